// Stencil rules for lazy and Butterfly prediction.
//
// Based on: N. Dyn, D. Levin, J. A. Gregory, "A butterfly subdivision scheme for surface
// interpolation with tension control", ACM TOG 9(2), 1990 (8-point rule, w = 0), and D. Zorin,
// P. Schroeder, W. Sweldens, "Interpolating subdivision for meshes with arbitrary topology",
// SIGGRAPH 1996 (extraordinary vertices; the 4-point rule on boundary edges).
//
// Cases (docs/wavelet.md):
//   regular           both ends interior, valence 6: 1/2 (a + b) + 1/8 (c + d) - 1/16 (4 far wings)
//   one extraordinary Zorin from the extraordinary end v (valence k): 3/4 v + sum_j s_j v_j
//   two extraordinary the average of the two Zorin predictions
//   boundary edge     9/16 (a + b) - 1/16 (a' + b'), a', b' the boundary neighbours beyond a, b
//   touches boundary  interior edge, one end on the boundary: Zorin from the interior end (its
//                     ring is complete whatever its valence)
//   both on boundary  interior edge, both ends on the boundary: 8-point rule, each far wing that
//                     lies beyond the boundary replaced by the reflection x + y - z of the
//                     triangle (x, y, z) across its edge (x, y), which keeps linear precision.
#include "wavelet/stencil_rules.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>

