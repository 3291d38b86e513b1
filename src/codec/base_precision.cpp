// Automatic base precision (base_precision.h).
#include "codec/base_precision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "codec/base_mesh_coder.h"
#include "srwave/draco_mesh.h"
#include "srwave/wavelet.h"

namespace srwave::codec {

int balanced_normal_bits(double tangent_weight) {
  const double bits = std::round(-std::log2(tangent_weight));
  return static_cast<int>(std::clamp(bits, 0.0, double(kMaxBaseNormalBits)));
}

BasePrecision choose_base_precision(const SrHierarchy& h, std::span<const Vec3d> positions,
                                    std::span<const RdCurve> curves, const Allocation& a,
                                    const EncodedBase& current, double tangent_weight,
                                    std::span<const int> position_bits,
                                    std::span<const int> normal_bits,
                                    std::vector<uint8_t>* chosen_bytes) {
  // Everything coded: the error stays on the base vertices. Else the fine details near a base
  // vertex, which would absorb its error, are mostly cut (their coded precision is coarser than
  // that error): it spreads with the synthesis gain of every level, and the coded coarse details
  // spend bytes on it, about as much again (the factor 2 is measured: on fandisk and elephant
  // at three rates each it picked the best of 10..16 bits or one within 0.1 dB, docs/codec.md;
  // 1 and 0.5 tried since, docs/rd_settings.md).
  bool everything = true;
  for (uint32_t s = 0; s < curves.size(); ++s)
    everything = everything && a.stream_bytes(curves, s) >= curves[s].bytes.back();
  const double gain = everything ? 1.0 : 2 * butterfly_synthesis_gain(h.levels());
  const double slope = a.taken.empty() ? INFINITY : a.taken.back().slope;
  const double tau2 = tangent_weight * tangent_weight;

  const DracoBase grid = draco_base(h, positions);
  const TriMesh& base = grid.mesh;
  const std::vector<Vec3d> normals = vertex_normals(base.positions, base.triangles);
  if (position_bits.empty()) position_bits = kBasePositionBitsCandidates;

  struct Candidate {
    BasePrecision precision;
    size_t bits_index;
    double error = 0;    // weighted squared error on the base vertices
    uint64_t extra = 0;  // refinement bytes (with the Draco length)
    double cost = INFINITY;
  };
  std::vector<Candidate> candidates;
  for (size_t i = 0; i < position_bits.size(); ++i) {
    // Draco rounds to a grid of step range / (2^bits - 1) from the box's corner: the error of
    // each vertex, its normal part refined (k > 0) to a multiple of step / 2^k, as the encoder
    // would (from Draco's decoded normals, which these approximate).
    const double step = grid.step(position_bits[i]);
    for (int k : normal_bits) {
      Candidate c{{position_bits[i], k}, i};
      const double refined_step = static_cast<float>(step / std::ldexp(1.0, k));
      std::vector<int32_t> values;
      for (size_t v = 0; v < base.positions.size(); ++v) {
        Vec3d e;
        for (int d = 0; d < 3; ++d) {
          const double x = base.positions[v][d] - grid.box.min[d];
          e[d] = x - std::round(x / step) * step;
        }
        const double normal = dot(e, normals[v]), all = squared_norm(e);
        double left = normal;
        if (k > 0 && normals[v] != Vec3d{}) {
          values.push_back(normal_refinement_value(normal, refined_step, k));
          left = normal - values.back() * refined_step;
        }
        c.error += left * left + tau2 * std::max(all - normal * normal, 0.0);
      }
      if (k > 0) c.extra = 4 + encode_normal_refinement(values, k).size();
      candidates.push_back(c);
    }
  }

  // The current base's size is known, and a candidate whose error term alone costs more than
  // the best so far cannot win (slope * bytes >= 0): it needs no Draco run. Each cost is the
  // number the full search computes, and ties still go to the first candidate.
  const bool weighted = std::isfinite(slope) && slope >= 0;
  std::vector<std::vector<uint8_t>> draco(position_bits.size());
  std::vector<int64_t> draco_size(position_bits.size(), -1);
  double best_cost = INFINITY;
  auto evaluate = [&](Candidate& c) {
    const uint64_t bytes = uint64_t(draco_size[c.bits_index]) + c.extra;
    // No segment fits the budget: only the fixed part's size matters.
    c.cost = std::isfinite(slope) ? gain * c.error + slope * double(bytes) : double(bytes);
    best_cost = std::min(best_cost, c.cost);
  };
  for (size_t i = 0; i < position_bits.size(); ++i)
    if (position_bits[i] == current.position_bits) draco_size[i] = int64_t(current.draco_bytes);
  for (Candidate& c : candidates)
    if (draco_size[c.bits_index] >= 0) evaluate(c);
  for (size_t n = candidates.size(); n-- > 0;) {  // finest grid (least error) first
    Candidate& c = candidates[n];
    if (std::isfinite(c.cost) || (weighted && gain * c.error > best_cost)) continue;
    if (draco_size[c.bits_index] < 0) {
      auto bytes = draco_encode(base, {.position_bits = c.precision.position_bits});
      if (!bytes) continue;
      draco_size[c.bits_index] = int64_t(bytes->size());
      draco[c.bits_index] = std::move(bytes.value());
    }
    evaluate(c);
  }
  BasePrecision best{current.position_bits, current.normal_bits};
  double chosen = INFINITY;
  for (const Candidate& c : candidates)
    if (c.cost < chosen) {
      chosen = c.cost, best = c.precision;
      if (chosen_bytes) *chosen_bytes = draco[c.bits_index];
    }
  return best;
}

}  // namespace srwave::codec
