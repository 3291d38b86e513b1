// Throughput of the SR hierarchy and the lifting transform on a ~1M-vertex SR mesh.
//
// Mesh: the CGAL sample fandisk (6475 vertices, valences 3..10) refined 4 times: 1.66M vertices,
// 3.3M faces, 1.65M odd vertices. Peer in the same process: CGAL's Loop subdivision
// (Subdivision_method_3 on a Surface_mesh) for the same 1:4 refinement, against srwave's
// subdivide (hierarchy + stencils + synthesis). The stencil and patch transform builds run on 1
// and 2 threads (the encoder and the decoder's parse build them in their task arena).
//
//   ./build/bench/bench_wavelet --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/subdivision_method_3.h>

#include <tbb/task_arena.h>

#include <cmath>
#include <numeric>
#include <random>

#include "bench_mesh.h"
#include "shapes.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/patch.h"
#include "srwave/wavelet.h"

namespace {

using namespace srwave;

struct Fixture {
  TriMesh base;
  SrHierarchy hierarchy;
  std::vector<Vec3d> positions;
  Stencils butterfly;
  TriMesh shuffled;  // the finest mesh, vertices and faces shuffled, for detection
};

constexpr int kLevels = 4;

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    bench::BenchMesh mesh = bench::fandisk_sr(kLevels);
    x.base = std::move(mesh.base);
    x.hierarchy = std::move(mesh.hierarchy);
    x.positions = std::move(mesh.positions);
    x.butterfly = build_stencils(x.hierarchy, Predictor::kButterfly);
    TriMesh flat = finest_mesh(x.hierarchy, x.positions);
    std::mt19937 rng(1);
    std::vector<uint32_t> perm(flat.positions.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), rng);
    x.shuffled.positions.resize(perm.size());
    for (size_t v = 0; v < perm.size(); ++v) x.shuffled.positions[perm[v]] = flat.positions[v];
    for (Tri t : flat.triangles)
      x.shuffled.triangles.push_back({perm[t[0]], perm[t[1]], perm[t[2]]});
    std::shuffle(x.shuffled.triangles.begin(), x.shuffled.triangles.end(), rng);
    return x;
  }();
  return f;
}

uint64_t odd_vertices(const SrHierarchy& h) {
  return h.total_vertex_count() - h.base_vertex_count();
}

void set_counters(benchmark::State& state, const Fixture& f) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * odd_vertices(f.hierarchy)));
  state.counters["sr_vertices"] = f.hierarchy.total_vertex_count();
}

