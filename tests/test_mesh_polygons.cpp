// Polygon faces on load (ReadOptions::triangulate_polygons): each polygon of n corners becomes
// n - 2 triangles that tile it (no overlap, nothing outside) with the polygon's orientation, in
// OFF, OBJ and PLY; without the option a polygon stays an error; bad polygons are errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>

#include "srwave/mesh_io.h"
#include "srwave/topology.h"
#include "test_support.h"

namespace srwave {
namespace {

// Writes `text` to `name` in `folder` and reads it.
Result<TriMesh> read_text(const std::string& folder, const std::string& name,
                          const std::string& text, bool triangulate) {
  const std::string path = folder + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return read_mesh(path, {.triangulate_polygons = triangulate});
}

// An L-shaped hexagon in the plane z = 1 (reflex corner at vertex 3), counter-clockwise seen
// from +z, area 3; and a unit square beside it (vertices 6-9).
const char* const kOff =
    "OFF\n10 2 0\n"
    "0 0 1\n2 0 1\n2 1 1\n1 1 1\n1 2 1\n0 2 1\n"
    "3 0 1\n4 0 1\n4 1 1\n3 1 1\n"
    "6 0 1 2 3 4 5\n4 6 7 8 9\n";

double area(const TriMesh& m, const Tri& t) {
  const Vec3d& a = m.positions[t[0]];
  return 0.5 * norm(cross(m.positions[t[1]] - a, m.positions[t[2]] - a));
}

// The triangles tile the polygons: n - 2 each, every one facing +z, their (unsigned) areas
// summing to the polygons' (a fan from the wrong corner of the L would cover 1 unit more).
void expect_tiled(const Result<TriMesh>& r) {
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->triangles.size(), 4u + 2u);
  double total = 0;
  for (const Tri& t : r->triangles) {
    const Vec3d& a = r->positions[t[0]];
    EXPECT_GT(cross(r->positions[t[1]] - a, r->positions[t[2]] - a).z, 0);
    total += area(*r, t);
  }
  EXPECT_NEAR(total, 3 + 1, 1e-12);
  const TopologyReport topo =
      analyze_topology(r->triangles, static_cast<uint32_t>(r->positions.size()));
  EXPECT_TRUE(topo.manifold && topo.oriented);
  EXPECT_EQ(topo.components, 2u);
}

TEST(MeshPolygons, OffObjAndPlyPolygonsAreTiled) {
  const std::string dir = testing::temp_dir();
  expect_tiled(read_text(dir, "l.off", kOff, true));
  expect_tiled(read_text(dir, "l.obj",
                         "v 0 0 1\nv 2 0 1\nv 2 1 1\nv 1 1 1\nv 1 2 1\nv 0 2 1\n"
                         "f 1/1 2/2 3/3 4/4 5/5 6/6\n"
                         "v 3 0 1\nv 4 0 1\nv 4 1 1\nv 3 1 1\nf -4 -3 -2 -1\n",
                         true));
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 1\n2 0 1\n2 1 1\n1 1 1\n1 2 1\n0 2 1\n3 0 1\n4 0 1\n4 1 1\n3 1 1\n"
      "6 0 1 2 3 4 5\n4 6 7 8 9\n";
  expect_tiled(read_text(dir, "l.ply", ply, true));
  // The same files without the option: the polygons are an error, as before.
  for (const char* name : {"l.off", "l.obj", "l.ply"}) {
    auto r = read_mesh(dir + "/" + name);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_NE(r.error().message.find("2 polygon faces"), std::string::npos) << r.error().message;
  }
}

// A clockwise polygon keeps its orientation: its triangles face -z.
TEST(MeshPolygons, OrientationFollowsTheCorners) {
  auto r = read_text(testing::temp_dir(), "cw.off",
                     "OFF\n5 1 0\n0 0 0\n0 1 0\n1 2 0\n2 1 0\n2 0 0\n5 0 1 2 3 4\n", true);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->triangles.size(), 3u);
  for (const Tri& t : r->triangles) {
    const Vec3d& a = r->positions[t[0]];
    EXPECT_LT(cross(r->positions[t[1]] - a, r->positions[t[2]] - a).z, 0);
  }
}

