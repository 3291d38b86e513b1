// srwave remesh IN -o OUT.ply: irregular mesh -> normal-mesh-like SR mesh, vertices coarse to fine.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "progress.h"
#include "srwave/mesh_io.h"
#include "srwave/remesh.h"
#include "srwave/topology.h"

namespace srwave::cli {

namespace {

struct RemeshArgs {
  std::string input, output;
  ReadOptions read;
  int levels = 0;
  uint32_t base_vertices = 0;
  size_t samples = 0;
  double base_max_error = -1;    // percent of the diagonal; < 0: the library's default
  std::string creases = "auto";  // parse_crease_angle
  int threads = 0;
  bool json = false, no_flips = false, no_evaluate = false, no_capture = false;
};

nlohmann::json angles_json(const AngleStatistics& a) {
  return {{"min_degrees", a.min_degrees},
          {"mean_degrees", a.mean_degrees},
          {"share_below_10", a.share_below_10},
          {"share_below_1", a.share_below_1}};
}

nlohmann::json report_json(const RemeshArgs& args, const RemeshReport& r) {
  nlohmann::json levels = nlohmann::json::array();
  for (const RemeshLevelReport& l : r.level_reports)
    levels.push_back({{"level", l.level},
                      {"odd", l.odd},
                      {"pierced", l.pierced},
                      {"closest_point", l.closest_point},
                      {"edge_midpoint", l.edge_midpoint},
                      {"relaxed", l.relaxed},
                      {"captured", l.captured}});
  nlohmann::json trials = nlohmann::json::array();
  for (const RemeshTrial& t : r.trials)
    trials.push_back({{"base_vertices", t.base_vertices},
                      {"levels", t.levels},
                      {"flipped_faces", t.flipped_faces},
                      {"normal_share", t.normal_share},
                      {"check_psnr_db", finite_or_null(t.check_psnr_db)}});
  nlohmann::json j = {
      {"input", {{"path", args.input}, {"vertices", r.input_vertices}, {"faces", r.input_faces}}},
      {"output", args.output},
      {"base",
       {{"vertices", r.base_vertices},
        {"faces", r.base_faces},
        {"flips", r.base_flips},
        {"max_input_distance_relative", r.base_error}}},
      {"crease_angle_degrees", r.crease_angle_degrees},
      {"levels", r.levels},
      {"sr_vertices", r.sr_vertices},
      {"sr_faces", r.sr_faces},
      {"per_level", levels},
      {"base_trials", trials},
      {"base_angles", angles_json(r.base_angles)},
      {"normal_share", r.normal_share},
      {"normal_energy_share", r.normal_energy_share},
      {"check_psnr_db", finite_or_null(r.check_psnr_db)},
      {"flipped_faces", r.flipped_faces},
      {"seconds",
       {{"validate", r.seconds.validate},
        {"base", r.seconds.base},
        {"regions", r.seconds.regions},
        {"refine", r.seconds.refine},
        {"check", r.seconds.check},
        {"evaluate", r.seconds.evaluate},
        {"total", r.seconds.total}}}};
  if (!args.no_evaluate) {
    const DistanceReport& d = r.distance;
    j["error"] = {{"rms", d.rms},
                  {"hausdorff", d.hausdorff},
                  {"bbox_diagonal", d.bbox_diagonal},
                  {"rms_relative", d.rms_relative},
                  {"hausdorff_relative", d.hausdorff_relative},
                  {"psnr_db", finite_or_null(d.psnr_db)}};
    j["sr_angles"] = angles_json(r.sr_angles);
    j["degenerate_faces"] = r.degenerate_faces;
  }
  return j;
}

void print_text(const RemeshArgs& args, const RemeshReport& r) {
  fmt::print("input:    {}: {} vertices, {} faces\n", args.input, r.input_vertices, r.input_faces);
  fmt::print(
      "base:     {} vertices, {} faces ({} flips), min angle {:.2f} deg, max input distance {:.3g} "
      "% of bbox diagonal\n",
      r.base_vertices, r.base_faces, r.base_flips, r.base_angles.min_degrees, 100 * r.base_error);
  fmt::print("output:   {}: {} levels, {} vertices, {} faces\n", args.output, r.levels,
             r.sr_vertices, r.sr_faces);
  if (r.crease_angle_degrees > 0)
    fmt::print("creases:  edges bending by more than {:g} degrees kept on base edges\n",
               r.crease_angle_degrees);
  for (const RemeshLevelReport& l : r.level_reports)
    fmt::print(
        "level {:>2}: {:>9} new vertices, {:>9} pierced, {:>7} closest point, {:>7} relaxed, "
        "{:>7} edge midpoint, {:>5} captured\n",
        l.level, l.odd, l.pierced, l.closest_point, l.relaxed, l.edge_midpoint, l.captured);
  if (r.trials.size() > 1) {
    fmt::print("tried:   ");
    for (const RemeshTrial& t : r.trials)
      fmt::print(" base {} ({} flipped, {:.1f} % normal, quick PSNR {});", t.base_vertices,
                 t.flipped_faces, 100 * t.normal_share,
                 std::isnan(t.check_psnr_db) ? std::string("not measured")
                                             : fmt::format("{:.1f} dB", t.check_psnr_db));
    fmt::print("\n");
  }
  fmt::print("normal:   {:.2f} % of coefficients purely normal, {:.4f} % of energy normal\n",
             100 * r.normal_share, 100 * r.normal_energy_share);
  fmt::print("faces:    {} flipped\n", r.flipped_faces);
  if (!args.no_evaluate) {
    const DistanceReport& d = r.distance;
    fmt::print(
        "error:    RMS {:.4e} ({:.4g} % of bbox diagonal), Hausdorff {:.4e} ({:.4g} %), "
        "PSNR {:.2f} dB\n",
        d.rms, 100 * d.rms_relative, d.hausdorff, 100 * d.hausdorff_relative, d.psnr_db);
    fmt::print("angles:   min {:.2f} deg, mean of minima {:.2f} deg, {:.3f} % below 10 deg\n",
               r.sr_angles.min_degrees, r.sr_angles.mean_degrees, 100 * r.sr_angles.share_below_10);
    fmt::print("faces:    {} degenerate\n", r.degenerate_faces);
  }
  fmt::print(
      "seconds:  validate {:.2f}, base {:.2f}, regions {:.2f}, refine {:.2f}, check {:.2f}, "
      "evaluate {:.2f}, total {:.2f}\n",
      r.seconds.validate, r.seconds.base, r.seconds.regions, r.seconds.refine, r.seconds.check,
      r.seconds.evaluate, r.seconds.total);
}

int run_remesh(const RemeshArgs& args) {
  auto mesh = read_mesh(args.input, args.read);
  if (!mesh) return report_error(mesh.error());
  const TopologyReport t =
      analyze_topology(mesh->triangles, static_cast<uint32_t>(mesh->positions.size()));
  if (!t.manifold || !t.oriented)
    return report_error(make_error(
        ErrorCode::kNonManifold,
        fmt::format("{}: cannot remesh a non-manifold or non-oriented mesh ({} non-manifold "
                    "edge(s), {} non-manifold vertex(es), {} misoriented edge(s))",
                    args.input, t.non_manifold_edges, t.non_manifold_vertices,
                    t.misoriented_edges)));
  RemeshOptions options;
  options.levels = args.levels;
  options.base_vertices = args.base_vertices;
  if (args.base_max_error >= 0) options.base_max_error = args.base_max_error / 100;
  auto creases = parse_crease_angle(args.creases);
  if (!creases) return report_error(creases.error());
  options.crease_angle_degrees = *creases;
  options.error_samples = args.samples;
  options.threads = args.threads;
  options.flip_base_edges = !args.no_flips;
  options.capture_features = !args.no_capture;
  options.evaluate = !args.no_evaluate;
  options.progress = terminal_progress();
  auto result = remesh(*mesh, options, args.input);
  clear_progress();
  if (!result) return report_error(result.error());
  const TriMesh sr = finest_mesh(result->hierarchy, result->positions);
  if (Status s = write_mesh(args.output, sr); !s) return report_error(s.error());
  if (args.json)
    fmt::print("{}\n", report_json(args, result->report).dump(2));
  else
    print_text(args, result->report);
  return kExitOk;
}

}  // namespace

void add_remesh_command(CLI::App& app, CommandList& commands) {
  auto args = std::make_shared<RemeshArgs>();
  CLI::App* sub = app.add_subcommand(
      "remesh",
      "Remesh an irregular manifold mesh into a normal-mesh-like semi-regular mesh (vertices "
      "listed coarse to fine); reports error, normal share, angles, flips and stage times");
  sub->add_option("IN", args->input, "input mesh (.off .obj .ply .stl)")->required();
  sub->add_option("-o,--output", args->output, "output SR mesh (.ply or .obj)")->required();
  sub->add_option("--levels", args->levels,
                  "subdivision levels [default: the fewest, at least 3, that make the SR mesh at "
                  "least 4x as dense as the input]")
      ->check(CLI::Range(1, kMaxLevels));
  sub->add_option(
         "--base-vertices", args->base_vertices,
         fmt::format("vertices of the base complex [default: the smallest of {0}, "
                     "1.41x{0}, 2x{0}, 2.83x{0}, ... up to a quarter of the input whose refinement "
                     "has no flipped face, >= {1:g} % normal coefficients and a quick "
                     "PSNR >= {2:g} dB]",
                     kDefaultBaseVertices, 100 * RemeshOptions{}.accept_normal_share,
                     RemeshOptions{}.accept_check_psnr_db))
      ->check(CLI::Range(4u, 1u << 24));
  sub->add_option("--base-max-error", args->base_max_error,
                  fmt::format("no base collapse may leave an input vertex farther than this "
                              "from the base, in % of the bbox diagonal (0: no bound); keeps "
                              "thin parts in the base [default: {:g} with the automatic base "
                              "size, none with --base-vertices]",
                              100 * kDefaultBaseMaxError))
      ->check(CLI::Range(0.0, 100.0));
  sub->add_option("--creases", args->creases,
                  "DEG: keep creases, input edges whose faces bend by more than DEG degrees stay "
                  "chains of base edges and the new vertices on them stay on the crease; off: "
                  "none; auto: 45 on piecewise smooth (CAD) meshes, whose creases form long "
                  "chains, off on others")
      ->capture_default_str()
      ->check(crease_angle_validator());
  sub->add_option("--samples", args->samples,
                  fmt::format("area samples per direction for the remeshing error [default: "
                              "metrics default, at most {}]",
                              kLargeOutputSamples))
      ->check(CLI::PositiveNumber);
  sub->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->default_val(0)
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--no-flips", args->no_flips, "keep the simplified base complex as is");
  sub->add_flag("--no-capture", args->no_capture,
                "leave the finest level's vertices where the refinement put them (no feature "
                "capture of input vertices the SR surface misses)");
  sub->add_flag("--no-evaluate", args->no_evaluate,
                "skip the error, normal-share and face checks (faster)");
  add_read_flags(sub, args->read);
  sub->add_flag("--json", args->json, "print the report as JSON");
  commands.push_back({sub, [args] { return run_remesh(*args); }});
}

}  // namespace srwave::cli
