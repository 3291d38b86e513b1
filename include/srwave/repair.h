// Repairing a triangle mesh into a consistently oriented combinatorial manifold
// (ReadOptions::repair, `--repair` on the command line): faces reoriented per connected
// component, non-manifold vertices and edges resolved by copying vertices.
#pragma once

#include <cstddef>
#include <string>

#include "srwave/mesh.h"
#include "srwave/result.h"

namespace srwave {

struct RepairReport {
  size_t reoriented_faces = 0;  // faces whose corner order was reversed
  size_t split_vertices = 0;    // input vertices given copies (non-manifold, or on a cut)
  size_t added_vertices = 0;    // the copies, appended after the input's vertices
  bool changed() const { return reoriented_faces > 0 || added_vertices > 0; }
};

// "12 faces reoriented, 3 vertices split (4 vertices added)", or "nothing changed".
std::string describe(const RepairReport& report);

// Makes `mesh` an oriented manifold, keeping the order of its vertices and faces: each
// connected component keeps the orientation of most of its faces (a reversed face keeps its
// first corner), and a vertex whose faces form several fans, or lie on an edge of more than two
// faces or on an edge between faces that cannot agree, gets one copy per extra fan, appended at
// the end with its position and colour; the fan with the vertex's lowest-numbered face keeps
// the original. Degenerate faces (a repeated corner, which analyze_topology ignores) are kept
// as they are. A mesh already manifold and oriented is left untouched. Fails (kNonManifold) if
// the result would still not be an oriented manifold; `name` prefixes the message.
Result<RepairReport> repair_mesh(TriMesh& mesh, const std::string& name = "mesh");

}  // namespace srwave
