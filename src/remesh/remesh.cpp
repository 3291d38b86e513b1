// The remeshing pipeline: validate, base complex, regions, refinement, evaluation.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <fmt/format.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <numbers>

#include "remesh_internal.h"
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

struct Evaluation {
  size_t flipped = 0, degenerate = 0;
};

// Flipped faces (only when check_flips: the refinement counts them otherwise) and degenerate ones.
Evaluation check_faces(const TriMesh& sr, const TriMesh& input, const SurfaceIndex& index,
                       bool check_flips) {
  std::atomic<size_t> flipped{0}, degenerate{0};
  constexpr double kDegenerate = 0.01 * std::numbers::pi / 180;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, sr.triangles.size(), 4096),
      [&](const tbb::blocked_range<size_t>& r) {
        size_t fl = 0, dg = 0;
        remesh_detail::HitHint hint;
        for (size_t f = r.begin(); f < r.end(); ++f) {
          const Tri& t = sr.triangles[f];
          const Vec3d &a = sr.positions[t[0]], &b = sr.positions[t[1]], &c = sr.positions[t[2]];
          const Vec3d n = cross(b - a, c - a);
          if (!(squared_norm(n) > 0) || remesh_detail::min_angle(a, b, c) < kDegenerate) ++dg;
          if (check_flips) fl += remesh_detail::flipped_against_input(a, b, c, input, index, &hint);
        }
        flipped += fl;
        degenerate += dg;
      });
  return {flipped.load(), degenerate.load()};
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
  SRWAVE_TRY(check_mesh_arrays(raw, name));
  if (raw.triangles.empty()) return make_error(ErrorCode::kInvalidMesh, name + ": no triangles");
  const TriMesh input = compact(raw);
  const uint32_t nv = static_cast<uint32_t>(input.positions.size());
  SRWAVE_TRY(build_connectivity(input.triangles, nv, name));
  RemeshResult result;
  RemeshReport& rep = result.report;
  rep.input_vertices = nv;
  rep.input_faces = static_cast<uint32_t>(input.triangles.size());
  auto input_index = SurfaceIndex::build(input, name.c_str());
  if (!input_index) return input_index.error();
  rep.seconds.validate = seconds_since(start);

  progress("base complex", 0.0);
  auto t = Clock::now();
  const double diagonal = bounding_box(input.positions).diagonal();
  std::vector<uint32_t> targets;
  if (opt.base_vertices) {
    targets.push_back(std::min(opt.base_vertices, nv));
  } else {
    // K, 2K, 4K, ... up to a quarter of the input, and the quarter itself (decreasing).
    const uint32_t cap = std::max(nv / 4, 4u);
    const uint32_t k = std::min(kDefaultBaseVertices, cap);
    for (uint32_t m = k; m <= cap && m <= k * 16; m *= 2) targets.insert(targets.begin(), m);
    if (targets.front() < cap && cap <= k * 32) targets.insert(targets.begin(), cap);
  }
  auto bases = remesh_detail::build_base_complexes(input, targets, opt.flip_base_edges);
  if (!bases) return bases.error();
  // From the smallest base up: the first one close enough to every input vertex.
  size_t chosen = 0;
  for (size_t i = bases->size(); i-- > 0;) {
    auto index = SurfaceIndex::build((*bases)[i].mesh, "base complex");
    if (!index) return index.error();
    std::atomic<uint64_t> worst{0};  // bit pattern of a non-negative double: ordered like it
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, nv, 2048),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        double w = 0;
                        for (uint32_t v = r.begin(); v < r.end(); ++v)
                          w = std::max(w, index->closest(input.positions[v]).distance);
                        uint64_t bits = std::bit_cast<uint64_t>(w), cur = worst.load();
                        while (bits > cur && !worst.compare_exchange_weak(cur, bits)) {
                        }
                      });
    const double error = std::bit_cast<double>(worst.load()) / diagonal;
    // With explicit levels, a base whose SR mesh would exceed kMaxDensity times the input is
    // too large (the smallest one is always allowed).
    if (opt.levels && i + 1 < bases->size() &&
        sr_vertex_count((*bases)[i].mesh, opt.levels) > kMaxDensity * double(nv))
      break;
    // A base triangle pointing against the input passes that to all its descendants.
    const TriMesh& bm = (*bases)[i].mesh;
    size_t flipped = 0;
    for (const Tri& f : bm.triangles)
      flipped += remesh_detail::flipped_against_input(bm.positions[f[0]], bm.positions[f[1]],
                                                      bm.positions[f[2]], input, *input_index);
    rep.base_error = error;
    chosen = i;
    if (rep.base_error <= opt.base_tolerance && flipped == 0) break;
  }
  result.base = std::move((*bases)[chosen].mesh);
  const std::vector<uint32_t> param_face = std::move((*bases)[chosen].param_face);
  const std::vector<Vec3d> param_bary = std::move((*bases)[chosen].param_bary);
  rep.base_vertices = static_cast<uint32_t>(result.base.positions.size());
  rep.base_faces = static_cast<uint32_t>(result.base.triangles.size());
  rep.base_flips = (*bases)[chosen].flips;
  rep.levels = opt.levels ? opt.levels : default_levels(result.base, nv, opt);
  auto h =
      build_hierarchy(result.base.triangles, rep.base_vertices, rep.levels, name + " base complex");
  if (!h) return h.error();
  result.hierarchy = std::move(*h);
  rep.seconds.base = seconds_since(t);

  progress("regions", 0.15);
  t = Clock::now();
  auto base_index = SurfaceIndex::build(result.base, "base complex");
  if (!base_index) return base_index.error();
  // The input drawn on the base by the MAPS parameterisation: its faces' centroids give the
  // regions, its index the parameter -> input map. Vertices it lost: their projection.
  TriMesh param_mesh;
  param_mesh.triangles = input.triangles;
  param_mesh.positions.resize(nv);
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t f = param_face.empty() ? kNoIndex : param_face[v];
    if (f == kNoIndex) {
      param_mesh.positions[v] = base_index->closest(input.positions[v]).point;
      continue;
    }
    const Tri& t = result.base.triangles[f];
    const Vec3d& w = param_bary[v];
    param_mesh.positions[v] = w.x * result.base.positions[t[0]] +
                              w.y * result.base.positions[t[1]] + w.z * result.base.positions[t[2]];
  }
  auto param_index = SurfaceIndex::build(param_mesh, "parameter mesh");
  const remesh_detail::Regions regions =
      remesh_detail::assign_regions(param_mesh, result.base, *base_index);
  const remesh_detail::PiercingIndex piercing(input, regions, *input_index,
                                              param_index ? &param_mesh : nullptr);
  rep.seconds.regions = seconds_since(t);

  progress("refine", 0.2);
  t = Clock::now();
  remesh_detail::RefineInput in;
  in.hierarchy = &result.hierarchy;
  in.base = &result.base;
  in.piercing = &piercing;
  in.input_index = &*input_index;
  in.input = &input;
  in.options = &opt;
  if (param_index) {
    in.param_mesh = &param_mesh;
    in.param_index = &*param_index;
  }
  in.progress = [&](double f) { progress("refine", 0.2 + 0.6 * f); };
  remesh_detail::Refined refined = remesh_detail::refine(in);
  result.positions = std::move(refined.positions);
  rep.level_reports = std::move(refined.levels);
  const size_t finest_flipped = refined.finest_flipped;
  rep.sr_vertices = result.hierarchy.total_vertex_count();
  rep.sr_faces = result.hierarchy.face_count.back();
  rep.seconds.refine = seconds_since(t);

  progress("evaluate", 0.8);
  t = Clock::now();
  rep.base_angles = angle_statistics(result.base);
  if (opt.evaluate) {
    const TriMesh sr = finest_mesh(result.hierarchy, result.positions);
    rep.sr_angles = angle_statistics(sr);
    const Evaluation e = check_faces(sr, input, *input_index, false);
    rep.flipped_faces = finest_flipped;
    rep.degenerate_faces = e.degenerate;
    coefficient_shares(result.hierarchy, result.positions, bounding_box(input.positions).diagonal(),
                       rep);
    DistanceOptions d;
    d.samples = opt.error_samples;
    if (d.samples == 0 && sr.triangles.size() * kDefaultSamplesPerFace > kLargeOutputSamples)
      d.samples = kLargeOutputSamples;
    d.threads = opt.threads;
    auto distance = surface_distance(input, sr, d);
    if (!distance) return distance.error();
    rep.distance = std::move(*distance);
  }
  rep.seconds.evaluate = seconds_since(t);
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
