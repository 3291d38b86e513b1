// Local frames as the codec uses them, and the level-by-level reconstruction shared by the
// encoder (closed loop at full rate) and the decoder.
//
// Frames come from the reconstruction of the coarser levels, never from the original, so the
// decoder recomputes them exactly (Khodakovsky et al. 2000 do the same). One exception keeps
// patches independent: a border vertex of level j > c + 1 lies on a border edge whose two faces
// belong to two patches, so its normal would depend on the neighbouring patch. Its normal is
// instead that of its anchor, the odd vertex of level c + 1 on the level-c edge it descends from
// (whose frame uses level-c faces: global data); the tangent is still its own parent edge.
//
// The frames are those of local_frames (wavelet.h), computed with the same operations in the
// same order, so the results are identical to the last bit; but no frame array is built: the
// normals are summed into the level's own (not yet synthesised) entries of the data array and
// each frame is made where it is used.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "hierarchy/fresh_array.h"
#include "srwave/hierarchy.h"
#include "srwave/patch.h"
#include "srwave/wavelet.h"
#include "wavelet/lifting.h"

namespace srwave::codec {

namespace detail {
template <class Visit>
void visit_children(const SrHierarchy& h, int j, int level, uint32_t f, const Tri& t,
                    Visit& visit) {
  if (j == level) {
    visit(f, t);
    return;
  }
  const uint32_t* m = h.edge_vertex[j].data() + 3 * size_t{f};
  const uint32_t c = 4 * f;  // fits: faces of any level number at most kMaxFaces = 2^31
  const Tri children[4] = {
      {t[0], m[0], m[2]}, {m[0], t[1], m[1]}, {m[2], m[1], t[2]}, {m[0], m[1], m[2]}};
  for (uint32_t i = 0; i < 4; ++i) {
    if (j + 1 == level)  // the last step without a call per face
      visit(c + i, children[i]);
    else
      visit_children(h, j + 1, level, c + i, children[i], visit);
  }
}
}  // namespace detail

// Calls visit(f, corners) for every face f of `level` in id order, walking the canonical
// children (hierarchy.h) down from each base face: the faces of level_triangles without the array.
template <class Visit>
void for_each_face(const SrHierarchy& h, int level, Visit&& visit) {
  for (uint32_t f = 0; f < h.base_triangles.size(); ++f)
    detail::visit_children(h, 0, level, f, h.base_triangles[f], visit);
}

// The frame of an odd vertex from its normal n and its parent edge b - a (local_frames' rule).
inline LocalFrame frame_from(const Vec3d& n, const Vec3d& edge) {
  Vec3d t = normalized(edge - dot(edge, n) * n);
  if (squared_norm(t) == 0)
    t = normalized(cross(n, std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
  return {n, t, cross(n, t)};
}

class CodecFrames {
 public:
  CodecFrames(const SrHierarchy& h, const PatchTransform& transform);

  // The frames of the odd vertices of `level`, in two steps. sum_normals sets data[v] of every
  // odd vertex v of the level to the sum of the area-weighted normals of the faces of level - 1
  // on its parent edge (from the entries of levels < level); frame(level, v, data) then makes
  // v's frame from it. Call for levels 1..J in order (level c + 1 records the anchors' normals);
  // frame() may run in parallel over the vertices of a level.
  void sum_normals(int level, std::span<Vec3d> data) const;
  LocalFrame frame(int level, uint32_t v, std::span<const Vec3d> data) {
    const auto& [a, b] = h_.parent(v);
    const Vec3d edge = data[b] - data[a];
    if (level >= c_ + 2 && anchor_.size()) {
      const uint32_t anchor = anchor_[v - h_.first_odd(c_ + 2)];
      if (anchor != UINT32_MAX) return frame_from(anchor_normal_[anchor - anchor_first_], edge);
    }
    const Vec3d n = normalized(data[v]);
    if (level == c_ + 1) anchor_normal_[v - anchor_first_] = n;
    return frame_from(n, edge);
  }

 private:
  const SrHierarchy& h_;
  int c_;
  uint32_t anchor_first_ = 0;  // first_odd(c + 1)
  // Fresh memory: a decoder builds these once per file.
  srwave::detail::FreshArray<uint32_t> anchor_;  // per odd vertex id - first_odd(c + 2): anchor,
                                                 // or UINT32_MAX
  srwave::detail::FreshArray<Vec3d> anchor_normal_;  // per odd vertex of level c + 1
};

// data = [base positions | anything]; level by level, frames are computed and the entries of
// the level's odd vertices set to detail(level, v, frame) (a displacement in the global frame)
// plus their prediction: the level's synthesis in the same pass. Afterwards data holds the
// positions of every level.
template <class Detail>
void reconstruct_levels(const SrHierarchy& h, const Stencils& stencils, CodecFrames& frames,
                        std::span<Vec3d> data, Detail&& detail, const LiftingOptions& lifting) {
  for (int j = 1; j <= h.levels(); ++j) {
    frames.sum_normals(j, data);
    const uint32_t first = h.first_odd(j);
    Vec3d* const x = data.data();
    srwave::detail::predict_level(h, stencils, j, x, lifting, [&](uint32_t i, const Vec3d& p) {
      const uint32_t v = first + i;
      x[v] = detail(j, v, frames.frame(j, v, data)) + p;
    });
  }
}

}  // namespace srwave::codec
