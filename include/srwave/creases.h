// Creases of a triangle mesh (edges whose two faces bend by more than an angle) and the automatic
// choice of the crease angle: piecewise smooth (CAD) surfaces have long crease chains that
// rarely end or branch, scans and organic shapes many short sharp edges that do.
#pragma once

#include <cstddef>

#include "srwave/mesh.h"

namespace srwave {

struct CreaseStatistics {
  size_t mesh_edges = 0;  // interior and boundary edges of the mesh
  size_t edges = 0;       // crease edges: interior, both faces with an area, normals apart
  size_t ends = 0;        // vertices on one crease edge
  size_t corners = 0;     // vertices on three or more
  // Ends and corners per crease edge: about 0.01-0.11 on the CGAL CAD parts (fandisk 0.033),
  // 0.3 and more on scans and organic shapes (lion-head 0.36, camel 0.49, armadillo 0.97).
  double breaks() const { return edges ? double(ends + corners) / double(edges) : 0.0; }
};

// The creases at `angle_degrees` (an edge whose faces' unit normals are more than that apart;
// faces of no area have no normal and make no crease). Zeros for a non-manifold mesh (an edge of
// more than two faces or an inconsistent orientation) or an angle outside (0, 180).
CreaseStatistics crease_statistics(const TriMesh& mesh, double angle_degrees);

// The automatic crease angle: kAutoCreaseAngle when the mesh looks piecewise smooth (at least
// kMinAutoCreaseEdges crease edges at that angle, with at most kMaxAutoCreaseBreaks ends and
// corners per crease edge), else 0 (no creases).
inline constexpr double kAutoCreaseAngle = 45;
inline constexpr size_t kMinAutoCreaseEdges = 12;
inline constexpr double kMaxAutoCreaseBreaks = 0.2;
double automatic_crease_angle(const TriMesh& mesh);

}  // namespace srwave
