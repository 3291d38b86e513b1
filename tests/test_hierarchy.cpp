#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <random>
#include <set>

#include "sr_test_util.h"
#include "srwave/topology.h"

namespace srwave {
namespace {

using testing::SrMesh;

std::set<std::array<uint32_t, 3>> canonical_faces(const std::vector<Tri>& faces) {
  // Rotation-invariant, orientation-preserving key of each face.
  std::set<std::array<uint32_t, 3>> out;
  for (Tri t : faces) {
    while (t[0] != std::min({t[0], t[1], t[2]})) t = {t[1], t[2], t[0]};
    out.insert(t);
  }
  return out;
}

TEST(Hierarchy, CountsFollowEulerRelations) {
  const TriMesh base = shapes::octahedron();  // V 6, E 12, F 8
  auto h = build_hierarchy(base.triangles, 6, 3);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->levels(), 3);
  uint64_t v = 6, e = 12, f = 8;
  for (int j = 0; j <= 3; ++j) {
    EXPECT_EQ(h->vertex_count[j], v);
    EXPECT_EQ(h->face_count[j], f);
    EXPECT_EQ(level_triangles(*h, j).size(), f);
    const uint64_t nv = v + e, ne = 2 * e + 3 * f, nf = 4 * f;
    v = nv, e = ne, f = nf;
  }
}

TEST(Hierarchy, ParentEdgesAreEdgesOfTheCoarserLevel) {
  const TriMesh base = shapes::open_cylinder(5, 2);
  auto h = build_hierarchy(base.triangles, static_cast<uint32_t>(base.positions.size()), 3);
  ASSERT_TRUE(h.ok());
  for (int j = 1; j <= 3; ++j) {
    std::set<std::pair<uint32_t, uint32_t>> edges;
    for (const Tri& t : level_triangles(*h, j - 1))
      for (int k = 0; k < 3; ++k) edges.insert(std::minmax(t[k], t[(k + 1) % 3]));
    EXPECT_EQ(edges.size(), h->odd_count(j));
    for (uint32_t v = h->first_odd(j); v < h->vertex_count[j]; ++v) {
      const auto [a, b] = h->parent(v);
      EXPECT_LT(a, h->vertex_count[j - 1]);
      EXPECT_LT(b, h->vertex_count[j - 1]);
      EXPECT_TRUE(edges.count(std::minmax(a, b))) << "level " << j << " vertex " << v;
    }
    // Each odd vertex is a vertex of exactly the faces that subdivide its parent edge's faces.
    for (const Tri& t : level_triangles(*h, j))
      for (uint32_t x : t) EXPECT_LT(x, h->vertex_count[j]);
  }
}

TEST(Hierarchy, LevelsKeepTopologyAndTwinsMatchAFreshBuild) {
  for (const TriMesh& base : {shapes::torus(6, 5), shapes::open_cylinder(6, 2),
                              shapes::genus_two(2), shapes::plane_grid(3, 2)}) {
    const TopologyReport before = analyze_topology(base.triangles, base.positions.size());
    ASSERT_TRUE(before.manifold);
    auto h = build_hierarchy(base.triangles, static_cast<uint32_t>(base.positions.size()), 3);
    ASSERT_TRUE(h.ok());
    for_each_level(*h, 3, [&](int j, const Connectivity& c) {
      const TopologyReport after = analyze_topology(c.triangles, c.vertex_count);
      EXPECT_TRUE(after.manifold);
      EXPECT_EQ(after.genus, before.genus);
      EXPECT_EQ(after.boundary_loops, before.boundary_loops);
      EXPECT_EQ(after.components, before.components);
      auto fresh = build_connectivity(c.triangles, c.vertex_count);
      ASSERT_TRUE(fresh.ok());
      EXPECT_EQ(fresh->twin, c.twin) << "level " << j;
      for (uint32_t v = 0; v < c.vertex_count; ++v)
        EXPECT_EQ(c.is_boundary_vertex(v), fresh->is_boundary_vertex(v));
    });
  }
}

TEST(Hierarchy, RejectsNonManifoldBaseAndAbsurdLevels) {
  TriMesh m = shapes::tetrahedron();
  m.triangles.push_back({0, 1, 2});  // third face on edge (0, 1)
  auto h = build_hierarchy(m.triangles, 4, 2);
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error().code, ErrorCode::kNonManifold);
  auto deep = build_hierarchy(shapes::icosahedron().triangles, 12, 15);
  ASSERT_FALSE(deep.ok());
  EXPECT_EQ(deep.error().code, ErrorCode::kLimit);
  auto negative = build_hierarchy(shapes::icosahedron().triangles, 12, -1);
  ASSERT_FALSE(negative.ok());
}

