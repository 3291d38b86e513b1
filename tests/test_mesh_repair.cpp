// The input repair (repair_mesh, ReadOptions::repair, --repair): flipped faces reoriented with
// each component's majority, non-manifold vertices and edges split into appended copies, vertex
// and face order kept, a good mesh left byte for byte as it was; on the command line, the hint
// in the non-manifold errors and the note.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "srwave/mesh_io.h"
#include "srwave/repair.h"
#include "srwave/topology.h"
#include "test_support.h"

namespace srwave {
namespace {

TopologyReport topology(const TriMesh& m) {
  return analyze_topology(m.triangles, static_cast<uint32_t>(m.positions.size()));
}

void expect_oriented_manifold(const TriMesh& m) {
  const TopologyReport t = topology(m);
  EXPECT_TRUE(t.manifold);
  EXPECT_TRUE(t.oriented);
  EXPECT_EQ(t.misoriented_edges, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
}

// Six times the enclosed volume: positive when the faces face outwards.
double signed_volume(const TriMesh& m) {
  double v = 0;
  for (const Tri& t : m.triangles)
    v += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
  return v;
}

Tri flipped(const Tri& t) {
  return {t[0], t[2], t[1]};
}

// The faces f with f % step == 0 flipped (face 0 among them: CGAL alone would keep its side).
TriMesh with_flips(TriMesh m, size_t step, size_t* count) {
  *count = 0;
  for (size_t f = 0; f < m.triangles.size(); f += step, ++*count)
    m.triangles[f] = flipped(m.triangles[f]);
  return m;
}

// Two meshes in one, the second's vertices after the first's.
TriMesh joined(const TriMesh& a, const TriMesh& b, Vec3d offset) {
  TriMesh m = a;
  const auto n = static_cast<uint32_t>(a.positions.size());
  for (const Vec3d& p : b.positions) m.positions.push_back(p + offset);
  for (const Tri& t : b.triangles) m.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  return m;
}

TEST(MeshRepair, FlippedFacesOfASphereTakeTheMajoritySide) {
  const TriMesh good = shapes::sphere(2);
  ASSERT_GT(signed_volume(good), 0);
  size_t flips = 0;
  TriMesh m = with_flips(good, 7, &flips);
  ASSERT_GT(topology(m).misoriented_edges, 0u);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(r->reoriented_faces, flips);
  EXPECT_EQ(r->added_vertices, 0u);
  EXPECT_EQ(r->split_vertices, 0u);
  EXPECT_EQ(m.positions.size(), good.positions.size());
  // A reversed face keeps its first corner: the sphere comes back exactly.
  EXPECT_EQ(m.triangles, good.triangles);
  EXPECT_GT(signed_volume(m), 0);
  EXPECT_EQ(describe(*r), fmt::format("{} faces reoriented", flips));
}

TEST(MeshRepair, MostFacesFlippedTurnsTheWholeComponent) {
  // With 2 of every 3 faces flipped the majority faces inwards, and the repair follows it.
  TriMesh good = shapes::sphere(2);
  TriMesh m = good;
  size_t flips = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f)
    if (f % 3 != 2) m.triangles[f] = flipped(m.triangles[f]), ++flips;
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(r->reoriented_faces, m.triangles.size() - flips);
  EXPECT_LT(signed_volume(m), 0);
  for (size_t f = 0; f < m.triangles.size(); ++f)
    EXPECT_EQ(m.triangles[f], flipped(good.triangles[f])) << f;
}

TEST(MeshRepair, EachComponentKeepsItsOwnMajority) {
  // A sphere with a few flipped faces beside one with most flipped: one reoriented each way.
  TriMesh a = shapes::sphere(1);
  TriMesh b = a;
  size_t flips_a = 0;
  a = with_flips(a, 5, &flips_a);
  for (Tri& t : b.triangles) t = flipped(t);
  b.triangles[3] = flipped(b.triangles[3]);
  TriMesh m = joined(a, b, {3, 0, 0});
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(topology(m).components, 2u);
  EXPECT_EQ(r->reoriented_faces, flips_a + 1);
}

TEST(MeshRepair, TwoClosedMeshesOnOneVertexAreSplit) {
  // Two octahedra touching at a vertex: vertex 0 (1, 0, 0) of the first is vertex 1 (-1, 0, 0)
  // of the second, moved by (2, 0, 0), and is used by both.
  const TriMesh o = shapes::octahedron();
  TriMesh m = o;
  const auto n = static_cast<uint32_t>(o.positions.size());
  std::vector<uint32_t> map(n);
  for (uint32_t v = 0, next = n; v < n; ++v) map[v] = v == 1 ? 0 : next++;
  for (uint32_t v = 0; v < n; ++v)
    if (v != 1) m.positions.push_back(o.positions[v] + Vec3d{2, 0, 0});
  for (const Tri& t : o.triangles) m.triangles.push_back({map[t[0]], map[t[1]], map[t[2]]});
  for (size_t v = 0; v < m.positions.size(); ++v)
    m.colors.push_back({static_cast<uint8_t>(v), static_cast<uint8_t>(2 * v), 7});
  const TriMesh before = m;
  ASSERT_EQ(topology(m).non_manifold_vertices, 1u);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(topology(m).components, 2u);
  EXPECT_EQ(m.positions.size(), before.positions.size() + 1);
  EXPECT_EQ(r->split_vertices, 1u);
  EXPECT_EQ(r->added_vertices, 1u);
  EXPECT_EQ(r->reoriented_faces, 0u);
  EXPECT_EQ(describe(*r), "1 vertex split (1 vertex added)");
  // The old vertices stay where they were; the copy is vertex 0's, colour included, and the
  // first octahedron (which has the lowest faces) keeps vertex 0.
  EXPECT_TRUE(std::equal(before.positions.begin(), before.positions.end(), m.positions.begin()));
  EXPECT_EQ(m.positions.back(), before.positions[0]);
  ASSERT_EQ(m.colors.size(), m.positions.size());
  EXPECT_EQ(m.colors.back(), before.colors[0]);
  EXPECT_TRUE(
      std::equal(before.triangles.begin(), before.triangles.begin() + 8, m.triangles.begin()));
  const uint32_t copy = n * 2 - 1;
  ASSERT_EQ(copy, m.positions.size() - 1);
  for (size_t f = 8; f < m.triangles.size(); ++f) {
    Tri expected = before.triangles[f];
    for (uint32_t& v : expected)
      if (v == 0) v = copy;
    EXPECT_EQ(m.triangles[f], expected) << f;
  }
}

// A face repeated, either way round, inside a closed surface: removed, so no edge is cut (CGAL
// would cut all three of its edges: a hole and two loose triangles).
TEST(MeshRepair, RepeatedFacesAreRemoved) {
  const TriMesh good = shapes::sphere(2);
  TriMesh m = good;
  m.triangles.push_back(flipped(good.triangles[5]));
  m.triangles.insert(m.triangles.begin() + 9, good.triangles[3]);
  ASSERT_GT(topology(m).non_manifold_edges, 0u);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(r->removed_duplicate_faces, 2u);
  EXPECT_EQ(r->reoriented_faces, 0u);
  EXPECT_EQ(r->added_vertices, 0u);
  EXPECT_EQ(m.positions, good.positions);
  EXPECT_EQ(m.triangles, good.triangles);
  EXPECT_EQ(topology(m).components, 1u);
  EXPECT_EQ(describe(*r), "2 duplicate faces removed");
}

TEST(MeshRepair, ThreeTrianglesOnOneEdge) {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  ASSERT_EQ(topology(m).non_manifold_edges, 1u);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  // Each triangle its own piece: the edge's ends get a copy for two of them.
  EXPECT_EQ(topology(m).components, 3u);
  EXPECT_EQ(r->split_vertices, 2u);
  EXPECT_EQ(r->added_vertices, 4u);
  EXPECT_EQ(r->reoriented_faces, 0u);  // three pieces, each its own majority
  EXPECT_EQ(m.positions.size(), 9u);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
}

TEST(MeshRepair, TwoTetrahedraOnOneEdge) {
  // Closed surfaces sharing an edge: each keeps its side, the edge's ends are copied once.
  const TriMesh a = shapes::tetrahedron();
  const TriMesh& b = a;
  TriMesh m = a;
  // A copy of it, its two other vertices moved up, shares the first face's first edge.
  const auto n = static_cast<uint32_t>(a.positions.size());
  const Tri e = a.triangles[0];
  std::vector<uint32_t> map(n);
  for (uint32_t v = 0, next = n; v < n; ++v) {
    if (v == e[0] || v == e[1]) {
      map[v] = v;
      continue;
    }
    map[v] = next++;
    m.positions.push_back(b.positions[v] + Vec3d{0, 0, 5});
  }
  for (const Tri& t : b.triangles) m.triangles.push_back({map[t[0]], map[t[1]], map[t[2]]});
  ASSERT_EQ(topology(m).non_manifold_edges, 1u);
  const size_t vertices = m.positions.size();
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(topology(m).components, 2u);
  EXPECT_EQ(topology(m).genus, 0);
  EXPECT_EQ(m.positions.size(), vertices + 2);
  EXPECT_EQ(r->reoriented_faces, 0u);
}

TEST(MeshRepair, AGoodMeshIsLeftAsItIs) {
  TriMesh m = shapes::torus(24, 12);
  m.colors.assign(m.positions.size(), {1, 2, 3});
  const TriMesh before = m;
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->changed());
  EXPECT_EQ(describe(*r), "nothing changed");
  ASSERT_EQ(m.positions.size(), before.positions.size());
  ASSERT_EQ(m.triangles.size(), before.triangles.size());
  EXPECT_EQ(
      std::memcmp(m.positions.data(), before.positions.data(), m.positions.size() * sizeof(Vec3d)),
      0);
  EXPECT_EQ(
      std::memcmp(m.triangles.data(), before.triangles.data(), m.triangles.size() * sizeof(Tri)),
      0);
  EXPECT_EQ(m.colors, before.colors);
}

TEST(MeshRepair, DegenerateFacesStayAsTheyAre) {
  // As on load, a face with a repeated corner is kept (find_face_defects counts it) and takes
  // no part in the topology.
  const TriMesh good = shapes::octahedron();
  TriMesh m = good;
  m.triangles[2] = flipped(m.triangles[2]);
  m.triangles.insert(m.triangles.begin() + 4, Tri{3, 3, 1});
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(r->reoriented_faces, 1u);
  ASSERT_EQ(m.triangles.size(), good.triangles.size() + 1);
  EXPECT_EQ(m.triangles[4], (Tri{3, 3, 1}));
  EXPECT_EQ(m.triangles[2], good.triangles[2]);
  EXPECT_EQ(find_face_defects(m).degenerate_faces, 1u);
}

TEST(MeshRepair, AMoebiusStripIsCutOpen) {
  // Non-orientable: CGAL cuts it across at an edge between faces that disagree, whose ends lie
  // on the boundary and are copied; the result is an oriented strip.
  const int n = 12;
  TriMesh m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n, twist = a / 2;
    const Vec3d centre{std::cos(a), std::sin(a), 0};
    const Vec3d out{std::cos(a) * std::cos(twist), std::sin(a) * std::cos(twist), std::sin(twist)};
    m.positions.push_back(centre + 0.3 * out);
    m.positions.push_back(centre - 0.3 * out);
  }
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * (i + 1), d = 2 * (i + 1) + 1;
    if (i + 1 == n) c = 1, d = 0;  // the half twist: the sides swap
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({b, d, c});
  }
  ASSERT_FALSE(topology(m).oriented);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  EXPECT_EQ(topology(m).boundary_loops, 1u);
  EXPECT_GT(r->added_vertices, 0u);
}