namespace srwave::detail {

uint32_t RegionView::fan_start(uint32_t h) const {
  uint32_t start = h;
  while (true) {
    const uint32_t t = twin(start);
    if (t == kNoIndex) return start;
    const uint32_t previous = next_halfedge(t);
    if (previous == h) return h;  // closed fan
    start = previous;
  }
}

uint32_t RegionView::valence(uint32_t h) const {
  const uint32_t start = fan_start(h);
  uint32_t count = 0, g = start;
  do {
    ++count;
    g = rotate(g);
  } while (g != kNoIndex && g != start);
  return g == kNoIndex ? count + 1 : count;
}

std::vector<double> zorin_weights(uint32_t k) {
  if (k == 3) return {5.0 / 12, -1.0 / 12, -1.0 / 12};
  if (k == 4) return {3.0 / 8, 0.0, -1.0 / 8, 0.0};
  std::vector<double> s(k);
  const double two_pi = 2.0 * std::numbers::pi;
  for (uint32_t j = 0; j < k; ++j)
    s[j] = (0.25 + std::cos(two_pi * j / k) + 0.5 * std::cos(2.0 * two_pi * j / k)) / k;
  return s;
}

namespace {

// 3/4 v + sum_j s_j v_j around v = source(h) (an interior vertex of the region), v_0 = target(h).
// zorin_weights(k), computed once per valence (the same doubles): irregular rows repeat at every
// level around the same extraordinary vertices.
const std::vector<double>& cached_zorin_weights(uint32_t k) {
  constexpr uint32_t kCached = 64;
  static const auto table = [] {
    std::vector<std::vector<double>> t(kCached);
    for (uint32_t v = 1; v < kCached; ++v) t[v] = zorin_weights(v);
    return t;
  }();
  if (k > 0 && k < kCached) return table[k];
  thread_local std::vector<double> other;
  other = zorin_weights(k);
  return other;
}

void append_zorin(const RegionView& view, uint32_t h, double scale, std::vector<Term>& terms) {
  const uint32_t k = view.valence(h);
  const std::vector<double>& s = cached_zorin_weights(k);
  terms.push_back({view.mesh().source(h), 0.75 * scale});
  uint32_t g = h;
  for (uint32_t j = 0; j < k; ++j) {
    terms.push_back({view.mesh().target(g), s[j] * scale});
    g = view.rotate(g);
  }
}

// The far wing across halfedge e of its face, or its reflection across e at the region boundary.
void append_far_wing(const RegionView& view, uint32_t e, std::vector<Term>& terms) {
  constexpr double w = -1.0 / 16;
  const uint32_t t = view.twin(e);
  if (t != kNoIndex) {
    terms.push_back({view.third_vertex(t), w});
  } else {
    terms.push_back({view.mesh().source(e), w});
    terms.push_back({view.mesh().target(e), w});
    terms.push_back({view.third_vertex(e), -w});
  }
}

// Last outgoing halfedge of the fan that starts at `start` (a region boundary halfedge).
uint32_t fan_end(const RegionView& view, uint32_t start) {
  uint32_t h = start;
  while (true) {
    const uint32_t r = view.rotate(h);
    if (r == kNoIndex || r == start) return h;
    h = r;
  }
}

}  // namespace

void butterfly_points(const Connectivity& c, uint32_t he, uint32_t points[6]) {
  const uint32_t tw = c.twin[he];
  auto far = [&](uint32_t e) {
    const uint32_t t = c.twin[e];
    return t == kNoIndex ? kNoIndex : c.target(next_halfedge(t));
  };
  points[0] = c.target(next_halfedge(he));
  points[1] = tw == kNoIndex ? kNoIndex : c.target(next_halfedge(tw));
  points[2] = far(next_halfedge(he));
  points[3] = far(prev_halfedge(he));
  points[4] = tw == kNoIndex ? kNoIndex : far(next_halfedge(tw));
  points[5] = tw == kNoIndex ? kNoIndex : far(prev_halfedge(tw));
}

std::vector<uint8_t> vertex_degrees(const Connectivity& c) {
  // Low 7 bits: faces around the vertex (saturating); bit 7: an outgoing boundary halfedge. In
  // a manifold mesh a vertex has one fan, so this is what valence() and interior() walk to.
  std::vector<uint8_t> degree(c.vertex_count, 0);
  const uint32_t nf = static_cast<uint32_t>(c.triangles.size());
  for (uint32_t f = 0; f < nf; ++f)
    for (uint32_t k = 0; k < 3; ++k) {
      uint8_t& d = degree[c.triangles[f][k]];
      if ((d & 0x7F) != 0x7F) ++d;
      if (c.twin[3 * f + k] == kNoIndex) d |= 0x80;
    }
  return degree;
}

void regular_rule(const Connectivity& c, uint32_t he, Rule& out) {
  // butterfly_points for an edge whose four wings exist, with each face's corner arithmetic
  // done once: halfedge 3 f + k of face f, the vertex opposite it is corner (k + 2) % 3.
  static constexpr uint32_t kNext[3] = {1, 2, 0}, kPrev[3] = {2, 0, 1};
  const Tri* tri = c.triangles.data();
  const uint32_t* twin = c.twin.data();
  const uint32_t f = he / 3, k = he % 3;
  const uint32_t tw = twin[he], g = tw / 3, l = tw % 3;
  auto far = [&](uint32_t e) {
    const uint32_t t = twin[e];
    return tri[t / 3][kPrev[t % 3]];
  };
  out.kind = StencilKind::kRegular;
  out.terms.clear();
  out.extras[0] = tri[f][kPrev[k]];
  out.extras[1] = tri[g][kPrev[l]];
  out.extras[2] = far(3 * f + kNext[k]);
  out.extras[3] = far(3 * f + kPrev[k]);
  out.extras[4] = far(3 * g + kNext[l]);
  out.extras[5] = far(3 * g + kPrev[l]);
}

void butterfly_rule(const RegionView& view, uint32_t he, Rule& out) {
  const Connectivity& c = view.mesh();
  const uint32_t a = c.source(he), b = c.target(he);
  const uint32_t tw = view.twin(he);
  out.terms.clear();
  if (tw == kNoIndex) {
    // Boundary edge of the region: a' ends the boundary edge into a, b' starts at b.
    out.kind = StencilKind::kBoundary;
    const uint32_t a_end = fan_end(view, he);
    const uint32_t b_start = view.fan_start(next_halfedge(he));
    out.terms = {{a, 9.0 / 16},
                 {b, 9.0 / 16},
                 {c.source(prev_halfedge(a_end)), -1.0 / 16},
                 {c.target(b_start), -1.0 / 16}};
    return;
  }
  const bool ia = view.interior(he), ib = view.interior(tw);
  if (ia && ib) {
    const uint32_t ka = view.valence(he), kb = view.valence(tw);
    if (ka == 6 && kb == 6) {
      out.kind = StencilKind::kRegular;
      butterfly_points(c, he, out.extras);
      return;
    }
    if (ka != 6 && kb != 6) {
      out.kind = StencilKind::kTwoExtraordinary;
      append_zorin(view, he, 0.5, out.terms);
      append_zorin(view, tw, 0.5, out.terms);
    } else {
      out.kind = StencilKind::kOneExtraordinary;
      append_zorin(view, ka != 6 ? he : tw, 1.0, out.terms);
    }
  } else if (ia || ib) {
    out.kind = StencilKind::kTouchesBoundary;
    append_zorin(view, ia ? he : tw, 1.0, out.terms);
  } else {
    out.kind = StencilKind::kBothEndsOnBoundary;
    out.terms = {
        {a, 0.5}, {b, 0.5}, {view.third_vertex(he), 0.125}, {view.third_vertex(tw), 0.125}};
    append_far_wing(view, next_halfedge(he), out.terms);
    append_far_wing(view, prev_halfedge(he), out.terms);
    append_far_wing(view, next_halfedge(tw), out.terms);
    append_far_wing(view, prev_halfedge(tw), out.terms);
  }
}

StencilWriter::StencilWriter(Stencils& s) : s_(s) {
  if (s_.shapes.empty()) {
    // Shape 0: the regular 8-point rule, extras (c, d, four far wings); lifting special-cases it.
    s_.shapes.push_back({0.5, 0.5, 0, 6, StencilKind::kRegular});
    s_.weights.insert(s_.weights.begin(), {0.125, 0.125, -0.0625, -0.0625, -0.0625, -0.0625});
  }
}

uint16_t StencilWriter::shape_of(StencilKind kind, double wa, double wb,
                                 std::span<const double> weights) {
  // The key in a reused buffer: most rows find an existing shape, without allocating.
  key_.assign({static_cast<double>(kind), wa, wb});
  key_.insert(key_.end(), weights.begin(), weights.end());
  uint64_t hash = 0x9E3779B97F4A7C15ull;
  for (double w : key_) {
    uint64_t bits;
    std::memcpy(&bits, &w, sizeof bits);
    hash = (hash ^ bits) * 0xBF58476D1CE4E5B9ull;
    hash ^= hash >> 31;
  }
  std::vector<uint32_t>& bucket = index_[hash];
  for (uint32_t k : bucket)
    if (made_[k].first == key_) return made_[k].second;
  const auto id = static_cast<uint16_t>(s_.shapes.size());
  bucket.push_back(static_cast<uint32_t>(made_.size()));
  made_.emplace_back(key_, id);
  if (s_.shapes.size() >= UINT16_MAX) std::abort();  // far beyond any mesh's case count
  StencilShape shape{wa, wb, static_cast<uint32_t>(s_.weights.size()),
                     static_cast<uint32_t>(weights.size()), kind};
  s_.weights.insert(s_.weights.end(), weights.begin(), weights.end());
  s_.shapes.push_back(shape);
  return id;
}

void StencilWriter::write(LevelStencils& out, uint32_t a, uint32_t b, const Rule& rule) {
  if (rule.kind == StencilKind::kRegular) {
    out.extra_ids.insert(out.extra_ids.end(), rule.extras, rule.extras + 6);
    out.row_shape.push_back(0);
    return;
  }
  // Fold a and b into w_a, w_b; merge repeated ids, keeping the order of first appearance.
  double wa = 0, wb = 0;
  extras_.clear();
  for (const Term& t : rule.terms) {
    if (t.id == a) {
      wa += t.weight;
    } else if (t.id == b) {
      wb += t.weight;
    } else {
      auto it =
          std::find_if(extras_.begin(), extras_.end(), [&](const Term& e) { return e.id == t.id; });
      if (it == extras_.end())
        extras_.push_back(t);
      else
        it->weight += t.weight;
    }
  }
  weights_.clear();
  for (const Term& e : extras_) {
    out.extra_ids.push_back(e.id);
    weights_.push_back(e.weight);
  }
  out.row_shape.push_back(shape_of(rule.kind, wa, wb, weights_));
}

uint16_t StencilWriter::intern(const Stencils& from, uint16_t id) {
  const StencilShape& shape = from.shapes[id];
  if (id == 0) return 0;  // both tables' shape 0 is the regular rule
  return shape_of(shape.kind, shape.wa, shape.wb,
                  std::span(from.weights).subspan(shape.first_weight, shape.count));
}

}  // namespace srwave::detail
