// The Butterfly prediction rules on a region of one level's faces (the whole mesh, or one patch
// seen as an open surface), and the writer that stores rows into a Stencils table. Private to the
// library: the wavelet stage uses the whole mesh, the patch stage its regions.
#pragma once

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "hierarchy/fresh_array.h"
#include "srwave/topology.h"
#include "srwave/wavelet.h"

namespace srwave::detail {

struct Term {
  uint32_t id;
  double weight;
};

// Faces of one level: all of them, or those whose label equals `label`.
struct Region {
  const uint32_t* face_label = nullptr;
  uint32_t label = 0;
  bool contains(uint32_t face) const { return !face_label || face_label[face] == label; }
};

// Halfedge navigation restricted to a region: a halfedge whose twin lies outside the region is a
// boundary halfedge of the region's surface.
class RegionView {
 public:
  RegionView(const Connectivity& c, Region region) : c_(c), region_(region) {}
  const Connectivity& mesh() const { return c_; }
  uint32_t twin(uint32_t h) const {
    const uint32_t t = c_.twin[h];
    return t != kNoIndex && region_.contains(t / 3) ? t : kNoIndex;
  }
  // Next outgoing halfedge around source(h), kNoIndex past the region's boundary.
  uint32_t rotate(uint32_t h) const { return twin(prev_halfedge(h)); }
  // The first outgoing halfedge of the fan of source(h) that contains h (the fan's boundary
  // halfedge), or h itself when the fan closes (interior vertex of the region).
  uint32_t fan_start(uint32_t h) const;
  bool interior(uint32_t h) const { return twin(fan_start(h)) != kNoIndex; }
  // Number of neighbours of source(h) in its fan.
  uint32_t valence(uint32_t h) const;
  uint32_t third_vertex(uint32_t h) const { return c_.target(next_halfedge(h)); }

