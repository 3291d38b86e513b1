// Rate-distortion allocation over embedded streams (rate_allocation.h).
#include "codec/rate_allocation.h"

#include <algorithm>
#include <cmath>

namespace srwave::codec {

std::vector<uint32_t> lower_hull(const RdCurve& c) {
  std::vector<uint32_t> hull{0};
  for (uint32_t i = 1; i < c.bytes.size(); ++i) {
    if (c.distortion[i] >= c.distortion[hull.back()]) continue;  // no gain: never a cut
    if (c.bytes[i] == c.bytes[hull.back()]) {
      if (hull.back() == 0) continue;  // "no data" stays the first point
      hull.pop_back();                 // same rate, less distortion
    }
    // Drop points that lie on or above the segment from their predecessor to i.
    while (hull.size() >= 2) {
      const uint32_t a = hull[hull.size() - 2], b = hull.back();
      const double slope_ab = (c.distortion[a] - c.distortion[b]) / double(c.bytes[b] - c.bytes[a]);
      const double slope_ai = (c.distortion[a] - c.distortion[i]) / double(c.bytes[i] - c.bytes[a]);
      if (slope_ai >= slope_ab)
        hull.pop_back();
      else
        break;
    }
    hull.push_back(i);
  }
  return hull;
}

std::vector<Segment> sorted_segments(std::span<const RdCurve> curves) {
  std::vector<Segment> segments;
  for (uint32_t s = 0; s < curves.size(); ++s) {
    const RdCurve& c = curves[s];
    const std::vector<uint32_t> hull = lower_hull(c);
    for (size_t k = 1; k < hull.size(); ++k) {
      const uint64_t bytes = c.bytes[hull[k]] - c.bytes[hull[k - 1]];
      const double gain = c.distortion[hull[k - 1]] - c.distortion[hull[k]];
      segments.push_back({s, hull[k], bytes ? gain / double(bytes) : INFINITY, bytes});
    }
  }
  // Slopes decrease along each hull, so a stable sort keeps every stream's segments in order.
  std::stable_sort(segments.begin(), segments.end(),
                   [](const Segment& a, const Segment& b) { return a.slope > b.slope; });
  return segments;
}

Allocation allocate(std::span<const RdCurve> curves, uint64_t budget, uint64_t min_partial) {
  return allocate(curves, sorted_segments(curves), budget, min_partial);
}

Allocation allocate(std::span<const RdCurve> curves, std::span<const Segment> segments,
                    uint64_t budget, uint64_t min_partial) {
  Allocation out;
  out.cut.assign(curves.size(), 0);
  const Segment* first_rejected = nullptr;
  for (const Segment& seg : segments) {
    if (seg.bytes > budget - out.bytes) {
      first_rejected = &seg;
      break;
    }
    out.bytes += seg.bytes;
    out.cut[seg.stream] = seg.to_point;
    out.taken.push_back(seg);
  }
  for (uint32_t s = 0; s < curves.size(); ++s) out.distortion += curves[s].distortion[out.cut[s]];
  if (first_rejected && budget - out.bytes >= min_partial) {
    out.partial_stream = first_rejected->stream;
    out.partial_bytes = budget - out.bytes;
    out.bytes = budget;
    out.distortion -= first_rejected->slope * double(out.partial_bytes);
  }
  return out;
}

std::vector<std::vector<uint64_t>> quality_layers(std::span<const RdCurve> curves,
                                                  const Allocation& a, int layers) {
  layers = std::max(layers, 1);
  std::vector<std::vector<uint64_t>> cuts(layers, std::vector<uint64_t>(curves.size(), 0));
  // Thresholds in log slope between the steepest finite and the flattest taken segment.
  double hi = 0, lo = INFINITY;
  for (const Segment& s : a.taken)
    if (std::isfinite(s.slope) && s.slope > 0)
      hi = std::max(hi, s.slope), lo = std::min(lo, s.slope);
  const double span = hi > lo ? std::log(hi / lo) : 0;
  std::vector<uint64_t> current(curves.size(), 0);
  int layer = 0;
  for (const Segment& s : a.taken) {
    int l = layers - 1;
    if (span > 0 && std::isfinite(s.slope) && s.slope > 0)
      l = std::clamp(static_cast<int>(std::log(hi / s.slope) / span * layers), 0, layers - 1);
    else if (!std::isfinite(s.slope))
      l = 0;
    // Segments come by decreasing slope, so layers never go back.
    l = std::max(l, layer);
    for (; layer < l; ++layer) cuts[layer] = current;
    current[s.stream] = curves[s.stream].bytes[s.to_point];
  }
  if (a.partial_stream != UINT32_MAX) current[a.partial_stream] += a.partial_bytes;
  for (; layer < layers; ++layer) cuts[layer] = current;
  return cuts;
}

}  // namespace srwave::codec
