// Triangulating the polygon faces of a file on load (ReadOptions::triangulate_polygons).
//
// Based on: P. Liepa, "Filling holes in meshes", SGP 2003 (the minimal-area / dihedral
// triangulation of a closed polyline CGAL falls back to), through CGAL's
// Polygon_mesh_processing::triangulate_hole_polyline with its 2D constrained Delaunay path for
// polygons near their best-fit plane.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "mesh/io_common.h"

namespace srwave::io_detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

// Polygons of more corners get only CGAL's Delaunay-based searches (each 32-corner search over
// all triangulations takes well under a millisecond).
constexpr size_t kMaxCubicSearchCorners = 32;
// Those searches still cost 0.05-0.09 s for 256 corners far from a plane, and a file may
// repeat such faces: the corners of the polygons above kMaxCubicSearchCorners are bounded per
// file (256 random 256-gons take 16-17 s, scripts/polygon_stress.py; 1000 cylinder caps of 64
// corners stay below the bound).
constexpr uint64_t kMaxLargePolygonCornersPerFile = 1 << 16;

// The triangles of one polygon (corner indices into `positions`, finite and distinct), or
// empty if CGAL finds none. CGAL sees the corners scaled by a power of two, moved to the centre
// of their box and scaled into [-1, 1]: the triangulation is the same, and no normal of huge
// coordinates overflows on the way (corners near 1e155 made GMP trap). Each triangle lists its
// corners in the polygon's order, which for a triangulation of a disc is the polygon's orientation,
// planar or not.
std::vector<Tri> triangulate_polygon(std::span<const Vec3d> positions,
                                     std::span<const uint32_t> corners) {
  // First an exact power-of-two scale that brings the largest coordinate near 1 (no rounding;
  // subnormal polygons become normal ones), then the centre of the box and its half extent.
  double largest = 0;
  for (uint32_t c : corners) {
    const Vec3d& p = positions[c];
    largest = std::max({largest, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  }
  if (!(largest > 0) || !std::isfinite(largest)) return {};
  const int exponent = std::ilogb(largest);
  std::vector<Vec3d> q;
  for (uint32_t c : corners) {
    const Vec3d& p = positions[c];
    q.push_back(
        {std::ldexp(p.x, -exponent), std::ldexp(p.y, -exponent), std::ldexp(p.z, -exponent)});
  }
  Vec3d low = q[0], high = low;
  for (const Vec3d& p : q) {
    low = {std::min(low.x, p.x), std::min(low.y, p.y), std::min(low.z, p.z)};
    high = {std::max(high.x, p.x), std::max(high.y, p.y), std::max(high.z, p.z)};
  }
  const Vec3d centre = 0.5 * (low + high);
  const double extent = 0.5 * std::max({high.x - low.x, high.y - low.y, high.z - low.z});
  if (!(extent > 0)) return {};
  std::vector<Kernel::Point_3> points;
  for (const Vec3d& p : q) {
    const Vec3d d = p - centre;
    points.emplace_back(d.x / extent, d.y / extent, d.z / extent);
  }
  // CGAL's last resort, the search over all triangulations, is cubic in time and quadratic in
  // memory: small polygons only (a file may repeat a large one).
  const bool cubic = corners.size() <= kMaxCubicSearchCorners;
  std::vector<CGAL::Triple<int, int, int>> patch;
  try {
    CGAL::Polygon_mesh_processing::triangulate_hole_polyline(
        points, std::back_inserter(patch),
        CGAL::parameters::use_2d_constrained_delaunay_triangulation(true)
            .do_not_use_cubic_algorithm(!cubic));
  } catch (...) {  // CGAL_error, a constraint intersection, memory: no triangulation
    return {};
  }
  std::vector<Tri> out;
  for (const auto& t : patch) {
    std::array<int, 3> k{t.first, t.second, t.third};
    std::sort(k.begin(), k.end());
    if (k[0] < 0 || k[2] >= static_cast<int>(corners.size()) || k[0] == k[1] || k[1] == k[2])
      return {};
    out.push_back({corners[k[0]], corners[k[1]], corners[k[2]]});
  }
  return out;
}

}  // namespace

Status triangulate_polygons(const std::string& path, TriMesh& mesh, const PolygonStats& polys) {
  const uint64_t nv = mesh.positions.size();
  uint64_t large = 0;
  for (uint32_t n : polys.sizes)
    if (n > kMaxCubicSearchCorners) large += n;
  if (large > kMaxLargePolygonCornersPerFile)
    return fail(path, ErrorCode::kLimit,
                fmt::format("{} corners in polygons of more than {} corners, above the {} "
                            "--triangulate takes: triangulate the mesh first",
                            large, kMaxCubicSearchCorners, kMaxLargePolygonCornersPerFile));
  std::vector<uint32_t> sorted;
  size_t start = 0;
  for (size_t i = 0; i < polys.sizes.size(); ++i) {
    const std::span<const uint32_t> corners(polys.corners.data() + start, polys.sizes[i]);
    start += polys.sizes[i];
    const size_t face = polys.faces[i];
    for (uint32_t v : corners)
      if (v >= nv) return index_out_of_range(path, face, int64_t{v} + polys.one_based, nv);
    for (uint32_t v : corners) {
      const Vec3d& p = mesh.positions[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        return fail(path, ErrorCode::kInvalidMesh,
                    fmt::format("face {} has a vertex with a non-finite coordinate ({})", face,
                                uint64_t{v} + polys.one_based));
    }
    sorted.assign(corners.begin(), corners.end());
    std::sort(sorted.begin(), sorted.end());
    if (auto it = std::adjacent_find(sorted.begin(), sorted.end()); it != sorted.end())
      return fail(
          path, ErrorCode::kInvalidMesh,
          fmt::format("face {} lists vertex {} twice", face, uint64_t{*it} + polys.one_based));
    const std::vector<Tri> triangles = triangulate_polygon(mesh.positions, corners);
    if (triangles.size() + 2 != corners.size())
      return fail(path, ErrorCode::kInvalidMesh,
                  fmt::format("cannot triangulate face {} ({} vertices): degenerate, or far "
                              "from planar with more than {} corners",
                              face, corners.size(), kMaxCubicSearchCorners));
    if (mesh.triangles.size() + triangles.size() > kMaxFaces)
      return fail(path, ErrorCode::kLimit, fmt::format("more than {} faces", kMaxFaces));
    mesh.triangles.insert(mesh.triangles.end(), triangles.begin(), triangles.end());
  }
  return Ok{};
}

}  // namespace srwave::io_detail
