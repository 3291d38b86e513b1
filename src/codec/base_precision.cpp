// Automatic base precision (base_precision.h).
#include "codec/base_precision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "codec/base_mesh_coder.h"
#include "srwave/draco_mesh.h"
#include "srwave/wavelet.h"

namespace srwave::codec {

int choose_base_position_bits(const SrHierarchy& h, std::span<const Vec3d> positions,
                              std::span<const RdCurve> curves, const Allocation& a, int fallback) {
  // Everything coded: the error stays on the base vertices. Else the fine details near a base
  // vertex, which would absorb its error, are mostly cut (their coded precision is coarser than
  // that error): it spreads with the synthesis gain of every level, and the coded coarse details
  // spend bytes on it, about as much again (the factor 2 is measured: on fandisk and elephant
  // at three rates each this picks the best of 10..16 bits or one within 0.1 dB, docs/codec.md).
  bool everything = true;
  for (uint32_t s = 0; s < curves.size(); ++s)
    everything = everything && a.stream_bytes(curves, s) >= curves[s].bytes.back();
  const double gain = everything ? 1.0 : 2 * butterfly_synthesis_gain(h.levels());
  const double slope = a.taken.empty() ? INFINITY : a.taken.back().slope;

  const DracoBase grid = draco_base(h, positions);
  const TriMesh& base = grid.mesh;
  const BoundingBox& box = grid.box;
  int best = fallback;
  double best_cost = INFINITY;
  for (int bits : kBasePositionBitsCandidates) {
    auto bytes = draco_encode(base, {.position_bits = bits});
    if (!bytes) continue;
    // Draco rounds to a grid of step range / (2^bits - 1) from the box's corner.
    const double step = grid.step(bits);
    double error = 0;
    for (const Vec3d& p : base.positions)
      for (int c = 0; c < 3; ++c) {
        const double x = p[c] - box.min[c];
        const double e = x - std::round(x / step) * step;
        error += e * e;
      }
    // No segment fits the budget: only the fixed part's size matters.
    const double cost =
        std::isfinite(slope) ? gain * error + slope * double(bytes->size()) : double(bytes->size());
    if (cost < best_cost) best_cost = cost, best = bits;
  }
  return best;
}

}  // namespace srwave::codec
