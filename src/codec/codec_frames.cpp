// Codec frames: local_frames with border vertices anchored to global data (codec_frames.h).
#include "codec/codec_frames.h"

#include <algorithm>

#include "hierarchy/fresh_array.h"

namespace srwave::codec {

CodecFrames::CodecFrames(const SrHierarchy& h, const PatchTransform& t) : h_(h), c_(t.level) {
  if (c_ + 1 > h.levels()) return;
  anchor_first_ = h.first_odd(c_ + 1);
  anchor_normal_ = srwave::detail::FreshArray<Vec3d>(h.odd_count(c_ + 1));
  if (c_ + 2 > h.levels()) return;
  const uint32_t first = h.first_odd(c_ + 2), end = h.total_vertex_count();
  anchor_ = srwave::detail::FreshArray<uint32_t>(end - first);
  for (uint32_t v = first; v < end; ++v) {
    if (t.vertex_stream[v] != kBorderStream) continue;
    // A border edge is half of a coarser border edge: its finer end is the odd one.
    const auto& [a, b] = h.parent(v);
    const uint32_t odd_end = std::max(a, b);
    if (odd_end < first)
      anchor_[v - first] = odd_end >= anchor_first_ ? odd_end + 1 : 0;
    else
      anchor_[v - first] = anchor_[odd_end - first];
  }
}

void CodecFrames::sum_normals(int level, std::span<Vec3d> data, bool zeroed) const {
  const uint32_t first = h_.first_odd(level);
  if (!zeroed) std::fill(data.begin() + first, data.begin() + h_.vertex_count[level], Vec3d{});
  // Faces in id order, as local_frames adds them: the same sums to the last bit.
  const uint32_t* edge_vertex = h_.edge_vertex[level - 1].data();
  for_each_face(h_, level - 1, [&](uint32_t f, const Tri& t) {
    const Vec3d n = cross(data[t[1]] - data[t[0]], data[t[2]] - data[t[0]]);
    const uint32_t* m = edge_vertex + 3 * size_t{f};
    data[m[0]] += n;
    data[m[1]] += n;
    data[m[2]] += n;
  });
}

}  // namespace srwave::codec
