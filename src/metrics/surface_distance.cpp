// Symmetric surface distance by area sampling and closest-point queries.
// Based on: N. Aspert, D. Santa-Cruz, T. Ebrahimi, "MESH: Measuring errors between surfaces
// using the Hausdorff distance", ICME 2002; P. Cignoni, C. Rocchini, R. Scopigno, "Metro:
// measuring error on simplified surfaces", CGF 17(2), 1998.
//
// Determinism: sample j of a mesh is a pure function of (seed, its triangle, j), and the work is
// cut into fixed chunks of samples whose partial sums are added in chunk order, so the numbers do
// not depend on the thread count or on scheduling.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "srwave/metrics.h"

namespace srwave {

namespace {

constexpr size_t kChunkSamples = 4096;  // fixed: part of what makes the result reproducible
constexpr size_t kNoHint = ~size_t{0};

uint64_t mix64(uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
double to_unit(uint64_t x) {
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

double triangle_area(const TriMesh& m, const Tri& t) {
  const Vec3d& a = m.positions[t[0]];
  return 0.5 * norm(cross(m.positions[t[1]] - a, m.positions[t[2]] - a));
}

// Stratified allocation: triangle f owns samples [offset[f], offset[f + 1]).
struct SamplePlan {
  std::vector<double> area;      // per triangle
  std::vector<uint64_t> offset;  // size F + 1
  double total_area = 0;
};

SamplePlan plan_samples(const TriMesh& mesh, size_t count) {
  SamplePlan plan;
  const size_t faces = mesh.triangles.size();
  plan.area.resize(faces);
  plan.offset.resize(faces + 1);
  for (size_t f = 0; f < faces; ++f) {
    plan.area[f] = triangle_area(mesh, mesh.triangles[f]);
    plan.total_area += plan.area[f];
  }
  double cumulative = 0;
  plan.offset[0] = 0;
  for (size_t f = 0; f < faces; ++f) {
    cumulative += plan.area[f];
    const double share = std::min(1.0, cumulative / plan.total_area);
    plan.offset[f + 1] = static_cast<uint64_t>(std::floor(share * count + 0.5));
  }
  plan.offset[faces] = count;
  return plan;
}

// Sample j (the i-th of triangle f): uniform on the triangle from two hashed uniforms.
Vec3d sample_point(const TriMesh& mesh, uint32_t f, uint64_t j, uint64_t seed) {
  const uint64_t key = mix64(seed ^ mix64(j * 2 + 1));
  const double s = std::sqrt(to_unit(key)), r = to_unit(mix64(key ^ f));
  const Tri& t = mesh.triangles[f];
  return (1 - s) * mesh.positions[t[0]] + (s * (1 - r)) * mesh.positions[t[1]] +
         (s * r) * mesh.positions[t[2]];
}

struct Partial {
  double sum_d2 = 0, sum_d = 0, max = 0;
};

template <class Body>
void run_parallel(int threads, size_t chunks, Body&& body) {
  auto loop = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t c = r.begin(); c != r.end(); ++c) body(c);
                      });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(loop);
  } else {
    loop();
  }
}

// Distances from the samples of X to Y; per-vertex distances of X when `vertex_distance`.
// Distances below `zero` (rounding of the closest-point construction) count as 0, so that a mesh
// against itself gives exactly 0.
DirectedDistance directed(const TriMesh& x, const SurfaceIndex& y, size_t count, double zero,
                          const DistanceOptions& options, std::vector<double>* vertex_distance) {
  const SamplePlan plan = plan_samples(x, count);
  DirectedDistance out;
  out.area = plan.total_area;
  out.area_samples = count;
  // Weight of a sample of triangle f: area(f) / samples(f), normalised by the area of the
  // triangles that received samples (all of them once count is above the face count).
  const size_t chunks = (count + kChunkSamples - 1) / kChunkSamples;
  std::vector<Partial> partial(chunks);
  run_parallel(options.threads, chunks, [&](size_t c) {
    const uint64_t begin = c * kChunkSamples,
                   end = std::min<uint64_t>(count, begin + kChunkSamples);
    size_t f = static_cast<size_t>(std::upper_bound(plan.offset.begin(), plan.offset.end(), begin) -
                                   plan.offset.begin() - 1);
    Partial p;
    SurfaceIndex::Hit hint;
    size_t hint_face = kNoHint;
    for (uint64_t j = begin; j < end; ++j) {
      while (plan.offset[f + 1] <= j) ++f;
      const Vec3d q = sample_point(x, static_cast<uint32_t>(f), j, options.seed);
      // The previous hit is a good start only within the same triangle of X: the next triangle
      // in file order may be anywhere, and a far hint makes the tree search a large ball (on a
      // dense Y that cost ~40 us per query). Elsewhere the index's own nearest-point hint.
      hint = hint_face == f ? y.closest(q, hint) : y.closest(q);
      hint_face = f;
      const double d = hint.distance > zero ? hint.distance : 0.0;
      const double w = plan.area[f] / static_cast<double>(plan.offset[f + 1] - plan.offset[f]);
      p.sum_d2 += w * d * d;
      p.sum_d += w * d;
      p.max = std::max(p.max, d);
    }
    partial[c] = p;
  });
  double covered = 0;
  for (size_t f = 0; f < plan.area.size(); ++f)
    if (plan.offset[f + 1] > plan.offset[f]) covered += plan.area[f];
  Partial total;
  for (const Partial& p : partial) {
    total.sum_d2 += p.sum_d2;
    total.sum_d += p.sum_d;
    total.max = std::max(total.max, p.max);
  }
  if (covered > 0) {
    out.rms = std::sqrt(total.sum_d2 / covered);
    out.mean = total.sum_d / covered;
  }
  out.max = total.max;

  const bool want_vertices = options.sample_vertices || vertex_distance;
  if (want_vertices) {
    std::vector<char> used(x.positions.size(), 0);
    for (const Tri& t : x.triangles) used[t[0]] = used[t[1]] = used[t[2]] = 1;
    std::vector<double> local(x.positions.size(), 0.0);
    const size_t vchunks = (x.positions.size() + kChunkSamples - 1) / kChunkSamples;
    std::vector<double> vmax(vchunks, 0.0);
    run_parallel(options.threads, vchunks, [&](size_t c) {
      const size_t begin = c * kChunkSamples,
                   end = std::min(x.positions.size(), begin + kChunkSamples);
      for (size_t v = begin; v < end; ++v) {
        if (!used[v]) continue;
        const double d = y.closest(x.positions[v]).distance;
        local[v] = d > zero ? d : 0.0;
        vmax[c] = std::max(vmax[c], local[v]);
      }
    });
    if (options.sample_vertices) {
      out.vertex_samples = static_cast<size_t>(std::count(used.begin(), used.end(), 1));
      for (double m : vmax) out.max = std::max(out.max, m);
    }
    if (vertex_distance) *vertex_distance = std::move(local);
  }
  return out;
}

