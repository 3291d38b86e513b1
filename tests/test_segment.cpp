// Segmentation: the steps on hand-made data, then the whole pipeline on SR spheres with a known
// rough cap, then the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "sr_test_util.h"
#include "srwave/mesh_io.h"
#include "srwave/segment.h"

namespace srwave {
namespace {

using testing::SrMesh;

// Unit sphere from an icosahedron subdivided `levels` times (projected, so every level has small
// coefficients), with uniform noise of amplitude `amplitude` on the vertices where z > z_min.
SrMesh noisy_sphere(int levels, double amplitude, double z_min, unsigned seed = 7) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), levels, Predictor::kButterfly);
  for (Vec3d& p : sr.positions) p = normalized(p);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (Vec3d& p : sr.positions)
    if (p.z > z_min) p += Vec3d{u(rng), u(rng), u(rng)};
  return sr;
}

std::vector<Vec3d> analysed(const SrMesh& sr) {
  std::vector<Vec3d> data = sr.positions;
  analyze(sr.hierarchy, build_stencils(sr.hierarchy, Predictor::kButterfly), data);
  return data;
}

Segmentation run(const SrMesh& sr, const SegmentOptions& o = {}) {
  auto s = segment(sr.hierarchy, analysed(sr), o);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s.value()) : Segmentation{};
}

Connectivity level_connectivity(const SrHierarchy& h, int level) {
  auto c = build_connectivity(level_triangles(h, level), h.vertex_count[level]);
  EXPECT_TRUE(c.ok());
  return std::move(c.value());
}

// Every patch id is used, ids follow the first face, and each patch is edge-connected.
void expect_valid_patches(const SrHierarchy& h, const Segmentation& s) {
  const Connectivity c = level_connectivity(h, s.level);
  const uint32_t nf = static_cast<uint32_t>(c.triangles.size());
  ASSERT_EQ(s.face_patch.size(), nf);
  ASSERT_EQ(s.patch_roughness.size(), s.patch_count());
  uint32_t next_new = 0;
  for (uint32_t p : s.face_patch) {
    ASSERT_LE(p, next_new) << "patch ids must appear in order of first face";
    if (p == next_new) ++next_new;
  }
  EXPECT_EQ(next_new, s.patch_count());
  for (uint8_t k : s.patch_cluster) EXPECT_LT(k, s.clusters);
  std::vector<uint8_t> seen(nf, 0);
  std::vector<size_t> size(s.patch_count(), 0);
  for (uint32_t p : s.face_patch) ++size[p];
  for (uint32_t p = 0; p < s.patch_count(); ++p) {
    const uint32_t start = static_cast<uint32_t>(
        std::find(s.face_patch.begin(), s.face_patch.end(), p) - s.face_patch.begin());
    std::vector<uint32_t> stack{start};
    seen[start] = 1;
    size_t reached = 1;
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const uint32_t g = c.twin[3 * f + k];
        if (g == kNoIndex || seen[g / 3] || s.face_patch[g / 3] != p) continue;
        seen[g / 3] = 1, ++reached, stack.push_back(g / 3);
      }
    }
    EXPECT_EQ(reached, size[p]) << "patch " << p << " is not edge-connected";
  }
}

TEST(SegmentSteps, KMeansSeparatesAndSortsClusters) {
  const std::vector<double> v{0.9, 0.0, 0.1, 1.0, 0.05, 0.5, 0.55};
  const KMeansResult two = kmeans_1d(v, 2);
  EXPECT_EQ(two.label, (std::vector<uint8_t>{1, 0, 0, 1, 0, 1, 1}));
  EXPECT_LT(two.centres[0], two.centres[1]);
  const KMeansResult three = kmeans_1d(v, 3);
  EXPECT_EQ(three.label, (std::vector<uint8_t>{2, 0, 0, 2, 0, 1, 1}));
  EXPECT_NEAR(three.centres[1], 0.525, 1e-12);
  // Constant data: one cluster takes everything, the others stay empty, no NaN.
  const KMeansResult flat = kmeans_1d(std::vector<double>(5, 0.3), 3);
  for (uint8_t l : flat.label) EXPECT_EQ(l, 0);
  for (double c : flat.centres) EXPECT_EQ(c, 0.3);
  EXPECT_TRUE(kmeans_1d({}, 2).label.empty());
}