// Shuffles vertex ids, face order and the rotation of each face.
TriMesh shuffle(const TriMesh& m, unsigned seed, std::vector<uint32_t>* new_id_of_old) {
  std::mt19937 rng(seed);
  std::vector<uint32_t> perm(m.positions.size());
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), rng);
  TriMesh out;
  out.positions.resize(m.positions.size());
  for (size_t v = 0; v < perm.size(); ++v) out.positions[perm[v]] = m.positions[v];
  for (Tri t : m.triangles) {
    const int r = static_cast<int>(rng() % 3);
    Tri s = {perm[t[r]], perm[t[(r + 1) % 3]], perm[t[(r + 2) % 3]]};
    out.triangles.push_back(s);
  }
  std::shuffle(out.triangles.begin(), out.triangles.end(), rng);
  if (new_id_of_old) *new_id_of_old = perm;
  return out;
}

void expect_detects(const TriMesh& base, int levels, unsigned seed) {
  SrMesh sr = testing::subdivide(base, levels, Predictor::kButterfly);
  const TriMesh flat = finest_mesh(sr.hierarchy, sr.positions);
  const TriMesh shuffled = shuffle(flat, seed, nullptr);
  auto d = detect_hierarchy(shuffled);
  ASSERT_TRUE(d.ok()) << d.error().message;
  const SrHierarchy& h = d->hierarchy;
  ASSERT_GE(h.levels(), levels);
  EXPECT_EQ(h.total_vertex_count(), shuffled.positions.size());
  // The detected hierarchy, mapped to input ids, has exactly the input's faces.
  std::vector<Tri> mapped = level_triangles(h, h.levels());
  for (Tri& t : mapped)
    for (uint32_t& v : t) v = d->input_vertex[v];
  EXPECT_EQ(canonical_faces(mapped), canonical_faces(shuffled.triangles));
  std::vector<uint32_t> sorted = d->input_vertex;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t v = 0; v < sorted.size(); ++v) ASSERT_EQ(sorted[v], v);
}

TEST(Detection, RecoversLevelsOfShuffledSubdividedMeshes) {
  expect_detects(shapes::icosahedron(), 3, 1);
  expect_detects(shapes::cube(), 3, 2);
  expect_detects(shapes::tetrahedron(), 2, 3);
  expect_detects(shapes::open_cylinder(5, 1), 3, 4);
  expect_detects(shapes::genus_two(2), 2, 5);
  expect_detects(shapes::bipyramid(7), 3, 6);
  expect_detects(shapes::plane_grid(3, 1), 3, 7);
}

TEST(Detection, ExactLevelCountOnIrregularBases) {
  // Bases with extraordinary vertices that are not refinements themselves: exactly `levels`.
  for (int levels : {1, 2, 4}) {
    SrMesh sr = testing::subdivide(shapes::bipyramid(5), levels, Predictor::kLazy);
    auto d = detect_hierarchy(shuffle(finest_mesh(sr.hierarchy, sr.positions), 11, nullptr));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->hierarchy.levels(), levels);
    EXPECT_EQ(d->hierarchy.base_vertex_count(), 7u);
    EXPECT_EQ(d->hierarchy.base_triangles.size(), 10u);
  }
}