void BM_Analyze(benchmark::State& state) {
  const Fixture& f = fixture();
  const Predictor p = state.range(0) ? Predictor::kButterfly : Predictor::kLazy;
  const Stencils lazy = build_stencils(f.hierarchy, Predictor::kLazy);
  const Stencils& s = p == Predictor::kButterfly ? f.butterfly : lazy;
  std::vector<Vec3d> data(f.positions.size());
  for (auto _ : state) {
    state.PauseTiming();
    data = f.positions;
    state.ResumeTiming();
    analyze(f.hierarchy, s, data, {.threads = static_cast<int>(state.range(1))});
    benchmark::DoNotOptimize(data.data());
  }
  set_counters(state, f);
  state.SetLabel(std::string(predictor_name(p)) + ", threads " + std::to_string(state.range(1)));
}
BENCHMARK(BM_Analyze)->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Synthesize(benchmark::State& state) {
  const Fixture& f = fixture();
  const Predictor p = state.range(0) ? Predictor::kButterfly : Predictor::kLazy;
  const Stencils lazy = build_stencils(f.hierarchy, Predictor::kLazy);
  const Stencils& s = p == Predictor::kButterfly ? f.butterfly : lazy;
  std::vector<Vec3d> coefficients = f.positions;
  analyze(f.hierarchy, s, coefficients);
  std::vector<Vec3d> data(f.positions.size());
  for (auto _ : state) {
    state.PauseTiming();
    data = coefficients;
    state.ResumeTiming();
    synthesize(f.hierarchy, s, data, {.threads = static_cast<int>(state.range(1))});
    benchmark::DoNotOptimize(data.data());
  }
  set_counters(state, f);
  state.SetLabel(std::string(predictor_name(p)) + ", threads " + std::to_string(state.range(1)));
}
BENCHMARK(BM_Synthesize)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Argument: threads. A level's rows are built in chunks on the threads (the same table).
void BM_BuildButterflyStencils(benchmark::State& state) {
  const Fixture& f = fixture();
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state)
    arena.execute(
        [&] { benchmark::DoNotOptimize(build_stencils(f.hierarchy, Predictor::kButterfly)); });
  set_counters(state, f);
}
BENCHMARK(BM_BuildButterflyStencils)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The patch transform a decoder builds (PB-SYM, two patches split at x = 0 on level 1).
// Argument: threads.
void BM_BuildPatchTransform(benchmark::State& state) {
  const Fixture& f = fixture();
  std::vector<uint32_t> labels;
  for (const Tri& t : level_triangles(f.hierarchy, 1))
    labels.push_back(f.positions[t[0]].x + f.positions[t[1]].x + f.positions[t[2]].x > 0);
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state)
    arena.execute([&] {
      auto t = build_patch_transform(f.hierarchy, 1, labels, BorderRule::kPBSym);
      if (!t) state.SkipWithError(t.error().message.c_str());
      benchmark::DoNotOptimize(t);
    });
  set_counters(state, f);
}
BENCHMARK(BM_BuildPatchTransform)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Argument 0: the finest mesh shuffled (the general search); 1: as finest_mesh writes it
// (hierarchy order: the faces read four by four, then the rebuild that confirms them).
void BM_DetectHierarchy(benchmark::State& state) {
  const Fixture& f = fixture();
  const TriMesh ordered = state.range(0) ? finest_mesh(f.hierarchy, f.positions) : TriMesh{};
  const TriMesh& mesh = state.range(0) ? ordered : f.shuffled;
  for (auto _ : state) {
    auto d = detect_hierarchy(mesh);
    if (!d || d->hierarchy.levels() != kLevels) state.SkipWithError("detection failed");
    benchmark::DoNotOptimize(d);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * mesh.triangles.size()));
  state.counters["faces"] = mesh.triangles.size();
}
BENCHMARK(BM_DetectHierarchy)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Memory of what the transform needs: hierarchy + Butterfly stencils + one Vec3d per vertex
// (positions become coefficients in place).
void BM_MemoryPerVertex(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.hierarchy.memory_bytes());
  const double n = f.hierarchy.total_vertex_count();
  state.counters["hierarchy_B_per_vertex"] = f.hierarchy.memory_bytes() / n;
  state.counters["stencils_B_per_vertex"] = f.butterfly.memory_bytes() / n;
  state.counters["data_B_per_vertex"] = sizeof(Vec3d);
  state.counters["total_B_per_vertex"] =
      (f.hierarchy.memory_bytes() + f.butterfly.memory_bytes()) / n + sizeof(Vec3d);
}
BENCHMARK(BM_MemoryPerVertex)->Iterations(1);

// The peer: 4 rounds of CGAL Loop subdivision against srwave's 4 rounds of Butterfly
// subdivision (connectivity, stencils and positions), from the same base mesh.
using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

void BM_PeerCgalLoopSubdivision(benchmark::State& state) {
  const Fixture& f = fixture();
  SurfaceMesh base;
  std::vector<SurfaceMesh::Vertex_index> v;
  for (const Vec3d& p : f.base.positions) v.push_back(base.add_vertex({p.x, p.y, p.z}));
  for (const Tri& t : f.base.triangles) base.add_face(v[t[0]], v[t[1]], v[t[2]]);
  for (auto _ : state) {
    state.PauseTiming();
    SurfaceMesh m = base;
    state.ResumeTiming();
    CGAL::Subdivision_method_3::Loop_subdivision(m,
                                                 CGAL::parameters::number_of_iterations(kLevels));
    benchmark::DoNotOptimize(m.number_of_vertices());
  }
  set_counters(state, f);
}
BENCHMARK(BM_PeerCgalLoopSubdivision)->Unit(benchmark::kMillisecond);

void BM_SrwaveButterflySubdivision(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    auto h =
        build_hierarchy(f.base.triangles, static_cast<uint32_t>(f.base.positions.size()), kLevels);
    std::vector<Vec3d> p(h->total_vertex_count());
    std::copy(f.base.positions.begin(), f.base.positions.end(), p.begin());
    synthesize(*h, build_stencils(*h, Predictor::kButterfly), p, {.threads = 1});
    benchmark::DoNotOptimize(p.data());
  }
  set_counters(state, f);
}
BENCHMARK(BM_SrwaveButterflySubdivision)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