TEST(SegmentSteps, GaussianNormalisationClampsOutliers) {
  std::vector<double> v(100, 1.0);
  for (int i = 0; i < 50; ++i) v[i] = 2.0;
  v[0] = 1000.0;  // far beyond mean + 1.96 sigma
  double lo = 0, hi = 0;
  const std::vector<double> n = gaussian_normalize(v, 1.96, &lo, &hi);
  EXPECT_EQ(lo, 1.0);
  EXPECT_LT(hi, 1000.0);
  EXPECT_EQ(n[0], 1.0);
  EXPECT_EQ(n[99], 0.0);
  for (double x : n) EXPECT_TRUE(x >= 0 && x <= 1);
  EXPECT_NEAR(n[1], (2.0 - lo) / (hi - lo), 1e-12);
  for (double x : gaussian_normalize(std::vector<double>(4, 3.0))) EXPECT_EQ(x, 0.0);
}

// Roughness of one coarse edge from coefficients placed by hand on an octahedron, 3 levels, c = 0:
// the edge's own coefficient (d = 0) and one on its first half (d = 1) count; one on an interior
// edge of a child face counts only with include_face_interiors.
TEST(SegmentSteps, FineAveragingAssociation) {
  auto hr = build_hierarchy(shapes::octahedron().triangles, 6, 3);
  ASSERT_TRUE(hr.ok());
  const SrHierarchy& h = *hr;
  std::vector<Vec3d> data(h.total_vertex_count());
  const uint32_t own = h.edge_vertex[0][0];       // on edge (a, b) = halfedge 0 of face 0
  const uint32_t half = h.edge_vertex[1][0];      // child 0 of face 0, local edge 0: (a, m0)
  const uint32_t interior = h.edge_vertex[1][1];  // child 0, local edge 1: (m0, m2), inside
  data[own] = {3, 0, 0};
  data[half] = {0, 4, 0};
  data[interior] = {0, 0, 5};
  const uint32_t a = h.base_triangles[0][0], b = h.base_triangles[0][1];
  // 2^(J - c) - 1 = 7 coefficients per edge; every octahedron vertex has 4 edges.
  const double edge = (3.0 + 2 * 4.0) / 7.0;
  std::vector<double> r = raw_vertex_roughness(h, data, 0, false);
  ASSERT_EQ(r.size(), 6u);
  EXPECT_NEAR(r[a], edge / 4, 1e-12);
  EXPECT_NEAR(r[b], edge / 4, 1e-12);
  const uint32_t c = h.base_triangles[0][2];
  EXPECT_EQ(r[c], 0.0);
  // With interiors: 3 + 18 interior coefficients per coarse face, each edge has two faces.
  r = raw_vertex_roughness(h, data, 0, true);
  const double count = 7 + 2 * 21;
  const double ab = (3.0 + 8.0 + 10.0) / count, other = 10.0 / count;
  EXPECT_NEAR(r[a], (ab + other) / 4, 1e-12);
  EXPECT_NEAR(r[c], 2 * other / 4, 1e-12);
  // At c = 1 the own coefficient is not read (it is a level-1 position, not a coefficient above).
  r = raw_vertex_roughness(h, data, 1, false);
  EXPECT_EQ(r.size(), h.vertex_count[1]);
}

