// Codec header, segmentation and distortion table payloads (docs/format.md, ".srw payloads").
#include "codec/codec_payloads.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "codec/arithmetic_coder.h"
#include "mesh/little_endian.h"
#include "srwave/format.h"
#include "srwave/hierarchy.h"
#include "srwave/segment.h"

namespace srwave::codec {
namespace {

using le::get;
using le::put;

constexpr size_t kHeaderFixedBytes = 32;

std::vector<uint8_t> to_bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

Error corrupt(const std::string& what) {
  return make_error(ErrorCode::kCorrupt, what);
}

}  // namespace

std::vector<uint8_t> write_codec_header(const CodecHeader& h) {
  std::string out;
  put<uint8_t>(out, static_cast<uint8_t>(h.levels));
  put<uint8_t>(out, static_cast<uint8_t>(h.border));
  put<uint8_t>(out, static_cast<uint8_t>(h.segmentation_level));
  put<uint8_t>(out, static_cast<uint8_t>(h.base_position_bits));
  put<double>(out, h.step);
  put<double>(out, h.rounding);
  put<uint32_t>(out, h.base_vertices);
  put<uint32_t>(out, h.base_faces);
  put<uint32_t>(out, h.reference_vertex_count);
  put<float>(out, h.tangent_weight);
  put<uint8_t>(out, static_cast<uint8_t>(h.base_normal_bits));
  put<float>(out, h.base_normal_step);
  put<uint8_t>(out, h.lifted ? 1 : 0);
  for (float w : h.level_weights) put<float>(out, w);
  return to_bytes(out);
}

Result<CodecHeader> read_codec_header(std::span<const uint8_t> bytes, uint16_t container_version) {
  // Version 3 adds the tangent weight after the fixed fields, version 6 the base mesh's normal
  // refinement (u8 bits, f32 step) after it, version 7 the transform (u8: 1 lifted) after that.
  const size_t fixed = kHeaderFixedBytes + (container_version >= 3 ? 4 : 0) +
                       (container_version >= 6 ? 5 : 0) + (container_version >= 7 ? 1 : 0);
  if (bytes.size() < fixed) return corrupt("codec header too short");
  const uint8_t* p = bytes.data();
  CodecHeader h;
  h.levels = p[0];
  if (h.levels < 1 || h.levels > kMaxLevels)
    return corrupt(fmt::format("codec header: {} levels (at most {})", h.levels, kMaxLevels));
  if (p[1] > static_cast<uint8_t>(BorderRule::kPBSym))
    return corrupt(fmt::format("codec header: unknown border rule {}", p[1]));
  h.border = static_cast<BorderRule>(p[1]);
  h.segmentation_level = p[2];
  if (h.segmentation_level >= h.levels)
    return corrupt(fmt::format("codec header: segmentation level {} of {} levels",
                               h.segmentation_level, h.levels));
  h.base_position_bits = p[3];
  h.step = get<double>(p + 4);
  h.rounding = get<double>(p + 12);
  if (!(std::isfinite(h.step) && h.step > 0) || !(h.rounding >= 0 && h.rounding <= 0.5))
    return corrupt("codec header: invalid quantiser");
  h.base_vertices = get<uint32_t>(p + 20);
  h.base_faces = get<uint32_t>(p + 24);
  h.reference_vertex_count = get<uint32_t>(p + 28);
  if (bytes.size() != fixed + 4 * size_t(h.levels))
    return corrupt(fmt::format("codec header of {} bytes for {} levels", bytes.size(), h.levels));
  if (container_version >= 3) {
    h.tangent_weight = get<float>(p + kHeaderFixedBytes);
    if (!(std::isfinite(h.tangent_weight) && h.tangent_weight >= format::kMinTangentWeight &&
          h.tangent_weight <= 1))
      return corrupt(fmt::format("codec header: tangent weight {} outside [{}, 1]",
                                 h.tangent_weight, format::kMinTangentWeight));
  }
  if (container_version >= 6) {
    h.base_normal_bits = p[kHeaderFixedBytes + 4];
    h.base_normal_step = get<float>(p + kHeaderFixedBytes + 5);
    if (h.base_normal_bits > format::kMaxBaseNormalBits ||
        (h.base_normal_bits > 0 && !(std::isfinite(h.base_normal_step) && h.base_normal_step > 0)))
      return corrupt(fmt::format("codec header: base normal refinement of {} bits, step {}",
                                 h.base_normal_bits, h.base_normal_step));
  }
  if (container_version >= 7) {
    const uint8_t transform = p[kHeaderFixedBytes + 9];
    if (transform > 1) return corrupt(fmt::format("codec header: unknown transform {}", transform));
    h.lifted = transform == 1;
  }
  for (int j = 0; j < h.levels; ++j) {
    const float w = get<float>(p + fixed + 4 * j);
    if (!(std::isfinite(w) && w > 0)) return corrupt("codec header: invalid level weight");
    h.level_weights.push_back(w);
  }
  return h;
}

// Body, range coded: per patch its cluster (equiprobable bits), then the face labels as a
// quadtree over each base face: the faces of level c descending from a face of level l are a
// contiguous range, so a node says "all one patch" (adaptive, context: l) and then its label, or
// splits into its four children; a face of level c only has its label. A label is "the same as
// the last label coded" (adaptive) or its id through a binary tree of adaptive models.
namespace {

struct LabelModels {
  explicit LabelModels(uint32_t patch_count)
      : bits(std::bit_width(patch_count - 1)), tree(size_t{1} << bits) {}
  int bits;
  std::vector<BitModel> tree;
  BitModel same_as_last;
  BitModel uniform[kMaxLevels];
  uint32_t last = 0;
};

void encode_label(ArithmeticEncoder& coder, LabelModels& m, uint32_t label) {
  const bool same = label == m.last;
  coder.encode(same, m.same_as_last);
  if (same) return;
  uint32_t node = 1;
  for (int b = m.bits - 1; b >= 0; --b) {
    const bool bit = (label >> b) & 1;
    coder.encode(bit, m.tree[node]);
    node = 2 * node + bit;
  }
  m.last = label;
}

void encode_node(ArithmeticEncoder& coder, LabelModels& m, std::span<const uint32_t> labels,
                 int depth) {
  if (depth == 0) return encode_label(coder, m, labels[0]);
  const bool uniform =
      std::all_of(labels.begin(), labels.end(), [&](uint32_t l) { return l == labels[0]; });
  coder.encode(uniform, m.uniform[depth - 1]);
  if (uniform) return encode_label(coder, m, labels[0]);
  const size_t quarter = labels.size() / 4;
  for (int c = 0; c < 4; ++c)
    encode_node(coder, m, labels.subspan(c * quarter, quarter), depth - 1);
}

// Returns false on a label no encoder writes.
bool decode_label(ArithmeticDecoder& coder, LabelModels& m, uint32_t patch_count, uint32_t& out) {
  if (coder.decode(m.same_as_last)) {
    out = m.last;
    return true;
  }
  uint32_t node = 1;
  for (int b = 0; b < m.bits; ++b) node = 2 * node + coder.decode(m.tree[node]);
  const uint32_t label = node - (uint32_t{1} << m.bits);
  if (label >= patch_count || label == m.last) return false;
  m.last = out = label;
  return true;
}

bool decode_node(ArithmeticDecoder& coder, LabelModels& m, uint32_t patch_count,
                 std::span<uint32_t> labels, int depth) {
  if (coder.stopped()) return false;
  if (depth == 0) return decode_label(coder, m, patch_count, labels[0]);
  if (coder.decode(m.uniform[depth - 1])) {
    uint32_t label = 0;
    if (!decode_label(coder, m, patch_count, label)) return false;
    std::fill(labels.begin(), labels.end(), label);
    return true;
  }
  const size_t quarter = labels.size() / 4;
  for (int c = 0; c < 4; ++c)
    if (!decode_node(coder, m, patch_count, labels.subspan(c * quarter, quarter), depth - 1))
      return false;
  return true;
}

}  // namespace

std::vector<uint8_t> write_segmentation(const SegmentationPayload& s, uint32_t base_faces) {
  std::string out;
  put<uint32_t>(out, s.patch_count);
  put<uint8_t>(out, static_cast<uint8_t>(s.clusters));
  const int cluster_bits = std::bit_width(static_cast<uint32_t>(s.clusters - 1));
  ArithmeticEncoder coder;
  for (uint8_t c : s.patch_cluster) coder.encode_raw_bits(c, cluster_bits);
  LabelModels models(s.patch_count);
  const size_t per_base = s.face_patch.size() / base_faces;
  const int depth = std::countr_zero(per_base) / 2;
  for (uint32_t f = 0; f < base_faces; ++f)
    encode_node(coder, models, std::span(s.face_patch).subspan(f * per_base, per_base), depth);
  const std::vector<uint8_t> body = coder.finish();
  std::vector<uint8_t> bytes = to_bytes(out);
  bytes.insert(bytes.end(), body.begin(), body.end());
  return bytes;
}

Result<SegmentationPayload> read_segmentation(std::span<const uint8_t> bytes, uint32_t base_faces,
                                              int level) {
  if (bytes.size() < 5) return corrupt("segmentation chunk too short");
  const uint64_t face_count = uint64_t{base_faces} << (2 * level);
  SegmentationPayload s;
  s.patch_count = get<uint32_t>(bytes.data());
  s.clusters = bytes[4];
  if (s.patch_count < 1 || s.patch_count > kMaxPatches || s.patch_count > face_count)
    return corrupt(fmt::format("segmentation: {} patches for {} faces", s.patch_count, face_count));
  if (s.clusters < 1 || s.clusters > kMaxClusters)
    return corrupt(fmt::format("segmentation: {} clusters", s.clusters));
  const int cluster_bits = std::bit_width(static_cast<uint32_t>(s.clusters - 1));
  ArithmeticDecoder coder(bytes.subspan(5));
  s.patch_cluster.resize(s.patch_count);
  for (uint8_t& c : s.patch_cluster) {
    c = static_cast<uint8_t>(coder.decode_raw_bits(cluster_bits));
    if (c >= s.clusters) return corrupt("segmentation: cluster out of range");
  }
  LabelModels models(s.patch_count);
  s.face_patch.resize(face_count);
  const size_t per_base = size_t{1} << (2 * level);
  for (uint32_t f = 0; f < base_faces; ++f)
    if (!decode_node(coder, models, s.patch_count,
                     std::span(s.face_patch).subspan(f * per_base, per_base), level))
      return corrupt("segmentation: invalid patch label");
  if (coder.stopped() || coder.corrupt())
    return corrupt("segmentation chunk is truncated or damaged");
  std::vector<bool> used(s.patch_count, false);
  for (uint32_t label : s.face_patch) used[label] = true;
  for (uint32_t p = 0; p < s.patch_count; ++p)
    if (!used[p]) return corrupt(fmt::format("segmentation: patch {} has no face", p));
  return s;
}

namespace {

// Distortions as u16: 0 for zero, else 32768 + round(256 log2 d) clamped to [1, 65535]
// (0.27 % steps over 2^-128 .. 2^128): an estimate for servers and reports, not exact data.
uint16_t distortion_code(double d) {
  if (!(d > 0)) return 0;
  const double code = 32768 + std::round(256 * std::log2(d));
  return static_cast<uint16_t>(std::clamp(code, 1.0, 65535.0));
}

double distortion_value(uint16_t code) {
  return code == 0 ? 0.0 : std::exp2((double(code) - 32768) / 256);
}

}  // namespace

std::vector<uint8_t> write_distortion_table(const DistortionTable& t) {
  std::string out;
  for (double d : t.stream_initial) put<uint16_t>(out, distortion_code(d));
  for (double d : t.after_part) put<uint16_t>(out, distortion_code(d));
  return to_bytes(out);
}

Result<DistortionTable> read_distortion_table(std::span<const uint8_t> bytes, size_t streams,
                                              size_t parts) {
  if (bytes.size() != 2 * (streams + parts))
    return corrupt(fmt::format("distortion table of {} bytes for {} streams and {} parts",
                               bytes.size(), streams, parts));
  DistortionTable t;
  for (size_t i = 0; i < streams + parts; ++i) {
    const double d = distortion_value(get<uint16_t>(bytes.data() + 2 * i));
    (i < streams ? t.stream_initial : t.after_part).push_back(d);
  }
  return t;
}

}  // namespace srwave::codec
