#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "sr_test_util.h"
#include "srwave/mesh_io.h"

namespace srwave {
namespace {

using testing::SrMesh;

double max_error(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, norm(a[i] - b[i]));
  return e;
}

std::map<uint32_t, double> weight_map(const std::vector<std::pair<uint32_t, double>>& stencil) {
  std::map<uint32_t, double> m;
  for (auto [id, w] : stencil) m[id] += w;
  for (auto it = m.begin(); it != m.end();) it = std::abs(it->second) < 1e-15 ? m.erase(it) : ++it;
  return m;
}

void expect_weights(const std::map<uint32_t, double>& actual,
                    const std::map<uint32_t, double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (auto [id, w] : expected) {
    ASSERT_TRUE(actual.count(id)) << "missing vertex " << id;
    EXPECT_NEAR(actual.at(id), w, 1e-15) << "vertex " << id;
  }
}

struct Case {
  const char* name;
  TriMesh base;
  int levels;
};

std::vector<Case> round_trip_cases() {
  return {{"icosahedron (closed, valence 5)", shapes::icosahedron(), 4},
          {"cube (valence 4 and 5)", shapes::cube(), 4},
          {"tetrahedron (valence 3)", shapes::tetrahedron(), 4},
          {"bipyramid-7 (valence 7)", shapes::bipyramid(7), 3},
          {"plane grid (open)", shapes::plane_grid(3, 2), 4},
          {"open cylinder (two boundary loops)", shapes::open_cylinder(7, 2), 3},
          {"torus (genus 1)", shapes::torus(8, 6), 3},
          {"genus two", shapes::genus_two(2), 3}};
}

TEST(Lifting, SynthesisInvertsAnalysisForEveryPredictor) {
  for (const Case& c : round_trip_cases()) {
    for (Predictor p : {Predictor::kLazy, Predictor::kButterfly}) {
      for (bool update : {false, true}) {
        SrMesh sr = testing::subdivide(c.base, c.levels, Predictor::kLazy);
        testing::add_noise(sr.positions, 0.05, 7);
        const std::vector<Vec3d> original = sr.positions;
        const Stencils s = build_stencils(sr.hierarchy, p);
        analyze(sr.hierarchy, s, sr.positions, {.update = update});
        EXPECT_GT(max_error(sr.positions, original), 1e-3) << c.name;  // really transformed
        synthesize(sr.hierarchy, s, sr.positions, {.update = update});
        const double diag = bounding_box(original).diagonal();
        EXPECT_LE(max_error(sr.positions, original), 1e-9 * diag)
            << c.name << " " << predictor_name(p) << " update " << update;
      }
    }
  }
}

// What the update step is for: on a regular mesh (valence 6, every Butterfly row the 8-point
// one) the coarse level keeps the mean of the fine one, sum(coarse) = sum(fine) / 4 for any
// signal (each fine vertex carries a quarter of a coarse one's area). Without the update the
// coarse level is a subsample and keeps no such sum.
TEST(Lifting, UpdateStepKeepsTheMeanOnARegularMesh) {
  SrMesh sr = testing::subdivide(shapes::torus(8, 6), 1, Predictor::kLazy);
  testing::add_noise(sr.positions, 0.3, 11);
  const SrHierarchy& h = sr.hierarchy;
  const Stencils s = build_stencils(h, Predictor::kButterfly);
  Vec3d fine{};
  for (const Vec3d& p : sr.positions) fine += p;
  for (bool update : {false, true}) {
    std::vector<Vec3d> data = sr.positions;
    analyze_level(h, s, 1, data, {.update = update});
    Vec3d coarse{};
    for (uint32_t v = 0; v < h.vertex_count[0]; ++v) coarse += data[v];
    const double error = norm(4.0 * coarse - fine);
    if (update)
      EXPECT_LT(error, 1e-12 * norm(fine));
    else
      EXPECT_GT(error, 1e-3);
  }
}

TEST(Lifting, ThreadCountDoesNotChangeTheResult) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 6, Predictor::kLazy);  // 40962 vertices
  testing::add_noise(sr.positions, 0.01, 3);
  const Stencils s = build_stencils(sr.hierarchy, Predictor::kButterfly);
  std::vector<Vec3d> one = sr.positions, many = sr.positions;
  analyze(sr.hierarchy, s, one, {.threads = 1});
  analyze(sr.hierarchy, s, many, {.threads = 2});
  EXPECT_EQ(one, many);
}

