#include <fmt/format.h>

#include <algorithm>

#include "hierarchy/fresh_array.h"
#include "srwave/hierarchy.h"

namespace srwave {
namespace {

// Marks, for every vertex, an outgoing halfedge (a boundary one when there is one), as
// build_connectivity does, for a level derived by refinement.
void assign_vertex_halfedges(Connectivity& c) {
  detail::assign_fresh(c.vertex_halfedge, c.vertex_count, kNoIndex);
  const uint32_t nh = c.halfedge_count();
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t v = c.source(h);
    if (c.vertex_halfedge[v] == kNoIndex || c.twin[h] == kNoIndex) c.vertex_halfedge[v] = h;
  }
}

// Refines level j (connectivity c, odd ids on its halfedges) into level j + 1.
// Parent halfedge 3f + k splits into a first half in child k (local k) and a second half in
// child (k + 1) % 3 (local k); corner child i meets the centre child 3 at its local (i + 1) % 3,
// the centre's local (i + 2) % 3. Without `vertex_halfedges` the result has faces and twins
// only (all that numbering the next level's edges needs).
Connectivity refine(const Connectivity& c, std::span<const uint32_t> edge_vertex,
                    uint32_t fine_vertex_count, bool vertex_halfedges = true) {
  Connectivity fine;
  fine.vertex_count = fine_vertex_count;
  const size_t nf = c.triangles.size();
  detail::reserve_fresh(fine.triangles, nf * 4);
  fine.triangles.resize(nf * 4);
  detail::assign_fresh(fine.twin, nf * 12, kNoIndex);
  for (uint32_t f = 0; f < nf; ++f) {
    const Tri& t = c.triangles[f];
    const uint32_t m0 = edge_vertex[3 * f], m1 = edge_vertex[3 * f + 1],
                   m2 = edge_vertex[3 * f + 2];
    Tri* child = &fine.triangles[4 * size_t{f}];
    child[0] = {t[0], m0, m2};
    child[1] = {m0, t[1], m1};
    child[2] = {m2, m1, t[2]};
    child[3] = {m0, m1, m2};
    const uint32_t base = 12 * f;
    for (uint32_t i = 0; i < 3; ++i) {
      const uint32_t corner = base + 3 * i + (i + 1) % 3, centre = base + 9 + (i + 2) % 3;
      fine.twin[corner] = centre;
      fine.twin[centre] = corner;
    }
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t g = c.twin[3 * f + k];
      if (g == kNoIndex) continue;
      const uint32_t gf = g / 3, gk = g % 3;
      // First half of (f, k) is the twin of the second half of (gf, gk), and vice versa.
      fine.twin[base + 3 * k + k] = 12 * gf + 3 * ((gk + 1) % 3) + gk;
      fine.twin[base + 3 * ((k + 1) % 3) + k] = 12 * gf + 3 * gk + gk;
    }
  }
  if (vertex_halfedges) assign_vertex_halfedges(fine);
  return fine;
}

// Numbers the odd vertices of the next level: one per edge, faces in order, edges k = 0..2.
void number_edges(const Connectivity& c, uint32_t first_id, std::vector<uint32_t>& edge_vertex,
                  std::vector<std::array<uint32_t, 2>>& parent_edge) {
  detail::assign_fresh(edge_vertex, c.halfedge_count(), kNoIndex);
  uint32_t next = first_id;
  for (uint32_t h = 0; h < c.halfedge_count(); ++h) {
    if (edge_vertex[h] != kNoIndex) continue;
    edge_vertex[h] = next;
    if (c.twin[h] != kNoIndex) edge_vertex[c.twin[h]] = next;
    parent_edge.push_back({c.source(h), c.target(h)});
    ++next;
  }
}

// Edges of levels 0..levels-1 of the refinement of `c`: each edge splits in two and each face
// adds three (E_{j+1} = 2 E_j + 3 F_j). Stops counting past 2^32.
uint64_t edge_total(const Connectivity& c, int levels) {
  const auto boundary = static_cast<uint64_t>(std::count(c.twin.begin(), c.twin.end(), kNoIndex));
  uint64_t edges = (c.halfedge_count() + boundary) / 2, faces = c.triangles.size(), total = 0;
  for (int j = 0; j < levels && total < (uint64_t{1} << 32); ++j) {
    total += edges;
    edges = 2 * edges + 3 * faces;
    faces *= 4;
  }
  return total;
}

}  // namespace