TEST(MeshRepair, AProjectivePlaneIsCutIntoADisc) {
  // The 6-vertex projective plane: closed, every edge on two faces, and no orientation.
  TriMesh m;
  for (int i = 0; i < 6; ++i) m.positions.push_back({std::cos(i), std::sin(i), 0.1 * i});
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}, {0, 5, 1},
                 {1, 2, 4}, {2, 3, 5}, {3, 4, 1}, {4, 5, 2}, {5, 1, 3}};
  ASSERT_EQ(topology(m).boundary_edges, 0u);
  ASSERT_FALSE(topology(m).oriented);
  auto r = repair_mesh(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_oriented_manifold(m);
  const TopologyReport t = topology(m);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(m.positions.size(), 6 + r->added_vertices);
}

TEST(MeshRepair, ReadOptionsRepairAfterReadingAndReports) {
  const std::string dir = testing::temp_dir();
  const std::string path = dir + "/flipped.ply";
  TriMesh good = shapes::sphere(1);
  good.colors.assign(good.positions.size(), {9, 8, 7});
  size_t flips = 0;
  ASSERT_TRUE(write_mesh(path, with_flips(good, 4, &flips)).ok());
  auto as_is = read_mesh(path);
  ASSERT_TRUE(as_is.ok()) << as_is.error().message;
  EXPECT_GT(topology(*as_is).misoriented_edges, 0u);

  size_t calls = 0;
  RepairReport seen;
  ReadOptions options{.repair = true};
  options.on_repair = [&](const std::string& p, const RepairReport& report) {
    EXPECT_EQ(p, path);
    seen = report;
    ++calls;
  };
  auto repaired = read_mesh(path, options);
  ASSERT_TRUE(repaired.ok()) << repaired.error().message;
  EXPECT_EQ(calls, 1u);
  EXPECT_EQ(seen.reoriented_faces, flips);
  EXPECT_EQ(repaired->triangles, good.triangles);
  EXPECT_EQ(repaired->colors, good.colors);
}

