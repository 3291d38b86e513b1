// The payloads of a .srw file's fixed chunks: the codec header, the segmentation and the
// distortion table. Writer and reader of each side by side (codec_payloads.cpp); the bytes are
// specified in docs/format.md. Readers check every field against the limits before allocating
// and never read past the payload.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "srwave/patch.h"
#include "srwave/result.h"

namespace srwave::codec {

struct CodecHeader {
  int levels = 0;  // J, 1..kMaxLevels
  BorderRule border = BorderRule::kPBSym;
  int segmentation_level = 0;  // c, 0..J-1
  int base_position_bits = 0;  // Draco quantisation of the base (informative)
  double step = 0;             // quantiser step of the weighted coefficients
  double rounding = 0;         // quantiser rounding, [0, 0.5]
  uint32_t base_vertices = 0, base_faces = 0;
  uint32_t reference_vertex_count = 0;  // the user's original mesh (bits per vertex)
  std::vector<float> level_weights;     // w_j for j = 1..J, finite and > 0
  // τ: the tangent and bitangent components are coded times w_j·τ, the normal times w_j
  // (container version 3; version 2 files have none, i.e. τ = 1).
  float tangent_weight = 1;
  // The base mesh chunk's normal refinement (container version 6; none before): k bits, 0..8,
  // and its step (> 0 when k > 0), base_mesh_coder.h.
  int base_normal_bits = 0;
  float base_normal_step = 0;
  // The lifted Butterfly (update_level, wavelet.h) instead of the plain one (container version
  // 7; none before). Only in files of a single stream.
  bool lifted = false;
};
// Writes the current container version's header; reads that of `container_version` (2 to 7).
std::vector<uint8_t> write_codec_header(const CodecHeader& header);
Result<CodecHeader> read_codec_header(std::span<const uint8_t> bytes, uint16_t container_version);

struct SegmentationPayload {
  uint32_t patch_count = 0;
  int clusters = 0;
  std::vector<uint8_t> patch_cluster;  // per patch
  std::vector<uint32_t> face_patch;    // per face of the segmentation level
};
inline constexpr uint32_t kMaxPatches = 1u << 16;
// face_patch has base_faces * 4^c entries (c: the segmentation level).
std::vector<uint8_t> write_segmentation(const SegmentationPayload& segmentation,
                                        uint32_t base_faces);
Result<SegmentationPayload> read_segmentation(std::span<const uint8_t> bytes, uint32_t base_faces,
                                              int level);

// Per coefficient stream (in order of first appearance in the index) its initial distortion,
// then per coefficient chunk (index order) the distortion its stream has after it.
struct DistortionTable {
  std::vector<double> stream_initial;
  std::vector<double> after_part;
};
std::vector<uint8_t> write_distortion_table(const DistortionTable& table);
Result<DistortionTable> read_distortion_table(std::span<const uint8_t> bytes, size_t streams,
                                              size_t parts);

}  // namespace srwave::codec
