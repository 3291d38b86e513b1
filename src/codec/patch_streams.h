// The coefficient streams of a patch transform and the reconstruction from them, shared by the
// encoder (to know what a cut stream decodes to) and the decoder.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "codec/bitplane_coder.h"
#include "codec/codec_frames.h"
#include "srwave/codec.h"
#include "srwave/patch.h"

namespace srwave::codec {

// One stream: its odd vertices in id order (coarse to fine) and their tree. A parent in another
// stream is "no parent": streams are decoded independently.
struct StreamLayout {
  uint32_t id = 0;  // kGlobalStream, kBorderStream or a patch id
  std::vector<uint32_t> vertices;
  CoefficientTree tree;
  Layout layout;  // make_layout(tree), known from the construction
};

// The neighbour rows (CoefficientTree::neighbours, entry + 1) of a tree holding every odd vertex
// of `h` in id order, written into `rows` (zeros on entry, kTreeNeighbours per odd vertex).
void fill_all_neighbours(const SrHierarchy& h, uint32_t* rows);

// Non-empty streams in file order: global, border, patches 0..P-1.
std::vector<StreamLayout> stream_layouts(const SrHierarchy& h, const PatchTransform& transform);

struct StreamDecode {
  uint64_t bytes_read = 0;
  int complete_planes = 0;
  bool complete = false;
};

// Decodes every stream from its bytes (possibly a prefix) into `local`, indexed by vertex id:
// weighted local coefficients. Only what was decoded is written: `local` must be zero on entry
// (so it stays zero where nothing was decoded). Streams run in parallel; results do not depend
// on the thread count.
Result<std::vector<StreamDecode>> decode_streams(std::span<const StreamLayout> layouts,
                                                 std::span<const std::span<const uint8_t>> bytes,
                                                 const QuantizerOptions& quantizer,
                                                 std::span<Vec3d> local);

// The factors of level j's local components (normal, tangent, bitangent), entry j - 1:
// (w_j, w_j·τ, w_j·τ) from the level weights w_j and the tangent weight τ (docs/codec.md, step 5).
std::vector<Vec3d> component_weights(std::span<const double> level_weights, double tangent_weight);
// Their reciprocals, per component: what the reconstruction multiplies by. The encoder's closed
// loop and reconstruct_positions both use these, so the two compute the same positions bit for
// bit.
std::vector<Vec3d> inverse_component_weights(std::span<const Vec3d> weights);

// Positions of every level from the base positions and the weighted local coefficients
// (`weights[j - 1]`: level j's component_weights), written into the memory of `scratch` when it
// has room (contents discarded): a caller's dead array of that size spares fresh pages.
std::vector<Vec3d> reconstruct_positions(
    const SrHierarchy& h, const PatchTransform& transform, const Stencils& stencils,
    std::span<const Vec3d> base_positions, std::span<const Vec3d> local,
    std::span<const Vec3d> weights, const LiftingOptions& lifting, std::vector<Vec3d> scratch = {});

}  // namespace srwave::codec