 private:
  const Connectivity& c_;
  Region region_;
};

// One row of a stencil table before it is stored.
struct Rule {
  StencilKind kind = StencilKind::kRegular;
  uint32_t extras[6] = {};  // when kind == kRegular: c, d and the four far wings
  std::vector<Term> terms;  // otherwise: every (vertex, weight), a and b included
};

// Zorin's weights s_j for an end point of valence k.
std::vector<double> zorin_weights(uint32_t k);

// The rules of docs/wavelet.md for edge `he` (a -> b, with a face of the region on it) applied
// to the region's surface.
void butterfly_rule(const RegionView& view, uint32_t he, Rule& out);

// Per vertex of a level: kRegularDegree when it is interior with six neighbours (the ends of a
// regular Butterfly edge), computed for all vertices in one pass over the faces instead of two
// fan walks per edge.
inline constexpr uint8_t kRegularDegree = 6;
std::vector<uint8_t> vertex_degrees(const Connectivity& c);
// A regular edge of the whole mesh: butterfly_rule on the global view gives kRegular with
// butterfly_points, which `regular_rule` writes directly.
inline bool regular_edge(const Connectivity& c, const std::vector<uint8_t>& degree, uint32_t he) {
  return c.twin[he] != kNoIndex && degree[c.source(he)] == kRegularDegree &&
         degree[c.target(he)] == kRegularDegree;
}
void regular_rule(const Connectivity& c, uint32_t he, Rule& out);
// butterfly_rule on the whole mesh (`view` without a region), the regular case (nearly every
// edge) from the per-vertex degrees instead of fan walks: the same rule.
inline void whole_mesh_rule(const RegionView& view, const std::vector<uint8_t>& degree, uint32_t he,
                            Rule& out) {
  if (regular_edge(view.mesh(), degree, he))
    regular_rule(view.mesh(), he, out);
  else
    butterfly_rule(view, he, out);
}
// regular_rule's extras when regular_edge(c, degree, he) holds; false (nothing written) if not.
inline bool regular_points(const Connectivity& c, const std::vector<uint8_t>& degree, uint32_t he,
                           uint32_t extras[6]) {
  static constexpr uint32_t kNext[3] = {1, 2, 0}, kPrev[3] = {2, 0, 1};
  const Tri* tri = c.triangles.data();
  const uint32_t* twin = c.twin.data();
  const uint32_t f = he / 3, k = he % 3, tw = twin[he];
  if (tw == kNoIndex || degree[tri[f][k]] != kRegularDegree ||
      degree[tri[f][kNext[k]]] != kRegularDegree)
    return false;
  const uint32_t g = tw / 3, l = tw % 3;
  auto far = [&](uint32_t e) {
    const uint32_t t = twin[e];
    return tri[t / 3][kPrev[t % 3]];
  };
  extras[0] = tri[f][kPrev[k]];
  extras[1] = tri[g][kPrev[l]];
  extras[2] = far(3 * f + kNext[k]);
  extras[3] = far(3 * f + kPrev[k]);
  extras[4] = far(3 * g + kNext[l]);
  extras[5] = far(3 * g + kPrev[l]);
  return true;
}

// The 8-point rule's vertices: c, d, far wings across (b, c), (c, a), (a, d), (d, b).
// A far wing across a boundary edge of the mesh is kNoIndex.
void butterfly_points(const Connectivity& c, uint32_t he, uint32_t points[6]);

// Appends rows to a Stencils table, sharing one shape among rows with the same weights.
class StencilWriter {
 public:
  explicit StencilWriter(Stencils& s);
  void begin_row(LevelStencils& out) {
    out.row_start.push_back(static_cast<uint32_t>(out.extra_ids.size()));
  }
  void write(LevelStencils& out, uint32_t a, uint32_t b, const Rule& rule);
  // write() of a kRegular rule with these extras.
  static void write_regular(LevelStencils& out, const uint32_t extras[6]) {
    out.extra_ids.insert(out.extra_ids.end(), extras, extras + 6);
    out.row_shape.push_back(0);
  }
  // Room for `rows` rows of the regular shape (6 ids), so a level fills without regrowing.
  static void reserve(LevelStencils& out, uint32_t rows) {
    reserve_fresh(out.row_start, size_t{rows} + 1);
    reserve_fresh(out.row_shape, rows);
    reserve_fresh(out.extra_ids, size_t{rows} * 6 + 64);
  }
  // The id in this writer's table of shape `id` of another table (made by another writer).
  uint16_t intern(const Stencils& from, uint16_t id);
  static void end_level(LevelStencils& out) {
    out.row_start.push_back(static_cast<uint32_t>(out.extra_ids.size()));
    // Shrinking copies the whole array: only worth it when much of it is unused.
    if (out.extra_ids.capacity() - out.extra_ids.size() > out.extra_ids.size() / 8)
      out.extra_ids.shrink_to_fit();
  }

