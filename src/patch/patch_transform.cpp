// Stencil tables of the patch-based transform and the ownership of every vertex.
//
// Based on: C. Roudet, "A study on patch-based progressive coding schemes of semi-regular 3D
// meshes for local wavelet compression and view-dependent transmission", JMPT 1(4), 2010,
// section 5.1 (NoPB, PB and the symmetric-ghost rule PB-SYM).
#include "srwave/patch.h"

#include <fmt/format.h>

#include <array>

#include "hierarchy/fresh_array.h"
#include "patch/patch_transform.h"
#include "wavelet/stencil_rules.h"

namespace srwave {
namespace {

using detail::Region;
using detail::RegionView;
using detail::Rule;
using detail::Term;

constexpr uint32_t kMixed = UINT32_MAX - 1;  // distinct from kNoIndex (no face yet)

// Per vertex of a level: the patch of all its faces, or kMixed when they differ.
std::vector<uint32_t> vertex_patches(const Connectivity& c, std::span<const uint32_t> face_patch) {
  std::vector<uint32_t> out(c.vertex_count, kNoIndex);
  for (uint32_t f = 0; f < c.triangles.size(); ++f)
    for (uint32_t v : c.triangles[f]) {
      if (out[v] == kNoIndex)
        out[v] = face_patch[f];
      else if (out[v] != face_patch[f])
        out[v] = kMixed;
    }
  return out;
}

// Calls visit(h) for every outgoing halfedge of v; stops early when visit returns true.
template <class Visit>
bool any_outgoing(const Connectivity& c, uint32_t v, Visit visit) {
  const uint32_t start = c.vertex_halfedge[v];
  uint32_t h = start;
  do {
    if (visit(h)) return true;
    h = c.rotate(h);
  } while (h != kNoIndex && h != start);
  return false;
}

struct LevelContext {
  const Connectivity& c;
  std::span<const uint32_t> face_patch;
  const std::vector<uint32_t>& vertex_patch;

