// Loading an SR mesh, remeshing it first when it is irregular (sr_input.h).
#include "sr_input.h"

#include "progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iterator>

#include "srwave/mesh_io.h"
#include "srwave/topology.h"

namespace srwave::cli {

Result<uint32_t> codec_base_vertices(const TriMesh& input, const RemeshOptions& options,
                                     const std::string& name) {
  const uint32_t vertices = static_cast<uint32_t>(input.vertex_count());
  const uint32_t largest = std::max<uint32_t>(vertices / 4, 4);
  uint32_t base = std::min(std::max<uint32_t>(vertices / 64, 64), largest);
  // The base error does not depend on the levels: trial runs with one level are cheap.
  RemeshOptions trial = options;
  trial.levels = 1;
  trial.evaluate = false;
  trial.progress = nullptr;
  for (;;) {
    trial.base_vertices = base;
    auto r = remesh(input, trial, name);
    if (!r) return r.error();
    if (r->report.base_error <= kCodecBaseTolerance || base >= largest) return base;
    base = std::min(2 * base, largest);
  }
}

Result<RemeshPolicy> parse_remesh_policy(const std::string& name) {
  if (name == "auto") return RemeshPolicy::kAuto;
  if (name == "always") return RemeshPolicy::kAlways;
  if (name == "never") return RemeshPolicy::kNever;
  return make_error(ErrorCode::kInvalidArgument,
                    "--remesh: expected auto, always or never, got '" + name + "'");
}

Result<double> parse_crease_angle(const std::string& text) {
  if (text == "auto") return -1.0;
  if (text == "off") return 0.0;
  size_t used = 0;
  double angle = -1;
  try {
    angle = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(angle >= 0 && angle < 180))
    return make_error(
        ErrorCode::kInvalidArgument,
        "--creases: expected auto, off or an angle in [0, 180) degrees, got '" + text + "'");
  return angle;
}

CLI::Validator crease_angle_validator() {
  return CLI::Validator(
      [](std::string& text) {
        auto angle = parse_crease_angle(text);
        return angle ? std::string() : angle.error().message;
      },
      "auto|off|DEG");
}

Result<SrInput> load_sr_input(const std::string& path, RemeshOptions options, RemeshPolicy policy,
                              const ReadOptions& read, bool base_search) {
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  SrInput in;
  auto t = Clock::now();
  auto mesh = read_mesh(path, read);
  if (!mesh) return mesh.error();
  in.original = std::move(mesh.value());
  in.seconds_read = since(t);
  t = Clock::now();
  Result<DetectedHierarchy> detected =
      make_error(ErrorCode::kNotSemiRegular, path + ": remeshing asked for");
  if (policy != RemeshPolicy::kAlways) detected = detect_hierarchy(in.original, {}, path);
  in.seconds_detect = since(t);
  if (!detected && policy == RemeshPolicy::kNever) return detected.error();
  if (detected && policy == RemeshPolicy::kAuto && detected->hierarchy.levels() < kMinCodecLevels)
    detected = make_error(ErrorCode::kNotSemiRegular, path + ": too few levels to code as is");
  if (detected) {
    SrMesh& sr = in.sr_meshes.emplace_back(SrMesh{std::move(detected->hierarchy), {}});
    sr.positions.resize(sr.hierarchy.total_vertex_count());
    for (uint32_t v = 0; v < sr.positions.size(); ++v)
      sr.positions[v] = in.original.positions[detected->input_vertex[v]];
    return in;
  }
  if (detected.error().code != ErrorCode::kNotSemiRegular) return detected.error();
  const TopologyReport topology =
      analyze_topology(in.original.triangles, static_cast<uint32_t>(in.original.vertex_count()));
  if (!topology.manifold || !topology.oriented)
    return make_error(ErrorCode::kNonManifold,
                      fmt::format("{}: not semi-regular, and cannot be remeshed: non-manifold or "
                                  "non-oriented ({} non-manifold edge(s), {} non-manifold "
                                  "vertex(es), {} misoriented edge(s))",
                                  path, topology.non_manifold_edges, topology.non_manifold_vertices,
                                  topology.misoriented_edges));
  const bool own_progress = !options.progress;
  if (own_progress) options.progress = terminal_progress("remesh: ");
  t = Clock::now();
  const bool search = base_search && options.base_vertices == 0 && options.levels == 0;
  if (options.base_vertices == 0) {
    auto base = codec_base_vertices(in.original, options, path);
    if (!base) return base.error();
    options.base_vertices = *base;
  }
  auto remeshed = remesh(in.original, options, path);
  if (!remeshed) {
    clear_progress();
    return remeshed.error();
  }
  in.sr_meshes.push_back({std::move(remeshed->hierarchy), std::move(remeshed->positions)});
  in.remeshed = true;
  in.crease_angle_degrees = remeshed->report.crease_angle_degrees;
  const int levels = in.sr().hierarchy.levels();
  // The codec's base as it came out (a bound the user gave may have kept more than the target).
  const uint32_t base = in.sr().hierarchy.base_vertex_count();
  const uint32_t input_vertices = static_cast<uint32_t>(in.original.vertex_count());
  uint32_t previous = 0;  // the base of the last smaller alternative (0: none yet)
  for (const BaseSearchTarget& target : kBaseSearchTargets) {
    if (!search) break;
    const uint64_t wanted = uint64_t{base} * target.numerator / target.denominator;
    const bool smaller = target.smaller();
    if (levels + target.extra_levels > kMaxLevels || wanted < kMinSearchBaseVertices ||
        wanted > input_vertices / kMaxSearchBaseFraction)
      continue;
    // The collapses run in one order whatever the target, so when the error bound stopped the
    // smaller target's base at or above this target, this target would give that base again.
    if (smaller && previous >= wanted) continue;
    RemeshOptions other_options = options;
    other_options.base_vertices = static_cast<uint32_t>(wanted);
    other_options.levels = levels + target.extra_levels;
    if (target.error_bound && other_options.base_max_error < 0)  // not given
      other_options.base_max_error = kDefaultBaseMaxError;
    if (own_progress) other_options.progress = terminal_progress(target.label);
    // A remeshing that fails (say, a base too small for the input's genus) only drops out.
    if (auto other = remesh(in.original, other_options, path)) {
      if (smaller) previous = other->hierarchy.base_vertex_count();
      in.sr_meshes.push_back({std::move(other->hierarchy), std::move(other->positions)});
    }
  }
  clear_progress();
  in.seconds_remesh = since(t);
  return in;
}

}  // namespace srwave::cli
