// Feature capture on the finest level (remesh_internal.h): input vertices that the refined
// surface misses by more than half an edge (a thin fin or spike, narrower than the edges, which
// no piercing along the predicted normals hits) each pull a nearby new vertex onto themselves;
// its new neighbours go to their closest input points, so the faces around it follow the
// feature's sides.
//
// Why: camel's mouth holds a fin 0.5-1 % of the diagonal deep and 0.07 % thick. At a 600-vertex
// base and 5 levels it alone set the input-to-SR RMS (7.0e-5 of the diagonal), and whether the
// base kept a vertex near it swung the floor between 77 and 85 dB across base sizes. Only moves
// that keep every face around them facing the input are made, so the flipped-face count does not
// grow. Tried and left out (docs/remesh.md): capture on every level (chaotic: the finer levels'
// repairs then flip faces elsewhere), and moves that may flip faces against the input.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "remesh_internal.h"
#include "untangle.h"

namespace srwave::remesh_detail {

namespace {

struct Missed {
  double distance;
  uint32_t input_vertex;
  uint32_t sr_face;
};

// A vertex's move with its ring: kept only where no face around the moved vertices reverses
// (against its normal before), falls below the smallest angle or points against the input.
class CaptureMove {
 public:
  CaptureMove(const std::vector<Tri>& faces, const VertexFaces& around, const TriMesh& input,
              const SurfaceIndex& input_index, uint32_t first, double min_angle_rad)
      : faces_(faces),
        around_(around),
        input_(input),
        input_index_(input_index),
        first_(first),
        min_angle_rad_(min_angle_rad) {}

  bool apply(uint32_t v, const Vec3d& target, const std::vector<uint8_t>& moved,
             std::vector<Vec3d>& x) {
    group_.assign(1, v);
    for (uint32_t o = around_.offset[v]; o < around_.offset[v + 1]; ++o)
      for (uint32_t w : faces_[around_.face[o]])
        if (w != v && w >= first_ && !moved[w]) group_.push_back(w);
    std::sort(group_.begin() + 1, group_.end());
    group_.erase(std::unique(group_.begin() + 1, group_.end()), group_.end());
    touched_.clear();
    for (uint32_t w : group_)
      for (uint32_t o = around_.offset[w]; o < around_.offset[w + 1]; ++o)
        touched_.push_back(around_.face[o]);
    std::sort(touched_.begin(), touched_.end());
    touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
    normals_.clear();
    for (uint32_t f : touched_) normals_.push_back(normal(faces_[f], x));
    saved_.clear();
    for (uint32_t w : group_) saved_.push_back(x[w]);
    x[v] = target;
    for (size_t k = 1; k < group_.size(); ++k)
      x[group_[k]] = input_index_.closest(x[group_[k]]).point;
    for (size_t k = 0; k < touched_.size(); ++k) {
      const Tri& t = faces_[touched_[k]];
      const Vec3d &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
      if (!(dot(normal(t, x), normals_[k]) > 0) || min_angle(a, b, c) < min_angle_rad_ ||
          flipped_against_input(a, b, c, input_, input_index_)) {
        for (size_t i = 0; i < group_.size(); ++i) x[group_[i]] = saved_[i];
        return false;
      }
    }
    return true;
  }
  const std::vector<uint32_t>& group() const { return group_; }

