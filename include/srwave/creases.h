// Creases of a triangle mesh (edges whose two faces bend by more than an angle) and the automatic
// choice of the crease angle: the creases of piecewise smooth (CAD) surfaces run in chains that
// end at corners or close, scans and organic shapes have many short sharp edges that just end.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "srwave/mesh.h"

namespace srwave {

struct CreaseStatistics {
  size_t mesh_edges = 0;  // interior and boundary edges of the mesh
  size_t edges = 0;       // crease edges: interior, both faces with an area, normals apart
  size_t ends = 0;        // vertices on one crease edge
  size_t corners = 0;     // vertices on three or more
  // Crease ends per crease edge. At 45 degrees (`srwave info MESH --json`, "creases"), on the
  // CGAL samples: the CAD parts 0-0.029
  // (fandisk 2 / 706, blade 4 / 137, couplingdown 2 / 988; anchor, cheese, rotor, knot2,
  // pinion, cube, joint, oblong, part, handle, cross, star 0), the scans and organic shapes
  // 0.167 and more (mannequin-devil 0.167, femur 0.170, bones 0.276, camel 0.378, lion-head
  // 0.404, cow 0.435, elephant 0.580, armadillo 1.117; bunny00 has no crease). fandisk_large, a
  // noisy fandisk, is 0.247.
  double end_share() const { return edges ? double(ends) / double(edges) : 0.0; }
};

// The crease edges at `angle_degrees`: interior edges whose two faces' unit normals are more
// than that apart (faces of no area have no normal and make no crease), each once (a < b), in
// halfedge order. Empty for a non-manifold mesh (an edge of more than two faces or an
// inconsistent orientation) or an angle outside (0, 180).
std::vector<std::array<uint32_t, 2>> crease_edges(const TriMesh& mesh, double angle_degrees);

// Their statistics (zeros in the same cases).
CreaseStatistics crease_statistics(const TriMesh& mesh, double angle_degrees);

// The automatic crease angle: kAutoCreaseAngle when the mesh looks piecewise smooth (at least
// kMinAutoCreaseEdges crease edges at that angle, with at most kMaxAutoCreaseEnds crease ends per
// crease edge), else 0 (no creases).
inline constexpr double kAutoCreaseAngle = 45;
inline constexpr size_t kMinAutoCreaseEdges = 12;
inline constexpr double kMaxAutoCreaseEnds = 0.1;
double automatic_crease_angle(const TriMesh& mesh);
// The same rule on statistics taken at kAutoCreaseAngle (`srwave info` reports both).
double automatic_crease_angle(const CreaseStatistics& at_auto_angle);

}  // namespace srwave
