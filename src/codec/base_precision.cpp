// Automatic base precision (base_precision.h).
#include "codec/base_precision.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <vector>

#include "codec/base_mesh_coder.h"
#include "srwave/draco_mesh.h"
#include "srwave/wavelet.h"

namespace srwave::codec {

int choose_base_position_bits(const SrHierarchy& h, std::span<const Vec3d> positions,
                              std::span<const RdCurve> curves, const Allocation& a,
                              const EncodedBase& current, double tangent_weight,
                              std::vector<uint8_t>* chosen_bytes) {
  // Everything coded: the error stays on the base vertices. Else the fine details near a base
  // vertex, which would absorb its error, are mostly cut (their coded precision is coarser than
  // that error): it spreads with the synthesis gain of every level, and the coded coarse details
  // spend bytes on it, about as much again (the factor 2 is measured, before the isotropic
  // weight below: on fandisk and elephant at three rates each it picked the best of 10..16 bits
  // or one within 0.1 dB, docs/codec.md; 1 and 0.5 tried since, docs/rd_settings.md).
  bool everything = true;
  for (uint32_t s = 0; s < curves.size(); ++s)
    everything = everything && a.stream_bytes(curves, s) >= curves[s].bytes.back();
  // The allocation's distortions are of weighted coefficients, whose tangential components are
  // scaled by the tangent weight (docs/codec.md, step 5): a tangential error moves the surface
  // little. Draco's rounding error is isotropic, a third of it along the normal, so it counts
  // (1 + 2 tau^2) / 3 of its squared size. Lion-head remeshed at 9145 bytes: base 2643 -> 2195
  // bytes, vertex PSNR 71.23 -> 71.95 dB (docs/rd_settings.md).
  const double isotropic = (1 + 2 * tangent_weight * tangent_weight) / 3;
  const double gain = isotropic * (everything ? 1.0 : 2 * butterfly_synthesis_gain(h.levels()));
  const double slope = a.taken.empty() ? INFINITY : a.taken.back().slope;

  const DracoBase grid = draco_base(h, positions);
  const TriMesh& base = grid.mesh;
  const BoundingBox& box = grid.box;
  constexpr size_t kCandidates = std::size(kBasePositionBitsCandidates);
  std::array<double, kCandidates> error{};
  for (size_t i = 0; i < kCandidates; ++i) {
    // Draco rounds to a grid of step range / (2^bits - 1) from the box's corner.
    const double step = grid.step(kBasePositionBitsCandidates[i]);
    for (const Vec3d& p : base.positions)
      for (int c = 0; c < 3; ++c) {
        const double x = p[c] - box.min[c];
        const double e = x - std::round(x / step) * step;
        error[i] += e * e;
      }
  }
  // The current base's size is known, and a candidate whose error term alone costs more than
  // the best so far cannot win (slope * bytes >= 0): it needs no Draco run. Each cost is the
  // number the full search computes, and ties still go to the first candidate.
  const bool weighted = std::isfinite(slope) && slope >= 0;
  std::array<double, kCandidates> cost;
  cost.fill(INFINITY);
  std::array<bool, kCandidates> coded{};
  std::array<std::vector<uint8_t>, kCandidates> draco;
  double best_cost = INFINITY;
  auto evaluate = [&](size_t i, uint64_t bytes) {
    // No segment fits the budget: only the fixed part's size matters.
    cost[i] = std::isfinite(slope) ? gain * error[i] + slope * double(bytes) : double(bytes);
    coded[i] = true;
    best_cost = std::min(best_cost, cost[i]);
  };
  for (size_t i = 0; i < kCandidates; ++i)
    if (kBasePositionBitsCandidates[i] == current.position_bits) evaluate(i, current.bytes.size());
  for (size_t i = kCandidates; i-- > 0;) {  // finest grid (least error) first
    if (coded[i] || (weighted && gain * error[i] > best_cost)) continue;
    auto bytes = draco_encode(base, {.position_bits = kBasePositionBitsCandidates[i]});
    if (!bytes) continue;
    evaluate(i, bytes->size());
    draco[i] = std::move(bytes.value());
  }
  int best = current.position_bits;
  double chosen = INFINITY;
  for (size_t i = 0; i < kCandidates; ++i)
    if (cost[i] < chosen) {
      chosen = cost[i], best = kBasePositionBitsCandidates[i];
      if (chosen_bytes) *chosen_bytes = draco[i];
    }
  return best;
}

}  // namespace srwave::codec