TEST(MeshRepair, ReadOptionsRepairAfterTriangulating) {
  // A quad and a triangle of the opposite orientation on a shared edge: the repair runs on the
  // triangulated mesh.
  const std::string dir = testing::temp_dir();
  const std::string path = dir + "/quad.off";
  std::ofstream(path) << "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n"
                         "4 0 1 2 3\n3 1 2 4\n";
  auto r = read_mesh(path, {.triangulate_polygons = true, .repair = true});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->triangles.size(), 3u);
  expect_oriented_manifold(*r);
  EXPECT_EQ(r->triangles[0], (Tri{1, 4, 2}));  // the file's triangle, reversed (the minority)
}

TEST(MeshRepairCli, RemeshNeedsRepairForAMisorientedFile) {
  const std::string dir = testing::temp_dir();
  const std::string in = dir + "/flipped.off", out = dir + "/sr.ply";
  size_t flips = 0;
  const TriMesh m = with_flips(shapes::torus(32, 16), 9, &flips);
  {
    std::ofstream f(in);
    f << "OFF\n" << m.positions.size() << ' ' << m.triangles.size() << " 0\n";
    for (const Vec3d& p : m.positions) f << fmt::format("{:.17g} {:.17g} {:.17g}\n", p.x, p.y, p.z);
    for (const Tri& t : m.triangles) f << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  }
  testing::expect_bad_data(testing::run_cli({"remesh", in, "-o", out}), in,
                           "--repair orients the faces");
  // The codec commands (sr_input) say the same.
  testing::expect_bad_data(testing::run_cli({"encode", in, "-o", dir + "/x.srw"}), in,
                           "--repair orients the faces");
  const testing::CliResult r = testing::run_cli({"remesh", in, "-o", out, "--repair", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, fmt::format("srwave: note: {}: repaired: {} faces reoriented\n", in, flips));
  auto sr = read_mesh(out);
  ASSERT_TRUE(sr.ok()) << sr.error().message;
  expect_oriented_manifold(*sr);
  // A good file gets no note.
  const std::string good = dir + "/good.ply";
  ASSERT_TRUE(write_mesh(good, shapes::torus(32, 16)).ok());
  const testing::CliResult info = testing::run_cli({"info", good, "--repair"});
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(info.err, "");
  // A command that reads two meshes: one note for each repaired one, with its path.
  const testing::CliResult d =
      testing::run_cli({"distance", good, in, "--repair", "--samples", "2000"});
  EXPECT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.err, fmt::format("srwave: note: {}: repaired: {} faces reoriented\n", in, flips));
  // A command without --repair names no flag it does not have.
  const testing::CliResult a = testing::run_cli({"analyze", in, "-o", dir + "/c.srwc"});
  EXPECT_EQ(a.exit_code, 1) << a.err;  // bad data: the same non-manifold error, without the hint
  EXPECT_NE(a.err.find("oriented"), std::string::npos) << a.err;
  EXPECT_EQ(a.err.find("--repair"), std::string::npos) << a.err;
}