// The orientation holds where a per-triangle normal test fails: polygons far from planar (a
// crown of random heights over a circle), tiny polygons far from the origin (UTM-like
// coordinates), huge coordinates (1e155, where CGAL's normals overflowed and GMP trapped; 1e308,
// near the largest doubles) and subnormal ones.
// A polygon and its reverse give reversed triangles, and the result is an oriented manifold
// once the polygon is closed off by a fan to an apex.
TEST(MeshPolygons, OrientationOfBentTinyAndHugePolygons) {
  const std::string dir = testing::temp_dir();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> height(-1, 1);
  auto polygon = [&](int n, double radius, Vec3d centre, bool bent) {
    std::vector<Vec3d> p;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      p.push_back(centre + Vec3d{radius * std::cos(a), radius * std::sin(a),
                                 bent ? radius * height(rng) : 0});
    }
    return p;
  };
  // The polygon, reversed or not, and a fan from an apex below: closed, so oriented exactly
  // when the polygon's triangles agree with the fan's.
  auto closed = [&](const std::vector<Vec3d>& p, double radius, Vec3d centre, bool reversed) {
    const auto n = static_cast<int>(p.size());
    const Vec3d apex{p[0].x, p[0].y, centre.z - 1.5 * radius};  // below every corner
    std::ostringstream off;
    off << std::setprecision(17) << "OFF\n" << n + 1 << " " << n + 1 << " 0\n";
    for (const Vec3d& q : p) off << q.x << " " << q.y << " " << q.z << "\n";
    off << apex.x << " " << apex.y << " " << apex.z << "\n" << n;
    for (int k = 0; k < n; ++k) off << " " << (reversed ? n - 1 - k : k);
    off << "\n";
    for (int k = 0; k < n; ++k) {
      const int a = k, b = (k + 1) % n;
      off << "3 " << (reversed ? a : b) << " " << (reversed ? b : a) << " " << n << "\n";
    }
    return off.str();
  };
  struct Case {
    double radius;
    Vec3d centre;
    bool bent;
  };
  for (const Case& c : {Case{1, {0, 0, 0}, true}, Case{1e-4, {5e5, 4e6, 100}, false},
                        Case{1e155, {0, 0, 0}, false}, Case{1e155, {1e155, 0, 0}, true},
                        Case{1e308, {0, 0, 0}, true}, Case{1e-310, {0, 0, 0}, false}}) {
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<Vec3d> p = polygon(6 + trial % 5, c.radius, c.centre, c.bent);
      for (bool reversed : {false, true}) {
        auto r = read_text(dir, "o.off", closed(p, c.radius, c.centre, reversed), true);
        ASSERT_TRUE(r.ok()) << c.radius << ": " << r.error().message;
        const TopologyReport topo =
            analyze_topology(r->triangles, static_cast<uint32_t>(r->positions.size()));
        EXPECT_TRUE(topo.manifold && topo.oriented) << c.radius << " trial " << trial;
        EXPECT_EQ(topo.boundary_loops, 0u);
      }
    }
  }
}

// A planar polygon of the largest size goes through the constrained Delaunay path (no
// exhaustive search): 254 triangles; and a quad of subnormal size keeps its two.
TEST(MeshPolygons, LargePlanarAndSubnormalPolygons) {
  const std::string dir = testing::temp_dir();
  std::ostringstream off;
  off << std::setprecision(17) << "OFF\n256 1 0\n";
  for (int k = 0; k < 256; ++k)  // a wavy star: not convex
    off << (1 + 0.3 * (k % 2)) * std::cos(2 * M_PI * k / 256) << " "
        << (1 + 0.3 * (k % 2)) * std::sin(2 * M_PI * k / 256) << " 2\n";
  off << 256;
  for (int k = 0; k < 256; ++k) off << " " << k;
  off << "\n";
  auto big = read_text(dir, "star.off", off.str(), true);
  ASSERT_TRUE(big.ok()) << big.error().message;
  EXPECT_EQ(big->triangles.size(), 254u);
  const TopologyReport topo =
      analyze_topology(big->triangles, static_cast<uint32_t>(big->positions.size()));
  EXPECT_TRUE(topo.manifold && topo.oriented);
  auto tiny = read_text(dir, "tiny.off",
                        "OFF\n4 1 0\n0 0 0\n5e-324 0 0\n5e-324 5e-324 0\n0 5e-324 0\n"
                        "4 0 1 2 3\n",
                        true);
  ASSERT_TRUE(tiny.ok()) << tiny.error().message;
  EXPECT_EQ(tiny->triangles.size(), 2u);
}

