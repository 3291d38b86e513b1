// The untangling pass of the refinement (refine.cpp): vertices of faces pointing against the
// input move to the kernel centre of their star; clusters are relaxed together.
// Based on: L. Freitag, P. Plassmann, "Local optimization-based simplicial mesh untangling and
// improvement", Int. J. Numer. Meth. Eng. 49, 2000.
#pragma once

#include <cstdint>
#include <vector>

#include "remesh_internal.h"

namespace srwave::remesh_detail {

// Vertex -> incident faces of one level (compressed rows).
struct VertexFaces {
  std::vector<uint32_t> offset, face;
  VertexFaces(const std::vector<Tri>& faces, size_t vertices) : offset(vertices + 1, 0) {
    for (const Tri& t : faces)
      for (uint32_t v : t) ++offset[v + 1];
    for (size_t v = 0; v < vertices; ++v) offset[v + 1] += offset[v];
    face.resize(offset.back());
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (uint32_t f = 0; f < faces.size(); ++f)
      for (uint32_t v : faces[f]) face[fill[v]++] = f;
  }
};

// Moves vertices of faces that point against the input (the report's check) to the kernel centre
// of their star in the input's tangent plane, then back onto the input by a piercing along the
// input normal (nearest hit on a face facing the same way: never the other sheet of a thin part,
// which a closest-point projection can jump to); the kernel centre only where it raises the
// star's margin t, then the vertex's own piercing and closest input point. A move is kept when it
// does not raise the star's flipped count and creates no sliver; Gauss-Seidel in vertex order, so
// the result is deterministic. `flip` (per face, valid on entry) is kept up to date.
class Untangler {
 public:
  Untangler(const TriMesh& input, const SurfaceIndex& index);

  // With a margin m > 0, faces whose normal is within 90 degrees of the input's but more than
  // acos(m) from it count as marginal (flag 2 in `flip`; 1: against the input, 0: fine): moves
  // then also lower the number of those, never at the cost of a face against the input.
  void set_margin(double m) { margin_ = m; }
  // Vertices that never move (per vertex, nonzero: pinned; the vertices on creases), or null.
  void set_pinned(const std::vector<uint8_t>* pinned) { pinned_ = pinned; }
  // The flag of triangle (a, b, c): the report's check (flipped_against_input), and the margin.
  uint8_t classify(const Vec3d& a, const Vec3d& b, const Vec3d& c) const;

  // Returns the vertices moved (sorted, unique). Vertices below `first_movable` stay unless
  // `all` is set.
  std::vector<uint32_t> run(const std::vector<Tri>& faces, const VertexFaces& around,
                            std::vector<Vec3d>& x, std::vector<uint8_t>& flip,
                            uint32_t first_movable, int rounds, double min_angle_rad,
                            bool own_normal = false) const;

  // Clusters of faces pointing against the input (a fold of the map onto the surface, often
  // inherited from the parent level) cannot be undone one vertex at a time. Their vertices and
  // `rings` rings around them are relaxed together (Jacobi rounds of the uniform Laplacian,
  // each point pierced back onto the input along the normal at its vertex), the rest fixed: on a
  // disk with a fixed boundary this converges to a fold-free (Tutte) embedding. Kept per cluster
  // (connected set of relaxed vertices) when its flipped count drops and no sliver appears.
  std::vector<uint32_t> relax_clusters(const std::vector<Tri>& faces, const VertexFaces& around,
                                       std::vector<Vec3d>& x, std::vector<uint8_t>& flip, int rings,
                                       int iterations, double min_angle_rad,
                                       bool own_normal = false) const;

 private:
  static bool interior(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around);

  bool try_move(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around,
                std::vector<Vec3d>& x, std::vector<uint8_t>& flip, double min_angle_rad,
                bool own_normal) const;

  // The piercing of the line p + s n (|s| <= reach) nearest to p on an input face facing along n.
  bool pierce(const Vec3d& p, const Vec3d& n, double reach, Vec3d* out) const;

  // Orders a star's flags: one face against the input outweighs any number of marginal ones.
  static int score(uint8_t flag) { return flag == 1 ? 64 : flag; }

  const TriMesh& input_;
  const SurfaceIndex& index_;
  std::vector<Vec3d> normal_;
  double margin_ = 0;
  const std::vector<uint8_t>* pinned_ = nullptr;
  bool pinned(uint32_t v) const { return pinned_ && v < pinned_->size() && (*pinned_)[v]; }
};

}  // namespace srwave::remesh_detail
