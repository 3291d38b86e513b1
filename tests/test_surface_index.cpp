// SurfaceIndex against brute force over all triangles: closest distances equal CGAL's
// point-triangle distance to rounding, the tie rule (smallest face id), hints that do not change
// the answer, and segment crossings equal to CGAL's exact-predicate segment-triangle test.
#include <gtest/gtest.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <random>
#include <string>

#include "shapes.h"
#include "srwave/metrics.h"

namespace srwave {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Exact = CGAL::Exact_predicates_inexact_constructions_kernel;

template <class K>
typename K::Point_3 point(const Vec3d& p) {
  return {p.x, p.y, p.z};
}
template <class K>
typename K::Triangle_3 triangle(const TriMesh& m, size_t f) {
  const Tri& t = m.triangles[f];
  return {point<K>(m.positions[t[0]]), point<K>(m.positions[t[1]]), point<K>(m.positions[t[2]])};
}
bool has_area(const TriMesh& m, size_t f) {
  const Tri& t = m.triangles[f];
  const Vec3d& a = m.positions[t[0]];
  return squared_norm(cross(m.positions[t[1]] - a, m.positions[t[2]] - a)) > 0;
}

// Random triangles of random sizes in the unit cube, a few slivers, and two zero-area faces.
TriMesh random_soup(size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TriMesh m;
  for (size_t i = 0; i < count; ++i) {
    const Vec3d c{u(rng), u(rng), u(rng)};
    const double size = 0.01 + 0.3 * u(rng) * u(rng);
    const uint32_t v = static_cast<uint32_t>(m.positions.size());
    for (int k = 0; k < 3; ++k)
      m.positions.push_back(c + size * Vec3d{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    if (i % 50 == 0)
      m.positions[v + 2] = 0.5 * (m.positions[v] + m.positions[v + 1]) +
                           1e-9 * Vec3d{u(rng), u(rng), u(rng)};  // a sliver
    m.triangles.push_back({v, v + 1, v + 2});
  }
  m.triangles.push_back({0, 1, 0});  // zero area: never a hit
  m.triangles.insert(m.triangles.begin() + std::min<size_t>(7, count), Tri{3, 3, 3});
  return m;
}

struct Case {
  const char* name;
  TriMesh mesh;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  c.push_back({"sphere", shapes::sphere(3)});
  c.push_back({"torus", shapes::torus(40, 24)});
  c.push_back({"grid", shapes::plane_grid(20, 17)});
  c.push_back({"soup", random_soup(600, 3)});
  c.push_back({"small soup", random_soup(3, 5)});  // a tree that is one leaf
  return c;
}

// Queries on the surface (vertices, edge midpoints, area points), near it and far from it.
std::vector<Vec3d> queries(const TriMesh& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const BoundingBox box = bounding_box(m.positions);
  const double diag = box.diagonal();
  std::vector<Vec3d> q;
  for (size_t i = 0; i < 600; ++i) {
    size_t f = rng() % m.triangles.size();
    while (!has_area(m, f)) f = (f + 1) % m.triangles.size();
    const Tri& t = m.triangles[f];
    const Vec3d& a = m.positions[t[0]];
    const Vec3d& b = m.positions[t[1]];
    const Vec3d& c = m.positions[t[2]];
    double r = u(rng), s = u(rng);
    if (r + s > 1) r = 1 - r, s = 1 - s;
    const Vec3d on = a + r * (b - a) + s * (c - a);
    const Vec3d n = normalized(cross(b - a, c - a));
    switch (i % 6) {
      case 0:
        q.push_back(a);
        break;
      case 1:
        q.push_back(0.5 * (a + b));
        break;
      case 2:
        q.push_back(on);
        break;
      case 3:
        q.push_back(on + (1e-3 * diag * (2 * u(rng) - 1)) * n);
        break;
      case 4:
        q.push_back(on + (0.05 * diag * (2 * u(rng) - 1)) * n);
        break;
      default:
        q.push_back(box.min + Vec3d{(3 * u(rng) - 1) * (box.max.x - box.min.x),
                                    (3 * u(rng) - 1) * (box.max.y - box.min.y),
                                    (3 * u(rng) - 1) * (box.max.z - box.min.z) + diag * u(rng)});
    }
  }
  return q;
}

TEST(SurfaceIndex, ClosestMatchesBruteForce) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    auto index = SurfaceIndex::build(c.mesh);
    ASSERT_TRUE(index.ok());
    const double diag = bounding_box(c.mesh.positions).diagonal();
    std::vector<double> face_d2(c.mesh.triangles.size());
    for (const Vec3d& q : queries(c.mesh, 11)) {
      double best = HUGE_VAL;
      for (size_t f = 0; f < c.mesh.triangles.size(); ++f) {
        face_d2[f] = has_area(c.mesh, f) ? CGAL::to_double(CGAL::squared_distance(
                                               point<Kernel>(q), triangle<Kernel>(c.mesh, f)))
                                         : HUGE_VAL;
        best = std::min(best, face_d2[f]);
      }
      const SurfaceIndex::Hit hit = index->closest(q);
      // Rounding; on the soups' slivers (1e-9 wide) CGAL's own construction is off by ~3e-12.
      const double tol =
          (std::string(c.name).find("soup") == std::string::npos ? 1e-12 : 1e-11) * diag;
      EXPECT_NEAR(hit.distance, std::sqrt(best), tol);
      EXPECT_NEAR(norm(q - hit.point), hit.distance, tol);
      ASSERT_LT(hit.face, c.mesh.triangles.size());
      EXPECT_TRUE(has_area(c.mesh, hit.face));
      // The hit's triangle is one of the closest; no smaller face id is clearly as close.
      EXPECT_NEAR(std::sqrt(face_d2[hit.face]), hit.distance, tol);
      for (size_t f = 0; f < hit.face; ++f) EXPECT_GT(std::sqrt(face_d2[f]), hit.distance - tol);
    }
  }
}

TEST(SurfaceIndex, HintGivesTheSameAnswer) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    auto index = SurfaceIndex::build(c.mesh);
    ASSERT_TRUE(index.ok());
    const std::vector<Vec3d> q = queries(c.mesh, 12);
    for (size_t i = 0; i < q.size(); ++i) {
      const SurfaceIndex::Hit plain = index->closest(q[i]);
      // A nearby hint (the previous query's hit) and an arbitrary one.
      for (const SurfaceIndex::Hit& hint :
           {index->closest(q[i == 0 ? 0 : i - 1]), index->closest(q[(i * 7919) % q.size()])}) {
        const SurfaceIndex::Hit h = index->closest(q[i], hint);
        EXPECT_EQ(h.face, plain.face);
        EXPECT_EQ(h.distance, plain.distance);
        EXPECT_TRUE(h.point == plain.point);
      }
    }
  }
}

