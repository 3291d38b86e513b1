// Triangulating the polygon faces of a file on load (ReadOptions::triangulate_polygons).
//
// Based on: P. Liepa, "Filling holes in meshes", SGP 2003 (the minimal-area / dihedral
// triangulation of a closed polyline CGAL falls back to), through CGAL's
// Polygon_mesh_processing::triangulate_hole_polyline with its 2D constrained Delaunay path for
// polygons near their best-fit plane.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <span>
#include <vector>

#include "mesh/io_common.h"

namespace srwave::io_detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// The triangles of one polygon (corner indices into `positions`), each turned to the
// polygon's orientation (its Newell normal); empty if CGAL finds none.
std::vector<Tri> triangulate_polygon(std::span<const Vec3d> positions,
                                     std::span<const uint32_t> corners) {
  std::vector<Kernel::Point_3> points;
  Vec3d newell{};
  for (size_t k = 0; k < corners.size(); ++k) {
    const Vec3d& p = positions[corners[k]];
    const Vec3d& q = positions[corners[(k + 1) % corners.size()]];
    newell += cross(p, q);
    points.emplace_back(p.x, p.y, p.z);
  }
  std::vector<CGAL::Triple<int, int, int>> patch;
  CGAL::Polygon_mesh_processing::triangulate_hole_polyline(
      points, std::back_inserter(patch),
      CGAL::parameters::use_2d_constrained_delaunay_triangulation(true));
  std::vector<Tri> out;
  for (const auto& t : patch) {
    Tri tri{corners[t.first], corners[t.second], corners[t.third]};
    const Vec3d& a = positions[tri[0]];
    if (dot(cross(positions[tri[1]] - a, positions[tri[2]] - a), newell) < 0)
      std::swap(tri[1], tri[2]);
    out.push_back(tri);
  }
  return out;
}

}  // namespace

Status triangulate_polygons(const std::string& path, TriMesh& mesh, const PolygonStats& polys) {
  const uint64_t nv = mesh.positions.size();
  size_t start = 0;
  for (size_t i = 0; i < polys.sizes.size(); ++i) {
    const std::span<const uint32_t> corners(polys.corners.data() + start, polys.sizes[i]);
    start += polys.sizes[i];
    for (uint32_t v : corners)
      if (v >= nv) return index_out_of_range(path, polys.faces[i], v, nv);
    for (uint32_t v : corners)
      if (!std::isfinite(mesh.positions[v].x) || !std::isfinite(mesh.positions[v].y) ||
          !std::isfinite(mesh.positions[v].z))
        return fail(path, ErrorCode::kInvalidMesh,
                    fmt::format("face {} has a vertex with a non-finite coordinate ({})",
                                polys.faces[i], v));
    const std::vector<Tri> triangles = triangulate_polygon(mesh.positions, corners);
    if (triangles.size() + 2 != corners.size())
      return fail(path, ErrorCode::kInvalidMesh,
                  fmt::format("cannot triangulate face {} ({} vertices): a degenerate or "
                              "self-intersecting polygon",
                              polys.faces[i], corners.size()));
    if (mesh.triangles.size() + triangles.size() > kMaxFaces)
      return fail(path, ErrorCode::kLimit, fmt::format("more than {} faces", kMaxFaces));
    mesh.triangles.insert(mesh.triangles.end(), triangles.begin(), triangles.end());
  }
  return Ok{};
}

}  // namespace srwave::io_detail
