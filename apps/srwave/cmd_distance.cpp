// srwave distance REF TEST: symmetric surface distance, Hausdorff, PSNR, optional error map.
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "srwave/mesh_io.h"
#include "srwave/metrics.h"

namespace srwave::cli {

namespace {

struct DistanceArgs {
  std::string ref, test, map;
  ReadOptions read;
  size_t samples = 0;
  uint64_t seed = 1;
  int threads = 0;
  bool json = false;
};

nlohmann::json directed_json(const DirectedDistance& d) {
  return {{"rms", d.rms},
          {"mean", d.mean},
          {"max", d.max},
          {"area", d.area},
          {"area_samples", d.area_samples},
          {"vertex_samples", d.vertex_samples}};
}

nlohmann::json mesh_json(const std::string& path, const TriMesh& m) {
  return {{"path", path}, {"vertices", m.vertex_count()}, {"faces", m.face_count()}};
}

bool boxes_overlap(const TriMesh& a, const TriMesh& b) {
  const BoundingBox x = bounding_box(a.positions), y = bounding_box(b.positions);
  for (int k = 0; k < 3; ++k)
    if (x.max[k] < y.min[k] || y.max[k] < x.min[k]) return false;
  return true;
}

int run_distance(const DistanceArgs& args) {
  auto ref = read_mesh(args.ref, args.read);
  if (!ref) return report_error(ref.error());
  auto test = read_mesh(args.test, args.read);
  if (!test) return report_error(test.error());
  if (!boxes_overlap(*ref, *test))
    std::fprintf(stderr,
                 "srwave: warning: the bounding boxes of REF and TEST do not overlap "
                 "(different units or placement?)\n");

  DistanceOptions options;
  options.samples = args.samples;
  options.seed = args.seed;
  options.threads = args.threads;
  options.per_vertex_distance = !args.map.empty();
  auto report = surface_distance(*ref, *test, options);
  if (!report) return report_error(report.error());
  const DistanceReport& r = *report;

  double map_scale = 0;
  if (!args.map.empty()) {
    for (double d : r.test_vertex_distance) map_scale = std::max(map_scale, d);
    TriMesh colored = *test;
    colored.colors.resize(colored.positions.size());
    for (size_t v = 0; v < colored.positions.size(); ++v)
      colored.colors[v] = error_color(map_scale > 0 ? r.test_vertex_distance[v] / map_scale : 0.0);
    if (Status s = write_mesh(args.map, colored); !s) return report_error(s.error());
  }

  if (args.json) {
    nlohmann::json j = {{"ref", mesh_json(args.ref, *ref)},
                        {"test", mesh_json(args.test, *test)},
                        {"seed", args.seed},
                        {"bbox_diagonal", r.bbox_diagonal},
                        {"ref_to_test", directed_json(r.ref_to_test)},
                        {"test_to_ref", directed_json(r.test_to_ref)},
                        {"rms", r.rms},
                        {"hausdorff", r.hausdorff},
                        {"rms_relative", r.rms_relative},
                        {"hausdorff_relative", r.hausdorff_relative},
                        // JSON has no infinity: identical surfaces give null.
                        {"psnr_db", std::isfinite(r.psnr_db) ? nlohmann::json(r.psnr_db)
                                                             : nlohmann::json(nullptr)}};
    if (!args.map.empty()) j["map"] = {{"path", args.map}, {"blue", 0.0}, {"red", map_scale}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  const double diag = r.bbox_diagonal;
  fmt::print("REF   {}: {} vertices, {} faces, area {:.6g}\n", args.ref, ref->vertex_count(),
             ref->face_count(), r.ref_to_test.area);
  fmt::print("TEST  {}: {} vertices, {} faces, area {:.6g}\n", args.test, test->vertex_count(),
             test->face_count(), r.test_to_ref.area);
  fmt::print("bounding-box diagonal of REF: {:.6g}\n", diag);
  fmt::print("{:<12} {:>13} {:>13} {:>13} {:>10}\n", "direction", "RMS", "mean", "max", "samples");
  auto row = [](const char* name, const DirectedDistance& d) {
    fmt::print("{:<12} {:>13.6e} {:>13.6e} {:>13.6e} {:>10}\n", name, d.rms, d.mean, d.max,
               d.area_samples + d.vertex_samples);
  };
  row("REF->TEST", r.ref_to_test);
  row("TEST->REF", r.test_to_ref);
  fmt::print("symmetric RMS {:.6e}  ({:.6g} % of bbox diagonal)\n", r.rms, 100 * r.rms_relative);
  fmt::print("Hausdorff     {:.6e}  ({:.6g} % of bbox diagonal)\n", r.hausdorff,
             100 * r.hausdorff_relative);
  if (std::isfinite(r.psnr_db))
    fmt::print("PSNR          {:.3f} dB\n", r.psnr_db);
  else
    fmt::print("PSNR          inf (identical surfaces)\n");
  if (!args.map.empty())
    fmt::print("error map     {}: blue = 0, red = {:.6e} ({:.6g} % of bbox diagonal)\n", args.map,
               map_scale, 100 * map_scale / diag);
  return kExitOk;
}

}  // namespace

void add_distance_command(CLI::App& app, CommandList& commands) {
  auto args = std::make_shared<DistanceArgs>();
  CLI::App* sub = app.add_subcommand(
      "distance",
      "Symmetric surface distance between REF and TEST: RMS, mean, max per direction, "
      "Hausdorff, PSNR = 20 log10(bbox diagonal of REF / symmetric RMS)");
  sub->add_option("REF", args->ref, "reference mesh (.off .obj .ply .stl)")->required();
  sub->add_option("TEST", args->test, "mesh to measure")->required();
  sub->add_option("--samples", args->samples,
                  fmt::format("area samples per direction, plus every vertex for the max "
                              "[default: max({}, {} x faces of the sampled mesh), which keeps "
                              "the RMS within 1 % of its converged value]",
                              kMinDefaultSamples, kDefaultSamplesPerFace))
      ->check(CLI::PositiveNumber);
  sub->add_option("--seed", args->seed, "random seed; results are reproducible for a seed")
      ->default_val(1);
  sub->add_option("--threads", args->threads,
                  "worker threads, 0 = all cores (the result does not depend on it)")
      ->default_val(0)
      ->check(CLI::NonNegativeNumber);
  add_read_flags(sub, args->read);
  sub->add_flag("--json", args->json, "print the report as JSON");
  sub->add_option("--map", args->map,
                  "write TEST with per-vertex colours for its distance to REF, blue (0) to red "
                  "(max), as .ply or .obj");
  commands.push_back({sub, [args] { return run_distance(*args); }});
}

}  // namespace srwave::cli