TEST(Lifting, SubdividedMeshesAnalyseToZero) {
  for (const Case& c : round_trip_cases()) {
    for (Predictor p : {Predictor::kLazy, Predictor::kButterfly}) {
      SrMesh sr = testing::subdivide(c.base, c.levels, p);
      const Stencils s = build_stencils(sr.hierarchy, p);
      std::vector<Vec3d> data = sr.positions;
      analyze(sr.hierarchy, s, data);
      const double diag = bounding_box(sr.positions).diagonal();
      for (uint32_t v = sr.hierarchy.base_vertex_count(); v < data.size(); ++v)
        ASSERT_LE(norm(data[v]), 1e-12 * diag) << c.name << " " << predictor_name(p) << " v " << v;
      // And the analysis with the other predictor does not vanish (the test can fail).
      const Predictor other = p == Predictor::kLazy ? Predictor::kButterfly : Predictor::kLazy;
      std::vector<Vec3d> other_data = sr.positions;
      analyze(sr.hierarchy, build_stencils(sr.hierarchy, other), other_data);
      double max_other = 0;
      for (uint32_t v = sr.hierarchy.base_vertex_count(); v < data.size(); ++v)
        max_other = std::max(max_other, norm(other_data[v]));
      if (std::string(c.name).find("plane") == std::string::npos) {
        EXPECT_GT(max_other, 1e-6 * diag) << c.name;
      }
    }
  }
}

