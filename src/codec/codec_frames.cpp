// Codec frames: local_frames with border vertices anchored to global data (codec_frames.h).
#include "codec/codec_frames.h"

#include <cmath>

namespace srwave::codec {

CodecFrames::CodecFrames(const SrHierarchy& h, const PatchTransform& t) : h_(h), c_(t.level) {
  if (c_ + 2 > h.levels()) return;
  const uint32_t first = h.first_odd(c_ + 2), end = h.total_vertex_count();
  const uint32_t anchor_first = h.first_odd(c_ + 1);
  anchor_.assign(end - first, UINT32_MAX);
  for (uint32_t v = first; v < end; ++v) {
    if (t.vertex_stream[v] != kBorderStream) continue;
    // A border edge is half of a coarser border edge: its finer end is the odd one.
    const auto& [a, b] = h.parent(v);
    const uint32_t odd_end = std::max(a, b);
    if (odd_end < first)
      anchor_[v - first] = odd_end >= anchor_first ? odd_end : UINT32_MAX;
    else
      anchor_[v - first] = anchor_[odd_end - first];
  }
}

std::vector<LocalFrame> CodecFrames::level_frames(int level, std::span<const Vec3d> positions) {
  std::vector<LocalFrame> frames = local_frames(h_, level, positions);
  if (level == c_ + 1) {
    anchor_normal_.resize(frames.size());
    for (size_t i = 0; i < frames.size(); ++i) anchor_normal_[i] = frames[i].normal;
  }
  if (level < c_ + 2 || anchor_.empty()) return frames;
  const uint32_t first = h_.first_odd(level), base = h_.first_odd(c_ + 2);
  const uint32_t anchor_first = h_.first_odd(c_ + 1);
  for (uint32_t i = 0; i < frames.size(); ++i) {
    const uint32_t anchor = anchor_[first + i - base];
    if (anchor == UINT32_MAX) continue;
    const Vec3d n = anchor_normal_[anchor - anchor_first];
    const auto& [a, b] = h_.parent(first + i);
    const Vec3d edge = positions[b] - positions[a];
    Vec3d t = normalized(edge - dot(edge, n) * n);
    if (squared_norm(t) == 0)
      t = normalized(cross(n, std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
    frames[i] = {n, t, cross(n, t)};
  }
  return frames;
}

}  // namespace srwave::codec
