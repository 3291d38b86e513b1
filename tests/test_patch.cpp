#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <map>
#include <set>

#include "patch/patch_transform.h"
#include "sr_test_util.h"
#include "srwave/patch.h"

namespace srwave {
namespace {

using testing::SrMesh;

// Patch labels of level `level`: faces split by the x coordinate of their centroid.
std::vector<uint32_t> slab_labels(const SrMesh& sr, int level, std::vector<double> cuts) {
  std::vector<uint32_t> labels;
  for (const Tri& t : level_triangles(sr.hierarchy, level)) {
    const double x = (sr.positions[t[0]].x + sr.positions[t[1]].x + sr.positions[t[2]].x) / 3;
    uint32_t p = 0;
    while (p < cuts.size() && x > cuts[p]) ++p;
    labels.push_back(p);
  }
  return labels;
}

struct Case {
  const char* name;
  TriMesh base;
  int levels, patch_level;
  std::vector<double> cuts;
};

std::vector<Case> cases() {
  return {{"sphere", shapes::icosahedron(), 4, 1, {-0.3, 0.4}},
          {"torus", shapes::torus(8, 6), 3, 1, {0.0}},
          {"open grid", shapes::plane_grid(4, 3), 3, 1, {0.5}},
          {"genus two", shapes::genus_two(2), 3, 0, {2.1}}};
}

TEST(PatchTransform, EveryRuleReconstructsExactly) {
  for (const Case& c : cases()) {
    SrMesh sr = testing::subdivide(c.base, c.levels, Predictor::kLazy);
    testing::add_noise(sr.positions, 0.02, 9);
    const auto labels = slab_labels(sr, c.patch_level, c.cuts);
    for (BorderRule rule : {BorderRule::kNoPB, BorderRule::kPB, BorderRule::kPBSym}) {
      auto t = build_patch_transform(sr.hierarchy, c.patch_level, labels, rule);
      ASSERT_TRUE(t.ok()) << t.error().message;
      std::vector<Vec3d> data = sr.positions;
      analyze(sr.hierarchy, t->stencils, data);
      synthesize(sr.hierarchy, t->stencils, data);
      double e = 0;
      for (size_t v = 0; v < data.size(); ++v) e = std::max(e, norm(data[v] - sr.positions[v]));
      EXPECT_LE(e, 1e-12) << c.name << " " << border_rule_name(rule);
      EXPECT_GT(t->border_vertex_count(), 0u) << c.name;
    }
  }
}

TEST(PatchTransform, NoPBUsesTheGlobalStencils) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 3, Predictor::kLazy);
  const auto labels = slab_labels(sr, 1, {0.0});
  auto t = build_patch_transform(sr.hierarchy, 1, labels, BorderRule::kNoPB);
  const Stencils global = build_stencils(sr.hierarchy, Predictor::kButterfly);
  for (uint32_t v = sr.hierarchy.base_vertex_count(); v < sr.hierarchy.total_vertex_count(); ++v)
    EXPECT_EQ(t->stencils.stencil_of(sr.hierarchy, v), global.stencil_of(sr.hierarchy, v));
}

// Two tables equal member by member: the shapes (ids included), weights and rows.
void expect_same_stencils(const Stencils& a, const Stencils& b, const std::string& what) {
  ASSERT_EQ(a.shapes.size(), b.shapes.size()) << what;
  for (size_t k = 0; k < a.shapes.size(); ++k) {
    EXPECT_EQ(a.shapes[k].wa, b.shapes[k].wa) << what;
    EXPECT_EQ(a.shapes[k].wb, b.shapes[k].wb) << what;
    EXPECT_EQ(a.shapes[k].first_weight, b.shapes[k].first_weight) << what;
    EXPECT_EQ(a.shapes[k].count, b.shapes[k].count) << what;
    EXPECT_EQ(a.shapes[k].kind, b.shapes[k].kind) << what;
  }
  EXPECT_EQ(a.weights, b.weights) << what;
  ASSERT_EQ(a.levels.size(), b.levels.size()) << what;
  for (size_t j = 0; j < a.levels.size(); ++j) {
    EXPECT_EQ(a.levels[j].row_start, b.levels[j].row_start) << what << " level " << j + 1;
    EXPECT_EQ(a.levels[j].row_shape, b.levels[j].row_shape) << what << " level " << j + 1;
    EXPECT_EQ(a.levels[j].extra_ids, b.levels[j].extra_ids) << what << " level " << j + 1;
  }
}