TEST(Lifting, PlanarRegionsGiveZeroButterflyCoefficients) {
  // A regular planar grid refined by midpoints: the 8-point rule (linear precision) and the
  // 4-point boundary rule (cubic precision, uniform spacing) predict every such vertex exactly.
  SrMesh sr = testing::subdivide(shapes::plane_grid(6, 5, 3.0, 2.0), 3, Predictor::kLazy);
  const Stencils s = build_stencils(sr.hierarchy, Predictor::kButterfly);
  std::vector<Vec3d> data = sr.positions;
  analyze(sr.hierarchy, s, data);
  size_t checked = 0;
  for (uint32_t v = sr.hierarchy.base_vertex_count(); v < data.size(); ++v) {
    const StencilKind kind = s.kind_of(sr.hierarchy, v);
    EXPECT_NEAR(data[v].z, 0.0, 1e-15);  // any rule keeps the plane
    bool straight = kind == StencilKind::kRegular;
    if (kind == StencilKind::kBoundary) {
      // Zero where a', a, b, b' are equally spaced on a line (not next to a grid corner).
      const auto st = s.stencil_of(sr.hierarchy, v);
      const Vec3d a = sr.positions[st[0].first], b = sr.positions[st[1].first];
      const Vec3d pa = sr.positions[st[2].first], pb = sr.positions[st[3].first];
      straight = norm((a - pa) - (b - a)) < 1e-12 && norm((pb - b) - (b - a)) < 1e-12;
      if (!straight) {
        EXPECT_GT(norm(data[v]), 1e-6);  // the corner case really differs
      }
    }
    if (straight) {
      EXPECT_LE(norm(data[v]), 1e-12) << stencil_kind_name(kind) << " vertex " << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, data.size() / 2);
}

TEST(Stencils, RegularButterflyOnATorus) {
  // torus(6, 6): vertex (i, j) has id j * 6 + i; all valences are 6.
  const TriMesh base = shapes::torus(6, 6);
  auto h = build_hierarchy(base.triangles, 36, 1);
  ASSERT_TRUE(h.ok());
  const Stencils s = build_stencils(*h, Predictor::kButterfly);
  auto id = [](int i, int j) { return static_cast<uint32_t>(((j + 6) % 6) * 6 + (i + 6) % 6); };
  // Find the odd vertex on edge (0,0)-(1,0).
  uint32_t odd = kNoIndex;
  for (uint32_t v = h->first_odd(1); v < h->vertex_count[1]; ++v)
    if (std::minmax(h->parent(v)[0], h->parent(v)[1]) == std::minmax(id(0, 0), id(1, 0))) odd = v;
  ASSERT_NE(odd, kNoIndex);
  EXPECT_EQ(s.kind_of(*h, odd), StencilKind::kRegular);
  // Hand-derived: wings (1,1) and (0,-1); far wings (2,1), (0,1), (1,-1), (-1,-1).
  expect_weights(weight_map(s.stencil_of(*h, odd)), {{id(0, 0), 0.5},
                                                     {id(1, 0), 0.5},
                                                     {id(1, 1), 0.125},
                                                     {id(0, -1), 0.125},
                                                     {id(2, 1), -0.0625},
                                                     {id(0, 1), -0.0625},
                                                     {id(1, -1), -0.0625},
                                                     {id(-1, -1), -0.0625}});
}

TEST(Stencils, ValenceThreeAndFourBothEndsExtraordinary) {
  {
    // Tetrahedron: both ends of valence 3, average of 3/4 v + 5/12 w - 1/12 (c + d) from each.
    auto h = build_hierarchy(shapes::tetrahedron().triangles, 4, 1);
    const Stencils s = build_stencils(*h, Predictor::kButterfly);
    for (uint32_t v = h->first_odd(1); v < h->vertex_count[1]; ++v) {
      EXPECT_EQ(s.kind_of(*h, v), StencilKind::kTwoExtraordinary);
      const auto [a, b] = h->parent(v);
      std::map<uint32_t, double> expected = {{a, 7.0 / 12}, {b, 7.0 / 12}};
      for (uint32_t x = 0; x < 4; ++x)
        if (x != a && x != b) expected[x] = -1.0 / 12;
      expect_weights(weight_map(s.stencil_of(*h, v)), expected);
    }
  }
  {
    // Octahedron: valence 4, s = {3/8, 0, -1/8, 0}; the -1/8 goes to the vertex opposite w in
    // v's ring, i.e. the antipode of w. Average: 9/16 a + 9/16 b - 1/16 (antipodes of a and b).
    const TriMesh o = shapes::octahedron();
    auto h = build_hierarchy(o.triangles, 6, 1);
    const Stencils s = build_stencils(*h, Predictor::kButterfly);
    auto antipode = [](uint32_t x) { return x ^ 1u; };  // ids (0,1), (2,3), (4,5) are opposite
    for (uint32_t v = h->first_odd(1); v < h->vertex_count[1]; ++v) {
      const auto [a, b] = h->parent(v);
      expect_weights(
          weight_map(s.stencil_of(*h, v)),
          {{a, 9.0 / 16}, {b, 9.0 / 16}, {antipode(a), -1.0 / 16}, {antipode(b), -1.0 / 16}});
    }
  }
}

// On a bipyramid refined once, each level-2 odd vertex on an edge between an apex (valence n)
// and a level-1 odd vertex (valence 6) uses Zorin's rule of valence n from the apex.
void check_zorin_one_end(int n) {
  const TriMesh base = shapes::bipyramid(n);
  auto h = build_hierarchy(base.triangles, static_cast<uint32_t>(base.positions.size()), 2);
  ASSERT_TRUE(h.ok());
  const Stencils s = build_stencils(*h, Predictor::kButterfly);
  const std::vector<Tri> level1 = level_triangles(*h, 1);
  const uint32_t apex = n;  // the top apex
  size_t seen = 0;
  for (uint32_t v = h->first_odd(2); v < h->vertex_count[2]; ++v) {
    const auto [a, b] = h->parent(v);
    if (a != apex && b != apex) continue;
    const uint32_t w = a == apex ? b : a;
    ASSERT_EQ(s.kind_of(*h, v), StencilKind::kOneExtraordinary) << "n " << n;
    // The apex's ring at level 1, in order, starting at w.
    std::vector<uint32_t> ring = {w};
    while (ring.size() < static_cast<size_t>(n)) {
      for (const Tri& t : level1)
        for (int k = 0; k < 3; ++k)
          if (t[k] == apex && t[(k + 1) % 3] == ring.back() &&
              std::find(ring.begin(), ring.end(), t[(k + 2) % 3]) == ring.end() &&
              ring.size() < static_cast<size_t>(n))
            ring.push_back(t[(k + 2) % 3]);
    }
    std::map<uint32_t, double> expected = {{apex, 0.75}};
    for (int j = 0; j < n; ++j) {
      double sj;
      if (n == 3)
        sj = j == 0 ? 5.0 / 12 : -1.0 / 12;
      else if (n == 4)
        sj = j == 0 ? 3.0 / 8 : (j == 2 ? -1.0 / 8 : 0.0);
      else
        sj = (0.25 + std::cos(2 * std::numbers::pi * j / n) +
              0.5 * std::cos(4 * std::numbers::pi * j / n)) /
             n;
      if (sj != 0) expected[ring[j]] = sj;
    }
    expect_weights(weight_map(s.stencil_of(*h, v)), expected);
    ++seen;
  }
  EXPECT_EQ(seen, static_cast<size_t>(n));
}

TEST(Stencils, ZorinRuleForValence3457) {
  for (int n : {3, 4, 5, 7}) check_zorin_one_end(n);
}

TEST(Stencils, BoundaryFourPointRule) {
  // plane_grid(4, 2): vertex (i, j) has id j * 5 + i. Bottom edge (1,0)-(2,0) at level 1:
  // 9/16 on its ends, -1/16 on (0,0) and (3,0).
  auto h = build_hierarchy(shapes::plane_grid(4, 2).triangles, 15, 1);
  const Stencils s = build_stencils(*h, Predictor::kButterfly);
  size_t boundary = 0;
  for (uint32_t v = h->first_odd(1); v < h->vertex_count[1]; ++v) {
    const auto [a, b] = h->parent(v);
    if (std::minmax(a, b) == std::minmax(1u, 2u)) {
      EXPECT_EQ(s.kind_of(*h, v), StencilKind::kBoundary);
      expect_weights(weight_map(s.stencil_of(*h, v)),
                     {{1, 9.0 / 16}, {2, 9.0 / 16}, {0, -1.0 / 16}, {3, -1.0 / 16}});
    }
    boundary += s.kind_of(*h, v) == StencilKind::kBoundary;
  }
  EXPECT_EQ(boundary, 12u);  // the grid's perimeter has 2 * (4 + 2) edges
}

TEST(Stencils, EveryRuleReproducesConstantsAndHasFewShapes) {
  for (const Case& c : round_trip_cases()) {
    SrMesh sr = testing::subdivide(c.base, c.levels, Predictor::kLazy);
    const Stencils s = build_stencils(sr.hierarchy, Predictor::kButterfly);
    for (uint32_t v = sr.hierarchy.base_vertex_count(); v < sr.hierarchy.total_vertex_count();
         v += 7) {
      double sum = 0;
      for (auto [id, w] : s.stencil_of(sr.hierarchy, v)) {
        ASSERT_LT(id, v);
        sum += w;
      }
      EXPECT_NEAR(sum, 1.0, 1e-14) << c.name;
    }
    EXPECT_LT(s.shapes.size(), 64u) << c.name;
  }
}

TEST(LocalFrames, OrthonormalAndNormalOnASphere) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kLazy);
  for (Vec3d& p : sr.positions) p = normalized(p);
  for (int j = 1; j <= 4; ++j) {
    const auto frames = local_frames(sr.hierarchy, j, sr.positions);
    for (uint32_t i = 0; i < frames.size(); ++i) {
      const LocalFrame& f = frames[i];
      EXPECT_NEAR(norm(f.normal), 1, 1e-12);
      EXPECT_NEAR(norm(f.tangent), 1, 1e-12);
      EXPECT_NEAR(dot(f.normal, f.tangent), 0, 1e-12);
      EXPECT_NEAR(norm(cross(f.normal, f.tangent) - f.bitangent), 0, 1e-12);
      // On the sphere the edge normal points outwards, along the position of the odd vertex.
      EXPECT_GT(dot(f.normal, sr.positions[sr.hierarchy.first_odd(j) + i]), 0.99);
      const Vec3d d{0.1, -0.2, 0.3};
      EXPECT_NEAR(norm(from_local(f, to_local(f, d)) - d), 0, 1e-14);
    }
  }
  // Coefficients of a normal displacement are all along the normal.
  SrMesh bumped = sr;
  const std::vector<Vec3d> original = bumped.positions;
  for (uint32_t v = bumped.hierarchy.base_vertex_count(); v < bumped.positions.size(); ++v)
    bumped.positions[v] *= 1.0 + 0.01 * std::sin(v);
  std::vector<Vec3d> data = bumped.positions;
  analyze(bumped.hierarchy, build_stencils(bumped.hierarchy, Predictor::kLazy), data);
  const auto stats = coefficient_statistics(bumped.hierarchy, bumped.positions, data);
  ASSERT_EQ(stats.size(), 4u);
  EXPECT_GT(stats[3].normal_energy_share, 0.9);
  EXPECT_GT(stats[3].max_norm, stats[3].mean_norm);
}

}  // namespace
}  // namespace srwave

