// Reading OFF, OBJ, PLY (ASCII and binary) and STL; writing PLY (binary or ASCII) and OBJ.
// Loading validates what every later stage relies on: indices in range, finite coordinates,
// triangles only (polygons are refused, or triangulated when asked). Degenerate and duplicate faces
// are counted (see find_face_defects) rather than rejected, since they are common in real files;
// topology checks come with topology.h, and the opt-in repair with repair.h (ReadOptions::repair).
#pragma once

#include <functional>
#include <string>

#include "srwave/mesh.h"
#include "srwave/repair.h"
#include "srwave/result.h"

namespace srwave {

struct ReadOptions {
  // Polygon faces (OFF, OBJ, PLY) split into triangles, appended after the file's triangles:
  // a 2D constrained Delaunay triangulation in the polygon's best-fit plane, or CGAL's
  // minimal-area hole filling for a polygon far from planar. Off: a polygon face is an error.
  bool triangulate_polygons = false;
  // After reading (and triangulating), the mesh is made an oriented manifold (repair_mesh in
  // repair.h); a mesh that cannot be is an error. Off: the mesh as the file has it.
  bool repair = false;
  // Called with the path and what the repair did (also when nothing changed): the library
  // prints nothing, its caller may.
  std::function<void(const std::string& path, const RepairReport& report)> on_repair = nullptr;
};
// Polygons of more corners are refused even with triangulate_polygons: CGAL's searches for a
// polygon far from planar grow fast (scripts/polygon_stress.py spiral: 4096 corners took 20 s and
// 2.7 GB with a raised limit; 256, 0.05 s).
inline constexpr uint32_t kMaxPolygonCorners = 256;

// Reads a mesh, choosing the format by extension (.off .obj .ply .stl, any case).
Result<TriMesh> read_mesh(const std::string& path, const ReadOptions& options = {});

enum class PlyEncoding { kBinary, kAscii };

struct WriteOptions {
  PlyEncoding ply_encoding = PlyEncoding::kBinary;
  bool write_colors = true;  // when the mesh has colours
};

// Writes .ply or .obj (by extension) atomically.
Status write_mesh(const std::string& path, const TriMesh& mesh, const WriteOptions& options = {});

// Checks indices in range and finite coordinates; `name` prefixes the message.
Status check_mesh_arrays(const TriMesh& mesh, const std::string& name);

struct FaceDefects {
  size_t degenerate_faces = 0;  // a repeated vertex index, e.g. (3, 3, 7)
  size_t duplicate_faces = 0;   // the same vertex set as an earlier face
  size_t zero_area_faces = 0;   // distinct indices but collinear or coincident positions
  size_t unreferenced_vertices = 0;
};
FaceDefects find_face_defects(const TriMesh& mesh);

}  // namespace srwave
