// srwave subdivide BASE -o OUT --levels N [--scheme midpoint|butterfly]
#include <fmt/format.h>

#include "commands.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/wavelet.h"

namespace srwave::cli {
namespace {

struct SubdivideOptions {
  std::string input, output;
  int levels = 1;
  std::string scheme = "butterfly";
  ReadOptions read;
};

int run_subdivide(const SubdivideOptions& o) {
  auto scheme = parse_predictor(o.scheme);
  if (!scheme) return report_error(scheme.error());
  auto base = read_mesh(o.input, o.read);
  if (!base) return report_error(base.error());
  auto h = build_hierarchy(base->triangles, static_cast<uint32_t>(base->positions.size()), o.levels,
                           o.input);
  if (!h) return report_error(h.error());
  // Subdivision is synthesis with zero coefficients.
  std::vector<Vec3d> positions(h->total_vertex_count());
  std::copy(base->positions.begin(), base->positions.end(), positions.begin());
  synthesize(*h, build_stencils(*h, *scheme), positions);
  const TriMesh out = finest_mesh(*h, positions);
  if (auto s = write_mesh(o.output, out); !s) return report_error(s.error());
  fmt::print(
      "{}: {} vertices, {} faces ({} level(s) of {} subdivision over {} vertices, {} faces)\n",
      o.output, out.positions.size(), out.triangles.size(), o.levels, predictor_name(*scheme),
      base->positions.size(), base->triangles.size());
  return kExitOk;
}

}  // namespace

void add_subdivide_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<SubdivideOptions>();
  CLI::App* sub = app.add_subcommand(
      "subdivide", "Make an SR mesh by rounds of 1:4 subdivision of a manifold triangle mesh");
  sub->add_option("base", options->input, "Base mesh (any manifold triangle mesh)")->required();
  sub->add_option("-o,--output", options->output, "Output mesh (.ply or .obj)")->required();
  sub->add_option("--levels", options->levels, "Rounds of 1:4 subdivision")
      ->required()
      ->check(CLI::Range(0, kMaxLevels));
  sub->add_option("--scheme", options->scheme, "Position of the new vertices")
      ->check(CLI::IsMember({"midpoint", "butterfly"}))
      ->capture_default_str();
  add_read_flags(sub, options->read);
  commands.push_back({sub, [options] { return run_subdivide(*options); }});
}

}  // namespace srwave::cli
