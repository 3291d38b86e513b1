// srwave msdm REF TEST: MSDM2 perceptual distortion (Lavoue 2011).
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "srwave/mesh_io.h"
#include "srwave/metrics.h"

namespace srwave::cli {

namespace {

struct MsdmArgs {
  std::string ref, test, map;
  ReadOptions read;
  int threads = 0;
  bool json = false;
};

int run_msdm(const MsdmArgs& args) {
  auto ref = read_mesh(args.ref, args.read);
  if (!ref) return report_error(ref.error());
  auto test = read_mesh(args.test, args.read);
  if (!test) return report_error(test.error());
  MsdmOptions options;
  options.threads = args.threads;
  options.per_vertex = !args.map.empty();
  auto report = msdm2(*ref, *test, options);
  if (!report) return report_error(report.error());
  const MsdmReport& r = *report;
  if (!args.map.empty()) {
    TriMesh colored = *test;
    colored.colors.resize(colored.positions.size());
    for (size_t v = 0; v < colored.positions.size(); ++v)
      colored.colors[v] = error_color(r.test_vertex_distortion[v]);
    if (Status s = write_mesh(args.map, colored); !s) return report_error(s.error());
  }
  if (args.json) {
    nlohmann::json j = {{"ref", args.ref},
                        {"test", args.test},
                        {"msdm2", r.msdm2},
                        {"ref_to_test", r.ref_to_test},
                        {"test_to_ref", r.test_to_ref},
                        {"scales", options.scales},
                        {"curvature_radius", options.curvature_radius}};
    if (!args.map.empty()) j["map"] = {{"path", args.map}, {"blue", 0.0}, {"red", 1.0}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("MSDM2 {:.6f}  (REF->TEST {:.6f}, TEST->REF {:.6f}; 0 = identical, 1 = worst)\n",
             r.msdm2, r.ref_to_test, r.test_to_ref);
  if (!args.map.empty()) fmt::print("distortion map {}: blue = 0, red = 1\n", args.map);
  return kExitOk;
}

}  // namespace

void add_msdm_command(CLI::App& app, CommandList& commands) {
  auto args = std::make_shared<MsdmArgs>();
  CLI::App* sub = app.add_subcommand(
      "msdm",
      "MSDM2 perceptual distortion of TEST against REF (Lavoue 2011), in [0, 1]: curvature "
      "statistics at 3 scales (1, 1.5, 2 % of the bbox diagonal), meshes of any connectivity");
  sub->add_option("REF", args->ref, "reference mesh (.off .obj .ply .stl)")->required();
  sub->add_option("TEST", args->test, "mesh to measure")->required();
  sub->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->default_val(0)
      ->check(CLI::NonNegativeNumber);
  add_read_flags(sub, args->read);
  sub->add_flag("--json", args->json, "print the report as JSON");
  sub->add_option(
      "--map", args->map,
      "write TEST with per-vertex colours for its local distortion, blue (0) to red (1)");
  commands.push_back({sub, [args] { return run_msdm(*args); }});
}

}  // namespace srwave::cli
