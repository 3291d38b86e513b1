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
// while they fit the budget; a stream whose next segment does not fit is closed, so the cut of
// every stream stays on its hull and the choice is Lagrangian-optimal for the budget it uses.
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
  uint64_t bytes = 0;
  double distortion = 0;
};

// The best cuts within `budget` bytes (UINT64_MAX: everything).
Allocation allocate(std::span<const RdCurve> curves, uint64_t budget);

// Splits the taken segments into at most `layers` quality layers by slope (geometric thresholds
// between the steepest and the flattest). Returns per layer, per stream, the cut point at the end
// of the layer; a stream's cuts do not decrease from layer to layer.
std::vector<std::vector<uint32_t>> quality_layers(std::span<const RdCurve> curves,
                                                  const Allocation& allocation, int layers);

}  // namespace srwave::codec
