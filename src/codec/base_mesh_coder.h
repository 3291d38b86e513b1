// The base mesh chunk: the coarsest level coded with Draco (Edgebreaker connectivity,
// parallelogram-predicted quantised positions). Draco reorders vertices and faces, so the
// encoder adopts the decoded base as the decoder will see it and maps its whole SR hierarchy
// onto the hierarchy built from that base.
//
// Since container version 6 the chunk may add a *normal refinement*: Draco's grid is coarse and
// each vertex then moves along its normal (of the Draco-decoded base) by a multiple of a finer
// step. The surface moves with the normal error and barely with the tangential one (the
// coefficients' tangent weight, docs/codec.md step 5), so k refinement bits give the normal the
// precision of Draco at bits + k for about k + 0.3 bits a vertex, where Draco would spend 3k.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "srwave/format.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh.h"
#include "srwave/result.h"
#include "srwave/vec3.h"

namespace srwave::codec {

// Normal refinement bits above Draco's grid: at most format::kMaxBaseNormalBits (its values fit
// in k + 2 bits).
using format::kMaxBaseNormalBits;

struct EncodedBase {
  std::vector<uint8_t> bytes;           // the chunk: Draco, then the refinement if any
  size_t draco_bytes = 0;               // Draco's part of `bytes`
  int position_bits = 0;                // what was used (raised when vertices would merge)
  int normal_bits = 0;                  // refinement bits k (0: none)
  float normal_step = 0;                // refinement step: Draco's step / 2^k, as stored (f32)
  SrHierarchy hierarchy;                // the decoder's hierarchy
  std::vector<uint32_t> source_vertex;  // per vertex of `hierarchy`: vertex of the input one
  std::vector<Vec3d> base_positions;    // decoded (quantised) base positions, decoder order
  bool kept_previous = false;           // hierarchy and source_vertex taken from `previous`
};

// The base (level 0) of an SR mesh as Draco codes it, and Draco's quantisation grid: a cube of
// side `range` (the largest extent of `box`) from the box's corner, step range / (2^bits - 1).
struct DracoBase {
  TriMesh mesh;
  BoundingBox box;
  double range = 0;
  double step(int bits) const { return range / static_cast<double>((uint64_t{1} << bits) - 1); }
  // How far a decoded vertex may lie from its original: within half a step on each axis, so
  // within one step in space, plus the rounding of Draco's float32 output (its dequantisation
  // rounds a few times, each by up to an ulp of the largest coordinate; 16 ulps is ample, and
  // exceeds the step of a fine grid far from the origin).
  double match_radius(int bits) const {
    const double largest =
        std::max({std::abs(box.min.x), std::abs(box.min.y), std::abs(box.min.z),
                  std::abs(box.max.x), std::abs(box.max.y), std::abs(box.max.z)});
    return step(bits) + 16 * largest * std::numeric_limits<float>::epsilon();
  }
  // The grid point p rounds to, in steps from the box's corner on each axis.
  std::array<int64_t, 3> cell(const Vec3d& p, int bits) const {
    const double s = step(bits);
    return {std::llround((p.x - box.min.x) / s), std::llround((p.y - box.min.y) / s),
            std::llround((p.z - box.min.z) / s)};
  }
  // p minus the grid point it rounds to.
  Vec3d rounding_error(const Vec3d& p, int bits) const {
    const double s = step(bits);
    const std::array<int64_t, 3> c = cell(p, bits);
    return {p.x - box.min.x - double(c[0]) * s, p.y - box.min.y - double(c[1]) * s,
            p.z - box.min.z - double(c[2]) * s};
  }
};
// encode_base_mesh raises Draco's bits by this step, up to the maximum, while two base vertices
// would share a cell.
inline constexpr int kBaseBitsRaise = 2, kMaxBasePositionBits = 24;
DracoBase draco_base(const SrHierarchy& h, std::span<const Vec3d> positions);

// Unit area-weighted vertex normals of a mesh ((0, 0, 0) where they cancel). Both sides compute
// them from the Draco-decoded base with this function, so they agree bit for bit.
std::vector<Vec3d> vertex_normals(std::span<const Vec3d> positions, std::span<const Tri> triangles);

// The refinement value of a normal offset r for `step` and k bits: round(r / step), clamped to
// the [-2^(k+1), 2^(k+1)) the chunk can hold (|r| <= sqrt(3)/2 Draco steps needs |m| < 0.87 2^k
// + 1).
int32_t normal_refinement_value(double r, double step, int bits);
// The refinement step of k bits on Draco's grid step, as the header stores it (f32).
inline float normal_refinement_step(double draco_step, int bits) {
  return static_cast<float>(draco_step / std::ldexp(1.0, bits));
}
// The refinement's bytes: the values range coded through a binary tree of adaptive models.
std::vector<uint8_t> encode_normal_refinement(std::span<const int32_t> values, int bits);

// Codes the base of `h` (positions in `h` order) at `position_bits` (raised by 2 up to 24 while
// two base vertices share a quantisation cell), with `normal_bits` of normal refinement (0:
// none). `previous`, an earlier result for the same `h` and positions, gives up its hierarchy
// and map when Draco orders the new base like its base (they are what building them again
// would give). `coded`, when not empty, is Draco's coding of this base at `position_bits` (a
// caller that has it spares a run).
Result<EncodedBase> encode_base_mesh(const SrHierarchy& h, std::span<const Vec3d> positions,
                                     int position_bits, int normal_bits = 0,
                                     EncodedBase* previous = nullptr,
                                     std::vector<uint8_t> coded = {});

struct DecodedBase {
  SrHierarchy hierarchy;
  std::vector<Vec3d> base_positions;
};

// Decodes the chunk and builds `levels` of subdivision on it. The declared counts must match
// what Draco returns; more than `max_faces` finest faces is a kLimit error (before allocating).
// `normal_bits` and `normal_step` are the codec header's (0: a chunk of Draco alone).
Result<DecodedBase> decode_base_mesh(std::span<const uint8_t> bytes, uint32_t vertices,
                                     uint32_t faces, int levels, uint64_t max_faces,
                                     int normal_bits = 0, float normal_step = 0);

}  // namespace srwave::codec