size_t SrHierarchy::memory_bytes() const {
  size_t bytes = base_triangles.size() * sizeof(Tri) + parent_edge.size() * sizeof(parent_edge[0]) +
                 (vertex_count.size() + face_count.size()) * sizeof(uint32_t);
  for (const auto& e : edge_vertex) bytes += e.size() * sizeof(uint32_t);
  return bytes;
}

Result<SrHierarchy> build_hierarchy(std::span<const Tri> base_triangles, uint32_t base_vertex_count,
                                    int levels, const std::string& name) {
  if (levels < 0 || levels > kMaxLevels)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("{}: level count {} outside [0, {}]", name, levels, kMaxLevels));
  if (base_triangles.empty())
    return make_error(ErrorCode::kInvalidMesh, fmt::format("{}: has no faces", name));
  if ((uint64_t{base_triangles.size()} << (2 * levels)) > kMaxFaces)
    return make_error(ErrorCode::kLimit,
                      fmt::format("{}: {} faces refined {} times exceed the limit of {} faces",
                                  name, base_triangles.size(), levels, kMaxFaces));
  auto base = build_connectivity(base_triangles, base_vertex_count, name);
  if (!base) return base.error();
  SrHierarchy h;
  h.base_triangles.assign(base_triangles.begin(), base_triangles.end());
  h.vertex_count.push_back(base_vertex_count);
  h.face_count.push_back(static_cast<uint32_t>(base_triangles.size()));
  Connectivity level = std::move(base.value());
  // parent_edge gets one entry per edge of levels 0..J-1: reserved at once, not regrown.
  const uint64_t odd_total = edge_total(level, levels);
  if (odd_total < kNoIndex) detail::reserve_fresh(h.parent_edge, odd_total);
  for (int j = 0; j < levels; ++j) {
    // Vertex ids must fit in 32 bits: V_{j+1} = V_j + E_j.
    const uint64_t edges = (uint64_t{level.halfedge_count()} +
                            [&] {
                              uint64_t b = 0;
                              for (uint32_t t : level.twin) b += t == kNoIndex;
                              return b;
                            }()) /
                           2;
    if (h.vertex_count.back() + edges >= kNoIndex)
      return make_error(ErrorCode::kLimit,
                        fmt::format("{}: too many vertices at level {}", name, j + 1));
    h.edge_vertex.emplace_back();
    number_edges(level, h.vertex_count.back(), h.edge_vertex.back(), h.parent_edge);
    const uint32_t fine_count = h.vertex_count.back() + static_cast<uint32_t>(edges);
    h.vertex_count.push_back(fine_count);
    h.face_count.push_back(h.face_count.back() * 4);
    if (j + 1 < levels) level = refine(level, h.edge_vertex.back(), fine_count, false);
  }
  return h;
}

void for_each_level(const SrHierarchy& h, int last_level,
                    const std::function<void(int, const Connectivity&)>& visit) {
  auto base = build_connectivity(h.base_triangles, h.vertex_count[0]);
  if (!base) return;  // cannot happen: build_hierarchy validated the base
  Connectivity level = std::move(base.value());
  for (int j = 0; j <= last_level; ++j) {
    visit(j, level);
    if (j < last_level) level = refine(level, h.edge_vertex[j], h.vertex_count[j + 1]);
  }
}

std::vector<Tri> level_triangles(const SrHierarchy& h, int level) {
  // One array of the final size, refined in place level by level: face f's children 4f..4f+3
  // lie at or after f, so walking f downwards reads every face before it is overwritten.
  std::vector<Tri> faces(h.face_count[level]);
  std::copy(h.base_triangles.begin(), h.base_triangles.end(), faces.begin());
  for (int j = 0; j < level; ++j) {
    const uint32_t* ev = h.edge_vertex[j].data();
    for (size_t f = h.face_count[j]; f-- > 0;) {
      const Tri t = faces[f];
      const uint32_t m0 = ev[3 * f], m1 = ev[3 * f + 1], m2 = ev[3 * f + 2];
      faces[4 * f] = {t[0], m0, m2};
      faces[4 * f + 1] = {m0, t[1], m1};
      faces[4 * f + 2] = {m2, m1, t[2]};
      faces[4 * f + 3] = {m0, m1, m2};
    }
  }
  return faces;
}

TriMesh finest_mesh(const SrHierarchy& h, std::span<const Vec3d> positions) {
  TriMesh m;
  m.positions.assign(positions.begin(), positions.end());
  m.triangles = level_triangles(h, h.levels());
  return m;
}

}  // namespace srwave