namespace srwave {
namespace {

// CGAL samples as base meshes: open (lion-head: one boundary loop; elephant-with-holes: 106
// loops, genus 3) and closed genus 3 (elephant), refined with noise, round-tripped with both
// predictors.
TEST(Lifting, RoundTripOnCgalSamples) {
  for (const char* name : {"lion-head.off", "elephant-with-holes.off", "elephant.off"}) {
    auto base = read_mesh(testing::sample_mesh(name));
    ASSERT_TRUE(base.ok()) << base.error().message;
    testing::SrMesh sr = testing::subdivide(*base, 2, Predictor::kButterfly);
    const double diag = bounding_box(sr.positions).diagonal();
    testing::add_noise(sr.positions, 1e-3 * diag, 2);
    for (Predictor p : {Predictor::kLazy, Predictor::kButterfly}) {
      std::vector<Vec3d> data = sr.positions;
      const Stencils s = build_stencils(sr.hierarchy, p);
      analyze(sr.hierarchy, s, data);
      synthesize(sr.hierarchy, s, data);
      double e = 0;
      for (size_t v = 0; v < data.size(); ++v) e = std::max(e, norm(data[v] - sr.positions[v]));
      EXPECT_LE(e, 1e-9 * diag) << name << " " << predictor_name(p);
    }
  }
}

}  // namespace
}  // namespace srwave