  bool available(uint32_t v, uint32_t patch) const {
    if (vertex_patch[v] != kMixed) return vertex_patch[v] == patch;
    return any_outgoing(c, v, [&](uint32_t h) { return face_patch[h / 3] == patch; });
  }
  // The patches on both sides of the edge of h, or kNoIndex for a mesh boundary edge.
  std::pair<uint32_t, uint32_t> sides(uint32_t h) const {
    const uint32_t t = c.twin[h];
    return {face_patch[h / 3], t == kNoIndex ? kNoIndex : face_patch[t / 3]};
  }
};

// The other end of the border edge at v between the same two patches, if there is exactly one.
uint32_t next_on_border(const LevelContext& ctx, uint32_t v, uint32_t from, uint32_t p,
                        uint32_t q) {
  uint32_t found = kNoIndex, count = 0;
  any_outgoing(ctx.c, v, [&](uint32_t h) {
    const uint32_t x = ctx.c.target(h);
    auto [s, t] = ctx.sides(h);
    if (x != from && t != kNoIndex && std::minmax(s, t) == std::minmax(p, q)) found = x, ++count;
    return false;
  });
  // A boundary vertex's fan misses the edge of its incoming boundary halfedge: it is on the
  // mesh boundary, never a border between two patches, so nothing is lost.
  return count == 1 ? found : kNoIndex;
}

// 9/16 (a + b) - 1/16 (a' + b') along the border curve between patches p and q; a missing
// neighbour (the curve ends at a or b) is extrapolated as 2a - b.
void border_rule(const LevelContext& ctx, uint32_t he, uint32_t p, uint32_t q, Rule& out) {
  const uint32_t a = ctx.c.source(he), b = ctx.c.target(he);
  out.kind = StencilKind::kPatchBorder;
  out.terms = {{a, 9.0 / 16}, {b, 9.0 / 16}};
  auto neighbour = [&](uint32_t v, uint32_t other) {
    const uint32_t x = next_on_border(ctx, v, other, p, q);
    if (x != kNoIndex) {
      out.terms.push_back({x, -1.0 / 16});
    } else {
      out.terms.push_back({v, -2.0 / 16});
      out.terms.push_back({other, 1.0 / 16});
    }
  };
  neighbour(a, b);
  neighbour(b, a);
}

// PB-SYM inside patch p: the 8-point rule; a far wing outside the patch becomes the point
// reflection of its diagonal partner through the edge midpoint (a + b - partner), or, when the
// partner is missing too, the reflection of the edge's end across its own edge (parallelogram).
void ghost_rule(const LevelContext& ctx, uint32_t he, uint32_t patch, Rule& out) {
  const Connectivity& c = ctx.c;
  const uint32_t a = c.source(he), b = c.target(he);
  uint32_t pts[6];
  detail::butterfly_points(c, he, pts);
  const uint32_t cv = pts[0], dv = pts[1];
  // Far wings 2..5 lie across (b, c), (c, a), (a, d), (d, b); diagonal partners 2<->4, 3<->5.
  const uint32_t own_edge[4][3] = {{b, cv, a}, {cv, a, b}, {a, dv, b}, {dv, b, a}};
  bool present[4];
  for (int i = 0; i < 4; ++i)
    present[i] = pts[2 + i] != kNoIndex && ctx.available(pts[2 + i], patch);
  out.kind = StencilKind::kGhostButterfly;
  out.terms = {{a, 0.5}, {b, 0.5}, {cv, 0.125}, {dv, 0.125}};
  constexpr double w = -1.0 / 16;
  for (int i = 0; i < 4; ++i) {
    const int partner = (i + 2) % 4;
    if (present[i]) {
      out.terms.push_back({pts[2 + i], w});
    } else if (present[partner]) {
      out.terms.push_back({a, w});
      out.terms.push_back({b, w});
      out.terms.push_back({pts[2 + partner], -w});
    } else {
      const auto& e = own_edge[i];  // x + y - z
      out.terms.push_back({e[0], w});
      out.terms.push_back({e[1], w});
      out.terms.push_back({e[2], -w});
    }
  }
}

bool rule_available(const LevelContext& ctx, const Rule& rule, uint32_t patch) {
  if (rule.kind == StencilKind::kRegular) {
    for (uint32_t v : rule.extras)
      if (v == kNoIndex || !ctx.available(v, patch)) return false;
    return true;
  }
  for (const Term& t : rule.terms)
    if (t.weight != 0 && !ctx.available(t.id, patch)) return false;
  return true;
}

}  // namespace

const char* border_rule_name(BorderRule rule) {
  switch (rule) {
    case BorderRule::kNoPB:
      return "nopb";
    case BorderRule::kPB:
      return "pb";
    case BorderRule::kPBSym:
      return "pbsym";
  }
  return "?";
}

Result<BorderRule> parse_border_rule(const std::string& name) {
  if (name == "nopb") return BorderRule::kNoPB;
  if (name == "pb") return BorderRule::kPB;
  if (name == "pbsym" || name == "pb-sym") return BorderRule::kPBSym;
  return make_error(ErrorCode::kInvalidArgument,
                    "unknown border rule '" + name + "' (expected nopb, pb or pbsym)");
}

size_t PatchTransform::border_vertex_count() const {
  return static_cast<size_t>(std::count(vertex_stream.begin(), vertex_stream.end(), kBorderStream));
}

Result<PatchTransform> build_patch_transform(const SrHierarchy& h, int level,
                                             std::span<const uint32_t> face_patch,
                                             BorderRule rule) {
  return build_patch_transform(h, level, face_patch, rule, Stencils{});
}

namespace {

// Validated labels: every face's patch from `level` on, every vertex in the global stream.
Result<PatchTransform> labelled_transform(const SrHierarchy& h, int level,
                                          std::span<const uint32_t> face_patch, BorderRule rule) {
  const int J = h.levels();
  if (level < 0 || level > J)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("patch level {} outside [0, {}]", level, J));
  if (face_patch.size() != h.face_count[level])
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("{} patch labels for {} faces of level {}", face_patch.size(),
                                  h.face_count[level], level));
  PatchTransform t;
  t.rule = rule;
  t.level = level;
  for (uint32_t p : face_patch) t.patch_count = std::max(t.patch_count, p + 1);
  detail::assign_fresh(t.vertex_stream, h.total_vertex_count(), kGlobalStream);
  t.face_patch.resize(J + 1);
  t.face_patch[level].assign(face_patch.begin(), face_patch.end());
  for (int j = level; j < J; ++j) {
    std::vector<uint32_t>& fine = t.face_patch[j + 1];
    detail::reserve_fresh(fine, t.face_patch[j].size() * 4);
    fine.resize(t.face_patch[j].size() * 4);
    for (size_t f = 0; f < t.face_patch[j].size(); ++f)
      std::fill_n(fine.begin() + 4 * f, 4, t.face_patch[j][f]);
  }
  return t;
}

