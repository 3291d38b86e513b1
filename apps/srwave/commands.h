// The srwave command line: one file per subcommand, each adding itself to the app.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "srwave/mesh_io.h"
#include "srwave/repair.h"
#include "srwave/result.h"

namespace srwave::cli {

// Exit statuses: 0 success, 1 bad data (the input or a file), 2 bad usage.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadData = 1;
inline constexpr int kExitUsage = 2;

// A subcommand: its CLI11 node and what runs when it is chosen. `run` returns an exit status.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using CommandList = std::vector<Command>;

// --triangulate and --repair on a command that reads input meshes (ReadOptions), and the note
// a repair that changed something prints.
inline void add_read_flags(CLI::App* sub, ReadOptions& options) {
  sub->add_flag("--triangulate", options.triangulate_polygons,
                "split the input's polygon faces into triangles (else they are an error)");
  sub->add_flag("--repair", options.repair,
                "orient the input's faces consistently, drop its repeated faces and split its "
                "non-manifold vertices and edges (CGAL's orient_polygon_soup; else such a mesh "
                "is an error where a manifold is needed)");
  options.on_repair = [](const std::string& path, const RepairReport& report) {
    if (report.changed())
      std::fprintf(stderr, "srwave: note: %s: repaired: %s\n", path.c_str(),
                   describe(report).c_str());
  };
}

// Prints "srwave: <message>" on one line to stderr and returns the exit status for the error.
int report_error(const Error& error);

void add_info_command(CLI::App& app, CommandList& commands);
void add_subdivide_command(CLI::App& app, CommandList& commands);
void add_analyze_command(CLI::App& app, CommandList& commands);
void add_synthesize_command(CLI::App& app, CommandList& commands);
void add_distance_command(CLI::App& app, CommandList& commands);
void add_msdm_command(CLI::App& app, CommandList& commands);
void add_remesh_command(CLI::App& app, CommandList& commands);
void add_segment_command(CLI::App& app, CommandList& commands);
void add_experiment_command(CLI::App& app, CommandList& commands);
void add_encode_command(CLI::App& app, CommandList& commands);
void add_decode_command(CLI::App& app, CommandList& commands);
void add_rd_command(CLI::App& app, CommandList& commands);

}  // namespace srwave::cli