TEST(Segment, FindsTheRoughCap) {
  const SrMesh sr = noisy_sphere(5, 0.02, 0.5);
  const Segmentation s = run(sr);
  EXPECT_EQ(s.level, 2);  // J - 3
  expect_valid_patches(sr.hierarchy, s);
  const std::vector<Tri> faces = level_triangles(sr.hierarchy, s.level);
  const SrMesh clean = noisy_sphere(5, 0.0, 0.5);
  size_t cap = 0, rough = 0, both = 0;
  for (size_t f = 0; f < faces.size(); ++f) {
    const Vec3d centroid =
        clean.positions[faces[f][0]] + clean.positions[faces[f][1]] + clean.positions[faces[f][2]];
    const bool in_cap = centroid.z / 3 > 0.5, is_rough = s.face_cluster(f) == 1;
    cap += in_cap, rough += is_rough, both += in_cap && is_rough;
  }
  ASSERT_GT(cap, 0u);
  EXPECT_GE(both, 0.8 * cap) << both << " of " << cap << " cap faces found";
  EXPECT_GE(both, 0.8 * rough) << both << " of " << rough << " rough faces in the cap";
  // The cap is one rough patch.
  std::set<uint32_t> rough_patches;
  for (uint32_t p = 0; p < s.patch_count(); ++p)
    if (s.patch_cluster[p] == 1) rough_patches.insert(p);
  EXPECT_EQ(rough_patches.size(), 1u);
  EXPECT_GT(s.patch_roughness[*rough_patches.begin()], 0.5);
}

TEST(Segment, IsDeterministic) {
  const SrMesh sr = noisy_sphere(4, 0.03, 0.2, 11);
  SegmentOptions o;
  o.clusters = 3;
  const Segmentation a = run(sr, o), b = run(sr, o);
  // The analysis itself does not depend on the thread count.
  std::vector<Vec3d> data = sr.positions;
  analyze(sr.hierarchy, build_stencils(sr.hierarchy, Predictor::kButterfly), data, {.threads = 1});
  auto c = segment(sr.hierarchy, data, o);
  ASSERT_TRUE(c.ok());
  for (const Segmentation* x : {&b, static_cast<const Segmentation*>(&c.value())}) {
    EXPECT_EQ(a.face_patch, x->face_patch);
    EXPECT_EQ(a.patch_cluster, x->patch_cluster);
    EXPECT_EQ(a.vertex_cluster, x->vertex_cluster);
    EXPECT_EQ(a.vertex_roughness, x->vertex_roughness);
  }
}

TEST(Segment, GivesKClustersAndConnectedPatches) {
  const SrMesh sr = noisy_sphere(5, 0.03, 0.0, 3);  // noise on the upper half, graded by chance
  for (int level : {1, 2, 3})
    for (int k : {1, 2, 3, 4})
      for (size_t min_faces : {size_t{0}, size_t{16}}) {
        SCOPED_TRACE(::testing::Message()
                     << "level " << level << " k " << k << " min " << min_faces);
        SegmentOptions o;
        o.level = level, o.clusters = k, o.min_patch_faces = min_faces;
        const Segmentation s = run(sr, o);
        EXPECT_EQ(s.level, level);
        EXPECT_EQ(s.clusters, k);
        ASSERT_EQ(s.vertex_cluster.size(), sr.hierarchy.vertex_count[level]);
        ASSERT_EQ(s.cluster_centres.size(), static_cast<size_t>(k));
        std::set<uint8_t> used(s.vertex_cluster.begin(), s.vertex_cluster.end());
        EXPECT_EQ(used.size(), static_cast<size_t>(k));
        EXPECT_TRUE(std::is_sorted(s.cluster_centres.begin(), s.cluster_centres.end()));
        for (double r : s.vertex_roughness) EXPECT_TRUE(r >= 0 && r <= 1);
        expect_valid_patches(sr.hierarchy, s);
      }
}

TEST(Segment, SmallPatchesMerge) {
  const SrMesh sr = noisy_sphere(4, 0.03, -2.0, 5);  // noise everywhere: many small patches
  SegmentOptions o;
  o.level = 2, o.clusters = 3, o.min_patch_faces = 0;
  const Segmentation fine = run(sr, o);
  o.min_patch_faces = 20;
  const Segmentation merged = run(sr, o);
  expect_valid_patches(sr.hierarchy, merged);
  EXPECT_LT(merged.patch_count(), fine.patch_count());
  std::vector<size_t> size(merged.patch_count(), 0);
  for (uint32_t p : merged.face_patch) ++size[p];
  for (size_t n : size) EXPECT_GE(n, 20u);
  // A limit above the face count leaves one patch.
  o.min_patch_faces = 10000;
  EXPECT_EQ(run(sr, o).patch_count(), 1u);
}