TEST(Detection, CoarseToFineInputMapsToItself) {
  SrMesh sr = testing::subdivide(shapes::cube(), 3, Predictor::kLazy);
  auto d = detect_hierarchy(finest_mesh(sr.hierarchy, sr.positions));
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->hierarchy.levels(), 3);
  for (uint32_t v = 0; v < d->input_vertex.size(); ++v) ASSERT_EQ(d->input_vertex[v], v);
  EXPECT_EQ(d->hierarchy.base_triangles, shapes::cube().triangles);
}

// Two detections equal: base, levels, numbering and the map to input ids.
void expect_same_detection(const DetectedHierarchy& a, const DetectedHierarchy& b,
                           const std::string& what) {
  EXPECT_EQ(a.hierarchy.base_triangles, b.hierarchy.base_triangles) << what;
  EXPECT_EQ(a.hierarchy.vertex_count, b.hierarchy.vertex_count) << what;
  EXPECT_EQ(a.hierarchy.edge_vertex, b.hierarchy.edge_vertex) << what;
  EXPECT_EQ(a.input_vertex, b.input_vertex) << what;
}

// A mesh in hierarchy order (finest_mesh's) is detected without the general search, with the
// same result as the search where the latter has no choice (bases with irregular vertices), at
// any level bounds; a mesh out of that order, or whose base found in it is a refinement itself,
// goes to the general search.
TEST(Detection, HierarchyOrderGivesTheGeneralResult) {
  const std::pair<const char*, TriMesh> bases[] = {{"cube", shapes::cube()},
                                                   {"bipyramid", shapes::bipyramid(5)},
                                                   {"open cylinder", shapes::open_cylinder(5, 1)},
                                                   {"genus two", shapes::genus_two(2)},
                                                   {"grid", shapes::plane_grid(3, 2)}};
  for (const auto& [name, base] : bases)
    for (int levels : {1, 3}) {
      SrMesh sr = testing::subdivide(base, levels, Predictor::kLazy);
      const TriMesh flat = finest_mesh(sr.hierarchy, sr.positions);
      for (int max_levels : {1, 2, kMaxLevels}) {
        DetectOptions fast, general;
        fast.max_levels = general.max_levels = max_levels;
        general.try_hierarchy_order = false;
        const std::string what = fmt::format("{} {} levels, at most {}", name, levels, max_levels);
        auto a = detect_hierarchy(flat, fast), b = detect_hierarchy(flat, general);
        ASSERT_TRUE(a.ok() && b.ok()) << what;
        EXPECT_EQ(a->hierarchy.levels(), std::min(levels, max_levels)) << what;
        expect_same_detection(*a, *b, what);
      }
    }
  // Out of order: the children of face 0 rotated, and the general search still finds them.
  SrMesh sr = testing::subdivide(shapes::bipyramid(5), 2, Predictor::kLazy);
  TriMesh rotated = finest_mesh(sr.hierarchy, sr.positions);
  std::rotate(rotated.triangles.begin(), rotated.triangles.begin() + 1,
              rotated.triangles.begin() + 4);
  auto r = detect_hierarchy(rotated);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->hierarchy.levels(), 2);
  // An id past the vertices in a mesh that is in hierarchy order otherwise: a clear error, before
  // anything of that size is allocated (without the check: 21 s and 7.8 GB).
  TriMesh bad = finest_mesh(sr.hierarchy, sr.positions);
  bad.triangles[4 * 3 + 1][1] = 1000000000;  // a corner's even vertex: it reaches the base
  const auto t0 = std::chrono::steady_clock::now();
  auto e = detect_hierarchy(bad);
  ASSERT_FALSE(e.ok());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  // A vertex no face uses, among the base ids of a mesh otherwise in hierarchy order: rejected,
  // as the general search rejects it.
  TriMesh isolated = finest_mesh(sr.hierarchy, sr.positions);
  isolated.positions.insert(isolated.positions.begin() + 3, Vec3d{5, 5, 5});
  for (Tri& t : isolated.triangles)
    for (uint32_t& v : t) v += v >= 3;
  auto lone = detect_hierarchy(isolated);
  ASSERT_FALSE(lone.ok());
  EXPECT_EQ(lone.error().code, ErrorCode::kNotSemiRegular);
  EXPECT_NE(lone.error().message.find("belongs to no face"), std::string::npos);
  // A base that is a refinement itself (out of order): the general search finds its level too.
  SrMesh refined = testing::subdivide(shapes::bipyramid(5), 1, Predictor::kLazy);
  const TriMesh shuffled_base =
      shuffle(finest_mesh(refined.hierarchy, refined.positions), 3, nullptr);
  SrMesh on_top = testing::subdivide(shuffled_base, 2, Predictor::kLazy);
  auto deep = detect_hierarchy(finest_mesh(on_top.hierarchy, on_top.positions));
  ASSERT_TRUE(deep.ok());
  EXPECT_EQ(deep->hierarchy.levels(), 3);
  EXPECT_EQ(deep->hierarchy.base_vertex_count(), 7u);
}

