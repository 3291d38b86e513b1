// Remeshing: SR output detected with the right levels, same topology, no folds, error and normal
// share thresholds (measured, docs/remesh.md), open and higher-genus inputs, clear errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "remesh/maps.h"
#include "remesh/remesh_internal.h"
#include "shapes.h"
#include "sr_test_util.h"
#include "srwave/creases.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/remesh.h"
#include "srwave/segment.h"
#include "srwave/topology.h"
#include "test_support.h"

namespace srwave {
namespace {

struct Expect {
  double min_psnr = 0;
  double min_normal_share = 0.9;
  size_t max_flipped = 0;
};

// Remeshes and checks what must hold for every input; returns the result for more checks.
RemeshResult remesh_and_check(const TriMesh& input, const Expect& expect,
                              RemeshOptions options = {}) {
  options.threads = 2;
  auto r = remesh(input, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return {};
  const RemeshReport& rep = r->report;
  const TriMesh sr = finest_mesh(r->hierarchy, r->positions);

  auto detected = detect_hierarchy(sr);
  EXPECT_TRUE(detected.ok()) << (detected.ok() ? "" : detected.error().message);
  if (detected.ok()) {
    EXPECT_EQ(detected->hierarchy.levels(), rep.levels);
    bool coarse_to_fine = true;
    for (uint32_t v = 0; v < detected->input_vertex.size(); ++v)
      coarse_to_fine = coarse_to_fine && detected->input_vertex[v] == v;
    EXPECT_TRUE(coarse_to_fine);
  }
  const TopologyReport a =
      analyze_topology(input.triangles, static_cast<uint32_t>(input.positions.size()));
  const TopologyReport b =
      analyze_topology(sr.triangles, static_cast<uint32_t>(sr.positions.size()));
  EXPECT_TRUE(b.manifold && b.oriented);
  EXPECT_EQ(a.genus, b.genus);
  EXPECT_EQ(a.boundary_loops, b.boundary_loops);
  EXPECT_EQ(a.components, b.components);
  EXPECT_GE(rep.sr_vertices, rep.input_vertices) << "default levels: at least as dense";
  EXPECT_EQ(rep.degenerate_faces, 0u);
  EXPECT_LE(rep.flipped_faces, expect.max_flipped);
  EXPECT_GE(rep.distance.psnr_db, expect.min_psnr);
  EXPECT_GE(rep.normal_share, expect.min_normal_share);
  EXPECT_GT(rep.sr_angles.min_degrees, 0.01);
  if (!options.base_vertices) {
    // The automatic size: every base tried before the chosen one failed the acceptance test,
    // and the chosen one is the last tried (it passes) or the best of them. A base is tried a
    // second time, with one level more, only when the quick PSNR alone failed.
    EXPECT_FALSE(rep.trials.empty());
    for (size_t i = 0; i + 1 < rep.trials.size(); ++i) {
      const RemeshTrial& t = rep.trials[i];
      const RemeshTrial& next = rep.trials[i + 1];
      const bool normal = t.flipped_faces == 0 && t.normal_share >= options.accept_normal_share;
      if (t.base_vertices == next.base_vertices) {
        EXPECT_EQ(next.levels, t.levels + 1);
        EXPECT_TRUE(normal) << "base " << t.base_vertices << " got a level more";
      } else {
        EXPECT_LT(t.base_vertices, next.base_vertices);
      }
      EXPECT_FALSE(normal && t.check_psnr_db >= options.accept_check_psnr_db)
          << "base " << t.base_vertices << " passed but was not chosen";
    }
    const RemeshTrial& last = rep.trials.back();
    if (last.flipped_faces == 0 && last.check_psnr_db >= options.accept_check_psnr_db) {
      EXPECT_EQ(last.base_vertices, rep.base_vertices);
      EXPECT_EQ(last.levels, rep.levels);
    }
  }
  return std::move(r.value());
}

TEST(Remesh, SphereIsNormalAndAccurate) {
  const RemeshResult r =
      remesh_and_check(shapes::sphere(4), {.min_psnr = 75, .min_normal_share = 0.97});
  EXPECT_LE(r.report.base_vertices, kDefaultBaseVertices * 8);
  EXPECT_EQ(r.report.level_reports.size(), static_cast<size_t>(r.report.levels));
}

// The MAPS parameterisation built during the collapses: every input vertex lies over a base face
// (base vertices at their own corner), near it, and the input drawn at its parameter points keeps
// the orientation of the base faces it lies over (one-to-one, up to a few faces at base edges).
TEST(RemeshMaps, EveryInputVertexLiesOverTheBase) {
  const TriMesh input = shapes::sphere(4);
  const size_t nv = input.positions.size();
  auto bases = remesh_detail::build_base_complexes(input, {400, 100}, true,
                                                   std::numeric_limits<double>::infinity());
  ASSERT_TRUE(bases.ok()) << bases.error().message;
  for (const remesh_detail::BaseComplex& b : *bases) {
    ASSERT_EQ(b.param_face.size(), nv);
    std::vector<Vec3d> at(nv);
    for (size_t v = 0; v < nv; ++v) {
      ASSERT_NE(b.param_face[v], kNoIndex);
      const Vec3d& w = b.param_bary[v];
      EXPECT_GE(std::min({w.x, w.y, w.z}), -1e-12);
      EXPECT_NEAR(w.x + w.y + w.z, 1.0, 1e-9);
      const Tri& t = b.mesh.triangles[b.param_face[v]];
      at[v] = w.x * b.mesh.positions[t[0]] + w.y * b.mesh.positions[t[1]] +
              w.z * b.mesh.positions[t[2]];
      EXPECT_LT(norm(at[v] - input.positions[v]), 0.2) << "unit sphere: near its vertex";
    }
    for (size_t i = 0; i < b.input_vertex.size(); ++i)
      EXPECT_EQ(norm(at[b.input_vertex[i]] - b.mesh.positions[i]), 0.0);
    size_t reversed = 0;
    for (const Tri& t : input.triangles) {
      const Vec3d n = cross(at[t[1]] - at[t[0]], at[t[2]] - at[t[0]]);
      reversed += dot(n, at[t[0]] + at[t[1]] + at[t[2]]) < 0;  // outward on the sphere
    }
    EXPECT_LE(reversed, input.triangles.size() / 100);
  }
}

// A crease through the removed vertex splits its ring into two half-disks: the crease's two ends
// land on the x axis exactly (angle 0 and pi), so points on the crease stay on the new crease edge.
TEST(RemeshMaps, CreaseRingFlattensOntoTheAxis) {
  // A planar ring of six around the origin, its crease ends 1 and 4 120 degrees apart (one side
  // 120 degrees, the other 240).
  std::vector<Vec3d> p(7);
  const double degrees[6] = {0, 40, 80, 120, 200, 280};
  for (int k = 0; k < 6; ++k) {
    const double a = degrees[k] * std::numbers::pi / 180;
    p[k + 1] = {std::cos(a), std::sin(a), 0};
  }
  std::vector<std::array<uint32_t, 2>> link;
  for (uint32_t k = 0; k < 6; ++k) link.push_back({k + 1, (k + 1) % 6 + 1});
  auto position = [&](uint32_t v) { return p[v]; };
  std::vector<remesh_detail::FlatVertex> flat;
  ASSERT_TRUE(remesh_detail::flatten_ring(0, link, position, &flat, 1, 4));
  ASSERT_EQ(flat.size(), 7u);
  auto find = [&](uint32_t id) {
    for (const auto& f : flat)
      if (f.id == id) return f;
    return remesh_detail::FlatVertex{kNoIndex, 0, 0};
  };
  EXPECT_EQ(find(1).y, 0.0);
  EXPECT_GT(find(1).x, 0.0);
  EXPECT_EQ(find(4).y, 0.0);
  EXPECT_LT(find(4).x, 0.0);
  for (uint32_t v : {2u, 3u}) EXPECT_GT(find(v).y, 0.0) << v;  // one side above the axis
  for (uint32_t v : {5u, 6u}) EXPECT_LT(find(v).y, 0.0) << v;  // the other below
  // Without the crease the ring keeps its angles (its total is 360 degrees): 4 is off the axis.
  ASSERT_TRUE(remesh_detail::flatten_ring(0, link, position, &flat));
  EXPECT_GT(std::abs(find(4).y), 0.1);
}

// The SR vertices on the base edges that crease_base_edges finds bent (their ends included).
std::vector<uint32_t> vertices_on_crease_edges(const RemeshResult& r, double angle) {
  const SrHierarchy& h = r.hierarchy;
  std::vector<std::array<uint32_t, 2>> edges;
  auto crease = crease_base_edges(h, r.positions, angle, &edges);
  EXPECT_TRUE(crease.ok());
  if (!crease.ok()) return {};
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> middle;
  for (uint32_t v = h.base_vertex_count(); v < h.total_vertex_count(); ++v) {
    const auto& [a, b] = h.parent(v);
    middle[{std::min(a, b), std::max(a, b)}] = v;
  }
  std::vector<uint32_t> out;
  for (size_t e = 0; e < edges.size(); ++e) {
    if (!(*crease)[e]) continue;
    std::vector<std::array<uint32_t, 2>> stack{edges[e]};
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      out.push_back(a);
      out.push_back(b);
      auto it = middle.find({std::min(a, b), std::max(a, b)});
      if (it == middle.end()) continue;
      stack.push_back({a, it->second});
      stack.push_back({it->second, b});
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Creases: a linearly subdivided cube, remeshed with its 90-degree edges as creases, keeps them
// as chains of base edges, puts every vertex on them onto the cube's edges, and its SR mesh is
// the cube (no face cuts a corner or an edge); without creases the SR faces cut across them.
TEST(RemeshCreases, CubeIsExactWithCreases) {
  const testing::SrMesh fine = testing::subdivide(shapes::cube(), 3, Predictor::kLazy);
  const TriMesh input = finest_mesh(fine.hierarchy, fine.positions);
  RemeshOptions o;
  o.base_vertices = 26;
  o.levels = 3;
  o.crease_angle_degrees = 30;
  // The vertices on the creases go to the crease, not along the normal of the (global)
  // prediction: fewer normal coefficients.
  const RemeshResult creased =
      remesh_and_check(input, {.min_psnr = 150, .min_normal_share = 0.8}, o);
  EXPECT_LT(creased.report.distance.hausdorff, 1e-9);
  const std::vector<uint32_t> on_creases = vertices_on_crease_edges(creased, 30);
  // 12 cube edges of 8 input edges each: at least 12 base edges, and 8 finest edges per input
  // edge at 3 levels over a base of 26 vertices.
  EXPECT_GE(on_creases.size(), 12u * 8);
  auto on_cube_edge = [](const Vec3d& q) {
    auto at_side = [](double c) { return std::abs(c) < 1e-12 || std::abs(c - 1) < 1e-12; };
    return at_side(q.x) + at_side(q.y) + at_side(q.z) >= 2;
  };
  for (uint32_t v : on_creases) EXPECT_TRUE(on_cube_edge(creased.positions[v])) << v;
  o.crease_angle_degrees = 0;
  auto plain = remesh(input, o);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_GT(plain->report.distance.hausdorff, 1e-3);
}

// A closed cylinder: a 24-gon tube capped by two fans, whose rims are curved creases (90
// degrees; the tube's facets bend by 15). The angles around a rim vertex add up to 180 degrees on
// the tube and 165 on the cap, so only the two half-disk flattening keeps the rim points on the
// rim through the collapses: every SR vertex on a crease base edge lies on a rim polygon, and
// none of them moves in the repairs.
TEST(RemeshCreases, CylinderRimsStayOnTheRims) {
  constexpr int kSides = 24;
  constexpr double kHeight = 2;
  TriMesh input = shapes::open_cylinder(kSides, 12, 1.0, kHeight);
  const uint32_t rim_top = 12 * kSides;
  const uint32_t bottom = static_cast<uint32_t>(input.positions.size());
  input.positions.push_back({0, 0, 0});
  input.positions.push_back({0, 0, kHeight});
  for (uint32_t i = 0; i < kSides; ++i) {
    const uint32_t next = (i + 1) % kSides;
    input.triangles.push_back({bottom, next, i});
    input.triangles.push_back({bottom + 1, rim_top + i, rim_top + next});
  }
  RemeshOptions o;
  o.base_vertices = 60;
  o.levels = 3;
  o.crease_angle_degrees = 30;
  const RemeshResult r = remesh_and_check(input, {.min_psnr = 60, .min_normal_share = 0.7}, o);
  const std::vector<uint32_t> on_rims = vertices_on_crease_edges(r, 30);
  // Both rims are found, whole: every base vertex on a rim lies on a crease base edge.
  size_t base_on_rims = 0;
  for (uint32_t v = 0; v < r.hierarchy.base_vertex_count(); ++v) {
    const Vec3d& q = r.positions[v];
    if (std::abs(std::hypot(q.x, q.y) - 1) > 1e-9 || (q.z != 0 && q.z != kHeight)) continue;
    ++base_on_rims;
    EXPECT_TRUE(std::binary_search(on_rims.begin(), on_rims.end(), v)) << v;
  }
  EXPECT_GE(base_on_rims, 6u);
  EXPECT_GE(on_rims.size(), base_on_rims * 8) << "8 finest edges per base edge at 3 levels";
  // The distance of q to the rim polygon in its plane.
  auto rim_distance = [&](const Vec3d& q) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kSides; ++i) {
      const double u0 = 2 * std::numbers::pi * i / kSides,
                   u1 = 2 * std::numbers::pi * (i + 1) / kSides;
      const Vec3d a{std::cos(u0), std::sin(u0), q.z}, b{std::cos(u1), std::sin(u1), q.z};
      const double t = std::clamp(dot(q - a, b - a) / squared_norm(b - a), 0.0, 1.0);
      best = std::min(best, norm(q - (a + t * (b - a))));
    }
    return best;
  };
  for (uint32_t v : on_rims) {
    const Vec3d& q = r.positions[v];
    EXPECT_TRUE(std::abs(q.z) < 1e-9 || std::abs(q.z - kHeight) < 1e-9) << v << " z " << q.z;
    EXPECT_LT(rim_distance(q), 1e-9) << v;
  }
  // Without creases the SR faces cut the rims: a larger error.
  o.crease_angle_degrees = 0;
  auto plain = remesh(input, o);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_GT(r.report.distance.psnr_db, plain->report.distance.psnr_db + 3)
      << r.report.distance.psnr_db << " " << plain->report.distance.psnr_db;
}

// The automatic crease angle: the statistics on shapes whose creases are known, and the choice on
// CAD parts and organic samples (all CGAL ones: docs/remesh.md, "Creases").
TEST(Creases, StatisticsAndTheAutomaticAngle) {
  const testing::SrMesh fine = testing::subdivide(shapes::cube(), 3, Predictor::kLazy);
  const TriMesh cube = finest_mesh(fine.hierarchy, fine.positions);
  const CreaseStatistics s = crease_statistics(cube, 45);
  EXPECT_EQ(s.edges, 12u * 8);  // 12 cube edges of 8 edges each
  EXPECT_EQ(s.corners, 8u);
  EXPECT_EQ(s.ends, 0u);
  EXPECT_EQ(s.mesh_edges, cube.triangles.size() * 3 / 2);
  const auto edges = crease_edges(cube, 45);
  ASSERT_EQ(edges.size(), s.edges);
  for (const auto& [a, b] : edges) {
    EXPECT_LT(a, b);
    const Vec3d d = cube.positions[a] - cube.positions[b];  // along one axis: a cube edge
    EXPECT_EQ((d.x != 0) + (d.y != 0) + (d.z != 0), 1);
  }
  EXPECT_EQ(crease_statistics(cube, 95).edges, 0u);  // it bends by 90 degrees
  EXPECT_EQ(crease_statistics(cube, 0).edges, 0u);
  EXPECT_EQ(crease_statistics(cube, std::nan("")).edges, 0u);
  EXPECT_EQ(automatic_crease_angle(cube), kAutoCreaseAngle);
  EXPECT_EQ(automatic_crease_angle(shapes::sphere(4)), 0.0);
  EXPECT_EQ(automatic_crease_angle(shapes::torus(32, 16)), 0.0);
  // A face of no area makes no crease: a T-junction closed by one, on a flat edge (a, b) of a
  // side, splitting the face (a, b, c) at the edge's midpoint m.
  TriMesh sliver = cube;
  auto normal = [&](const Tri& t) {
    const std::vector<Vec3d>& p = sliver.positions;
    return normalized(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
  };
  bool split = false;
  for (size_t f = 0; f < cube.triangles.size() && !split; ++f)
    for (int k = 0; k < 3 && !split; ++k) {
      const Tri t = cube.triangles[f];
      const uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      for (const Tri& g : cube.triangles) {
        const bool opposite =
            (g[0] == b && g[1] == a) || (g[1] == b && g[2] == a) || (g[2] == b && g[0] == a);
        if (!opposite || dot(normal(g), normal(t)) < 0.99) continue;
        const uint32_t m = static_cast<uint32_t>(sliver.positions.size());
        sliver.positions.push_back(0.5 * (sliver.positions[a] + sliver.positions[b]));
        sliver.triangles[f] = {a, m, c};
        sliver.triangles.push_back({m, b, c});
        sliver.triangles.push_back({a, b, m});  // no area
        split = true;
        break;
      }
    }
  ASSERT_TRUE(split);
  EXPECT_EQ(crease_statistics(sliver, 45).edges, s.edges);
  // Sharp edges that end: a sphere with noise, like a scan (its sharp edges lie scattered). Six
  // spikes pulled out of a sphere instead make closed stars (tip, spokes, the ring where each
  // cone meets the sphere): no ends, so creases, which is what such cones want.
  TriMesh noisy = shapes::sphere(4);
  testing::add_noise(noisy.positions, 0.015, 3);
  const CreaseStatistics scattered = crease_statistics(noisy, 45);
  EXPECT_GE(scattered.edges, kMinAutoCreaseEdges);
  EXPECT_GT(scattered.end_share(), kMaxAutoCreaseEnds);
  EXPECT_EQ(automatic_crease_angle(noisy), 0.0);
  for (const char* name : {"fandisk.off", "elephant.off", "lion-head.off"}) {
    auto m = read_mesh(testing::sample_mesh(name));
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(automatic_crease_angle(*m), std::string(name) == "fandisk.off" ? 45.0 : 0.0) << name;
  }
  // The remesher's default is the automatic choice, and its report says which.
  RemeshOptions o;
  o.base_vertices = 26;
  o.levels = 2;
  o.evaluate = false;
  auto r = remesh(cube, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->report.crease_angle_degrees, kAutoCreaseAngle);
  auto smooth = remesh(shapes::sphere(3), o);
  ASSERT_TRUE(smooth.ok()) << smooth.error().message;
  EXPECT_EQ(smooth->report.crease_angle_degrees, 0.0);
}

// Sides: the base faces connected without crossing a crease edge; the regions' masks then hold
// only faces of the same side, so a new vertex never pierces the input across a crease.
TEST(RemeshCreases, SidesSplitAtCreasesAndBoundTheRegions) {
  const TriMesh cube = shapes::cube();
  std::vector<std::array<uint32_t, 2>> creases;
  for (uint32_t a = 0; a < 8; ++a)
    for (uint32_t b = a + 1; b < 8; ++b) {
      const Vec3d d = cube.positions[a] - cube.positions[b];
      if ((d.x != 0) + (d.y != 0) + (d.z != 0) == 1) creases.push_back({a, b});
    }
  ASSERT_EQ(creases.size(), 12u);
  const std::vector<uint32_t> side = remesh_detail::crease_sides(cube, creases);
  ASSERT_EQ(side.size(), 12u);
  auto normal = [&](uint32_t f) {
    const Tri& t = cube.triangles[f];
    return normalized(cross(cube.positions[t[1]] - cube.positions[t[0]],
                            cube.positions[t[2]] - cube.positions[t[0]]));
  };
  for (uint32_t f = 0; f < 12; ++f)
    for (uint32_t g = 0; g < 12; ++g)
      EXPECT_EQ(side[f] == side[g], dot(normal(f), normal(g)) > 0.5) << f << " " << g;
  EXPECT_EQ(std::set<uint32_t>(side.begin(), side.end()).size(), 6u);
  EXPECT_EQ(remesh_detail::crease_sides(cube, {}), std::vector<uint32_t>(12, 0));
  auto index = SurfaceIndex::build(cube, "cube");
  ASSERT_TRUE(index.ok());
  const remesh_detail::Regions all = remesh_detail::assign_regions(cube, cube, *index);
  const remesh_detail::Regions sided = remesh_detail::assign_regions(cube, cube, *index, side);
  for (uint32_t f = 0; f < 12; ++f)
    for (uint32_t g = 0; g < 12; ++g) {
      const bool in_all = all.mask(f)[g / 64] >> (g % 64) & 1;
      const bool in_sided = sided.mask(f)[g / 64] >> (g % 64) & 1;
      EXPECT_EQ(in_sided, in_all && side[f] == side[g]) << f << " " << g;
    }
  // Every face of the cube shares a vertex with a face of another side.
  size_t dropped = 0;
  for (uint32_t f = 0; f < 12; ++f)
    for (uint32_t g = 0; g < 12; ++g)
      dropped += (all.mask(f)[g / 64] >> (g % 64) & 1) && side[f] != side[g];
  EXPECT_GT(dropped, 0u);
}

// The collapse error bound: a thin spike keeps base vertices, so every input vertex stays within
// the bound of the base (up to the angle-raising flips on nearly flat parts); without the bound
// Lindstrom-Turk's volume cost gives the spike away.
// A sphere whose topmost vertex is pulled out to `scale` times its radius: a thin spike.
TriMesh spiky_sphere(double scale) {
  TriMesh mesh = shapes::sphere(4);
  size_t tip = 0;
  for (size_t v = 0; v < mesh.positions.size(); ++v)
    if (mesh.positions[v].z > mesh.positions[tip].z) tip = v;
  mesh.positions[tip] = scale * mesh.positions[tip];
  return mesh;
}

TEST(RemeshBase, ErrorBoundKeepsAThinSpike) {
  const TriMesh input = spiky_sphere(1.8);
  const double diagonal = bounding_box(input.positions).diagonal();
  auto farthest = [&](double bound) {
    auto bases = remesh_detail::build_base_complexes(input, {24}, true, bound * diagonal);
    EXPECT_TRUE(bases.ok());
    if (!bases.ok()) return 0.0;
    auto index = SurfaceIndex::build(bases->front().mesh);
    EXPECT_TRUE(index.ok());
    if (!index.ok()) return 0.0;
    double worst = 0;
    for (const Vec3d& p : input.positions) worst = std::max(worst, index->closest(p).distance);
    return worst / diagonal;
  };
  const double unbounded = farthest(std::numeric_limits<double>::infinity());
  const double bounded = farthest(0.05);
  EXPECT_GT(unbounded, 0.1) << "the spike is lost without the bound";
  EXPECT_LE(bounded, 0.05 * 1.5);
}

// Feature capture: a spike thinner than the finest edges, which a small base without the error
// bound gives away and no piercing along the predicted normals reaches, pulls finest-level
// vertices onto its vertices: the input's distance to the SR mesh drops, no face flips.
TEST(Remesh, CaptureBringsBackAThinSpike) {
  const TriMesh input = spiky_sphere(1.3);
  RemeshOptions options;
  options.base_vertices = 40;
  options.levels = 3;
  options.threads = 2;
  auto run = [&](bool capture) {
    options.capture_features = capture;
    auto r = remesh(input, options);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? r->report : RemeshReport{};
  };
  const RemeshReport with = run(true), without = run(false);
  EXPECT_EQ(without.level_reports.back().captured, 0u);
  EXPECT_GT(with.level_reports.back().captured, 0u);
  for (size_t j = 0; j + 1 < with.level_reports.size(); ++j)
    EXPECT_EQ(with.level_reports[j].captured, 0u) << "only the finest level captures";
  EXPECT_LE(with.flipped_faces, without.flipped_faces);
  const double diagonal = with.distance.bbox_diagonal;
  EXPECT_GT(without.distance.ref_to_test.max, 0.05 * diagonal) << "the refinement misses it";
  EXPECT_LT(with.distance.ref_to_test.max, 0.5 * without.distance.ref_to_test.max);
  EXPECT_GT(with.distance.psnr_db, without.distance.psnr_db);
}

TEST(Remesh, TorusGenusOne) {
  remesh_and_check(shapes::torus(64, 32), {.min_psnr = 70, .min_normal_share = 0.95});
}

TEST(Remesh, GenusTwo) {
  // A box-like surface with sharp edges: the Butterfly surface rounds them, hence lower figures.
  // Flat-subdivided so that the base complex has room for the two handles.
  const testing::SrMesh fine = testing::subdivide(shapes::genus_two(2), 3, Predictor::kLazy);
  remesh_and_check(finest_mesh(fine.hierarchy, fine.positions),
                   {.min_psnr = 45, .min_normal_share = 0.8, .max_flipped = 10});
}

TEST(Remesh, OpenCylinderKeepsItsTwoBoundaries) {
  remesh_and_check(shapes::open_cylinder(64, 24), {.min_psnr = 70, .min_normal_share = 0.9});
}

TEST(Remesh, PlaneGridIsExact) {
  const RemeshResult r = remesh_and_check(shapes::plane_grid(30, 30), {.min_psnr = 100});
  EXPECT_GE(r.report.normal_share, 0.97);
}

TEST(Remesh, ExplicitLevelsAndBaseSize) {
  RemeshOptions o;
  o.levels = 2;
  o.base_vertices = 100;
  auto r = remesh(shapes::sphere(3), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->report.levels, 2);
  EXPECT_EQ(r->report.base_vertices, 100u);
  EXPECT_EQ(r->hierarchy.levels(), 2);
}

TEST(Remesh, TwoComponents) {
  TriMesh a = shapes::sphere(3), b = shapes::sphere(3);
  const uint32_t offset = static_cast<uint32_t>(a.positions.size());
  for (Vec3d p : b.positions) a.positions.push_back(p + Vec3d{3, 0, 0});
  for (Tri t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  remesh_and_check(a, {.min_psnr = 70, .min_normal_share = 0.9});
}

TEST(Remesh, NonManifoldInputIsAClearError) {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};  // edge (0, 1) has three faces
  auto r = remesh(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNonManifold);
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

TEST(Remesh, BadOptionsAreInvalidArguments) {
  RemeshOptions o;
  o.levels = kMaxLevels + 1;
  auto r = remesh(shapes::sphere(2), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  o.levels = 0;
  for (double angle : {180.0, 270.0, std::nan("")}) {
    o.crease_angle_degrees = angle;
    auto c = remesh(shapes::sphere(2), o);
    ASSERT_FALSE(c.ok()) << angle;
    EXPECT_EQ(c.error().code, ErrorCode::kInvalidArgument) << angle;
  }
}

// CGAL samples with default options; thresholds are what the implementation meets (see
// docs/remesh.md for the full table and where the targets are missed).
TEST(Remesh, ElephantSample) {
  auto m = read_mesh(testing::sample_mesh("elephant.off"));
  ASSERT_TRUE(m.ok()) << m.error().message;
  const RemeshResult r =
      remesh_and_check(*m, {.min_psnr = 78, .min_normal_share = 0.93, .max_flipped = 0});
  EXPECT_GE(r.report.sr_vertices, 4 * r.report.input_vertices) << "default: >= 4x as dense";
  EXPECT_GE(r.report.levels, 3);
}

TEST(Remesh, ArmadilloAndBunnySamplesAtAFewHundredBaseVertices) {
  // The two largest samples of the six (26k and 38k vertices): one trial each now.
  for (const char* name : {"armadillo.off", "bunny00.off"}) {
    SCOPED_TRACE(name);
    auto m = read_mesh(testing::sample_mesh(name));
    ASSERT_TRUE(m.ok()) << m.error().message;
    const RemeshResult r =
        remesh_and_check(*m, {.min_psnr = 78, .min_normal_share = 0.93, .max_flipped = 0});
    EXPECT_LE(r.report.base_vertices, 700u);
  }
}

TEST(Remesh, FandiskSample) {
  auto m = read_mesh(testing::sample_mesh("fandisk.off"));
  ASSERT_TRUE(m.ok()) << m.error().message;
  // Creases: the untangling pass leaves no face pointing against the input. Parameter points
  // where the piercing leaves the vertex's part of the input: fewer normal coefficients. A crease
  // across a face loses half its error per level, so a base of a few hundred vertices passes
  // with one level more than the density asks for (1618 base vertices before).
  const RemeshResult r =
      remesh_and_check(*m, {.min_psnr = 78, .min_normal_share = 0.93, .max_flipped = 0});
  EXPECT_LE(r.report.base_vertices, 700u);
}

TEST(Remesh, LionHeadSampleHasNoFlippedFacesAtAFewHundredBaseVertices) {
  // Thin parts and creases (mane, ears): 19 faces pointed against the input before the
  // untangling pass (docs/remesh.md); its 600-vertex base had 8 before the restore step.
  auto m = read_mesh(testing::sample_mesh("lion-head.off"));
  ASSERT_TRUE(m.ok()) << m.error().message;
  const RemeshResult r =
      remesh_and_check(*m, {.min_psnr = 78, .min_normal_share = 0.93, .max_flipped = 0});
  EXPECT_LE(r.report.base_vertices, 700u);
}

TEST(Remesh, CamelSampleKeepsItsThinParts) {
  // Tail and ears: the bound on the base's collapses keeps them (a 416-vertex base without it
  // was 3.4 % of the diagonal from the tail tip, 54.7 dB; docs/remesh.md). Its 416-vertex base
  // refines without flipped faces since the untangling tries each vertex's own projection
  // (before: 1200); the acceptance check's 78 dB is then the floor.
  auto m = read_mesh(testing::sample_mesh("camel.off"));
  ASSERT_TRUE(m.ok()) << m.error().message;
  const RemeshResult r =
      remesh_and_check(*m, {.min_psnr = 78, .min_normal_share = 0.94, .max_flipped = 0});
  EXPECT_LE(r.report.base_error, 0.01);
  EXPECT_LE(r.report.base_vertices, 700u);
}

TEST(RemeshCli, WritesAnSrMeshAndReportsJson) {
  const std::string dir = testing::temp_dir();
  const std::string in = dir + "/torus.ply", out = dir + "/torus_sr.ply";
  ASSERT_TRUE(write_mesh(in, shapes::torus(32, 16)).ok());
  const testing::CliResult r = testing::run_cli({"remesh", in, "-o", out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"normal_share\""), std::string::npos);
  EXPECT_NE(r.out.find("\"psnr_db\""), std::string::npos);
  const testing::CliResult info = testing::run_cli({"info", out});
  EXPECT_EQ(info.exit_code, 0);
  EXPECT_NE(info.out.find("coarse to fine"), std::string::npos) << info.out;
}

TEST(RemeshCli, ErrorsAndUsage) {
  const std::string dir = testing::temp_dir();
  const std::string bad = dir + "/nonmanifold.off";
  std::ofstream(bad) << "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n"
                        "3 0 1 2\n3 1 0 3\n3 0 1 4\n";
  testing::CliResult r = testing::run_cli({"remesh", bad, "-o", dir + "/x.ply"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("non-manifold"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  r = testing::run_cli({"remesh", bad});  // no -o
  EXPECT_EQ(r.exit_code, 2);
  r = testing::run_cli({"remesh", bad, "-o", dir + "/x.ply", "--levels", "0"});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace srwave
