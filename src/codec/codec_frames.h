// Local frames as the codec uses them, and the level-by-level reconstruction shared by the
// encoder (closed loop at full rate) and the decoder.
//
// Frames come from the reconstruction of the coarser levels, never from the original, so the
// decoder recomputes them exactly (Khodakovsky et al. 2000 do the same). One exception keeps
// patches independent: a border vertex of level j > c + 1 lies on a border edge whose two faces
// belong to two patches, so its normal would depend on the neighbouring patch. Its normal is
// instead that of its anchor, the odd vertex of level c + 1 on the level-c edge it descends from
// (whose frame uses level-c faces: global data); the tangent is still its own parent edge.
#pragma once

#include <tbb/parallel_for.h>

#include <cstdint>
#include <span>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/patch.h"
#include "srwave/wavelet.h"

namespace srwave::codec {

class CodecFrames {
 public:
  CodecFrames(const SrHierarchy& h, const PatchTransform& transform);

  // Frames of the odd vertices of `level` from `positions` of levels < level. Call for levels
  // 1..J in order (level c + 1 records the anchors' normals).
  std::vector<LocalFrame> level_frames(int level, std::span<const Vec3d> positions);

 private:
  const SrHierarchy& h_;
  int c_;
  std::vector<uint32_t> anchor_;      // per odd vertex id - first_odd(c + 2): anchor, or UINT32_MAX
  std::vector<Vec3d> anchor_normal_;  // per odd vertex of level c + 1
};

// data = [base positions | anything]; level by level, frames are computed, the entries of the
// level's odd vertices set to detail(level, v, frame) (a displacement in the global frame), and the
// level synthesised. Afterwards data holds the positions of every level.
template <class Detail>
void reconstruct_levels(const SrHierarchy& h, const Stencils& stencils, CodecFrames& frames,
                        std::span<Vec3d> data, Detail&& detail, const LiftingOptions& lifting) {
  for (int j = 1; j <= h.levels(); ++j) {
    const std::vector<LocalFrame> f = frames.level_frames(j, data);
    const uint32_t first = h.first_odd(j);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, h.odd_count(j), 4096),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        for (uint32_t i = r.begin(); i < r.end(); ++i)
                          data[first + i] = detail(j, first + i, f[i]);
                      });
    synthesize_level(h, stencils, j, data, lifting);
  }
}

}  // namespace srwave::codec
