// Symmetric surface distance of two ~100k-face meshes with 1M samples each way, and MSDM2.
// SurfaceIndex (closest point, segment crossings, build) on an 829k-face SR mesh, with CGAL's
// AABB tree (the index before the flat BVH, same settings) as the peer on the same queries.
// Run: bench_distance --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <random>

#include "bench_mesh.h"
#include "shapes.h"
#include "srwave/hierarchy.h"
#include "srwave/metrics.h"

namespace {

using namespace srwave;

// Two tessellations of one torus (100 000 and 100 352 faces), the second with a small
// deterministic ripple so that distances are not trivially zero.
const TriMesh& ref_mesh() {
  static const TriMesh m = shapes::torus(250, 200);
  return m;
}
const TriMesh& test_mesh() {
  static const TriMesh m = [] {
    TriMesh t = shapes::torus(224, 224);
    for (Vec3d& p : t.positions) p *= 1.0 + 0.002 * std::sin(37 * p.x) * std::cos(41 * p.y);
    return t;
  }();
  return m;
}

void BM_SymmetricDistance(benchmark::State& state) {
  DistanceOptions options;
  options.samples = static_cast<size_t>(state.range(0));
  options.threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
    auto r = surface_distance(ref_mesh(), test_mesh(), options);
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
  // Both directions' area samples per second of wall time.
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(2 * options.samples),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SymmetricDistance)
    ->Args({1'000'000, 0})
    ->Args({1'000'000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_IndexBuild(benchmark::State& state) {
  for (auto _ : state) {
    auto index = SurfaceIndex::build(ref_mesh());
    benchmark::DoNotOptimize(index);
  }
}
BENCHMARK(BM_IndexBuild)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Msdm2(benchmark::State& state) {
  for (auto _ : state) {
    auto r = msdm2(ref_mesh(), test_mesh());
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Msdm2)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---- SurfaceIndex against CGAL's AABB tree ----

// The former SurfaceIndex: CGAL's AABB tree with a KD-tree of at most 2^18 hint points.
class CgalIndex {
 public:
  using Kernel = CGAL::Simple_cartesian<double>;
  using Point = Kernel::Point_3;
  using Triangle = Kernel::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Tree =
      CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_triangle_primitive<Kernel, Iterator>>>;

  explicit CgalIndex(const TriMesh& mesh) {
    for (const Tri& t : mesh.triangles) {
      const Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
      if (squared_norm(cross(b - a, c - a)) > 0)
        triangles_.emplace_back(point(a), point(b), point(c));
    }
    tree_.insert(triangles_.cbegin(), triangles_.cend());
    tree_.build();
    const size_t n = triangles_.size(), k = (n + (1 << 18) - 1) / (1 << 18);
    std::vector<Tree::Point_and_primitive_id> hints;
    for (size_t i = 0; i < n; i += k)
      hints.emplace_back(triangles_[i].vertex(0), triangles_.cbegin() + i);
    tree_.accelerate_distance_queries(hints.begin(), hints.end());
  }
  Tree::Point_and_primitive_id closest(const Vec3d& q) const {
    return tree_.closest_point_and_primitive(point(q));
  }
  Tree::Point_and_primitive_id closest(const Vec3d& q,
                                       const Tree::Point_and_primitive_id& hint) const {
    return tree_.closest_point_and_primitive(point(q), hint);
  }
  size_t crossed(const Vec3d& from, const Vec3d& to) const {
    return tree_.number_of_intersected_primitives(Kernel::Segment_3(point(from), point(to)));
  }
  static Point point(const Vec3d& p) { return {p.x, p.y, p.z}; }

 private:
  std::vector<Triangle> triangles_;
  Tree tree_;
};

// The fandisk SR mesh of 3 levels (828 544 faces), 200k queries near its surface (area samples
// moved along the normal by up to 1e-3 of the diagonal, in sample order: the coherent stream the
// remesher and the distance make) and segments through them along the normal.
struct SrSetup {
  TriMesh mesh;
  std::vector<Vec3d> queries;
  std::vector<Vec3d> from, to;
};
const SrSetup& sr() {
  static const SrSetup s = [] {
    SrSetup s;
    const bench::BenchMesh m = bench::fandisk_sr(3);
    s.mesh = finest_mesh(m.hierarchy, m.positions);
    const double diag = bounding_box(s.mesh.positions).diagonal();
    const SurfaceSamples samples = sample_surface(s.mesh, 200'000, 7);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (size_t i = 0; i < samples.points.size(); ++i) {
      const Tri& t = s.mesh.triangles[samples.face[i]];
      const Vec3d& a = s.mesh.positions[t[0]];
      const Vec3d n = normalized(cross(s.mesh.positions[t[1]] - a, s.mesh.positions[t[2]] - a));
      s.queries.push_back(samples.points[i] + (1e-3 * diag * u(rng)) * n);
      s.from.push_back(samples.points[i] - (0.01 * diag) * n);
      s.to.push_back(samples.points[i] + (0.01 * diag) * n);
    }
    return s;
  }();
  return s;
}
const SurfaceIndex& sr_index() {
  static const SurfaceIndex index = std::move(SurfaceIndex::build(sr().mesh).value());
  return index;
}
const CgalIndex& sr_cgal() {
  static const CgalIndex index(sr().mesh);
  return index;
}

void set_query_counters(benchmark::State& state, size_t queries) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * queries));
  state.counters["faces"] = static_cast<double>(sr().mesh.triangles.size());
}

void BM_ClosestPoint(benchmark::State& state) {
  const SurfaceIndex& index = sr_index();
  for (auto _ : state) {
    double sum = 0;
    for (const Vec3d& q : sr().queries) sum += index.closest(q).distance;
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().queries.size());
}
BENCHMARK(BM_ClosestPoint)->Unit(benchmark::kMillisecond);

void BM_ClosestPointCgal(benchmark::State& state) {
  const CgalIndex& index = sr_cgal();
  for (auto _ : state) {
    double sum = 0;
    for (const Vec3d& q : sr().queries)
      sum += CGAL::squared_distance(index.closest(q).first, CgalIndex::point(q));
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().queries.size());
}
BENCHMARK(BM_ClosestPointCgal)->Unit(benchmark::kMillisecond);

// Each query hinted with the previous hit (the remesher's refinement and quick check).
void BM_ClosestPointHinted(benchmark::State& state) {
  const SurfaceIndex& index = sr_index();
  for (auto _ : state) {
    double sum = 0;
    SurfaceIndex::Hit hit = index.closest(sr().queries.front());
    for (const Vec3d& q : sr().queries) sum += (hit = index.closest(q, hit)).distance;
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().queries.size());
}
BENCHMARK(BM_ClosestPointHinted)->Unit(benchmark::kMillisecond);

void BM_ClosestPointHintedCgal(benchmark::State& state) {
  const CgalIndex& index = sr_cgal();
  for (auto _ : state) {
    double sum = 0;
    auto hit = index.closest(sr().queries.front());
    for (const Vec3d& q : sr().queries) {
      hit = index.closest(q, hit);
      sum += CGAL::squared_distance(hit.first, CgalIndex::point(q));
    }
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().queries.size());
}
BENCHMARK(BM_ClosestPointHintedCgal)->Unit(benchmark::kMillisecond);

void BM_CrossedFaces(benchmark::State& state) {
  const SurfaceIndex& index = sr_index();
  uint32_t faces[64];
  for (auto _ : state) {
    size_t sum = 0;
    for (size_t i = 0; i < sr().from.size(); ++i)
      sum += index.crossed_faces(sr().from[i], sr().to[i], faces, 64);
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().from.size());
}
BENCHMARK(BM_CrossedFaces)->Unit(benchmark::kMillisecond);

void BM_CrossedFacesCgal(benchmark::State& state) {
  const CgalIndex& index = sr_cgal();
  for (auto _ : state) {
    size_t sum = 0;
    for (size_t i = 0; i < sr().from.size(); ++i) sum += index.crossed(sr().from[i], sr().to[i]);
    benchmark::DoNotOptimize(sum);
  }
  set_query_counters(state, sr().from.size());
}
BENCHMARK(BM_CrossedFacesCgal)->Unit(benchmark::kMillisecond);

// Build on 1 thread and on all cores (the CGAL tree builds on one).
void BM_IndexBuildSr(benchmark::State& state) {
  tbb::task_arena arena(state.range(0) > 0 ? static_cast<int>(state.range(0))
                                           : tbb::task_arena::automatic);
  const TriMesh& mesh = sr().mesh;
  for (auto _ : state)
    arena.execute([&] {
      auto index = SurfaceIndex::build(mesh);
      benchmark::DoNotOptimize(index);
    });
  state.counters["faces"] = static_cast<double>(mesh.triangles.size());
}
BENCHMARK(BM_IndexBuildSr)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_IndexBuildSrCgal(benchmark::State& state) {
  const TriMesh& mesh = sr().mesh;
  for (auto _ : state) {
    CgalIndex index(mesh);
    benchmark::DoNotOptimize(index);
  }
  state.counters["faces"] = static_cast<double>(mesh.triangles.size());
}
BENCHMARK(BM_IndexBuildSrCgal)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