// The finest levels' rows are built in chunks on the arena's threads (more than 32768 rows per
// chunk): the tables must be the single pass's, whatever the thread count. A torus (closed) and
// a grid (open: chunks may start at boundary halfedges), patches on level 1.
TEST(PatchTransform, TablesDoNotDependOnTheThreadCount) {
  const std::pair<const char*, TriMesh> bases[] = {{"torus", shapes::torus(32, 24)},
                                                   {"grid", shapes::plane_grid(40, 30)}};
  for (const auto& [name, base] : bases) {
    SrMesh sr = testing::subdivide(base, 4, Predictor::kLazy);
    ASSERT_GT(sr.hierarchy.odd_count(4), 4u * 32768) << name;
    const auto labels = slab_labels(sr, 1, {-0.2, 0.3});
    auto in_threads = [](int threads, auto&& f) { return tbb::task_arena(threads).execute(f); };
    const Stencils one =
        in_threads(1, [&] { return build_stencils(sr.hierarchy, Predictor::kButterfly); });
    for (int threads : {2, 3, 4}) {
      const Stencils many =
          in_threads(threads, [&] { return build_stencils(sr.hierarchy, Predictor::kButterfly); });
      expect_same_stencils(one, many, fmt::format("{} global, {} threads", name, threads));
    }
    for (BorderRule rule : {BorderRule::kNoPB, BorderRule::kPB, BorderRule::kPBSym}) {
      auto build = [&] { return build_patch_transform(sr.hierarchy, 1, labels, rule); };
      const auto single = in_threads(1, build);
      ASSERT_TRUE(single.ok());
      EXPECT_GT(single->border_vertex_count(), 0u);
      for (int threads : {2, 3}) {
        const auto chunked = in_threads(threads, build);
        ASSERT_TRUE(chunked.ok());
        const std::string what =
            fmt::format("{} {}, {} threads", name, border_rule_name(rule), threads);
        expect_same_stencils(single->stencils, chunked->stencils, what);
        EXPECT_EQ(single->vertex_stream, chunked->vertex_stream) << what;
      }
    }
  }
}

// One patch has no borders: its rows are the whole mesh's. build_patch_transform's shortcut
// for one patch and single_patch_transform (the global table taken over) both equal the general
// path, which all faces in patch 1 (patch 0 empty) take, but for the patch id in the streams.
TEST(PatchTransform, OnePatchHasTheGlobalRows) {
  const std::pair<const char*, TriMesh> bases[] = {{"torus", shapes::torus(8, 6)},
                                                   {"grid", shapes::plane_grid(5, 4)},
                                                   {"genus two", shapes::genus_two(2)}};
  for (const auto& [name, base] : bases) {
    SrMesh sr = testing::subdivide(base, 3, Predictor::kLazy);
    for (int level : {0, 1})
      for (BorderRule rule : {BorderRule::kNoPB, BorderRule::kPB, BorderRule::kPBSym}) {
        const std::string what = fmt::format("{} level {} {}", name, level, border_rule_name(rule));
        const std::vector<uint32_t> zeros(sr.hierarchy.face_count[level], 0);
        const std::vector<uint32_t> ones(sr.hierarchy.face_count[level], 1);
        auto general = build_patch_transform(sr.hierarchy, level, ones, rule);
        auto shortcut = build_patch_transform(sr.hierarchy, level, zeros, rule);
        auto taken = single_patch_transform(sr.hierarchy, level, rule,
                                            build_stencils(sr.hierarchy, Predictor::kButterfly));
        ASSERT_TRUE(general.ok() && shortcut.ok() && taken.ok()) << what;
        std::vector<uint32_t> streams = general->vertex_stream;
        for (uint32_t& s : streams)
          if (s == 1) s = 0;
        EXPECT_EQ(std::count(general->vertex_stream.begin(), general->vertex_stream.end(), 1u),
                  sr.hierarchy.total_vertex_count() - sr.hierarchy.vertex_count[level])
            << what;
        for (const PatchTransform* t : {&*shortcut, &*taken}) {
          expect_same_stencils(general->stencils, t->stencils, what);
          EXPECT_EQ(t->vertex_stream, streams) << what;
          EXPECT_EQ(t->patch_count, 1u) << what;
          EXPECT_EQ(t->face_patch.size(), general->face_patch.size()) << what;
          for (size_t j = 0; j < t->face_patch.size(); ++j)
            EXPECT_EQ(t->face_patch[j].size(), general->face_patch[j].size()) << what;
        }
      }
  }
  SrMesh sr = testing::subdivide(shapes::torus(8, 6), 3, Predictor::kLazy);
  EXPECT_FALSE(single_patch_transform(sr.hierarchy, 1, BorderRule::kPBSym,
                                      build_stencils(sr.hierarchy, Predictor::kLazy))
                   .ok());
}