// The CGAL samples made of quads and other polygons: every one loads; the closed ones become
// closed, oriented manifolds, the open ones oriented manifolds with their holes; cube4-shuffled,
// whose faces disagree in orientation in the file, loads but stays unoriented.
TEST(MeshPolygons, CgalPolygonSamples) {
  const char* const closed[] = {"pyramid.off",   "cube_quad.off",
                                "beam.off",      "corner_poly.off",
                                "cube_poly.off", "prim.off",
                                "corner.off",    "P.off",
                                "hole.off",      "cross_quad.off",
                                "3torus.off",    "torus_quad.off",
                                "mpi.off",       "double-torus-example.off"};
  const char* const open[] = {"quad.off",
                              "corner_with_hole.off",
                              "quads_to_stitch.off",
                              "corner_with_sharp_edge.off",
                              "mesh_with_colors.off",
                              "double-torus-3-holes.off"};
  auto load = [](const char* name) {
    auto r = read_mesh(testing::sample_mesh(name), {.triangulate_polygons = true});
    EXPECT_TRUE(r.ok()) << name << ": " << (r.ok() ? "" : r.error().message);
    if (!r.ok()) return TopologyReport{};
    EXPECT_EQ(find_face_defects(*r).zero_area_faces, 0u) << name;  // no sliver from a corner
    return analyze_topology(r->triangles, static_cast<uint32_t>(r->positions.size()));
  };
  for (const char* name : closed) {
    const TopologyReport topo = load(name);
    EXPECT_TRUE(topo.manifold && topo.oriented) << name;
    EXPECT_EQ(topo.boundary_loops, 0u) << name;
  }
  for (const char* name : open) {
    const TopologyReport topo = load(name);
    EXPECT_TRUE(topo.manifold && topo.oriented) << name;
    EXPECT_GT(topo.boundary_loops, 0u) << name;
  }
  EXPECT_FALSE(load("cube4-shuffled.off").oriented);
}

TEST(MeshPolygons, BadPolygonsAreErrors) {
  const std::string dir = testing::temp_dir();
  auto expect = [](const Result<TriMesh>& r, ErrorCode code, const std::string& needle) {
    ASSERT_FALSE(r.ok()) << needle;
    EXPECT_EQ(r.error().code, code) << r.error().message;
    EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
  };
  // All corners on a line: nothing to tile.
  expect(read_text(dir, "line.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 0\n4 0 1 2 3\n", true),
         ErrorCode::kInvalidMesh, "cannot triangulate face 0");
  // A corner that is not finite, an index past the vertices (OBJ checks it at the end).
  expect(read_text(dir, "nan.off", "OFF\n4 1 0\n0 0 0\n1 0 0\nnan 1 0\n0 1 0\n4 0 1 2 3\n", true),
         ErrorCode::kInvalidMesh, "");
  expect(read_text(dir, "far.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3 9\n", true),
         ErrorCode::kInvalidMesh, "references vertex 9");  // OBJ's own, 1-based
  expect(read_text(dir, "twice.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n5 0 1 2 0 3\n", true),
         ErrorCode::kInvalidMesh, "face 0 lists vertex 0 twice");
  // A large polygon far from planar (a spiral over a sphere) gets no exhaustive search (it took
  // 0.23 s): refused at once.
  {
    std::ostringstream off;
    off << std::setprecision(17) << "OFF\n256 1 0\n";
    for (int k = 0; k < 256; ++k) {
      const double z = -1 + 2 * (k + 0.5) / 256, r = std::sqrt(1 - z * z), t = 2.399963 * k;
      off << r * std::cos(t) << " " << r * std::sin(t) << " " << z << "\n";
    }
    off << 256;
    for (int k = 0; k < 256; ++k) off << " " << k;
    off << "\n";
    expect(read_text(dir, "spiral.off", off.str(), true), ErrorCode::kInvalidMesh,
           "far from planar with more than 32 corners");
  }
  // A file repeating large polygons: bounded per file, refused before any is triangulated.
  {
    std::ostringstream off;
    off << "OFF\n256 257 0\n";
    for (int k = 0; k < 256; ++k)
      off << std::cos(2 * M_PI * k / 256) << " " << std::sin(2 * M_PI * k / 256) << " 0\n";
    for (int f = 0; f < 257; ++f) {
      off << 256;
      for (int k = 0; k < 256; ++k) off << " " << k;
      off << "\n";
    }
    expect(read_text(dir, "many.off", off.str(), true), ErrorCode::kLimit,
           "65792 corners in polygons of more than 32 corners");
  }
  // More corners than a polygon may have, refused before reading them all.
  const uint32_t n = kMaxPolygonCorners + 1;
  std::ostringstream big;
  big << "OFF\n" << n << " 1 0\n";
  for (uint32_t k = 0; k < n; ++k)
    big << std::cos(2 * M_PI * k / n) << " " << std::sin(2 * M_PI * k / n) << " 0\n";
  big << n;
  for (uint32_t k = 0; k < n; ++k) big << " " << k;
  big << "\n";
  expect(read_text(dir, "big.off", big.str(), true), ErrorCode::kLimit, "more than the 256");
}

}  // namespace
}  // namespace srwave
