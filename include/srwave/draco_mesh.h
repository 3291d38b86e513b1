// Draco wrapper: codes a triangle mesh's positions and triangles with Google's Draco library
// (Debian libdraco-dev 1.5.5). Used by the codec for the base mesh and as the peer codec of
// rate-distortion comparisons and benchmarks. Colours are not coded. The draco::Mesh is built
// by hand, one point per input vertex, so Draco never merges vertices that share a position
// (only its file readers and TriangleSoupMeshBuilder deduplicate; the encoder does not).
//
// Based on: Google Draco (github.com/google/draco); its Edgebreaker connectivity coder after
// J. Rossignac, "Edgebreaker: connectivity compression for triangle meshes", IEEE TVCG 1999;
// its parallelogram position prediction after C. Touma, C. Gotsman, "Triangle mesh
// compression", Graphics Interface 1998.
//
// Quantisation (both methods). Draco works on the float32 coordinates: R = the largest side of
// their bounding box (1 if all points coincide), origin = its min corner, and each coordinate
// becomes q = floor((c - min) (2^b - 1) / R + 0.5), decoded as q R / (2^b - 1) + min. So every
// decoded coordinate is within R / (2 (2^b - 1)) (<= R / 2^b) of the input, plus float32
// rounding (a few ulps of max |c| + R). The decoded floats are returned as doubles.
// Beyond about 16 bits Draco's encoder adds time and memory that double with every bit, about
// the same for any mesh size (it fills integer tables sized by the quantised range). Measured
// with Edgebreaker on a 128-vertex torus: 20 bits 30 ms, 24 bits 0.5 s and 130 MB, 27 bits 5 s
// and 1 GB, 29 bits 22 s and 4 GB, 30 bits over 100 s and 20 GB (it failed under a 12 GB
// limit: kLimit). Decoding stays fast. Keep position_bits at or below about 24.
//
// What is preserved (measured on Draco 1.5.5, pinned by tests/test_draco.cpp):
// - preserve_order = true (MESH_SEQUENTIAL_ENCODING): vertex order, face order and the order of
//   each face's indices are kept exactly, and so are unreferenced vertices, repeated-index
//   (degenerate) faces, duplicate faces and non-manifold configurations; draco_encode checks
//   the counts Draco reports. Cost: 5-15x the Edgebreaker size on the CGAL samples (the
//   indices are stored raw, 1-2 bytes each, or delta + entropy coded; the smaller is kept).
// - preserve_order = false (Edgebreaker): vertices and faces are renumbered in traversal
//   order; each face keeps its orientation (its indices may be rotated). On an
//   edge-manifold mesh (with or without boundary) the vertex and face counts are kept and the
//   faces map one to one to the input's. But unreferenced vertices and faces with a repeated
//   index are dropped, and non-manifold configurations (a duplicate face, a face oriented
//   against its neighbours, an edge of 3+ faces, a bowtie vertex) are split: the decoded mesh
//   has extra vertices at the same positions. So counts are not a reliable correspondence;
//   a caller that needs the input numbering must use preserve_order.
//
// Robustness of draco_decode: it never throws. On about 175,000 corrupted streams of six small
// meshes (every prefix, every single-bit flip, bytes set to 0x00/0x7f/0x80/0xff, 1-4 random
// bytes, random garbage with and without a valid Draco header; run under valgrind too) Draco
// 1.5.5 never crashed, hung, read out of bounds or allocated much; declared counts up to 2^32 - 1
// in the header are rejected before allocating. It does, however, return meshes that are not
// valid: faces referencing points past the point count (its sequential decoder does not check
// them) and meshes without a position attribute. This wrapper checks both, plus finite
// positions. A corrupted stream can still decode to a valid but wrong mesh: the codec must
// CRC-check the bytes before decoding them.
//
// Draco quirk worked around: with "compress_connectivity" its sequential decoder rejects a
// stream that has fewer than 3 bytes per face after the counts (a size check meant for raw
// indices), which the compressed stream of a regular mesh (a plane grid) often has. Such a
// stream is padded with zeros, which the decoder ignores, and kept only if it then decodes.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "srwave/mesh.h"
#include "srwave/result.h"

namespace srwave {

struct DracoOptions {
  int position_bits = 14;       // quantisation bits of positions, 1..30 (Draco's limit)
  int speed = 0;                // Draco encoding and decoding speed: 0 (best compression) .. 10
  bool preserve_order = false;  // true: sequential coding, keeps vertex and face order and
                                // counts; false: Edgebreaker (smaller, renumbers, see above)
};

// Codes positions and triangles. kInvalidArgument for options out of range; kInvalidMesh for
// a mesh without vertices or triangles, a non-finite coordinate (or one beyond the float
// range), an index out of range; kLimit past 2^31 / 3 vertices or triangles.
Result<std::vector<uint8_t>> draco_encode(const TriMesh& mesh, const DracoOptions& options = {});

// Decodes a stream of draco_encode (or any Draco mesh with a float position attribute). Never
// throws; on garbage or truncated input it returns kParse (Draco rejected the stream) or
// kCorrupt (Draco decoded something that is not a valid mesh), with a one-line message. A
// success has at least one triangle, indices in range and finite positions; colours are empty.
Result<TriMesh> draco_decode(std::span<const uint8_t> bytes);

}  // namespace srwave
