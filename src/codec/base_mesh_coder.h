// The base mesh chunk: the coarsest level coded with Draco (Edgebreaker connectivity,
// parallelogram-predicted quantised positions). Draco reorders vertices and faces, so the
// encoder adopts the decoded base as the decoder will see it and maps its whole SR hierarchy
// onto the hierarchy built from that base.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/mesh.h"
#include "srwave/result.h"
#include "srwave/vec3.h"

namespace srwave::codec {

struct EncodedBase {
  std::vector<uint8_t> bytes;           // Draco
  int position_bits = 0;                // what was used (raised when vertices would merge)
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
};
DracoBase draco_base(const SrHierarchy& h, std::span<const Vec3d> positions);

// Codes the base of `h` (positions in `h` order) at `position_bits` (raised by 2 up to 24 while
// two base vertices share a quantisation cell). `previous`, an earlier result for the same `h`
// and positions, gives up its hierarchy and map when Draco orders the new base like its base
// (they are what building them again would give). `coded`, when not empty, is Draco's coding of
// this base at `position_bits` (a caller that has it spares a run).
Result<EncodedBase> encode_base_mesh(const SrHierarchy& h, std::span<const Vec3d> positions,
                                     int position_bits, EncodedBase* previous = nullptr,
                                     std::vector<uint8_t> coded = {});

struct DecodedBase {
  SrHierarchy hierarchy;
  std::vector<Vec3d> base_positions;
};

// Decodes the chunk and builds `levels` of subdivision on it. The declared counts must match
// what Draco returns; more than `max_faces` finest faces is a kLimit error (before allocating).
Result<DecodedBase> decode_base_mesh(std::span<const uint8_t> bytes, uint32_t vertices,
                                     uint32_t faces, int levels, uint64_t max_faces);

}  // namespace srwave::codec
