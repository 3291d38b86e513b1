// The coefficient tree of an SR hierarchy and local-frame coefficients in tree order.
#include <string>

#include "codec/patch_streams.h"
#include "srwave/codec.h"
#include "srwave/wavelet.h"

namespace srwave {

CoefficientTree coefficient_tree(const SrHierarchy& h) {
  CoefficientTree tree;
  const uint32_t n0 = h.base_vertex_count();
  const uint32_t odd = h.total_vertex_count() - n0;
  tree.parent.assign(odd, kNoParent);
  tree.level.assign(odd, 0);
  for (int j = 1; j <= h.levels(); ++j)
    for (uint32_t v = h.first_odd(j); v < h.vertex_count[j]; ++v)
      tree.level[v - n0] = static_cast<uint8_t>(j);
  // Odd vertices of level j + 1 sit on the edges of the faces of level j; faces 4f + r of
  // level j are the children of face f, 4f + 3 the centre (m0, m1, m2).
  for (int j = 1; j < h.levels(); ++j) {
    const std::vector<Tri> faces = level_triangles(h, j);
    const std::vector<uint32_t>& edge_vertex = h.edge_vertex[j];
    const uint32_t first = h.first_odd(j);
    auto is_odd = [&](uint32_t v) { return v >= first; };  // odd of level j (ids < count[j])
    for (size_t f = 0; f < faces.size(); ++f) {
      const Tri& t = faces[f];
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = t[k], b = t[(k + 1) % 3];
        uint32_t parent;
        if (is_odd(a) && is_odd(b)) {
          // An edge inside a coarse face: it parallels the coarse edge of the centre's third
          // vertex. Taken from the centre face only (its twin in a corner face is the same).
          if (f % 4 != 3) continue;
          parent = t[(k + 2) % 3];
        } else {
          parent = is_odd(a) ? a : b;  // half of a coarser edge: its midpoint
        }
        tree.parent[edge_vertex[3 * f + k] - n0] = parent - n0;
      }
    }
  }
  tree.neighbours.assign(size_t{kTreeNeighbours} * odd, 0);
  codec::fill_all_neighbours(h, tree.neighbours.data());
  return tree;
}

std::vector<Vec3d> local_coefficients(const SrHierarchy& h, std::span<const Vec3d> positions,
                                      std::span<const Vec3d> data) {
  const uint32_t n0 = h.base_vertex_count();
  std::vector<Vec3d> out(h.total_vertex_count() - n0);
  for (int j = 1; j <= h.levels(); ++j) {
    const std::vector<LocalFrame> frames = local_frames(h, j, positions);
    const uint32_t first = h.first_odd(j);
    for (uint32_t i = 0; i < h.odd_count(j); ++i)
      out[first + i - n0] = to_local(frames[i], data[first + i]);
  }
  return out;
}

}  // namespace srwave