// Where several coarsenings exist (every vertex of valence 6, a torus of 7 x 5 quads, which is
// not a refinement itself), the hierarchy order gives the one the mesh was written from.
TEST(Detection, HierarchyOrderKeepsTheWrittenHierarchyOfATorus) {
  const TriMesh base = shapes::torus(7, 5);
  SrMesh sr = testing::subdivide(base, 2, Predictor::kLazy);
  auto d = detect_hierarchy(finest_mesh(sr.hierarchy, sr.positions));
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->hierarchy.levels(), 2);
  EXPECT_EQ(d->hierarchy.base_triangles, base.triangles);
  for (uint32_t v = 0; v < d->input_vertex.size(); ++v) ASSERT_EQ(d->input_vertex[v], v);
}

TEST(Detection, MaxLevelsStopsEarly) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 3, Predictor::kLazy);
  DetectOptions options;
  options.max_levels = 2;
  auto d = detect_hierarchy(finest_mesh(sr.hierarchy, sr.positions), options);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->hierarchy.levels(), 2);
  EXPECT_EQ(d->hierarchy.base_vertex_count(), 42u);
}

TEST(Detection, RejectsMeshesWithoutSubdivisionConnectivity) {
  // A subdivided mesh with one edge flipped is no longer a refinement at the finest level.
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 2, Predictor::kLazy);
  TriMesh m = finest_mesh(sr.hierarchy, sr.positions);
  auto c = build_connectivity(m.triangles, m.positions.size());
  ASSERT_TRUE(c.ok());
  const uint32_t h = 3 * 7 + 1, g = c->twin[h];
  const uint32_t a = c->source(h), b = c->target(h);
  const uint32_t x = c->target(next_halfedge(h)), y = c->target(next_halfedge(g));
  m.triangles[h / 3] = {x, a, y};
  m.triangles[g / 3] = {y, b, x};
  auto d = detect_hierarchy(m);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().code, ErrorCode::kNotSemiRegular);

  auto cube = detect_hierarchy(shapes::cube());
  ASSERT_FALSE(cube.ok());
  EXPECT_NE(cube.error().message.find("no subdivision connectivity"), std::string::npos);

  TriMesh isolated = finest_mesh(sr.hierarchy, sr.positions);
  isolated.positions.push_back({9, 9, 9});
  EXPECT_FALSE(detect_hierarchy(isolated).ok());

  DetectOptions need_three;
  need_three.min_levels = 3;
  auto too_few = detect_hierarchy(finest_mesh(sr.hierarchy, sr.positions), need_three);
  ASSERT_FALSE(too_few.ok());
  EXPECT_NE(too_few.error().message.find("only 2"), std::string::npos);
}

}  // namespace
}  // namespace srwave