TEST(PatchTransform, OwnershipIsAPartition) {
  SrMesh sr = testing::subdivide(shapes::torus(8, 6), 3, Predictor::kLazy);
  const int c = 1;
  const auto labels = slab_labels(sr, c, {-0.5, 0.5});
  auto t = build_patch_transform(sr.hierarchy, c, labels, BorderRule::kPBSym);
  ASSERT_TRUE(t.ok());
  const SrHierarchy& h = sr.hierarchy;
  for (uint32_t v = 0; v < h.vertex_count[c]; ++v) EXPECT_EQ(t->vertex_stream[v], kGlobalStream);
  for (int j = c + 1; j <= h.levels(); ++j) {
    // The patches of the faces around each odd vertex's parent edge decide its stream.
    const std::vector<Tri> faces = level_triangles(h, j - 1);
    std::map<std::pair<uint32_t, uint32_t>, std::set<uint32_t>> edge_patches;
    for (size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < 3; ++k)
        edge_patches[std::minmax(faces[f][k], faces[f][(k + 1) % 3])].insert(
            t->face_patch[j - 1][f]);
    for (uint32_t v = h.first_odd(j); v < h.vertex_count[j]; ++v) {
      const auto& patches = edge_patches[std::minmax(h.parent(v)[0], h.parent(v)[1])];
      const uint32_t expected = patches.size() == 1 ? *patches.begin() : kBorderStream;
      EXPECT_EQ(t->vertex_stream[v], expected);
    }
  }
}

// Analyses with all data, then replaces every coefficient outside the streams `patch` decodes
// with and synthesises: returns how many of the patch's vertices differ from the original.
size_t vertices_changed_by_neighbours(const SrMesh& sr, const PatchTransform& t, uint32_t patch) {
  std::vector<Vec3d> coefficients = sr.positions;
  analyze(sr.hierarchy, t.stencils, coefficients);
  std::vector<Vec3d> reference = coefficients;
  synthesize(sr.hierarchy, t.stencils, reference);
  std::vector<Vec3d> damaged = coefficients;
  for (uint32_t v = 0; v < damaged.size(); ++v)
    if (!decodes_with(t, v, patch)) damaged[v] = Vec3d{0.3, -0.2, 0.1} * std::sin(v);
  synthesize(sr.hierarchy, t.stencils, damaged);
  size_t changed = 0;
  for (uint32_t v = 0; v < damaged.size(); ++v)
    if (decodes_with(t, v, patch) && !(damaged[v] == reference[v])) ++changed;
  return changed;
}

TEST(PatchTransform, PBAndPBSymDecodePatchesIndependently) {
  for (const Case& c : cases()) {
    SrMesh sr = testing::subdivide(c.base, c.levels, Predictor::kLazy);
    testing::add_noise(sr.positions, 0.02, 4);
    const auto labels = slab_labels(sr, c.patch_level, c.cuts);
    for (BorderRule rule : {BorderRule::kPB, BorderRule::kPBSym}) {
      auto t = build_patch_transform(sr.hierarchy, c.patch_level, labels, rule);
      ASSERT_TRUE(t.ok());
      for (uint32_t p = 0; p < t->patch_count; ++p)
        EXPECT_EQ(vertices_changed_by_neighbours(sr, *t, p), 0u)
            << c.name << " " << border_rule_name(rule) << " patch " << p;
    }
    // NoPB: the neighbours' data leak into the patch.
    auto nopb = build_patch_transform(sr.hierarchy, c.patch_level, labels, BorderRule::kNoPB);
    size_t leaked = 0;
    for (uint32_t p = 0; p < nopb->patch_count; ++p)
      leaked += vertices_changed_by_neighbours(sr, *nopb, p);
    EXPECT_GT(leaked, 0u) << c.name;
  }
}

