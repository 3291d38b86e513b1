// Connectivity of a triangle mesh as flat halfedge arrays, apart from the geometry.
// Halfedge h = 3 f + k runs from triangles[f][k] to triangles[f][(k + 1) % 3], so next/prev
// and the face are arithmetic; only the twin needs storing.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "srwave/mesh.h"
#include "srwave/result.h"

namespace srwave {

inline constexpr uint32_t kNoIndex = UINT32_MAX;

inline uint32_t next_halfedge(uint32_t h) {
  return h % 3 == 2 ? h - 2 : h + 1;
}
inline uint32_t prev_halfedge(uint32_t h) {
  return h % 3 == 0 ? h + 2 : h - 1;
}
inline uint32_t halfedge_face(uint32_t h) {
  return h / 3;
}

struct Connectivity {
  uint32_t vertex_count = 0;
  std::vector<Tri> triangles;
  std::vector<uint32_t> twin;             // per halfedge; kNoIndex on the boundary
  std::vector<uint32_t> vertex_halfedge;  // one outgoing halfedge per vertex (kNoIndex: isolated);
                                          // for a boundary vertex, its outgoing boundary halfedge

  uint32_t halfedge_count() const { return static_cast<uint32_t>(twin.size()); }
  uint32_t source(uint32_t h) const { return triangles[h / 3][h % 3]; }
  uint32_t target(uint32_t h) const { return triangles[h / 3][h % 3 == 2 ? 0 : h % 3 + 1]; }
  bool is_boundary_halfedge(uint32_t h) const { return twin[h] == kNoIndex; }
  bool is_boundary_vertex(uint32_t v) const {
    return vertex_halfedge[v] != kNoIndex && twin[vertex_halfedge[v]] == kNoIndex;
  }
  // Next outgoing halfedge of source(h) turning around it; kNoIndex past a boundary.
  uint32_t rotate(uint32_t h) const { return twin[prev_halfedge(h)]; }
  // Number of distinct neighbours of v.
  uint32_t valence(uint32_t v) const;
};

// Builds the halfedge arrays. Fails (kNonManifold / kInvalidMesh) on an edge with more than two
// faces, two faces using an edge in the same direction (inconsistent orientation), a vertex whose
// faces form more than one fan (bowtie), or a face with a repeated vertex. `name` prefixes
// messages.
Result<Connectivity> build_connectivity(std::span<const Tri> triangles, uint32_t vertex_count,
                                        const std::string& name = "mesh");

// Topological summary, computed for any mesh (manifold or not); never fails.
struct TopologyReport {
  size_t vertices = 0, faces = 0, edges = 0;
  size_t components = 0;  // connected components of faces (isolated vertices excluded)
  size_t isolated_vertices = 0;
  size_t boundary_edges = 0;
  size_t boundary_loops = 0;
  size_t non_manifold_edges = 0;     // edges with more than two faces
  size_t non_manifold_vertices = 0;  // vertices whose faces form several fans
  size_t misoriented_edges = 0;      // interior edges whose two faces disagree on orientation
  bool manifold = false;             // edge- and vertex-manifold
  bool oriented = false;
  long long euler_characteristic = 0;
  long long genus = -1;  // sum over components, when manifold and oriented; else -1
};
TopologyReport analyze_topology(std::span<const Tri> triangles, uint32_t vertex_count);

// One key per undirected edge (a, b), either order: for hash sets and maps of edges.
inline uint64_t undirected_edge_key(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t{a} << 32 | b) : (uint64_t{b} << 32 | a);
}

// Regions of faces connected across edges, where the edges in `cuts` (vertex pairs, either
// order) separate them: the region of each face (0-based, in order of first face), and the count
// in `count` if given. The patches between creases, the sides of a crease.
std::vector<uint32_t> face_regions(const Connectivity& c,
                                   std::span<const std::array<uint32_t, 2>> cuts,
                                   size_t* count = nullptr);

// Connected component of each face (0-based, in order of first face) and the count.
std::vector<uint32_t> face_components(std::span<const Tri> triangles, uint32_t vertex_count,
                                      size_t* component_count);

}  // namespace srwave
