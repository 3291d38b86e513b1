// Crease statistics and the automatic crease angle (include/srwave/creases.h).
#include "srwave/creases.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "srwave/topology.h"

namespace srwave {

namespace {

// The crease edges, and the count of all edges if asked.
std::vector<std::array<uint32_t, 2>> find_creases(const TriMesh& mesh, double angle_degrees,
                                                  size_t* mesh_edges) {
  std::vector<std::array<uint32_t, 2>> creases;
  if (!(angle_degrees > 0 && angle_degrees < 180)) return creases;
  auto c = build_connectivity(mesh.triangles, static_cast<uint32_t>(mesh.positions.size()));
  if (!c) return creases;
  std::vector<Vec3d> normal(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    normal[f] = normalized(cross(mesh.positions[t[1]] - mesh.positions[t[0]],
                                 mesh.positions[t[2]] - mesh.positions[t[0]]));
  }
  const double min_cos = std::cos(angle_degrees * std::numbers::pi / 180);
  size_t edges = 0;
  for (uint32_t h = 0; h < c->halfedge_count(); ++h) {
    const uint32_t twin = c->twin[h];
    if (twin != kNoIndex && twin < h) continue;  // each edge once
    ++edges;
    if (twin == kNoIndex) continue;
    const Vec3d &a = normal[h / 3], &b = normal[twin / 3];
    if (!(squared_norm(a) > 0 && squared_norm(b) > 0) || !(dot(a, b) < min_cos)) continue;
    const uint32_t u = c->source(h), v = c->target(h);
    creases.push_back({std::min(u, v), std::max(u, v)});
  }
  if (mesh_edges) *mesh_edges = edges;
  return creases;
}

}  // namespace

std::vector<std::array<uint32_t, 2>> crease_edges(const TriMesh& mesh, double angle_degrees) {
  return find_creases(mesh, angle_degrees, nullptr);
}

CreaseStatistics crease_statistics(const TriMesh& mesh, double angle_degrees) {
  CreaseStatistics s;
  const std::vector<std::array<uint32_t, 2>> creases =
      find_creases(mesh, angle_degrees, &s.mesh_edges);
  s.edges = creases.size();
  std::vector<uint32_t> degree(mesh.positions.size(), 0);
  for (const auto& [a, b] : creases) ++degree[a], ++degree[b];
  for (uint32_t d : degree) {
    s.ends += d == 1;
    s.corners += d >= 3;
  }
  return s;
}

double automatic_crease_angle(const TriMesh& mesh) {
  return automatic_crease_angle(crease_statistics(mesh, kAutoCreaseAngle));
}

double automatic_crease_angle(const CreaseStatistics& s) {
  return s.edges >= kMinAutoCreaseEdges && s.end_share() <= kMaxAutoCreaseEnds ? kAutoCreaseAngle
                                                                               : 0.0;
}

}  // namespace srwave
