// The remeshing pipeline: validate, base complex, regions, refinement, evaluation.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

#include "remesh_internal.h"
#include "srwave/creases.h"
#include "srwave/mesh_io.h"
#include "srwave/topology.h"
#include "srwave/wavelet.h"

namespace srwave {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The input without unreferenced vertices (they would count as base vertices otherwise).
TriMesh compact(const TriMesh& in) {
  std::vector<uint32_t> map(in.positions.size(), kNoIndex);
  TriMesh out;
  out.triangles = in.triangles;
  for (Tri& t : out.triangles)
    for (uint32_t& v : t) {
      if (map[v] == kNoIndex) {
        map[v] = static_cast<uint32_t>(out.positions.size());
        out.positions.push_back(in.positions[v]);
      }
      v = map[v];
    }
  return out;
}

// Vertex count of the finest mesh after `levels` 1:4 subdivisions of `base`.
uint64_t sr_vertex_count(const TriMesh& base, int levels) {
  const TopologyReport t =
      analyze_topology(base.triangles, static_cast<uint32_t>(base.positions.size()));
  uint64_t v = t.vertices, e = t.edges, f = t.faces;
  for (int l = 0; l < levels; ++l) {
    v += e;
    e = 2 * e + 3 * f;
    f *= 4;
  }
  return v;
}

// The fewest levels (at least options.min_levels) whose finest mesh has at least
// options.density times the input's vertices.
int default_levels(const TriMesh& base, size_t input_vertices, const RemeshOptions& opt) {
  const TopologyReport t =
      analyze_topology(base.triangles, static_cast<uint32_t>(base.positions.size()));
  uint64_t v = t.vertices, e = t.edges, f = t.faces;
  const double target = opt.density * static_cast<double>(input_vertices);
  int levels = 0;
  while ((v < target || levels < opt.min_levels) && levels < kMaxLevels && 4 * f <= kMaxFaces) {
    v += e;
    e = 2 * e + 3 * f;
    f *= 4;
    ++levels;
  }
  return std::max(levels, 1);
}

// Faces of zero area or with a smallest angle below 0.01 degree.
size_t degenerate_faces(const TriMesh& mesh) {
  constexpr double kDegenerate = 0.01 * std::numbers::pi / 180;
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, mesh.triangles.size(), 4096), size_t{0},
      [&](const tbb::blocked_range<size_t>& r, size_t count) {
        for (size_t f = r.begin(); f < r.end(); ++f) {
          const Tri& t = mesh.triangles[f];
          const Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]],
                      &c = mesh.positions[t[2]];
          count += !(squared_norm(cross(b - a, c - a)) > 0) ||
                   remesh_detail::min_angle(a, b, c) < kDegenerate;
        }
        return count;
      },
      std::plus<>());
}

// Shares of purely normal coefficients and of normal energy under the unlifted Butterfly analysis.
void coefficient_shares(const SrHierarchy& h, const std::vector<Vec3d>& positions, double diagonal,
                        RemeshReport& report) {
  std::vector<Vec3d> data = positions;
  analyze(h, build_stencils(h, Predictor::kButterfly), data);
  const double tolerance = 1e-9 * diagonal;
  size_t normal = 0, odd = 0;
  double energy = 0, normal_energy = 0;
  for (int j = 1; j <= h.levels(); ++j) {
    const std::vector<LocalFrame> frames = local_frames(h, j, positions);
    for (uint32_t i = 0; i < h.odd_count(j); ++i) {
      const Vec3d& d = data[h.first_odd(j) + i];
      const double dn = dot(d, frames[i].normal);
      normal += norm(d - dn * frames[i].normal) <= tolerance;
      energy += squared_norm(d);
      normal_energy += dn * dn;
    }
    odd += h.odd_count(j);
  }
  report.normal_share = odd ? double(normal) / odd : 1.0;
  report.normal_energy_share = energy > 0 ? normal_energy / energy : 1.0;
}

