// Post-compression rate-distortion optimisation over embedded streams.
//
// Based on: D. Taubman, "High performance scalable image compression with EBCOT", IEEE TIP 9,
// 2000, section IV (truncation points on the lower convex hull of each code-block's
// rate-distortion curve, a common slope threshold, quality layers); Y. Shoham, A. Gersho,
// "Efficient bit allocation for an arbitrary set of quantizers", IEEE TASSP 1988 (Lagrangian
// allocation).
//
// Each stream offers cut points (bytes, distortion), the first being (0, initial distortion).
// Allocation takes hull segments in order of decreasing slope (distortion removed per byte)
// while they fit the budget, then gives the bytes left to a prefix of the next segment (any
// prefix of a stream decodes). Every stream's cut is a hull point (or just past one), the
// choice is Lagrangian-optimal at every slope threshold, and it grows with the budget.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace srwave::codec {

struct RdCurve {
  std::vector<uint64_t> bytes;     // non-decreasing, bytes[0] = 0
  std::vector<double> distortion;  // distortion[0] = the stream's initial distortion
};

// Indices of the points on the lower convex hull of a curve, from point 0, with strictly
// decreasing slopes.
std::vector<uint32_t> lower_hull(const RdCurve& curve);

struct Segment {
  uint32_t stream = 0;
  uint32_t to_point = 0;  // the hull point the segment ends at (index into the curve)
  double slope = 0;       // distortion removed per byte
  uint64_t bytes = 0;     // bytes it adds
};

struct Allocation {
  std::vector<uint32_t> cut;   // per stream: chosen point (index into its curve)
  std::vector<Segment> taken;  // in order of decreasing slope
  // The bytes left over go to a prefix of the first segment that did not fit; its gain is
  // estimated linearly along the segment.
  uint32_t partial_stream = UINT32_MAX;
  uint64_t partial_bytes = 0;
  uint64_t bytes = 0;  // including the partial segment
  double distortion = 0;

  // Bytes of stream s that the allocation keeps.
  uint64_t stream_bytes(std::span<const RdCurve> curves, uint32_t s) const {
    return curves[s].bytes[cut[s]] + (s == partial_stream ? partial_bytes : 0);
  }
  // Whether it keeps every stream whole.
  bool keeps_everything(std::span<const RdCurve> curves) const {
    for (uint32_t s = 0; s < curves.size(); ++s)
      if (stream_bytes(curves, s) < curves[s].bytes.back()) return false;
    return true;
  }
};

// The best cuts within `budget` bytes (UINT64_MAX: everything); leftover bytes of at least
// `min_partial` go to a partial segment.
Allocation allocate(std::span<const RdCurve> curves, uint64_t budget, uint64_t min_partial = 16);
// The hull segments of all streams, steepest first, and the allocation over them: for many
// budgets on the same curves (the base precision choice).
std::vector<Segment> sorted_segments(std::span<const RdCurve> curves);
Allocation allocate(std::span<const RdCurve> curves, std::span<const Segment> segments,
                    uint64_t budget, uint64_t min_partial = 16);

// Splits the taken segments into at most `layers` quality layers by slope (geometric thresholds
// between the steepest and the flattest; the partial segment joins the last layer). Returns per
// layer, per stream, the bytes kept at the end of the layer; they do not decrease from layer to
// layer, and the last layer's are the allocation's.
std::vector<std::vector<uint64_t>> quality_layers(std::span<const RdCurve> curves,
                                                  const Allocation& allocation, int layers);

}  // namespace srwave::codec
