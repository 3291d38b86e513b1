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
#include <unordered_map>

#include "srwave/segment.h"

namespace srwave {

namespace {

uint64_t edge_key(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t{a} << 32 | b) : (uint64_t{b} << 32 | a);
}

}  // namespace

std::vector<uint8_t> crease_base_edges(const SrHierarchy& h, std::span<const Vec3d> positions,
                                       double crease_angle_degrees,
                                       std::vector<std::array<uint32_t, 2>>* edges) {
  edges->clear();
  for (const Tri& t : h.base_triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < t[(k + 1) % 3]) edges->push_back({t[k], t[(k + 1) % 3]});
  // Base edges of one face only (the boundary) have their other half missing: add them too.
  {
    std::unordered_map<uint64_t, int> seen;
    for (const Tri& t : h.base_triangles)
      for (int k = 0; k < 3; ++k) ++seen[edge_key(t[k], t[(k + 1) % 3])];
    for (const Tri& t : h.base_triangles)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = t[k], b = t[(k + 1) % 3];
        if (a > b && seen[edge_key(a, b)] == 1) edges->push_back({b, a});
      }
  }
  std::vector<uint8_t> crease(edges->size(), 0);
  const int levels = h.levels();
  if (levels < 1 || !(crease_angle_degrees > 0)) return crease;
  // The odd vertex on each edge of the hierarchy, by its two parents.
  std::unordered_map<uint64_t, uint32_t> middle;
  middle.reserve(h.total_vertex_count() - h.vertex_count[0]);
  for (uint32_t v = h.vertex_count[0]; v < h.total_vertex_count(); ++v) {
    const auto& [a, b] = h.parent(v);
    middle.emplace(edge_key(a, b), v);
  }
  // The finest edges along each base edge, and which base edge they lie on.
  std::unordered_map<uint64_t, uint32_t> finest_on;
  std::vector<std::array<uint32_t, 2>> stack;
  for (uint32_t e = 0; e < edges->size(); ++e) {
    stack.assign(1, (*edges)[e]);
    for (int j = 0; j < levels; ++j) {
      std::vector<std::array<uint32_t, 2>> next;
      for (const auto& [a, b] : stack) {
        auto it = middle.find(edge_key(a, b));
        if (it == middle.end()) continue;
        next.push_back({a, it->second});
        next.push_back({it->second, b});
      }
      stack.swap(next);
    }
    for (const auto& [a, b] : stack) finest_on.emplace(edge_key(a, b), e);
  }
  // Per finest edge on a base edge: the normals of its faces (two inside the mesh).
  std::unordered_map<uint64_t, std::array<Vec3d, 2>> normals;
  std::unordered_map<uint64_t, int> seen;
  for (const Tri& t : level_triangles(h, levels)) {
    const Vec3d n =
        normalized(cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
    for (int k = 0; k < 3; ++k) {
      const uint64_t key = edge_key(t[k], t[(k + 1) % 3]);
      if (!finest_on.count(key)) continue;
      int& count = seen[key];
      if (count < 2) normals[key][count] = n;
      ++count;
    }
  }
  // A base edge is a crease when at least half of its finest edges bend by more than the angle.
  const double min_cos = std::cos(crease_angle_degrees * std::numbers::pi / 180);
  std::vector<uint32_t> bent(edges->size(), 0), total(edges->size(), 0);
  for (const auto& [key, e] : finest_on) {
    ++total[e];
    auto it = seen.find(key);
    if (it == seen.end() || it->second != 2) continue;
    const auto& n = normals[key];
    if (dot(n[0], n[1]) < min_cos) ++bent[e];
  }
  for (uint32_t e = 0; e < edges->size(); ++e) crease[e] = total[e] > 0 && 2 * bent[e] >= total[e];
  return crease;
}

Result<Segmentation> segment_by_creases(const SrHierarchy& h, std::span<const Vec3d> positions,
                                        double crease_angle_degrees) {
  if (h.levels() < 1)
    return make_error(ErrorCode::kNotSemiRegular,
                      "crease patches need at least one level of subdivision above the base mesh");
  if (positions.size() != h.total_vertex_count())
    return make_error(ErrorCode::kInvalidMesh,
                      fmt::format("crease patches: {} positions for a hierarchy of {} vertices",
                                  positions.size(), h.total_vertex_count()));
  if (!(crease_angle_degrees > 0 && crease_angle_degrees < 180))
    return make_error(
        ErrorCode::kInvalidArgument,
        fmt::format("crease angle must be in (0, 180) degrees, got {}", crease_angle_degrees));
  for (const Vec3d& p : positions)
    if (!is_finite(p))
      return make_error(ErrorCode::kInvalidMesh, "crease patches: a position is not finite");
  std::vector<std::array<uint32_t, 2>> edges;
  const std::vector<uint8_t> crease = crease_base_edges(h, positions, crease_angle_degrees, &edges);
  std::unordered_map<uint64_t, uint8_t> is_crease;
  for (size_t e = 0; e < edges.size(); ++e)
    is_crease[edge_key(edges[e][0], edges[e][1])] = crease[e];
  // Patches: base faces connected across edges that are no crease, numbered in face order.
  const std::vector<Tri>& faces = h.base_triangles;
  std::unordered_map<uint64_t, std::vector<uint32_t>> edge_faces;
  for (uint32_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      edge_faces[edge_key(faces[f][k], faces[f][(k + 1) % 3])].push_back(f);
  Segmentation s;
  s.level = 0;
  s.clusters = 1;
  s.face_patch.assign(faces.size(), UINT32_MAX);
  uint32_t patches = 0;
  std::vector<uint32_t> stack;
  for (uint32_t seed = 0; seed < faces.size(); ++seed) {
    if (s.face_patch[seed] != UINT32_MAX) continue;
    s.face_patch[seed] = patches;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const uint64_t key = edge_key(faces[f][k], faces[f][(k + 1) % 3]);
        if (is_crease[key]) continue;
        for (uint32_t g : edge_faces[key])
          if (s.face_patch[g] == UINT32_MAX) s.face_patch[g] = patches, stack.push_back(g);
      }
    }
    ++patches;
  }
  s.patch_cluster.assign(patches, 0);
  s.cluster_centres.assign(1, 0.0);
  s.patch_roughness.assign(patches, 0.0);
  return s;
}

}  // namespace srwave