TEST(SurfaceIndex, ExactTiesGoToTheSmallestFaceId) {
  // Above a vertex of a convex mesh (and of a plane), the vertex is the closest point of every
  // face around it: an exact tie, which the smallest face id wins.
  for (const TriMesh& m : {shapes::sphere(3), shapes::plane_grid(9, 7)}) {
    auto index = SurfaceIndex::build(m);
    ASSERT_TRUE(index.ok());
    std::vector<uint32_t> first_face(m.positions.size(), ~0u);
    for (size_t f = m.triangles.size(); f-- > 0;)
      for (uint32_t v : m.triangles[f]) first_face[v] = static_cast<uint32_t>(f);
    for (size_t v = 0; v < m.positions.size(); ++v) {
      const Vec3d p = m.positions[v];
      const Vec3d q = m.positions.size() > 100 ? 1.1 * p : p + Vec3d{0, 0, 0.25};
      const SurfaceIndex::Hit hit = index->closest(q);
      EXPECT_TRUE(hit.point == p) << v;
      EXPECT_EQ(hit.face, first_face[v]) << v;
    }
  }
}

TEST(SurfaceIndex, CrossedFacesMatchBruteForce) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    auto index = SurfaceIndex::build(c.mesh);
    ASSERT_TRUE(index.ok());
    const std::vector<Vec3d> q = queries(c.mesh, 13);
    std::mt19937 rng(5);
    size_t crossings = 0;
    for (size_t i = 0; i < q.size(); ++i) {
      // Short and long segments through the query points, in random directions.
      std::normal_distribution<double> g;
      const Vec3d dir{g(rng), g(rng), g(rng)};
      const double reach = (i % 2 ? 0.01 : 1.0) * bounding_box(c.mesh.positions).diagonal();
      const Vec3d from = q[i] - reach * dir, to = q[i] + 1.3 * reach * dir;
      std::vector<uint32_t> expected;
      const Exact::Segment_3 segment(point<Exact>(from), point<Exact>(to));
      for (size_t f = 0; f < c.mesh.triangles.size(); ++f)
        if (has_area(c.mesh, f) && CGAL::do_intersect(segment, triangle<Exact>(c.mesh, f)))
          expected.push_back(static_cast<uint32_t>(f));
      std::vector<uint32_t> got(c.mesh.triangles.size() + 1);
      got.resize(index->crossed_faces(from, to, got.data(), got.size()));
      std::sort(got.begin(), got.end());
      // A segment through a vertex or an edge (the queries i % 6 == 0, 1) meets the triangles
      // around it only at their boundary, where rounding decides: there the sets may differ by
      // triangles touching the query point. Elsewhere they are equal.
      std::vector<uint32_t> differ;
      std::set_symmetric_difference(got.begin(), got.end(), expected.begin(), expected.end(),
                                    std::back_inserter(differ));
      if (i % 6 < 2) {
        for (uint32_t f : differ)
          EXPECT_LT(CGAL::squared_distance(point<Kernel>(q[i]), triangle<Kernel>(c.mesh, f)),
                    1e-20);
      } else {
        EXPECT_EQ(got, expected) << i;
      }
      crossings += expected.size();
      // At most `capacity`, all of them crossed.
      if (got.size() > 1) {
        uint32_t few[2];
        const size_t n = index->crossed_faces(from, to, few, 1);
        ASSERT_EQ(n, 1u);
        EXPECT_TRUE(std::binary_search(got.begin(), got.end(), few[0]));
      }
    }
    EXPECT_GT(crossings, q.size() / 4);
  }
}