TEST(PatchTransform, PlanarGridGivesZeroCoefficientsAlongStraightBorders) {
  // Linear precision of the border rule and of the ghosts: on a uniform planar grid refined by
  // midpoints every border row and every ghost row predicts exactly.
  SrMesh sr = testing::subdivide(shapes::plane_grid(8, 6, 4.0, 3.0), 3, Predictor::kLazy);
  const auto labels = slab_labels(sr, 1, {2.0});
  for (BorderRule rule : {BorderRule::kPB, BorderRule::kPBSym}) {
    auto t = build_patch_transform(sr.hierarchy, 1, labels, rule);
    std::vector<Vec3d> data = sr.positions;
    analyze(sr.hierarchy, t->stencils, data);
    size_t border = 0, ghost = 0;
    for (uint32_t v = sr.hierarchy.vertex_count[1]; v < data.size(); ++v) {
      const StencilKind kind = t->stencils.kind_of(sr.hierarchy, v);
      const Vec3d p = sr.positions[v];
      const bool inside = p.x > 0.01 && p.x < 3.99 && p.y > 0.01 && p.y < 2.99;
      if (kind == StencilKind::kPatchBorder && inside) {
        EXPECT_LE(norm(data[v]), 1e-12) << "border vertex " << v;
        ++border;
      }
      if (kind == StencilKind::kGhostButterfly) {
        EXPECT_LE(norm(data[v]), 1e-12) << "ghost vertex " << v;
        ++ghost;
      }
    }
    EXPECT_GT(border, 10u);
    if (rule == BorderRule::kPBSym) {
      EXPECT_GT(ghost, 10u);
    } else {
      EXPECT_EQ(ghost, 0u);
    }
  }
}

// The ghost cases of PB-SYM on a regular torus: edge (0,0)-(1,0) of level 0 with its two faces
// in patch 0, and each far wing present in the patch only when its face is added to patch 0.
// Far wings: e0 = (2,1) across (b, c), e1 = (0,1) across (c, a), e2 = (-1,-1) across (a, d),
// e3 = (1,-1) across (d, b); a = (0,0), b = (1,0), c = (1,1), d = (0,-1). Diagonal partners:
// e0 <-> e2, e1 <-> e3.
std::map<uint32_t, double> ghost_stencil(std::vector<int> present) {
  const TriMesh base = shapes::torus(12, 12);
  auto h = build_hierarchy(base.triangles, 144, 1);
  auto id = [](int i, int j) {
    return static_cast<uint32_t>(((j + 12) % 12) * 12 + (i + 12) % 12);
  };
  auto quad_tri = [](int i, int j, int k) {  // face index of triangle k of quad (i, j)
    return static_cast<size_t>((((j + 12) % 12) * 12 + (i + 12) % 12) * 2 + k);
  };
  std::vector<uint32_t> labels(base.triangles.size(), 1);
  labels[quad_tri(0, 0, 0)] = 0;   // (a, b, c)
  labels[quad_tri(0, -1, 1)] = 0;  // (d, b, a)
  const size_t wing_face[4] = {quad_tri(1, 0, 1), quad_tri(0, 0, 1), quad_tri(-1, -1, 0),
                               quad_tri(0, -1, 0)};
  for (int i : present) labels[wing_face[i]] = 0;
  auto t = build_patch_transform(*h, 0, labels, BorderRule::kPBSym);
  EXPECT_TRUE(t.ok());
  uint32_t odd = kNoIndex;
  for (uint32_t v = h->first_odd(1); v < h->vertex_count[1]; ++v)
    if (std::minmax(h->parent(v)[0], h->parent(v)[1]) == std::minmax(id(0, 0), id(1, 0))) odd = v;
  EXPECT_EQ(t->stencils.kind_of(*h, odd),
            present.size() == 4 ? StencilKind::kRegular : StencilKind::kGhostButterfly);
  std::map<uint32_t, double> m;
  for (auto [v, w] : t->stencils.stencil_of(*h, odd)) m[v] += w;
  for (auto it = m.begin(); it != m.end();) it = std::abs(it->second) < 1e-15 ? m.erase(it) : ++it;
  return m;
}

