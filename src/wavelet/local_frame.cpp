// Local frames of the odd vertices and per-level coefficient statistics.
#include <algorithm>
#include <cmath>

#include "srwave/wavelet.h"

namespace srwave {
namespace {

// Adds the area-weighted normal of every face of `level` (its id f, corners t) to the odd
// vertices on its edges, faces in id order: the canonical children (hierarchy.h) walked down
// from each base face, so no per-level face array is built.
void add_face_normals(const SrHierarchy& h, int j, int level, uint32_t f, const Tri& t,
                      std::span<const Vec3d> positions, std::vector<Vec3d>& normal,
                      uint32_t first) {
  const uint32_t* m = h.edge_vertex[j].data() + 3 * size_t{f};
  if (j == level) {
    const Vec3d n = cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    for (int k = 0; k < 3; ++k) normal[m[k] - first] += n;
    return;
  }
  const uint32_t c = 4 * f;  // fits: faces of any level number at most kMaxFaces = 2^31
  add_face_normals(h, j + 1, level, c, {t[0], m[0], m[2]}, positions, normal, first);
  add_face_normals(h, j + 1, level, c + 1, {m[0], t[1], m[1]}, positions, normal, first);
  add_face_normals(h, j + 1, level, c + 2, {m[2], m[1], t[2]}, positions, normal, first);
  add_face_normals(h, j + 1, level, c + 3, {m[0], m[1], m[2]}, positions, normal, first);
}

}  // namespace

std::vector<LocalFrame> local_frames(const SrHierarchy& h, int level,
                                     std::span<const Vec3d> positions) {
  const uint32_t first = h.first_odd(level), count = h.odd_count(level);
  std::vector<Vec3d> normal(count);
  // Faces of level - 1 add their area-weighted normal to the odd vertices on their edges.
  for (uint32_t f = 0; f < h.base_triangles.size(); ++f)
    add_face_normals(h, 0, level - 1, f, h.base_triangles[f], positions, normal, first);
  std::vector<LocalFrame> frames(count);
  for (uint32_t i = 0; i < count; ++i) {
    const auto& [a, b] = h.parent(first + i);
    const Vec3d n = normalized(normal[i]);
    const Vec3d edge = positions[b] - positions[a];
    Vec3d t = normalized(edge - dot(edge, n) * n);
    if (squared_norm(t) == 0)
      t = normalized(cross(n, std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
    frames[i] = {n, t, cross(n, t)};
  }
  return frames;
}

std::vector<LevelStatistics> coefficient_statistics(const SrHierarchy& h,
                                                    std::span<const Vec3d> positions,
                                                    std::span<const Vec3d> coefficients) {
  std::vector<LevelStatistics> stats;
  for (int j = 1; j <= h.levels(); ++j) {
    const std::vector<LocalFrame> frames = local_frames(h, j, positions);
    LevelStatistics s;
    s.level = j;
    s.count = h.odd_count(j);
    double sum = 0, sum_sq = 0, normal_sq = 0;
    for (uint32_t i = 0; i < s.count; ++i) {
      const Vec3d& d = coefficients[h.first_odd(j) + i];
      const double n = norm(d);
      sum += n;
      sum_sq += n * n;
      s.max_norm = std::max(s.max_norm, n);
      const double dn = dot(d, frames[i].normal);
      normal_sq += dn * dn;
    }
    if (s.count) {
      s.mean_norm = sum / s.count;
      s.rms_norm = std::sqrt(sum_sq / s.count);
    }
    s.normal_energy_share = sum_sq > 0 ? normal_sq / sum_sq : 1.0;
    stats.push_back(s);
  }
  return stats;
}

}  // namespace srwave
