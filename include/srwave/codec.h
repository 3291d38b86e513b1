// Embedded entropy coding of wavelet coefficient streams (the core of the .srw codec).
//
// A stream is a list of odd-vertex coefficients in their local frames (x = normal, y = tangent,
// z = bitangent; see local_frames / to_local in wavelet.h) with, per coefficient, its level and
// its parent: the coefficient one level coarser on the parent edge (Khodakovsky et al. 2000).
// Coefficients are quantised with step q (sign-magnitude, |x| / q rounded toward zero by
// default) and sent bit plane by bit plane, so any prefix of the bytes decodes to a coarser
// quantisation of the same coefficients. docs/codec.md describes the design.
//
// Based on: A. Khodakovsky, P. Schroeder, W. Sweldens, "Progressive geometry compression",
// SIGGRAPH 2000 (hierarchical significance contexts); D. Taubman, "High performance scalable
// image compression with EBCOT", IEEE TIP 2000 (significance / refinement passes, context
// modelling, truncation points with their distortion).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/result.h"
#include "srwave/vec3.h"

namespace srwave {

inline constexpr uint32_t kNoParent = UINT32_MAX;

// Slots per entry in CoefficientTree::neighbours.
inline constexpr int kTreeNeighbours = 4;

// The structure both sides know before any coefficient: parent and level of each entry, and its
// same-level neighbours for the contexts of format version 4.
struct CoefficientTree {
  std::vector<uint32_t> parent;  // index of the parent entry (< own index) or kNoParent
  std::vector<uint8_t> level;    // 1..kMaxLevels
  // kTreeNeighbours per entry: neighbour index + 1, 0 for an empty slot (any order). Empty when
  // the tree has none (then only QuantizerOptions::neighbour_contexts = false codes with it).
  std::vector<uint32_t> neighbours;
  size_t size() const { return level.size(); }
};

// The tree of all odd vertices of a hierarchy, entry i = vertex first_odd(1) + i (coarse to
// fine). Parent of odd vertex v on edge (a, b) of level j - 1: the end of (a, b) that is an odd
// vertex of level j - 1 (the edge is half of a coarser edge); if both ends are odd (an edge
// inside a coarse face), the odd vertex of the parallel coarse edge. Level-1 vertices have none.
// Neighbours of v: the odd vertices of its level on the other edges of the one or two faces of
// level j - 1 that hold its edge (two per face).
CoefficientTree coefficient_tree(const SrHierarchy& hierarchy);

// Odd-vertex coefficients of `data` (after analysis, global frame) in local frames computed from
// `positions` (levels < j for level j), in tree order.
std::vector<Vec3d> local_coefficients(const SrHierarchy& hierarchy,
                                      std::span<const Vec3d> positions,
                                      std::span<const Vec3d> data);

// Quantiser shared by encoder and decoder (a container stores it next to the stream).
struct QuantizerOptions {
  double step = 0;      // q > 0
  double rounding = 0;  // m = floor(|x| / q + rounding): 0 toward zero (dead zone), 0.5 nearest
  // How the stream is coded (not the quantiser itself, but both sides need it): true, since .srw
  // version 3, with the tangential pair decision of docs/codec.md; false for version 2 files.
  bool version3_coding = true;
  // Since version 4: the entry and sign decisions also take their context from the tree's
  // neighbours (docs/codec.md), which the tree must then have. False for older files.
  bool neighbour_contexts = true;
  // Since version 5: eight consecutive entries of a level with nothing significant, in them,
  // their parents or their neighbours, share one decision (docs/codec.md, "Quiet groups").
  bool quiet_groups = true;
};

enum class PassKind : uint8_t { kHeader = 0, kSignificance = 1, kRefinement = 2 };

// A place where the stream may be cut: after a pass of one bit plane.
struct TruncationPoint {
  int plane = 0;  // bit plane of the pass (the header: the number of planes)
  PassKind pass = PassKind::kHeader;
  uint64_t bytes = 0;               // a prefix this long decodes the pass completely
  double distortion_reduction = 0;  // squared error removed by this pass (coefficient units)
  double distortion = 0;            // squared error left after it (sum over components)
};

struct EncodedCoefficients {
  std::vector<uint8_t> bytes;
  int planes = 0;                     // bit planes coded (highest plane + 1)
  std::vector<uint8_t> level_planes;  // per level 1..max level: planes of that level
  double initial_distortion = 0;      // squared error of an all-zero reconstruction
  std::vector<TruncationPoint> truncation_points;
};

Result<EncodedCoefficients> encode_coefficients(const CoefficientTree& tree,
                                                std::span<const Vec3d> coefficients,
                                                const QuantizerOptions& quantizer);

struct DecodedCoefficients {
  std::vector<Vec3d> coefficients;  // reconstruction, local frames, tree order
  std::vector<int32_t> quantized;   // 3 per entry: signed magnitude bits known so far
  int planes = 0;                   // planes in the stream (0 if the header was cut)
  int complete_planes = 0;          // planes whose two passes were decoded completely
  bool complete = false;            // everything decoded
  bool corrupt = false;             // the bytes cannot come from the encoder (prefix kept)
  uint64_t bytes_read = 0;          // bytes the decoder looked at
};

// Decodes any prefix of an encoded stream. Errors only for an invalid tree or quantiser, or a
// header no encoder writes; a cut or damaged body gives the coarser quantisation it determines.
Result<DecodedCoefficients> decode_coefficients(const CoefficientTree& tree,
                                                std::span<const uint8_t> bytes,
                                                const QuantizerOptions& quantizer);

}  // namespace srwave
