// Stream layouts, stream decoding and reconstruction (patch_streams.h).
#include "codec/patch_streams.h"

#include <tbb/parallel_for.h>

#include <optional>

namespace srwave::codec {

std::vector<StreamLayout> stream_layouts(const SrHierarchy& h, const PatchTransform& t) {
  const uint32_t first = h.vertex_count[0], end = h.total_vertex_count();
  // Stream slot: 0 global, 1 border, 2 + p patch p.
  auto slot_of = [&](uint32_t v) -> uint32_t {
    const uint32_t s = t.vertex_stream[v];
    return s == kGlobalStream ? 0 : s == kBorderStream ? 1 : 2 + s;
  };
  std::vector<StreamLayout> slots(2 + t.patch_count);
  slots[0].id = kGlobalStream;
  slots[1].id = kBorderStream;
  for (uint32_t p = 0; p < t.patch_count; ++p) slots[2 + p].id = p;
  const CoefficientTree all = coefficient_tree(h);
  std::vector<uint32_t> local_index(end - first);
  for (uint32_t v = first; v < end; ++v) {
    StreamLayout& s = slots[slot_of(v)];
    local_index[v - first] = static_cast<uint32_t>(s.vertices.size());
    s.vertices.push_back(v);
    const uint32_t parent = all.parent[v - first];
    const bool same = parent != kNoParent && slot_of(first + parent) == slot_of(v);
    s.tree.parent.push_back(same ? local_index[parent] : kNoParent);
    s.tree.level.push_back(all.level[v - first]);
  }
  std::vector<StreamLayout> out;
  for (StreamLayout& s : slots)
    if (!s.vertices.empty()) out.push_back(std::move(s));
  return out;
}

Result<std::vector<StreamDecode>> decode_streams(std::span<const StreamLayout> layouts,
                                                 std::span<const std::span<const uint8_t>> bytes,
                                                 const QuantizerOptions& quantizer,
                                                 std::span<Vec3d> local) {
  std::vector<StreamDecode> out(layouts.size());
  std::vector<std::optional<Error>> errors(layouts.size());
  tbb::parallel_for(size_t{0}, layouts.size(), [&](size_t s) {
    const StreamLayout& layout = layouts[s];
    if (bytes[s].empty()) return;  // nothing received: zeros
    auto decoded = decode_coefficients(layout.tree, bytes[s], quantizer);
    if (!decoded) {
      errors[s] = decoded.error();
      return;
    }
    out[s] = {decoded->bytes_read, decoded->complete_planes, decoded->complete};
    for (size_t k = 0; k < layout.vertices.size(); ++k)
      local[layout.vertices[k]] = decoded->coefficients[k];
  });
  for (size_t s = 0; s < layouts.size(); ++s)
    if (errors[s]) return *errors[s];
  return out;
}

std::vector<Vec3d> reconstruct_positions(const SrHierarchy& h, const PatchTransform& transform,
                                         const Stencils& stencils,
                                         std::span<const Vec3d> base_positions,
                                         std::span<const Vec3d> local,
                                         std::span<const double> weights,
                                         const LiftingOptions& lifting) {
  std::vector<Vec3d> data(h.total_vertex_count());
  std::copy(base_positions.begin(), base_positions.end(), data.begin());
  CodecFrames frames(h, transform);
  std::vector<double> inverse(weights.size());
  for (size_t j = 0; j < weights.size(); ++j) inverse[j] = 1.0 / weights[j];
  reconstruct_levels(
      h, stencils, frames, data,
      [&](int j, uint32_t v, const LocalFrame& f) {
        return from_local(f, local[v] * inverse[j - 1]);
      },
      lifting);
  return data;
}

}  // namespace srwave::codec
