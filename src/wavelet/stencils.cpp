// Stencil tables: the per-level rows of docs/wavelet.md, built with the rules of
// stencil_rules.cpp over the whole mesh of each level.
#include "srwave/wavelet.h"
#include "wavelet/stencil_rules.h"

namespace srwave {

const char* predictor_name(Predictor p) {
  return p == Predictor::kLazy ? "lazy" : "butterfly";
}

Result<Predictor> parse_predictor(const std::string& name) {
  if (name == "lazy" || name == "midpoint") return Predictor::kLazy;
  if (name == "butterfly") return Predictor::kButterfly;
  return make_error(ErrorCode::kInvalidArgument,
                    "unknown predictor '" + name + "' (expected lazy, midpoint or butterfly)");
}

const char* stencil_kind_name(StencilKind kind) {
  switch (kind) {
    case StencilKind::kMidpoint:
      return "midpoint";
    case StencilKind::kRegular:
      return "regular";
    case StencilKind::kOneExtraordinary:
      return "one-extraordinary";
    case StencilKind::kTwoExtraordinary:
      return "two-extraordinary";
    case StencilKind::kBoundary:
      return "boundary";
    case StencilKind::kTouchesBoundary:
      return "touches-boundary";
    case StencilKind::kBothEndsOnBoundary:
      return "both-ends-on-boundary";
    case StencilKind::kPatchBorder:
      return "patch-border";
    case StencilKind::kGhostButterfly:
      return "ghost-butterfly";
  }
  return "?";
}

size_t Stencils::memory_bytes() const {
  size_t bytes = shapes.size() * sizeof(StencilShape) + weights.size() * sizeof(double);
  for (const LevelStencils& l : levels)
    bytes += l.row_start.size() * 4 + l.row_shape.size() * 2 + l.extra_ids.size() * 4;
  return bytes;
}

std::vector<std::pair<uint32_t, double>> Stencils::stencil_of(const SrHierarchy& h,
                                                              uint32_t v) const {
  int level = 1;
  while (v >= h.vertex_count[level]) ++level;
  const auto [a, b] = h.parent(v);
  std::vector<std::pair<uint32_t, double>> out;
  if (predictor == Predictor::kLazy) return {{a, 0.5}, {b, 0.5}};
  const LevelStencils& l = levels[level - 1];
  const uint32_t row = v - l.first_odd;
  const StencilShape& shape = shapes[l.row_shape[row]];
  out.push_back({a, shape.wa});
  out.push_back({b, shape.wb});
  for (uint32_t k = 0; k < shape.count; ++k)
    out.push_back({l.extra_ids[l.row_start[row] + k], weights[shape.first_weight + k]});
  return out;
}

StencilKind Stencils::kind_of(const SrHierarchy& h, uint32_t v) const {
  if (predictor == Predictor::kLazy) return StencilKind::kMidpoint;
  int level = 1;
  while (v >= h.vertex_count[level]) ++level;
  const LevelStencils& l = levels[level - 1];
  return shapes[l.row_shape[v - l.first_odd]].kind;
}

Stencils build_stencils(const SrHierarchy& h, Predictor predictor) {
  Stencils s;
  s.predictor = predictor;
  const int J = h.levels();
  s.levels.resize(J);
  for (int j = 1; j <= J; ++j) {
    s.levels[j - 1].first_odd = h.first_odd(j);
    s.levels[j - 1].odd_count = h.odd_count(j);
  }
  if (predictor == Predictor::kLazy || J == 0) return s;

  detail::StencilWriter writer(s);
  for_each_level(h, J - 1, [&](int j, const Connectivity& c) {
    LevelStencils& out = s.levels[j];
    detail::StencilWriter::reserve(out, out.odd_count);
    const detail::RegionView view(c, detail::Region{});
    const std::vector<uint8_t> degree = detail::vertex_degrees(c);
    detail::write_level_rows(c, h.edge_vertex[j], writer, out, [&] {
      return [&, rule = detail::Rule{}](detail::StencilWriter& w, LevelStencils& rows,
                                        uint32_t he) mutable {
        detail::whole_mesh_rule(view, degree, he, rule);
        w.write(rows, c.source(he), c.target(he), rule);
      };
    });
    writer.end_level(out);
  });
  return s;
}

}  // namespace srwave