// RMS distance of the points to a surface. No hint from the previous hit: it may
// lie far away, which makes the tree search a large ball.
double rms_distance(const std::vector<Vec3d>& points, const SurfaceIndex& surface) {
  const size_t n = points.size();
  const double sum = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 4096), 0.0,
      [&](const tbb::blocked_range<size_t>& r, double acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const double d = surface.closest(points[i]).distance;
          acc += d * d;
        }
        return acc;
      },
      std::plus<>());
  return std::sqrt(sum / static_cast<double>(std::max<size_t>(n, 1)));
}

// Points per direction of the quick check: area samples of the input against the SR mesh and of
// the SR mesh against the input.
constexpr size_t kCheckSamples = 200'000;

// The largest distance of `points` to `mesh`.
Result<double> max_distance(const std::vector<Vec3d>& points, const TriMesh& mesh) {
  auto index = SurfaceIndex::build(mesh, "base complex");
  if (!index) return index.error();
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, points.size(), 2048), 0.0,
      [&](const tbb::blocked_range<size_t>& r, double worst) {
        for (size_t i = r.begin(); i < r.end(); ++i)
          worst = std::max(worst, index->closest(points[i]).distance);
        return worst;
      },
      [](double x, double y) { return std::max(x, y); });
}

struct Validated {
  TriMesh input;
  std::optional<SurfaceIndex> index;
  double diagonal = 0;
};

// One base size refined: the result, its finest mesh and that mesh's closest-point index.
struct Trial {
  RemeshResult result;
  TriMesh sr;
  std::optional<SurfaceIndex> sr_index;
};

// Regions, refinement and the quick check on one base complex; fills the trial's result (its
// report's base, level, output and check fields) and adds to the stage times.
Status refine_on_base(const Validated& v, const remesh_detail::BaseComplex& base, int levels,
                      const RemeshOptions& opt, const std::string& name,
                      const std::function<void(const char*, double)>& progress,
                      RemeshStageTimes& seconds, Trial& trial) {
  RemeshResult& result = trial.result;
  const TriMesh& input = v.input;
  const SurfaceIndex& input_index = *v.index;
  const uint32_t nv = static_cast<uint32_t>(input.positions.size());
  RemeshReport& rep = result.report;
  auto t = Clock::now();
  result.base = base.mesh;
  rep.base_vertices = static_cast<uint32_t>(result.base.positions.size());
  rep.base_faces = static_cast<uint32_t>(result.base.triangles.size());
  rep.base_flips = base.flips;
  rep.levels = levels;
  auto h =
      build_hierarchy(result.base.triangles, rep.base_vertices, rep.levels, name + " base complex");
  if (!h) return h.error();
  result.hierarchy = std::move(*h);
  seconds.base += seconds_since(t);

  progress("regions", 0.15);
  t = Clock::now();
  auto base_index = SurfaceIndex::build(result.base, "base complex");
  if (!base_index) return base_index.error();
  // The input drawn on the base by the MAPS parameterisation: its faces' centroids give the
  // regions, its index the parameter -> input map. Vertices it lost: their projection.
  TriMesh param_mesh;
  param_mesh.triangles = input.triangles;
  param_mesh.positions.resize(nv);
  for (uint32_t i = 0; i < nv; ++i) {
    const uint32_t f = base.param_face.empty() ? kNoIndex : base.param_face[i];
    if (f == kNoIndex) {
      param_mesh.positions[i] = base_index->closest(input.positions[i]).point;
      continue;
    }
    const Tri& tri = result.base.triangles[f];
    const Vec3d& w = base.param_bary[i];
    param_mesh.positions[i] = w.x * result.base.positions[tri[0]] +
                              w.y * result.base.positions[tri[1]] +
                              w.z * result.base.positions[tri[2]];
  }
  auto param_index = SurfaceIndex::build(param_mesh, "parameter mesh");
  const remesh_detail::Regions regions = remesh_detail::assign_regions(
      param_mesh, result.base, *base_index,
      base.crease_edges.empty() ? std::vector<uint32_t>{}
                                : remesh_detail::crease_sides(result.base, base.crease_edges));
  const remesh_detail::PiercingIndex piercing(input, regions, input_index,
                                              param_index ? &param_mesh : nullptr);
  seconds.regions += seconds_since(t);

  progress("refine", 0.2);
  t = Clock::now();
  remesh_detail::RefineInput in;
  in.hierarchy = &result.hierarchy;
  in.base = &result.base;
  in.piercing = &piercing;
  in.input_index = &input_index;
  in.input = &input;
  in.options = &opt;
  if (param_index) {
    in.param_mesh = &param_mesh;
    in.param_index = &*param_index;
    if (!base.crease_edges.empty()) in.crease_edges = &base.crease_edges;
  }
  in.progress = [&](double f) { progress("refine", 0.2 + 0.6 * f); };
  remesh_detail::Refined refined = remesh_detail::refine(in);
  result.positions = std::move(refined.positions);
  rep.level_reports = std::move(refined.levels);
  rep.flipped_faces = refined.finest_flipped;
  rep.sr_vertices = result.hierarchy.total_vertex_count();
  rep.sr_faces = result.hierarchy.face_count.back();
  seconds.refine += seconds_since(t);

  progress("check", 0.8);
  t = Clock::now();
  rep.base_angles = angle_statistics(result.base);
  coefficient_shares(result.hierarchy, result.positions, v.diagonal, rep);
  trial.sr = finest_mesh(result.hierarchy, result.positions);
  rep.check_psnr_db = std::numeric_limits<double>::quiet_NaN();
  // The distance check only where the cheaper ones pass (it needs the SR mesh's index).
  if (opt.base_vertices || rep.flipped_faces > 0 || rep.normal_share < opt.accept_normal_share) {
    seconds.check += seconds_since(t);
    return Ok{};
  }
  const TriMesh& sr = trial.sr;
  auto sr_index = SurfaceIndex::build(sr, "SR mesh");
  if (!sr_index) return sr_index.error();
  // Area samples both ways: the SR mesh's vertices lie on the input (pierced), so its error sits
  // inside its faces (creases cut across), which vertex samples miss.
  const double rms =
      std::max(rms_distance(sample_surface(input, kCheckSamples, 1).points, *sr_index),
               rms_distance(sample_surface(sr, kCheckSamples, 1).points, input_index));
  rep.check_psnr_db =
      rms > 0 ? 20 * std::log10(v.diagonal / rms) : std::numeric_limits<double>::infinity();
  trial.sr_index.emplace(std::move(*sr_index));
  seconds.check += seconds_since(t);
  return Ok{};
}