// The stream of each odd vertex of the levels > c: the patch of the faces on its parent edge, or
// the border stream when they differ (the mesh boundary: its one face's). From the numbering of
// the edges' halfedges alone (no connectivity): both halfedges of an edge name its vertex.
void assign_streams(const SrHierarchy& h, PatchTransform& t) {
  uint32_t* const stream = t.vertex_stream.data();
  if (t.patch_count == 1) {
    std::fill(stream + h.vertex_count[t.level], stream + h.total_vertex_count(), 0u);
    return;
  }
  for (int j = t.level; j < h.levels(); ++j) {
    const uint32_t* const edge_vertex = h.edge_vertex[j].data();
    const uint32_t* const patch = t.face_patch[j].data();
    const size_t halfedges = h.edge_vertex[j].size();
    for (size_t he = 0; he < halfedges; ++he) {
      uint32_t& s = stream[edge_vertex[he]];
      const uint32_t p = patch[he / 3];
      s = s == kGlobalStream || s == p ? p : kBorderStream;
    }
  }
}

}  // namespace

Result<PatchTransform> patch_transform_without_stencils(const SrHierarchy& h, int level,
                                                        std::span<const uint32_t> face_patch,
                                                        BorderRule rule) {
  auto t = labelled_transform(h, level, face_patch, rule);
  if (!t) return t.error();
  assign_streams(h, *t);
  return t;
}

Result<PatchTransform> single_patch_transform(const SrHierarchy& h, int level, BorderRule rule,
                                              Stencils&& global) {
  if (global.predictor != Predictor::kButterfly || global.levels.size() != size_t(h.levels()))
    return make_error(ErrorCode::kInvalidArgument,
                      "single_patch_transform: not a Butterfly table of this hierarchy");
  for (int j = 1; j <= h.levels(); ++j)
    if (global.levels[j - 1].row_shape.size() != h.odd_count(j))
      return make_error(ErrorCode::kInvalidArgument,
                        "single_patch_transform: not a Butterfly table of this hierarchy");
  if (level < 0 || level > h.levels())
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("patch level {} outside [0, {}]", level, h.levels()));
  const std::vector<uint32_t> labels(h.face_count[level], 0);
  auto t = patch_transform_without_stencils(h, level, labels, rule);
  if (!t) return t.error();
  if (h.levels() == 0)  // no rows: the table build_patch_stencils makes (its regular shape)
    build_patch_stencils(h, *t, std::move(global));
  else
    t->stencils = std::move(global);
  return t;
}

Result<PatchTransform> build_patch_transform(const SrHierarchy& h, int level,
                                             std::span<const uint32_t> face_patch, BorderRule rule,
                                             Stencils&& scratch) {
  auto t = patch_transform_without_stencils(h, level, face_patch, rule);
  if (!t) return t.error();
  build_patch_stencils(h, *t, std::move(scratch));
  return t;
}

