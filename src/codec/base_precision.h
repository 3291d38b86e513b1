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

// The candidate bits with the least gain * (squared error of Draco's grid on the base vertices)
// + slope * (Draco bytes), where the slope (distortion per byte) and the gain come from the
// allocation `a` of the streams' `curves` at the file's budget. The error is weighted as the
// coefficients' is: its normal third by 1, its tangential two thirds by tangent_weight^2.
// `h` and `positions` are the caller's SR mesh and `current` its base as encode_base_mesh coded
// it (its size is reused; its bits are returned if Draco codes no candidate). `chosen_bytes`, if
// given, receives Draco's bytes of the choice when they were coded here (else it is left empty).
int choose_base_position_bits(const SrHierarchy& h, std::span<const Vec3d> positions,
                              std::span<const RdCurve> curves, const Allocation& a,
                              const EncodedBase& current, double tangent_weight,
                              std::vector<uint8_t>* chosen_bytes = nullptr);

}  // namespace srwave::codec
