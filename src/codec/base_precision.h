// The automatic precision of the base mesh (docs/codec.md, encoder step 2): the allocation's own
// Lagrangian criterion applied to Draco's quantisation of the base.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "codec/base_mesh_coder.h"
#include "codec/rate_allocation.h"
#include "srwave/hierarchy.h"
#include "srwave/vec3.h"

namespace srwave::codec {

inline constexpr int kBasePositionBitsCandidates[] = {8, 9, 10, 11, 12, 14, 16};

// The normal refinement bits that balance the tangent weight τ: the tangential error counts τ^2,
// so its step may be 1/τ times the normal's (round(log2(1/τ)), 0 for τ = 1).
int balanced_normal_bits(double tangent_weight);

struct BasePrecision {
  int position_bits = 0;  // Draco's
  int normal_bits = 0;    // the refinement's (0: none)
};

// The candidate (Draco bits, refinement bits) with the least gain * (weighted squared error of
// the base vertices) + slope * (chunk bytes), where the slope (distortion per byte) and the gain
// come from the allocation `a` of the streams' `curves` at the file's budget. The error is
// weighted as the coefficients' is: its normal part by 1, its tangential part by
// tangent_weight^2 (the normals of the input base). Candidates: `position_bits` (empty: all of
// kBasePositionBitsCandidates) times `normal_bits`. `h` and `positions` are the caller's SR
// mesh and `current` its base as encode_base_mesh coded it (its size is reused; its precision is
// returned if Draco codes no candidate, and when no candidate lowers the cost by more than
// 0.1 dB of the file's distortion: another precision means coding every coefficient again).
// `chosen_bytes`, if given, receives Draco's bytes of the choice when they were coded here
// (else it is left empty).
BasePrecision choose_base_precision(const SrHierarchy& h, std::span<const Vec3d> positions,
                                    std::span<const RdCurve> curves, const Allocation& a,
                                    const EncodedBase& current, double tangent_weight,
                                    std::span<const int> position_bits,
                                    std::span<const int> normal_bits,
                                    std::vector<uint8_t>* chosen_bytes = nullptr);

}  // namespace srwave::codec