TEST(PatchTransform, GhostCasesOfPBSym) {
  auto id = [](int i, int j) {
    return static_cast<uint32_t>(((j + 12) % 12) * 12 + (i + 12) % 12);
  };
  const uint32_t a = id(0, 0), b = id(1, 0), c = id(1, 1), d = id(0, -1);
  const uint32_t e0 = id(2, 1), e1 = id(0, 1), e2 = id(-1, -1), e3 = id(1, -1);
  const double h = 1.0 / 16, q = 1.0 / 8;
  using W = std::map<uint32_t, double>;
  // None missing: the regular rule.
  EXPECT_EQ(ghost_stencil({0, 1, 2, 3}),
            (W{{a, 0.5}, {b, 0.5}, {c, q}, {d, q}, {e0, -h}, {e1, -h}, {e2, -h}, {e3, -h}}));
  // One missing (e0): its diagonal partner e2 reflected through the midpoint, a + b - e2.
  EXPECT_EQ(ghost_stencil({1, 2, 3}),
            (W{{a, 0.5 - h}, {b, 0.5 - h}, {c, q}, {d, q}, {e1, -h}, {e3, -h}}));
  // Two missing on one side (e0, e1): both mirrored from the other side.
  EXPECT_EQ(ghost_stencil({2, 3}), (W{{a, 0.5 - 2 * h}, {b, 0.5 - 2 * h}, {c, q}, {d, q}}));
  // Two missing on a diagonal (e0, e2): no symmetry; each completes the parallelogram of its own
  // triangle: e0' = b + c - a, e2' = a + d - b.
  EXPECT_EQ(ghost_stencil({1, 3}),
            (W{{a, 0.5}, {b, 0.5}, {c, q - h}, {d, q - h}, {e1, -h}, {e3, -h}}));
  // Two missing across (e0, e3): e0 from e2, e3 from e1.
  EXPECT_EQ(ghost_stencil({1, 2}), (W{{a, 0.5 - 2 * h}, {b, 0.5 - 2 * h}, {c, q}, {d, q}}));
  // Three missing (e0, e1, e2): e1 from its partner e3; e0 and e2 by parallelograms.
  EXPECT_EQ(ghost_stencil({3}), (W{{a, 0.5 - h}, {b, 0.5 - h}, {c, q - h}, {d, q - h}}));
  // All four missing: four parallelograms, e0' = b + c - a, e1' = c + a - b, e2' = a + d - b,
  // e3' = d + b - a: the far wings cancel into 1/2 (a + b).
  EXPECT_EQ(ghost_stencil({}), (W{{a, 0.5}, {b, 0.5}}));
}

TEST(PatchTransform, MidpointRowsForPatchesWithoutData) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 3, Predictor::kLazy);
  const auto labels = slab_labels(sr, 1, {0.0});
  auto t = build_patch_transform(sr.hierarchy, 1, labels, BorderRule::kPBSym);
  const Stencils s = with_midpoint_rows(sr.hierarchy, *t, {true, false});
  for (uint32_t v = sr.hierarchy.vertex_count[1]; v < sr.hierarchy.total_vertex_count(); ++v) {
    const auto stencil = s.stencil_of(sr.hierarchy, v);
    if (t->vertex_stream[v] == 0) {
      ASSERT_EQ(stencil.size(), 2u);
      EXPECT_EQ(stencil[0].second, 0.5);
    } else {
      EXPECT_EQ(stencil, t->stencils.stencil_of(sr.hierarchy, v));
    }
  }
}

TEST(PatchTransform, RejectsBadLabels) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), 2, Predictor::kLazy);
  EXPECT_FALSE(
      build_patch_transform(sr.hierarchy, 1, std::vector<uint32_t>(3, 0), BorderRule::kPB).ok());
  EXPECT_FALSE(build_patch_transform(sr.hierarchy, 5, {}, BorderRule::kPB).ok());
  EXPECT_FALSE(parse_border_rule("sym").ok());
  EXPECT_EQ(*parse_border_rule("pbsym"), BorderRule::kPBSym);
}

}  // namespace
}  // namespace srwave