TEST(Segment, FineProjectionIsConsistent) {
  const SrMesh sr = noisy_sphere(5, 0.02, 0.5);
  const SrHierarchy& h = sr.hierarchy;
  const Segmentation s = run(sr);
  const int finest = h.levels();
  const std::vector<uint32_t> fine = project_face_labels(h, s.level, s.face_patch, finest);
  ASSERT_EQ(fine.size(), h.face_count[finest]);
  // Level by level gives the same as in one go.
  std::vector<uint32_t> step(s.face_patch);
  for (int j = s.level; j < finest; ++j) step = project_face_labels(h, j, step, j + 1);
  EXPECT_EQ(step, fine);
  // Independent check through the vertices: every corner of a finest face descends (through
  // parent edges) only from corners of the level-c face whose label it carries.
  const uint32_t coarse_vertices = h.vertex_count[s.level];
  std::vector<std::vector<uint32_t>> roots(h.total_vertex_count());
  for (uint32_t v = 0; v < h.total_vertex_count(); ++v) {
    if (v < coarse_vertices) {
      roots[v] = {v};
      continue;
    }
    const auto& [a, b] = h.parent(v);
    std::set<uint32_t> u(roots[a].begin(), roots[a].end());
    u.insert(roots[b].begin(), roots[b].end());
    roots[v].assign(u.begin(), u.end());
  }
  const std::vector<Tri> coarse = level_triangles(h, s.level),
                         finest_faces = level_triangles(h, finest);
  // Labels to project: the coarse face index itself.
  std::vector<uint32_t> ids(coarse.size());
  for (uint32_t f = 0; f < ids.size(); ++f) ids[f] = f;
  const std::vector<uint32_t> ancestor = project_face_labels(h, s.level, ids, finest);
  for (size_t f = 0; f < finest_faces.size(); ++f) {
    const Tri& t = coarse[ancestor[f]];
    for (uint32_t v : finest_faces[f])
      for (uint32_t r : roots[v]) ASSERT_TRUE(r == t[0] || r == t[1] || r == t[2]) << "face " << f;
    ASSERT_EQ(fine[f], s.face_patch[ancestor[f]]);
  }
  EXPECT_TRUE(project_face_labels(h, 3, s.face_patch, 2).empty());
  EXPECT_TRUE(project_face_labels(h, s.level + 1, s.face_patch, finest).empty());
}