size_t default_samples(const TriMesh& mesh) {
  return std::max(kMinDefaultSamples, kDefaultSamplesPerFace * mesh.triangles.size());
}

}  // namespace

SurfaceSamples sample_surface(const TriMesh& mesh, size_t count, uint64_t seed) {
  SurfaceSamples out;
  if (mesh.triangles.empty() || count == 0) return out;
  const SamplePlan plan = plan_samples(mesh, count);
  if (!(plan.total_area > 0)) return out;
  out.points.reserve(count);
  out.face.reserve(count);
  size_t f = 0;
  for (uint64_t j = 0; j < count; ++j) {
    while (plan.offset[f + 1] <= j) ++f;
    out.points.push_back(sample_point(mesh, static_cast<uint32_t>(f), j, seed));
    out.face.push_back(static_cast<uint32_t>(f));
  }
  return out;
}

Result<DistanceReport> surface_distance(const TriMesh& ref, const TriMesh& test,
                                        const DistanceOptions& options) {
  if (options.threads < 0) return make_error(ErrorCode::kInvalidArgument, "threads must be >= 0");
  auto ref_index = SurfaceIndex::build(ref, "REF");
  if (!ref_index) return ref_index.error();
  auto test_index = SurfaceIndex::build(test, "TEST");
  if (!test_index) return test_index.error();
  return surface_distance(ref, *ref_index, test, *test_index, options);
}

Result<DistanceReport> surface_distance(const TriMesh& ref, const SurfaceIndex& ref_index,
                                        const TriMesh& test, const DistanceOptions& options) {
  auto test_index = SurfaceIndex::build(test, "TEST");
  if (!test_index) return test_index.error();
  return surface_distance(ref, ref_index, test, *test_index, options);
}

Result<DistanceReport> surface_distance(const TriMesh& ref, const SurfaceIndex& ref_index,
                                        const TriMesh& test, const SurfaceIndex& test_index,
                                        const DistanceOptions& options) {
  if (options.threads < 0) return make_error(ErrorCode::kInvalidArgument, "threads must be >= 0");
  DistanceReport report;
  report.bbox_diagonal = bounding_box(ref.positions).diagonal();
  if (!std::isfinite(report.bbox_diagonal) || !(report.bbox_diagonal > 0))
    return make_error(ErrorCode::kInvalidMesh, "REF: bounding box is degenerate or overflows");
  // Rounding scale: coordinates carry ~1e-16 relative error, far from the origin too.
  const BoundingBox test_box = bounding_box(test.positions), ref_box = bounding_box(ref.positions);
  double magnitude = report.bbox_diagonal;
  for (const BoundingBox* b : {&ref_box, &test_box})
    for (int k = 0; k < 3; ++k)
      magnitude = std::max({magnitude, std::abs(b->min[k]), std::abs(b->max[k])});
  const double zero = 1e-13 * magnitude;
  const size_t ref_samples = options.samples ? options.samples : default_samples(ref);
  const size_t test_samples = options.samples ? options.samples : default_samples(test);
  report.ref_to_test = directed(ref, test_index, ref_samples, zero, options, nullptr);
  report.test_to_ref =
      directed(test, ref_index, test_samples, zero, options,
               options.per_vertex_distance ? &report.test_vertex_distance : nullptr);
  report.rms = std::max(report.ref_to_test.rms, report.test_to_ref.rms);
  report.hausdorff = std::max(report.ref_to_test.max, report.test_to_ref.max);
  report.psnr_db = report.rms > 0 ? 20.0 * std::log10(report.bbox_diagonal / report.rms)
                                  : std::numeric_limits<double>::infinity();
  report.rms_relative = report.rms / report.bbox_diagonal;
  report.hausdorff_relative = report.hausdorff / report.bbox_diagonal;
  return report;
}

Rgb8 error_color(double t) {
  if (!(t > 0)) t = 0;  // also NaN
  if (t > 1) t = 1;
  // Piecewise-linear blue -> cyan -> green -> yellow -> red, 4 equal segments.
  const double s = 4 * t;
  double r = 0, g = 0, b = 0;
  if (s < 1)
    g = s, b = 1;
  else if (s < 2)
    g = 1, b = 2 - s;
  else if (s < 3)
    r = s - 2, g = 1;
  else
    r = 1, g = 4 - s;
  auto byte = [](double v) { return static_cast<uint8_t>(std::lround(255 * v)); };
  return {byte(r), byte(g), byte(b)};
}

}  // namespace srwave