void build_patch_stencils(const SrHierarchy& h, PatchTransform& t, Stencils&& scratch) {
  const int J = h.levels();
  const int level = t.level;
  const BorderRule rule = t.rule;
  // One patch has no borders, and on the mesh boundary every rule takes the patch as an open
  // surface, which is the whole mesh: every row is the whole mesh's.
  const bool one_patch = t.patch_count == 1;

  Stencils& s = t.stencils;
  // Only the scratch table's memory is kept (already faulted in): the rows start empty, so the
  // table is the one built from nothing.
  s = std::move(scratch);
  s.predictor = Predictor::kButterfly;
  s.shapes.clear();
  s.weights.clear();
  s.levels.resize(J);
  for (int j = 1; j <= J; ++j) {
    LevelStencils& l = s.levels[j - 1];
    l.first_odd = h.first_odd(j);
    l.odd_count = h.odd_count(j);
    l.row_start.clear();
    l.row_shape.clear();
    l.extra_ids.clear();
  }
  detail::StencilWriter writer(s);
  for_each_level(h, J - 1, [&](int j, const Connectivity& c) {
    LevelStencils& level_rows = s.levels[j];
    detail::StencilWriter::reserve(level_rows, level_rows.odd_count);
    const RegionView global(c, Region{});
    const std::vector<uint8_t> degree = detail::vertex_degrees(c);
    const bool patched = j >= level && !one_patch;
    std::vector<uint32_t> vertex_patch;
    if (patched) vertex_patch = vertex_patches(c, t.face_patch[j]);
    const LevelContext ctx{c, t.face_patch[j], vertex_patch};
    const uint32_t* const patch_of = t.face_patch[j].data();
    // A chunk's row writer (write_level_rows), with its own rule and stencil points.
    auto make_row = [&] {
      return [&, r = Rule{}, ids = std::array<uint32_t, 6>{}](
                 detail::StencilWriter& writer, LevelStencils& out, uint32_t he) mutable {
        auto global_rule = [&] { detail::whole_mesh_rule(global, degree, he, r); };
        // The usual row in one step: a regular edge whose 8-point rule the border rule keeps
        // (every rule but a border's or a ghost's): what the general path below writes for it.
        auto fast_row = [&] {
          if (!detail::regular_points(c, degree, he, ids.data())) return false;
          if (patched) {
            const uint32_t p = patch_of[he / 3];
            if (patch_of[c.twin[he] / 3] != p) return false;  // a border edge
            if (rule == BorderRule::kPB &&
                (vertex_patch[c.source(he)] != p || vertex_patch[c.target(he)] != p))
              return false;
            if (rule == BorderRule::kPBSym)
              for (uint32_t x : ids)
                if (!ctx.available(x, p)) return false;
          }
          detail::StencilWriter::write_regular(out, ids.data());
          return true;
        };
        if (fast_row()) return;
        if (!patched) {
          global_rule();
          writer.write(out, c.source(he), c.target(he), r);
          return;
        }
        const auto [p, q] = ctx.sides(he);
        const bool border = q != kNoIndex && q != p;
        if (rule == BorderRule::kNoPB) {
          global_rule();
        } else if (border) {
          border_rule(ctx, he, p, q, r);
        } else if (rule == BorderRule::kPB || q == kNoIndex) {
          // PB everywhere, and PB-SYM on the mesh boundary: the patch as an open surface. When
          // every face around both ends is in the patch, the region is the whole mesh there.
          if (vertex_patch[c.source(he)] == p && vertex_patch[c.target(he)] == p)
            global_rule();
          else
            detail::butterfly_rule(RegionView(c, Region{patch_of, p}), he, r);
        } else {
          global_rule();
          if (!rule_available(ctx, r, p)) ghost_rule(ctx, he, p, r);
        }
        writer.write(out, c.source(he), c.target(he), r);
      };
    };
    detail::write_level_rows(c, h.edge_vertex[j], writer, level_rows, make_row);
    writer.end_level(level_rows);
  });
}

Stencils with_midpoint_rows(const SrHierarchy& h, const PatchTransform& t,
                            const std::vector<bool>& lazy_patch) {
  Stencils s = t.stencils;
  // A row with no extras and weights 1/2, 1/2: the midpoint. Registered once as a new shape.
  const uint16_t midpoint = static_cast<uint16_t>(s.shapes.size());
  s.shapes.push_back(
      {0.5, 0.5, static_cast<uint32_t>(s.weights.size()), 0, StencilKind::kMidpoint});
  for (int j = 1; j <= h.levels(); ++j) {
    LevelStencils& l = s.levels[j - 1];
    LevelStencils rebuilt{l.first_odd, l.odd_count, {}, {}, {}};
    for (uint32_t i = 0; i < l.odd_count; ++i) {
      const uint32_t stream = t.vertex_stream[l.first_odd + i];
      rebuilt.row_start.push_back(static_cast<uint32_t>(rebuilt.extra_ids.size()));
      if (stream < lazy_patch.size() && lazy_patch[stream]) {
        rebuilt.row_shape.push_back(midpoint);
        continue;
      }
      rebuilt.row_shape.push_back(l.row_shape[i]);
      rebuilt.extra_ids.insert(rebuilt.extra_ids.end(), l.extra_ids.begin() + l.row_start[i],
                               l.extra_ids.begin() + l.row_start[i + 1]);
    }
    rebuilt.row_start.push_back(static_cast<uint32_t>(rebuilt.extra_ids.size()));
    l = std::move(rebuilt);
  }
  return s;
}

}  // namespace srwave
