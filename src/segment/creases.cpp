// Patches between creases: the base edges along which the SR surface bends sharply bound the
// patches, so a border rule that treats each patch as an open surface (PB) predicts the vertices
// on a crease along it (the 4-point rule of the border curve) and never smooths across it.
// Based on: D. Zorin, P. Schroeder, W. Sweldens, "Interpolating subdivision for meshes with
// arbitrary topology", SIGGRAPH 1996, and H. Hoppe et al., "Piecewise smooth surface
// reconstruction", SIGGRAPH 1994 (creases as boundary curves of the smooth pieces).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "segment_internal.h"
#include "srwave/segment.h"
#include "srwave/topology.h"

namespace srwave {

namespace {

// The vertices of face f of `level`, from its base ancestor down through the child order
// (include/srwave/hierarchy.h), without building the level's triangles.
Tri face_triangle(const SrHierarchy& h, int level, uint32_t f) {
  if (level == 0) return h.base_triangles[f];
  const uint32_t parent = f / 4;
  const Tri t = face_triangle(h, level - 1, parent);
  const std::vector<uint32_t>& odd = h.edge_vertex[level - 1];
  const uint32_t m0 = odd[3 * parent], m1 = odd[3 * parent + 1], m2 = odd[3 * parent + 2];
  switch (f % 4) {
    case 0:
      return {t[0], m0, m2};
    case 1:
      return {m0, t[1], m1};
    case 2:
      return {m2, m1, t[2]};
    default:
      return {m0, m1, m2};
  }
}

}  // namespace

Result<std::vector<uint8_t>> crease_base_edges(const SrHierarchy& h,
                                               std::span<const Vec3d> positions,
                                               double crease_angle_degrees,
                                               std::vector<std::array<uint32_t, 2>>* edges) {
  edges->clear();
  if (h.levels() < 1)
    return make_error(ErrorCode::kNotSemiRegular,
                      "crease patches need at least one level of subdivision above the base mesh");
  SRWAVE_TRY(segment_detail::check_vertex_values(h, positions, 0, "crease patches", "position"));
  auto base = build_connectivity(h.base_triangles, h.base_vertex_count(), "base mesh");
  if (!base) return base.error();
  // Each base edge once: its first halfedge in halfedge order.
  std::vector<uint32_t> first_halfedge;
  for (uint32_t he = 0; he < base->halfedge_count(); ++he)
    if (base->twin[he] == kNoIndex || he < base->twin[he]) {
      first_halfedge.push_back(he);
      const uint32_t a = base->source(he), b = base->target(he);
      edges->push_back({std::min(a, b), std::max(a, b)});
    }
  std::vector<uint8_t> crease(edges->size(), 0);
  if (!(crease_angle_degrees > 0)) return crease;
  const int levels = h.levels();
  // The finest halfedges along base halfedge `he`, from its source to its target: halfedge
  // 3 f + k of a level splits into halfedge k of child k and halfedge k of child (k + 1) % 3
  // (docs/wavelet.md, the hierarchy's child order).
  std::vector<uint32_t> along, next;
  auto finest_along = [&](uint32_t he, std::vector<uint32_t>* out) {
    out->assign(1, he);
    for (int j = 0; j < levels; ++j) {
      next.clear();
      for (uint32_t g : *out) {
        const uint32_t f = g / 3, k = g % 3;
        next.push_back(3 * (4 * f + k) + k);
        next.push_back(3 * (4 * f + (k + 1) % 3) + k);
      }
      out->swap(next);
    }
  };
  auto normal = [&](uint32_t face) {
    const Tri t = face_triangle(h, levels, face);
    return normalized(cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
  };
  // A base edge is a crease when at least half of its finest edges bend by more than the angle
  // (a finest face of no area has no normal: its edge does not count as bent).
  const double min_cos = std::cos(crease_angle_degrees * std::numbers::pi / 180);
  std::vector<uint32_t> other_side;
  for (size_t e = 0; e < edges->size(); ++e) {
    const uint32_t he = first_halfedge[e], twin = base->twin[he];
    if (twin == kNoIndex) continue;  // the boundary
    finest_along(he, &along);
    finest_along(twin, &other_side);
    const size_t n = along.size();
    size_t bent = 0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3d a = normal(along[i] / 3), b = normal(other_side[n - 1 - i] / 3);
      if (squared_norm(a) > 0 && squared_norm(b) > 0 && dot(a, b) < min_cos) ++bent;
    }
    crease[e] = 2 * bent >= n;
  }
  return crease;
}

Result<Segmentation> segment_by_creases(const SrHierarchy& h, std::span<const Vec3d> positions,
                                        double crease_angle_degrees) {
  if (!(crease_angle_degrees > 0 && crease_angle_degrees < 180))
    return make_error(
        ErrorCode::kInvalidArgument,
        fmt::format("crease angle must be in (0, 180) degrees, got {}", crease_angle_degrees));
  std::vector<std::array<uint32_t, 2>> edges;
  auto found = crease_base_edges(h, positions, crease_angle_degrees, &edges);
  if (!found) return found.error();
  const std::vector<uint8_t>& crease = *found;
  std::vector<std::array<uint32_t, 2>> cuts;
  for (size_t e = 0; e < edges.size(); ++e)
    if (crease[e]) cuts.push_back(edges[e]);
  auto base = build_connectivity(h.base_triangles, h.base_vertex_count(), "base mesh");
  if (!base) return base.error();
  // Patches: base faces connected across edges that are no crease, numbered in face order.
  Segmentation s;
  s.level = 0;
  s.clusters = 1;
  size_t patches = 0;
  s.face_patch = face_regions(*base, cuts, &patches);
  s.patch_cluster.assign(patches, 0);
  s.cluster_centres.assign(1, 0.0);
  s.patch_roughness.assign(patches, 0.0);
  return s;
}

double automatic_crease_angle(const SrHierarchy& h, std::span<const Vec3d> positions) {
  std::vector<std::array<uint32_t, 2>> edges;
  auto crease = crease_base_edges(h, positions, kAutoCreaseAngle, &edges);
  if (!crease) return 0;
  std::vector<uint32_t> degree(h.base_vertex_count(), 0);
  size_t count = 0;
  for (size_t e = 0; e < edges.size(); ++e)
    if ((*crease)[e]) {
      ++count;
      ++degree[edges[e][0]];
      ++degree[edges[e][1]];
    }
  size_t ends = 0;
  for (uint32_t d : degree) ends += d == 1;
  return count >= kMinAutoCreaseEdges && double(ends) <= kMaxAutoCreaseBaseEnds * double(count)
             ? kAutoCreaseAngle
             : 0.0;
}

}  // namespace srwave