 private:
  static Vec3d normal(const Tri& t, const std::vector<Vec3d>& x) {
    return cross(x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
  }
  const std::vector<Tri>& faces_;
  const VertexFaces& around_;
  const TriMesh& input_;
  const SurfaceIndex& input_index_;
  const uint32_t first_;
  const double min_angle_rad_;
  std::vector<uint32_t> group_, touched_;
  std::vector<Vec3d> normals_, saved_;
};

}  // namespace

Captured capture_missed_features(const SrHierarchy& h, const TriMesh& input,
                                 const SurfaceIndex& input_index, const std::vector<Tri>& faces,
                                 std::vector<Vec3d>& x, double min_angle_rad) {
  Captured out;
  std::vector<uint32_t>& changed_faces = out.changed_faces;
  const int finest = h.levels();
  if (finest < 1) return out;
  const uint32_t first = h.first_odd(finest), vertices = h.vertex_count[finest];
  const VertexFaces around(faces, vertices);
  // Edge lengths before any capture: a captured vertex's long faces must not raise the
  // threshold of the input vertices it has not reached.
  std::vector<double> edge(faces.size());
  for (size_t f = 0; f < edge.size(); ++f) {
    const Tri& t = faces[f];
    edge[f] = (norm(x[t[1]] - x[t[0]]) + norm(x[t[2]] - x[t[1]]) + norm(x[t[0]] - x[t[2]])) / 3;
  }
  std::vector<uint8_t> moved(vertices, 0), face_changed(faces.size(), 0);
  CaptureMove move(faces, around, input, input_index, first, min_angle_rad);
  TriMesh sr;
  sr.triangles = faces;
  sr.positions.assign(x.begin(), x.begin() + vertices);
  auto index = SurfaceIndex::build(sr, "SR mesh");
  if (!index) return out;  // no surface to measure: nothing to capture
  std::vector<Missed> found(input.positions.size(), {0, 0, kNoIndex});
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, static_cast<uint32_t>(found.size()), 512),
                    [&](const tbb::blocked_range<uint32_t>& r) {
                      for (uint32_t u = r.begin(); u < r.end(); ++u) {
                        const SurfaceIndex::Hit hit = index->closest(input.positions[u]);
                        if (hit.distance > kCaptureEdges * edge[hit.face])
                          found[u] = {hit.distance, u, hit.face};
                      }
                    });
  std::erase_if(found, [](const Missed& m) { return m.sr_face == kNoIndex; });
  // Farthest first (ties by vertex: the result does not depend on the threads).
  std::sort(found.begin(), found.end(), [](const Missed& a, const Missed& b) {
    return a.distance != b.distance ? a.distance > b.distance : a.input_vertex < b.input_vertex;
  });
  for (const Missed& m : found) {
    const Vec3d& target = input.positions[m.input_vertex];
    const double threshold = kCaptureEdges * edge[m.sr_face];
    // Still missed? The faces no move changed are at least m.distance away (they were all
    // there when it was measured), so only the changed ones can have reached it.
    bool reached = false;
    for (size_t k = 0; k < changed_faces.size() && !reached; ++k) {
      const Tri& t = faces[changed_faces[k]];
      reached =
          norm(closest_point_on_triangle(target, x[t[0]], x[t[1]], x[t[2]]) - target) <= threshold;
    }
    if (reached) continue;
    // The new vertices around the face nearest to it (its corners' stars) that have not moved
    // yet, nearest first: the first whose move passes the checks.
    std::vector<std::pair<double, uint32_t>> options;
    for (uint32_t c : faces[m.sr_face])
      for (uint32_t o = around.offset[c]; o < around.offset[c + 1]; ++o)
        for (uint32_t v : faces[around.face[o]])
          if (v >= first && !moved[v]) options.emplace_back(squared_norm(x[v] - target), v);
    std::sort(options.begin(), options.end());
    options.erase(std::unique(options.begin(), options.end()), options.end());
    if (options.size() > kCaptureTries) options.resize(kCaptureTries);
    uint32_t best = kNoIndex;
    for (const auto& [d, v] : options)
      if (move.apply(v, target, moved, x)) {
        best = v;
        break;
      }
    if (best == kNoIndex) continue;
    moved[best] = 1;
    ++out.vertices;
    for (uint32_t w : move.group())
      for (uint32_t o = around.offset[w]; o < around.offset[w + 1]; ++o)
        if (!face_changed[around.face[o]]) {
          face_changed[around.face[o]] = 1;
          changed_faces.push_back(around.face[o]);
        }
  }
  return out;
}

}  // namespace srwave::remesh_detail
