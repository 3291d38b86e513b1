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
  size_t removed_duplicate_faces = 0;  // faces on the same three vertices as an earlier one
  size_t reoriented_faces = 0;         // faces whose corner order was reversed
  size_t split_vertices = 0;           // input vertices given copies (non-manifold, or on a cut)
  size_t added_vertices = 0;           // the copies, appended after the input's vertices
  bool changed() const {
    return removed_duplicate_faces > 0 || reoriented_faces > 0 || added_vertices > 0;
  }
};

// "1 duplicate face removed, 12 faces reoriented, 3 vertices split (4 vertices added)", or
// "nothing changed".
std::string describe(const RepairReport& report);

// Makes `mesh` an oriented manifold, keeping the order of its vertices and faces: each
// connected component keeps the orientation of most of its faces (a reversed face keeps its
// first corner), and a vertex whose faces form several fans, or lie on an edge of more than two
// faces or on an edge between faces that cannot agree, gets one copy per extra fan, appended at
// the end with its position and colour; the fan with the vertex's lowest-numbered face keeps
// the original. Degenerate faces (a repeated corner, which analyze_topology ignores) are kept
// as they are; a face on the same three vertices as an earlier one (either orientation) is
// removed, the others keeping their order. A mesh already manifold and oriented is left
// untouched. Fails with kNonManifold if the result would still not be an oriented manifold,
// kLimit if the copies pass the reader's vertex limit (and with build_connectivity's errors);
// `name` prefixes the message.
Result<RepairReport> repair_mesh(TriMesh& mesh, const std::string& name = "mesh");

}  // namespace srwave