// The evaluation of the chosen trial: two-sided distance, angles, degenerate faces.
Status evaluate_output(const Validated& v, const RemeshOptions& opt, RemeshStageTimes& seconds,
                       Trial& trial) {
  const auto t = Clock::now();
  RemeshReport& rep = trial.result.report;
  const TriMesh& sr = trial.sr;
  if (!trial.sr_index) {
    auto index = SurfaceIndex::build(sr, "SR mesh");
    if (!index) return index.error();
    trial.sr_index.emplace(std::move(*index));
  }
  rep.sr_angles = angle_statistics(sr);
  rep.degenerate_faces = degenerate_faces(sr);
  DistanceOptions d;
  d.samples = opt.error_samples;
  if (d.samples == 0 && sr.triangles.size() * kDefaultSamplesPerFace > kLargeOutputSamples)
    d.samples = kLargeOutputSamples;
  d.threads = opt.threads;
  auto distance = surface_distance(v.input, *v.index, sr, *trial.sr_index, d);
  if (!distance) return distance.error();
  rep.distance = std::move(*distance);
  seconds.evaluate += seconds_since(t);
  return Ok{};
}

// Order of the trials when none passes: fewer flipped faces, then enough normal coefficients,
// then a higher quick PSNR (not measured: lowest).
bool ranks_above(const RemeshReport& a, const RemeshReport& b, const RemeshOptions& opt) {
  if (a.flipped_faces != b.flipped_faces) return a.flipped_faces < b.flipped_faces;
  const bool normal_a = a.normal_share >= opt.accept_normal_share,
             normal_b = b.normal_share >= opt.accept_normal_share;
  if (normal_a != normal_b) return normal_a;
  auto psnr = [](double x) { return std::isnan(x) ? -std::numeric_limits<double>::infinity() : x; };
  return psnr(a.check_psnr_db) > psnr(b.check_psnr_db);
}

