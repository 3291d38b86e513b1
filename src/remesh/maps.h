// A MAPS-like parameterisation of the input over the base complex, built during the half-edge
// collapses: every input vertex that is not a vertex of the current mesh keeps a triangle of the
// current mesh and barycentric coordinates in it. A collapse flattens the removed vertex's 1-ring
// (conformal z^a map), expresses the removed vertex and every point over its star in 2-D, and
// locates them in the new triangles; an edge flip does the same over the unfolded quad.
// Based on: A. Lee, W. Sweldens, P. Schroeder, L. Cowsar, D. Dobkin, "MAPS: Multiresolution
// Adaptive Parameterization of Surfaces", SIGGRAPH 1998, section 3.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

#include "srwave/mesh.h"
#include "srwave/topology.h"

namespace srwave::remesh_detail {

// A vertex id and its image in a flattened 1-ring.
struct FlatVertex {
  uint32_t id;
  double x, y;
};
// The 1-ring of `removed` (its star's outer edges u -> w, counter-clockwise, any order) flattened
// by MAPS' z^a map, `removed` at the origin; false when it is not a disk or fan. A crease through
// `removed` (ring vertices `crease_a` and `crease_b`, interior rings only) splits the ring into
// two sectors, each flattened like a boundary vertex's: the crease becomes the x axis, crease_a at
// angle 0 and crease_b at pi, so points on it stay on the crease edge after the collapse (MAPS,
// section 3.4, feature lines).
bool flatten_ring(uint32_t removed, const std::vector<std::array<uint32_t, 2>>& link,
                  const std::function<Vec3d(uint32_t)>& position, std::vector<FlatVertex>* flat,
                  uint32_t crease_a = kNoIndex, uint32_t crease_b = kNoIndex);

class CollapseMap {
 public:
  // Triangles as input vertex ids; the current mesh's vertices keep their input positions.
  explicit CollapseMap(const std::vector<Vec3d>& positions);

  // Before the half-edge collapse of `removed` into `kept`: `star` holds the triangles around
  // `removed`, in the mesh's orientation (any rotation). `crease_end`: for a collapse along a
  // crease (kept -> removed -> crease_end), the crease's other neighbour of `removed`.
  void collapse(uint32_t removed, uint32_t kept, const std::vector<std::array<uint32_t, 3>>& star,
                uint32_t crease_end = kNoIndex);
  // Before flipping the edge of triangles (a, b, c) and (b, a, d) into (a, d, c) and (d, b, c).
  void flip(uint32_t a, uint32_t b, uint32_t c, uint32_t d);
  // Appends the input vertices parameterised over triangle (a, b, c) (oriented) to `out`.
  void points_over(uint32_t a, uint32_t b, uint32_t c, std::vector<uint32_t>* out) const;

  // Per input vertex: the base face it lies on (kNoIndex if lost) and its barycentric
  // coordinates in that face's corner order. `base_input_vertex`: the input id of each base vertex.
  void extract(const std::vector<uint32_t>& base_input_vertex, const std::vector<Tri>& base_faces,
               std::vector<uint32_t>* face, std::vector<Vec3d>* bary) const;

 private:
  struct Key {
    uint32_t v[3];
    bool operator==(const Key& o) const {
      return v[0] == o.v[0] && v[1] == o.v[1] && v[2] == o.v[2];
    }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return (uint64_t{k.v[0]} * 0x9E3779B97F4A7C15ull) ^
             (uint64_t{k.v[1]} * 0xC2B2AE3D27D4EB4Full) ^
             (uint64_t{k.v[2]} * 0x165667B19E3779F9ull);
    }
  };
  struct Param {  // an input vertex over a triangle of the current mesh
    std::array<uint32_t, 3> tri{};
    std::array<double, 3> bary{};
    bool tracked = false;
  };
  static Key key(uint32_t a, uint32_t b, uint32_t c);
  std::vector<uint32_t> take(uint32_t a, uint32_t b, uint32_t c);
  // Moves `points` (parameterised over the old triangles, whose vertices are all in `flat`) onto
  // the new triangles (ids in `flat`), each to the one containing it (else the nearest, clamped).
  void relocate(const std::vector<uint32_t>& points, const std::vector<FlatVertex>& flat,
                const std::vector<std::array<uint32_t, 3>>& new_triangles);

  const std::vector<Vec3d>& positions_;
  std::vector<Param> param_;
  std::unordered_map<Key, std::vector<uint32_t>, KeyHash> over_;  // triangle -> its points
};

}  // namespace srwave::remesh_detail