TEST(Segment, RejectsBadArguments) {
  const SrMesh sr = noisy_sphere(3, 0.02, 0.5);
  const std::vector<Vec3d> data = analysed(sr);
  SegmentOptions o;
  o.level = 3;  // the finest level has no coefficients above it
  auto r = segment(sr.hierarchy, data, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("out of range"), std::string::npos) << r.error().message;
  o.level = 0, o.clusters = 0;
  EXPECT_EQ(segment(sr.hierarchy, data, o).error().code, ErrorCode::kInvalidArgument);
  o.clusters = 13;  // the icosahedron has 12 vertices
  EXPECT_EQ(segment(sr.hierarchy, data, o).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(segment(sr.hierarchy, std::span(data).first(10)).error().code, ErrorCode::kInvalidMesh);
  std::vector<Vec3d> bad = data;
  bad.back().x = std::nan("");
  EXPECT_EQ(segment(sr.hierarchy, bad).error().code, ErrorCode::kInvalidMesh);
  auto flat = build_hierarchy(shapes::icosahedron().triangles, 12, 0);
  ASSERT_TRUE(flat.ok());
  EXPECT_EQ(segment(*flat, shapes::icosahedron().positions).error().code,
            ErrorCode::kNotSemiRegular);
  // Auto level on a shallow hierarchy clamps to 0.
  EXPECT_EQ(run(sr).level, 0);
}

// Crease patches: a cube subdivided linearly bends by 90 degrees along its 12 edges only, so its
// six sides (two base faces each) are the patches; a smooth sphere has one; bad arguments fail.
TEST(SegmentCreases, CubeSidesAreThePatches) {
  const SrMesh cube = testing::subdivide(shapes::cube(), 3, Predictor::kLazy);
  std::vector<std::array<uint32_t, 2>> edges;
  auto found = crease_base_edges(cube.hierarchy, cube.positions, 30, &edges);
  ASSERT_TRUE(found.ok()) << found.error().message;
  const std::vector<uint8_t>& crease = *found;
  ASSERT_EQ(edges.size(), 18u);  // 12 cube edges and 6 side diagonals
  EXPECT_EQ(std::count(crease.begin(), crease.end(), 1), 12);
  for (size_t e = 0; e < edges.size(); ++e) {
    // A cube edge joins corners that differ in one coordinate, a diagonal in two.
    const Vec3d d = cube.positions[edges[e][0]] - cube.positions[edges[e][1]];
    const int differ = (d.x != 0) + (d.y != 0) + (d.z != 0);
    EXPECT_EQ(crease[e] != 0, differ == 1) << "edge " << e;
  }
  auto s = segment_by_creases(cube.hierarchy, cube.positions, 30);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->level, 0);
  EXPECT_EQ(s->patch_count(), 6u);
  const std::vector<Tri>& faces = cube.hierarchy.base_triangles;
  for (uint32_t f = 0; f < faces.size(); ++f)
    for (uint32_t g = 0; g < faces.size(); ++g) {
      // Two base faces share a patch exactly when they lie in one side (a common coordinate).
      const Vec3d nf = cross(cube.positions[faces[f][1]] - cube.positions[faces[f][0]],
                             cube.positions[faces[f][2]] - cube.positions[faces[f][0]]);
      const Vec3d ng = cross(cube.positions[faces[g][1]] - cube.positions[faces[g][0]],
                             cube.positions[faces[g][2]] - cube.positions[faces[g][0]]);
      EXPECT_EQ(s->face_patch[f] == s->face_patch[g], dot(nf, ng) > 0) << f << " " << g;
    }
  // A steeper threshold than the cube's bend finds no crease.
  auto none = segment_by_creases(cube.hierarchy, cube.positions, 95);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->patch_count(), 1u);
  const SrMesh sphere = noisy_sphere(3, 0.0, 2.0);
  auto smooth = segment_by_creases(sphere.hierarchy, sphere.positions, 30);
  ASSERT_TRUE(smooth.ok());
  EXPECT_EQ(smooth->patch_count(), 1u);

  EXPECT_EQ(segment_by_creases(cube.hierarchy, cube.positions, 0).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(segment_by_creases(cube.hierarchy, cube.positions, 180).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(
      segment_by_creases(cube.hierarchy, std::span(cube.positions).first(10), 30).error().code,
      ErrorCode::kInvalidMesh);
  std::vector<Vec3d> bad = cube.positions;
  bad.back().y = std::nan("");
  EXPECT_EQ(segment_by_creases(cube.hierarchy, bad, 30).error().code, ErrorCode::kInvalidMesh);
  auto flat = build_hierarchy(shapes::cube().triangles, 8, 0);
  ASSERT_TRUE(flat.ok());
  EXPECT_EQ(segment_by_creases(*flat, shapes::cube().positions, 30).error().code,
            ErrorCode::kNotSemiRegular);
  // The automatic angle on SR meshes: the cube's creases are chains without ends; a smooth sphere
  // has no crease base edge; a base with sharp edges that lie apart (a noisy cube's) has ends.
  EXPECT_EQ(automatic_crease_angle(cube.hierarchy, cube.positions), kAutoCreaseAngle);
  EXPECT_EQ(automatic_crease_angle(sphere.hierarchy, sphere.positions), 0.0);
  EXPECT_EQ(automatic_crease_angle(*flat, shapes::cube().positions), 0.0);
  // Too few crease base edges: a tetrahedron's 6. Enough, closed: an octahedron's 12.
  const SrMesh tetra = testing::subdivide(shapes::tetrahedron(), 2, Predictor::kLazy);
  EXPECT_EQ(automatic_crease_angle(tetra.hierarchy, tetra.positions), 0.0);
  const SrMesh octa = testing::subdivide(shapes::octahedron(), 2, Predictor::kLazy);
  EXPECT_EQ(automatic_crease_angle(octa.hierarchy, octa.positions), kAutoCreaseAngle);
  // Sharp base edges that end: spikes pulled out of a sphere's base (each a star of crease base
  // edges whose outer ends end there).
  TriMesh base = shapes::sphere(1);
  std::vector<uint32_t> tips;
  for (uint32_t v = 0; v < base.positions.size() && tips.size() < 6; ++v) {
    bool apart = true;
    for (uint32_t t : tips) apart = apart && norm(base.positions[t] - base.positions[v]) > 1.0;
    if (apart) tips.push_back(v);
  }
  for (uint32_t t : tips) base.positions[t] = 1.6 * base.positions[t];
  const SrMesh spiky = testing::subdivide(base, 2, Predictor::kLazy);
  std::vector<std::array<uint32_t, 2>> spiky_edges;
  auto spiky_creases = crease_base_edges(spiky.hierarchy, spiky.positions, 45, &spiky_edges);
  ASSERT_TRUE(spiky_creases.ok());
  const auto spiky_count = std::count(spiky_creases->begin(), spiky_creases->end(), 1);
  EXPECT_GE(spiky_count, 12);  // measured: 30, five around each of the 6 tips
  EXPECT_EQ(automatic_crease_angle(spiky.hierarchy, spiky.positions), 0.0);
}

// ---- CLI ----

std::string write_sr(const SrMesh& sr, const std::string& path) {
  EXPECT_TRUE(write_mesh(path, finest_mesh(sr.hierarchy, sr.positions)).ok());
  return path;
}

// --creases: the cube's six sides, each its own colour; the roughness options exclude it.
TEST(SegmentCli, CreasePatches) {
  const std::string dir = testing::temp_dir();
  const std::string in =
      write_sr(testing::subdivide(shapes::cube(), 3, Predictor::kLazy), dir + "/cube.ply");
  const std::string out = dir + "/cube-seg.ply";
  const auto r = testing::run_cli({"segment", in, "-o", out, "--creases", "30", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["level"], 0);
  EXPECT_EQ(j["creases"], 30.0);
  ASSERT_EQ(j["patches"].size(), 6u);
  for (const auto& p : j["patches"]) EXPECT_EQ(p["faces"], 2);
  auto mesh = read_mesh(out);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  std::set<std::array<uint8_t, 3>> colours;
  for (const Rgb8& c : mesh->colors) colours.insert({c.r, c.g, c.b});
  EXPECT_EQ(colours.size(), 6u);
  EXPECT_EQ(
      testing::run_cli({"segment", in, "-o", out, "--creases", "30", "--clusters", "3"}).exit_code,
      2);
  const auto automatic =
      testing::run_cli({"segment", in, "-o", out, "--creases", "auto", "--json"});
  ASSERT_EQ(automatic.exit_code, 0) << automatic.err;
  EXPECT_EQ(nlohmann::json::parse(automatic.out)["patches"].size(), 6u);
  for (const char* bad : {"180", "sharp"})
    EXPECT_EQ(testing::run_cli({"segment", in, "-o", out, "--creases", bad}).exit_code, 2) << bad;
}

TEST(SegmentCli, WritesColouredMeshAndJson) {
  const std::string dir = testing::temp_dir();
  const std::string in = write_sr(noisy_sphere(5, 0.02, 0.5), dir + "/cap.ply");
  const std::string out = dir + "/seg.ply";
  const auto r = testing::run_cli({"segment", in, "-o", out, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["level"], 2);
  EXPECT_EQ(j["levels"], 5);
  EXPECT_EQ(j["clusters"], 2);
  ASSERT_TRUE(j["patches"].is_array());
  ASSERT_GE(j["patches"].size(), 2u);
  size_t faces = 0, finest = 0;
  std::set<int> clusters;
  for (const auto& p : j["patches"]) {
    for (const char* key : {"id", "cluster", "faces", "finest_faces", "mean_roughness"})
      EXPECT_TRUE(p.contains(key)) << key;
    faces += p["faces"].get<size_t>();
    finest += p["finest_faces"].get<size_t>();
    EXPECT_EQ(p["finest_faces"].get<size_t>(), 64 * p["faces"].get<size_t>());
    clusters.insert(p["cluster"].get<int>());
  }
  EXPECT_EQ(faces, 320u);
  EXPECT_EQ(finest, 20480u);
  EXPECT_EQ(clusters, (std::set<int>{0, 1}));
  auto mesh = read_mesh(out);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 10242u);
  EXPECT_EQ(mesh->triangles.size(), 20480u);
  ASSERT_EQ(mesh->colors.size(), mesh->positions.size());
  // By cluster: exactly two colours; by roughness: a ramp of many.
  for (const char* mode : {"cluster", "roughness", "patch"}) {
    const auto c = testing::run_cli({"segment", in, "-o", out, "--color", mode});
    ASSERT_EQ(c.exit_code, 0) << c.err;
    EXPECT_NE(c.out.find("patches"), std::string::npos);
    auto m = read_mesh(out);
    ASSERT_TRUE(m.ok());
    ASSERT_EQ(m->colors.size(), m->positions.size());
    std::set<std::tuple<int, int, int>> distinct;
    for (const Rgb8& x : m->colors) distinct.insert({x.r, x.g, x.b});
    const std::string m_name = mode;
    if (m_name == "cluster") {
      EXPECT_EQ(distinct.size(), 2u);
    } else if (m_name == "roughness") {
      EXPECT_GT(distinct.size(), 20u);
    } else {
      EXPECT_EQ(distinct.size(), j["patches"].size());
    }
  }
  const auto k3 = testing::run_cli({"segment", in, "-o", out, "--clusters", "3", "--level", "1",
                                    "--min-patch-faces", "4", "--json"});
  ASSERT_EQ(k3.exit_code, 0) << k3.err;
  const auto j3 = nlohmann::json::parse(k3.out);
  EXPECT_EQ(j3["level"], 1);
  EXPECT_EQ(j3["clusters"], 3);
  EXPECT_EQ(j3["cluster_vertices"].size(), 3u);
}

TEST(SegmentCli, BadInput) {
  const std::string dir = testing::temp_dir();
  const std::string out = dir + "/seg.ply";
  // Not semi-regular: 14 faces cannot come from 1:4 subdivision.
  const std::string flat = dir + "/bipyramid.ply";
  ASSERT_TRUE(write_mesh(flat, shapes::bipyramid(7)).ok());
  auto r = testing::run_cli({"segment", flat, "-o", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(flat), std::string::npos) << r.err;
  // Level out of range.
  const std::string in = write_sr(noisy_sphere(3, 0.02, 0.5), dir + "/cap.ply");
  r = testing::run_cli({"segment", in, "-o", out, "--level", "3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("[0, 2]"), std::string::npos) << r.err;
  EXPECT_EQ(testing::run_cli({"segment", in, "-o", out, "--clusters", "0"}).exit_code, 2);
  EXPECT_EQ(testing::run_cli({"segment", in, "-o", out, "--color", "rainbow"}).exit_code, 2);
  EXPECT_EQ(testing::run_cli({"segment", dir + "/missing.ply", "-o", out}).exit_code, 1);
  EXPECT_EQ(testing::run_cli({"segment", in}).exit_code, 2);
}

}  // namespace
}  // namespace srwave