TEST(MeshRepair, RandomSoupsBecomeOrientedManifolds) {
  // Random triangles over a few vertices (non-manifold edges and vertices, disagreeing and
  // repeated faces, degenerate ones): always an oriented manifold, each face still its input
  // face up to the copies, with its first corner first, but for the repeats of an earlier face's
  // three vertices, which are removed. (20000 such soups, none refused.)
  std::mt19937 rng(1);
  for (int iteration = 0; iteration < 2000; ++iteration) {
    TriMesh m;
    const uint32_t nv = 4 + rng() % 10;
    for (uint32_t v = 0; v < nv; ++v) m.positions.push_back({double(v), double(v * v), 0});
    const uint32_t nf = 1 + rng() % 30;
    for (uint32_t f = 0; f < nf; ++f)
      m.triangles.push_back({uint32_t(rng() % nv), uint32_t(rng() % nv), uint32_t(rng() % nv)});
    // The faces that stay: all but a non-degenerate face whose vertices an earlier one has (a
    // mesh already an oriented manifold, such as two faces back to back, is left as it is).
    const TopologyReport t0 = topology(m);
    const bool good = t0.manifold && t0.oriented;
    std::vector<Tri> kept, seen;
    for (const Tri& t : m.triangles) {
      Tri key = t;
      std::sort(key.begin(), key.end());
      const bool degenerate = key[0] == key[1] || key[1] == key[2];
      if (!good && !degenerate && std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
      if (!degenerate) seen.push_back(key);
      kept.push_back(t);
    }
    auto r = repair_mesh(m);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const TopologyReport t = topology(m);
    ASSERT_TRUE(t.manifold && t.oriented) << iteration;
    ASSERT_EQ(m.positions.size(), nv + r->added_vertices);
    ASSERT_EQ(m.triangles.size(), kept.size());
    ASSERT_EQ(r->removed_duplicate_faces, nf - kept.size());
    size_t reversed = 0;
    for (size_t f = 0; f < m.triangles.size(); ++f) {
      Tri back;  // the input vertex of each corner (positions are distinct: x is the index)
      for (int k = 0; k < 3; ++k) back[k] = static_cast<uint32_t>(m.positions[m.triangles[f][k]].x);
      const Tri& in = kept[f];
      ASSERT_TRUE(back == in || back == flipped(in)) << iteration << " face " << f;
      reversed += back != in;
    }
    EXPECT_EQ(reversed, r->reoriented_faces);
  }
}

}  // namespace
}  // namespace srwave