// The automatic base size's acceptance test (RemeshOptions::accept_*).
bool acceptable(const RemeshReport& r, const RemeshOptions& opt) {
  return r.flipped_faces == 0 && r.normal_share >= opt.accept_normal_share &&
         r.check_psnr_db >= opt.accept_check_psnr_db;
}

Result<RemeshResult> run(const TriMesh& raw, const RemeshOptions& opt, const std::string& name) {
  const auto start = Clock::now();
  auto progress = [&](const char* stage, double f) {
    if (opt.progress) opt.progress(stage, f);
  };
  if (opt.levels < 0 || opt.levels > kMaxLevels)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("--levels must be in 0..{} (0: automatic)", kMaxLevels));
  if (!(opt.max_normal_distance > 0))
    return make_error(ErrorCode::kInvalidArgument, "the normal search distance must be positive");
  if (!(opt.crease_angle_degrees < 180))
    return make_error(ErrorCode::kInvalidArgument,
                      "the crease angle must be below 180 degrees (negative: automatic)");
  SRWAVE_TRY(check_mesh_arrays(raw, name));
  if (raw.triangles.empty()) return make_error(ErrorCode::kInvalidMesh, name + ": no triangles");
  Validated v;
  v.input = compact(raw);
  const TriMesh& input = v.input;
  const uint32_t nv = static_cast<uint32_t>(input.positions.size());
  SRWAVE_TRY(build_connectivity(input.triangles, nv, name));
  auto input_index = SurfaceIndex::build(input, name.c_str());
  if (!input_index) return input_index.error();
  v.index.emplace(std::move(*input_index));
  v.diagonal = bounding_box(input.positions).diagonal();
  RemeshStageTimes seconds;
  seconds.validate = seconds_since(start);

  progress("base complex", 0.0);
  auto t = Clock::now();
  std::vector<uint32_t> targets;
  if (opt.base_vertices) {
    targets.push_back(std::min(opt.base_vertices, nv));
  } else {
    // K, 1.41K, 2K, 2.83K, ... up to a quarter of the input, and the quarter itself (decreasing).
    const uint32_t cap = std::max(nv / 4, 4u);
    const uint32_t k = std::min(kDefaultBaseVertices, cap);
    for (int i = 0;; ++i) {
      const auto m = static_cast<uint32_t>(std::lround(k * std::exp2(0.5 * i)));
      if (m > cap || m > k * 16) break;
      targets.insert(targets.begin(), m);
    }
    if (targets.front() < cap && cap <= k * 32) targets.insert(targets.begin(), cap);
    if (opt.levels) {
      // Explicit levels: the candidates below stop at the first base whose SR mesh exceeds
      // kMaxDensity times the input; a base has at least its target's vertices, and its SR mesh
      // about 4^levels times that, so larger targets need no simplification snapshot.
      const double factor = std::exp2(2.0 * opt.levels);
      size_t keep = 0;  // targets kept from the smallest up
      while (keep < targets.size() &&
             targets[targets.size() - 1 - keep] * factor <= kMaxDensity * double(nv))
        ++keep;
      keep = std::min(keep + 1, targets.size());  // and the first one above (estimates)
      targets.erase(targets.begin(), targets.end() - static_cast<std::ptrdiff_t>(keep));
    }
  }
  const double bound = opt.base_max_error >= 0 ? opt.base_max_error
                       : opt.base_vertices     ? 0
                                               : kDefaultBaseMaxError;
  const double max_error = bound > 0 ? bound * v.diagonal : std::numeric_limits<double>::infinity();
  const double crease_angle =
      opt.crease_angle_degrees < 0 ? automatic_crease_angle(input) : opt.crease_angle_degrees;
  auto bases = remesh_detail::build_base_complexes(input, targets, opt.flip_base_edges, max_error,
                                                   crease_angle * std::numbers::pi / 180);
  if (!bases) return bases.error();
  // Candidates from the smallest up; with explicit levels, those with an SR mesh of at most
  // kMaxDensity times the input (the smallest base is always a candidate).
  std::vector<size_t> candidates;
  for (size_t i = bases->size(); i-- > 0;) {
    const TriMesh& bm = (*bases)[i].mesh;
    if (i + 1 < bases->size() && bm.positions.size() == (*bases)[i + 1].mesh.positions.size())
      continue;  // the error bound stopped the simplification above both targets
    if (opt.levels && i + 1 < bases->size() &&
        sr_vertex_count(bm, opt.levels) > kMaxDensity * double(nv))
      break;
    candidates.push_back(i);
  }
  if (candidates.empty()) candidates.push_back(0);  // the largest
  seconds.base = seconds_since(t);

  // The smallest candidate whose refinement passes the acceptance test; else the best one tried.
  std::optional<Trial> best;
  std::vector<RemeshTrial> trials;
  for (size_t n = 0; n < candidates.size(); ++n) {
    const size_t i = candidates[n];
    Trial trial;
    RemeshReport& r = trial.result.report;
    const auto tb = Clock::now();
    auto base_error = max_distance(input.positions, (*bases)[i].mesh);
    if (!base_error) return base_error.error();
    const double base_error_relative = *base_error / v.diagonal;
    r.base_error = base_error_relative;
    seconds.base += seconds_since(tb);
    const int levels = opt.levels ? opt.levels : default_levels((*bases)[i].mesh, nv, opt);
    // One more level when only the quick PSNR fails (creases).
    const bool may_add_level =
        !opt.levels && !opt.base_vertices &&
        double(sr_vertex_count((*bases)[i].mesh, levels + 1)) <= kMaxExtraLevelDensity * nv;
    SRWAVE_TRY(refine_on_base(v, (*bases)[i], levels, opt, name, progress, seconds, trial));
    trials.push_back({r.base_vertices, r.levels, r.flipped_faces, r.normal_share, r.check_psnr_db});
    const bool psnr_only =
        !acceptable(r, opt) && r.flipped_faces == 0 && r.normal_share >= opt.accept_normal_share;
    if (!best || ranks_above(r, best->result.report, opt)) best = std::move(trial);
    if (opt.base_vertices || acceptable(best->result.report, opt)) break;
    if (!may_add_level || !psnr_only) continue;
    Trial finer;
    RemeshReport& f = finer.result.report;
    f.base_error = base_error_relative;
    SRWAVE_TRY(refine_on_base(v, (*bases)[i], levels + 1, opt, name, progress, seconds, finer));
    trials.push_back({f.base_vertices, f.levels, f.flipped_faces, f.normal_share, f.check_psnr_db});
    if (ranks_above(f, best->result.report, opt)) best = std::move(finer);
    if (acceptable(best->result.report, opt)) break;
  }
  if (opt.evaluate) {
    progress("evaluate", 0.9);
    SRWAVE_TRY(evaluate_output(v, opt, seconds, *best));
  }
  RemeshResult result = std::move(best->result);
  RemeshReport& rep = result.report;
  rep.input_vertices = nv;
  rep.input_faces = static_cast<uint32_t>(input.triangles.size());
  rep.trials = std::move(trials);
  rep.crease_angle_degrees = crease_angle;
  rep.seconds = seconds;
  rep.seconds.total = seconds_since(start);
  progress("done", 1.0);
  return result;
}

}  // namespace

AngleStatistics angle_statistics(const TriMesh& mesh) {
  AngleStatistics s;
  if (mesh.triangles.empty()) return s;
  constexpr double kDeg = 180 / std::numbers::pi;
  double sum = 0, lo = 180;
  size_t below10 = 0, below1 = 0;
  for (const Tri& t : mesh.triangles) {
    const double a = kDeg * remesh_detail::min_angle(mesh.positions[t[0]], mesh.positions[t[1]],
                                                     mesh.positions[t[2]]);
    sum += a;
    lo = std::min(lo, a);
    below10 += a < 10;
    below1 += a < 1;
  }
  const double n = static_cast<double>(mesh.triangles.size());
  s.min_degrees = lo;
  s.mean_degrees = sum / n;
  s.share_below_10 = below10 / n;
  s.share_below_1 = below1 / n;
  return s;
}

Result<RemeshResult> remesh(const TriMesh& input, const RemeshOptions& options,
                            const std::string& name) {
  if (options.threads > 0) {
    tbb::task_arena arena(options.threads);
    return arena.execute([&] { return run(input, options, name); });
  }
  return run(input, options, name);
}

}  // namespace srwave
