// The semi-regular (SR) hierarchy: a base mesh (level 0) and levels 1..J of 1:4 subdivision.
//
// Vertex ids of level j are the prefix [0, vertex_count[j]) of level j + 1: level j + 1 adds one
// odd vertex per edge of level j. Everything is canonical given the base triangles: odd vertices
// are numbered by walking the faces of level j in order and their edges k = 0, 1, 2; the four
// children of face (a, b, c), with odd vertices m0 on (a, b), m1 on (b, c), m2 on (c, a), are
// (a, m0, m2), (m0, b, m1), (m2, m1, c), (m0, m1, m2), in that order. So a file needs only the
// base mesh and the level count to rebuild the whole connectivity.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "srwave/mesh.h"
#include "srwave/result.h"
#include "srwave/topology.h"

namespace srwave {

// Refusing absurd requests before allocating: at most this many levels and finest faces.
inline constexpr int kMaxLevels = 16;
inline constexpr uint64_t kMaxFaces = uint64_t{1} << 31;

struct SrHierarchy {
  std::vector<Tri> base_triangles;
  std::vector<uint32_t> vertex_count;  // per level 0..J
  std::vector<uint32_t> face_count;    // per level 0..J
  // Parent edge (a, b) of every odd vertex v, at index v - vertex_count[0].
  std::vector<std::array<uint32_t, 2>> parent_edge;
  // Per level j < J, per halfedge 3 f + k of level j: the odd vertex of level j + 1 on that edge.
  std::vector<std::vector<uint32_t>> edge_vertex;

  int levels() const { return static_cast<int>(vertex_count.size()) - 1; }
  uint32_t base_vertex_count() const { return vertex_count.front(); }
  uint32_t total_vertex_count() const { return vertex_count.back(); }
  // Odd vertices of level j (1 <= j <= J) are [first_odd(j), vertex_count[j]).
  uint32_t first_odd(int level) const { return vertex_count[level - 1]; }
  uint32_t odd_count(int level) const { return vertex_count[level] - vertex_count[level - 1]; }
  const std::array<uint32_t, 2>& parent(uint32_t v) const {
    return parent_edge[v - vertex_count[0]];
  }
  size_t memory_bytes() const;
};

// Builds the hierarchy of `levels` rounds of 1:4 subdivision over a manifold base mesh
// (boundaries and any genus allowed). Fails on a non-manifold base or absurd sizes.
Result<SrHierarchy> build_hierarchy(std::span<const Tri> base_triangles, uint32_t base_vertex_count,
                                    int levels, const std::string& name = "base mesh");

// Triangles of level j (0 <= j <= J).
std::vector<Tri> level_triangles(const SrHierarchy& hierarchy, int level);

// Calls visit(j, connectivity of level j) for j = 0..last_level, coarse to fine, deriving each
// level's halfedge twins from the coarser one (no hashing, linear time).
void for_each_level(const SrHierarchy& hierarchy, int last_level,
                    const std::function<void(int, const Connectivity&)>& visit);

// The finest level as a mesh: positions in hierarchy order (coarse to fine).
TriMesh finest_mesh(const SrHierarchy& hierarchy, std::span<const Vec3d> positions);

// Detecting subdivision connectivity in a flat mesh (any vertex and face order).
// Based on: G. Taubin, "Detecting and reconstructing subdivision connectivity", The Visual
// Computer 18, 2002 (inverse 1:4 subdivision by covering the faces with quadrisection groups).
struct DetectedHierarchy {
  SrHierarchy hierarchy;
  std::vector<uint32_t> input_vertex;  // input vertex id of each hierarchy vertex
};
struct DetectOptions {
  int max_levels = kMaxLevels;  // stop after this many levels (the finest ones)
  int min_levels = 1;           // fewer levels found than this: kNotSemiRegular
  // First try the order finest_mesh writes (vertices coarse to fine, each face's four children
  // in a row): such a mesh is that hierarchy, confirmed by rebuilding it, with the identity map,
  // without the general search (whose choice may differ only where every vertex of a component
  // has valence 6 and several coarsenings exist, as on a torus).
  bool try_hierarchy_order = true;
};
Result<DetectedHierarchy> detect_hierarchy(const TriMesh& mesh, const DetectOptions& options = {},
                                           const std::string& name = "mesh");

}  // namespace srwave