 private:
  uint16_t shape_of(StencilKind kind, double wa, double wb, std::span<const double> weights);
  Stencils& s_;
  // Shapes by a hash of their key (kind, w_a, w_b, extra weights); a bucket holds the ids of
  // the shapes this writer made whose keys share the hash (indices into made_). A lookup per
  // row that is not the regular one: a search tree of weight vectors cost more than the row.
  std::unordered_map<uint64_t, std::vector<uint32_t>> index_;
  std::vector<std::pair<std::vector<double>, uint16_t>> made_;  // key, shape id
  std::vector<double> key_;
  std::vector<Term> extras_;
  std::vector<double> weights_;  // extras_' weights
};

// The rows of one level, in halfedge order: odd vertex v's row at the first halfedge numbered v
// (the numbering's halfedge: no twin, or the lower of the two). Built in chunks of halfedges on
// the current task arena's threads, then merged in order, so the table is the one a single pass
// writes, shape ids included: a chunk's new shapes join `writer`'s table after the earlier
// chunks', in the order the chunk met them. `make_row()` gives each chunk its row writer (its
// scratch its own): a callable (StencilWriter&, LevelStencils&, uint32_t he) that writes the
// row of he's edge, begun. `out` gets the rows; end_level is the caller's.
inline constexpr uint32_t kMinChunkRows = 1u << 15;
template <class MakeRow>
void write_level_rows(const Connectivity& c, std::span<const uint32_t> edge_vertex,
                      StencilWriter& writer, LevelStencils& out, MakeRow&& make_row) {
  const uint32_t halfedges = c.halfedge_count();
  // Rows from halfedge `begin` to `end`, the first for vertex `expected`; returns the vertex
  // after the last.
  auto run = [&](StencilWriter& w, LevelStencils& rows, uint32_t begin, uint32_t end,
                 uint32_t expected) {
    auto row = make_row();
    for (uint32_t he = begin; he < end; ++he) {
      if (edge_vertex[he] != expected) continue;  // the edge was numbered from its twin
      ++expected;
      w.begin_row(rows);
      row(w, rows, he);
    }
    return expected;
  };
  const uint32_t chunks = std::min<uint32_t>(
      static_cast<uint32_t>(std::max(1, tbb::this_task_arena::max_concurrency())),
      out.odd_count / kMinChunkRows);
  if (chunks <= 1) {
    run(writer, out, 0, halfedges, out.first_odd);
    return;
  }
  struct Chunk {
    uint32_t begin = 0, end = 0;
    uint32_t first = kNoIndex;  // its first row's vertex (kNoIndex: no row)
    uint32_t next = 0;          // the vertex after its last row
    Stencils shapes;            // chunks after the first: their own shape table
    LevelStencils rows;
  };
  std::vector<Chunk> parts(chunks);
  for (uint32_t k = 0; k < chunks; ++k) {
    Chunk& p = parts[k];
    p.begin = static_cast<uint32_t>(uint64_t{halfedges} * k / chunks);
    p.end = static_cast<uint32_t>(uint64_t{halfedges} * (k + 1) / chunks);
    for (uint32_t he = p.begin; he < p.end && p.first == kNoIndex; ++he)
      if (c.twin[he] > he) p.first = edge_vertex[he];  // kNoIndex (no twin) is above too
  }
  parts[0].first = out.first_odd;
  const size_t starts_before = out.row_start.size(), rows_before = out.row_shape.size(),
               ids_before = out.extra_ids.size();
  tbb::parallel_for(uint32_t{0}, chunks, [&](uint32_t k) {
    Chunk& p = parts[k];
    if (p.first == kNoIndex) return;
    if (k == 0) {
      p.next = run(writer, out, p.begin, p.end, p.first);
      return;
    }
    StencilWriter own(p.shapes);
    StencilWriter::reserve(p.rows, (p.end - p.begin) / 2);
    p.next = run(own, p.rows, p.begin, p.end, p.first);
  });
  // Each chunk must start where the one before it ended (the numbering rule above), and the
  // last end after every row. Else the single pass, which finds again, in the same order, the
  // shapes the first chunk added.
  uint32_t next = parts[0].next;
  bool in_order = true;
  for (uint32_t k = 1; k < chunks && in_order; ++k) {
    if (parts[k].first == kNoIndex) continue;
    in_order = parts[k].first == next;
    next = parts[k].next;
  }
  if (!in_order || next != out.first_odd + out.odd_count) {
    out.row_start.resize(starts_before);
    out.row_shape.resize(rows_before);
    out.extra_ids.resize(ids_before);
    run(writer, out, 0, halfedges, out.first_odd);
    return;
  }
  for (uint32_t k = 1; k < chunks; ++k) {
    const Chunk& p = parts[k];
    if (p.first == kNoIndex) continue;
    std::vector<uint16_t> id(p.shapes.shapes.size());
    for (size_t s = 0; s < id.size(); ++s)
      id[s] = writer.intern(p.shapes, static_cast<uint16_t>(s));
    const auto offset = static_cast<uint32_t>(out.extra_ids.size());
    for (uint32_t start : p.rows.row_start) out.row_start.push_back(start + offset);
    for (uint16_t shape : p.rows.row_shape) out.row_shape.push_back(id[shape]);
    out.extra_ids.insert(out.extra_ids.end(), p.rows.extra_ids.begin(), p.rows.extra_ids.end());
  }
}

}  // namespace srwave::detail