TEST(SurfaceIndex, QueriesFarBeyondTheSquaresRangeStillHit) {
  auto index = SurfaceIndex::build(shapes::sphere(2));
  ASSERT_TRUE(index.ok());
  const SurfaceIndex::Hit hit = index->closest({1e300, 0, 0});
  EXPECT_LT(hit.face, 320u);
  const SurfaceIndex::Hit nan = index->closest({std::nan(""), 0, 0});
  EXPECT_LT(nan.face, 320u);
}

TEST(SurfaceIndex, LargeMeshAgainstBruteForceSample) {
  // A tree of many levels (the parallel build): a few hundred queries against brute force.
  const TriMesh m = shapes::torus(400, 200);
  auto index = SurfaceIndex::build(m);
  ASSERT_TRUE(index.ok());
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  for (int i = 0; i < 200; ++i) {
    const Vec3d q{u(rng), u(rng), 0.3 * u(rng)};
    double best = HUGE_VAL;
    for (size_t f = 0; f < m.triangles.size(); ++f)
      best = std::min(
          best, CGAL::to_double(CGAL::squared_distance(point<Kernel>(q), triangle<Kernel>(m, f))));
    EXPECT_NEAR(index->closest(q).distance, std::sqrt(best), 1e-12);
  }
}

}  // namespace
}  // namespace srwave
