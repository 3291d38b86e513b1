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

// choose_base_precision without a budget (the whole stream).
inline constexpr int64_t kNoCoefficientBudget = INT64_MAX;

inline constexpr int kBasePositionBitsCandidates[] = {8, 9, 10, 11, 12, 14, 16};

// The normal refinement bits that balance the tangent weight τ: the tangential error counts τ^2,
// so its step may be 1/τ times the normal's (round(log2(1/τ)), 0 for τ = 1).
int balanced_normal_bits(double tangent_weight);

struct BasePrecision {
  int position_bits = 0;  // Draco's
  int normal_bits = 0;    // the refinement's (0: none)
};

// The candidate (Draco bits, refinement bits) with the least predicted distortion: gain *
// (weighted squared error of the base vertices) + the distortion of the coefficients' best
// allocation in the bytes the candidate leaves (`coefficient_room`: the budget minus the fixed
// part with the current base; the `curves` of the current coding stand for every candidate's).
// The gain is that of the base's spread through the synthesis: 2 G_J where details are cut
// (they would absorb it, and the coded coarse details spend bytes on it), else 1, or G_J with
// the `lifted` transform (whose details never absorb it). Without a budget
// (kNoCoefficientBudget) the least gain * error + slope * (chunk bytes), where the slope
// (distortion per byte) and the gain come from the allocation `a`. The error is
// weighted as the coefficients' is: its normal part by 1, its tangential part by
// tangent_weight^2 plus a bend term for the tilt of the vertex's faces (the normals of the input
// base; base_precision.cpp). Candidates: `position_bits` (empty: all of
// kBasePositionBitsCandidates) times `normal_bits`. `h` and `positions` are the caller's SR
// mesh and `current` its base as encode_base_mesh coded it (its size is reused; its precision is
// returned if Draco codes no candidate, and when no candidate lowers the cost by more than
// 0.1 dB of the file's distortion: another precision means coding every coefficient again).
// `chosen_bytes`, if given, receives Draco's bytes of the choice when they were coded here
// (else it is left empty). `streams_whole`: every curve is its whole stream's (none was stopped
// early for the budget); else an allocation that takes every coded byte still cuts a stream.
BasePrecision choose_base_precision(const SrHierarchy& h, std::span<const Vec3d> positions,
                                    std::span<const RdCurve> curves, bool streams_whole,
                                    const Allocation& a, int64_t coefficient_room,
                                    const EncodedBase& current, double tangent_weight, bool lifted,
                                    std::span<const int> position_bits,
                                    std::span<const int> normal_bits,
                                    std::vector<uint8_t>* chosen_bytes = nullptr);

}  // namespace srwave::codec
