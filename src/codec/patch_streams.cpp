// Stream layouts, stream decoding and reconstruction (patch_streams.h).
#include "codec/patch_streams.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <optional>

#include "hierarchy/fresh_array.h"

namespace srwave::codec {

namespace {
// A vertex's first free pair of neighbour slots, given that it is on at most two faces of its
// parent level and a face writes its first slot before its second: the first pair while its
// first slot is empty.
uint32_t* free_pair(uint32_t* row) {
  return row + (row[0] == 0 ? 0 : 2);
}
}  // namespace

void fill_all_neighbours(const SrHierarchy& h, uint32_t* rows) {
  const uint32_t first = h.vertex_count[0];
  auto put = [rows](uint32_t entry, uint32_t a, uint32_t b) {
    uint32_t* pair = free_pair(rows + size_t{kTreeNeighbours} * entry);
    pair[0] = a, pair[1] = b;
  };
  for (int j = 0; j < h.levels(); ++j) {
    const uint32_t* odd = h.edge_vertex[j].data();  // per halfedge 3 f + k of level j
    for (size_t f = 0; f < h.face_count[j]; ++f, odd += 3) {
      const uint32_t e0 = odd[0] - first, e1 = odd[1] - first, e2 = odd[2] - first;
      put(e0, e1 + 1, e2 + 1), put(e1, e0 + 1, e2 + 1), put(e2, e0 + 1, e1 + 1);
    }
  }
}

std::vector<StreamLayout> stream_layouts(const SrHierarchy& h, const PatchTransform& t) {
  const uint32_t first = h.vertex_count[0], end = h.total_vertex_count();
  // Stream slot: 0 global, 1 border, 2 + p patch p.
  // Branch-free: s + 2 wraps the global (2^32 - 1) and border (2^32 - 2) streams to 1 and 0.
  static_assert(kGlobalStream + 2 == 1 && kBorderStream + 2 == 0);
  const uint32_t* const stream = t.vertex_stream.data();
  auto slot_of = [stream](uint32_t v) -> uint32_t {
    const uint32_t s = stream[v];
    return (s + 2) ^ static_cast<uint32_t>(s >= kBorderStream);
  };
  std::vector<StreamLayout> slots(2 + size_t{t.patch_count});
  slots[0].id = kGlobalStream;
  slots[1].id = kBorderStream;
  for (uint32_t p = 0; p < t.patch_count; ++p) slots[2 + p].id = p;
  // Sized once, then filled in id order (coarse to fine): a stream's entries are its vertices,
  // one run per level (its layout, without make_layout's pass over the entries).
  const int levels = h.levels();
  std::vector<uint32_t> fill(slots.size(), 0);
  std::vector<uint32_t> level_fill(slots.size() * (levels + 1), 0);  // [slot][level]
  for (int j = 1; j <= levels; ++j)
    for (uint32_t v = h.first_odd(j); v < h.vertex_count[j]; ++v)
      ++level_fill[slot_of(v) * (levels + 1) + j];
  for (size_t s = 0; s < slots.size(); ++s) {
    Layout& layout = slots[s].layout;
    for (int j = 1; j <= levels; ++j) {
      const uint32_t count = level_fill[s * (levels + 1) + j];
      if (count == 0) continue;
      layout.runs.push_back({fill[s], fill[s] + count, static_cast<uint8_t>(j)});
      layout.max_level = j;
      fill[s] += count;
    }
    layout.present.assign(layout.max_level + 1, false);
    for (const Run& r : layout.runs) layout.present[r.level] = true;
  }
  for (size_t s = 0; s < slots.size(); ++s) {
    srwave::detail::reserve_fresh(slots[s].vertices, fill[s]);
    slots[s].vertices.resize(fill[s]);
    srwave::detail::assign_fresh(slots[s].tree.parent, fill[s], kNoParent);
    srwave::detail::reserve_fresh(slots[s].tree.level, fill[s]);
    slots[s].tree.level.resize(fill[s]);
    fill[s] = 0;
  }
  std::vector<uint32_t> local_index;
  srwave::detail::assign_fresh(local_index, end - first, 0u);
  for (int j = 1; j <= h.levels(); ++j)
    for (uint32_t v = h.first_odd(j); v < h.vertex_count[j]; ++v) {
      StreamLayout& s = slots[slot_of(v)];
      const uint32_t k = fill[&s - slots.data()]++;
      local_index[v - first] = k;
      s.vertices[k] = v;
      s.tree.level[k] = static_cast<uint8_t>(j);
    }
  // Parents by coefficient_tree's rule (codec.h); a parent in another stream is none. An odd
  // vertex of level j + 1 on an edge of level j with one odd end (half of a coarser edge) has
  // that end as its parent.
  auto link = [&](uint32_t v, uint32_t parent) {
    const uint32_t slot = slot_of(v);
    if (slot_of(parent) == slot)
      slots[slot].tree.parent[local_index[v - first]] = local_index[parent - first];
  };
  for (int j = 1; j < h.levels(); ++j) {
    const uint32_t odd = h.first_odd(j);
    for (uint32_t v = h.first_odd(j + 1); v < h.vertex_count[j + 1]; ++v) {
      const auto& [a, b] = h.parent(v);
      if (a >= odd && b >= odd) continue;  // inside a coarse face: below
      link(v, a >= odd ? a : b);
    }
  }
  // The edges with two odd ends are those of the centre children (m0, m1, m2) of the faces of
  // level j - 1: each parallels a coarse edge, whose odd vertex is the parent (child 4f + 3,
  // halfedge k: the third vertex of the centre face).
  for (int j = 1; j < h.levels(); ++j) {
    const uint32_t* coarse = h.edge_vertex[j - 1].data();
    const uint32_t* fine = h.edge_vertex[j].data();
    for (size_t f = 0; f < h.face_count[j - 1]; ++f) {
      const uint32_t* m = coarse + 3 * f;
      const uint32_t* centre = fine + 3 * (4 * f + 3);
      link(centre[0], m[2]);
      link(centre[1], m[0]);
      link(centre[2], m[1]);
    }
  }
  // Neighbours by coefficient_tree's rule (codec.h), in the same stream only: the others are
  // decoded independently.
  std::vector<uint32_t*> neighbours(slots.size());
  for (size_t k = 0; k < slots.size(); ++k) {
    CoefficientTree& tree = slots[k].tree;
    srwave::detail::assign_fresh(tree.neighbours, size_t{kTreeNeighbours} * tree.size(), 0u);
    neighbours[k] = tree.neighbours.data();
  }
  // One stream with every odd vertex (one patch, no borders: the usual single-cluster file): its
  // entries are the vertices in id order, the whole tree's rows.
  const auto whole = std::find(fill.begin(), fill.end(), end - first);
  if (whole != fill.end()) fill_all_neighbours(h, neighbours[whole - fill.begin()]);
  // Else face by face, each vertex gets those of the face's two others in its stream (a or b, 0
  // when in another stream).
  auto add = [&](uint32_t slot, uint32_t entry, uint32_t a, uint32_t b) {
    uint32_t* pair = free_pair(neighbours[slot] + size_t{kTreeNeighbours} * entry);
    pair[0] = a ? a : b;
    pair[1] = a ? b : 0;
  };
  for (int j = 0; j < h.levels() && whole == fill.end(); ++j) {
    const uint32_t* odd = h.edge_vertex[j].data();
    for (size_t f = 0; f < h.face_count[j]; ++f, odd += 3) {
      const uint32_t s0 = slot_of(odd[0]), s1 = slot_of(odd[1]), s2 = slot_of(odd[2]);
      const uint32_t e0 = local_index[odd[0] - first], e1 = local_index[odd[1] - first],
                     e2 = local_index[odd[2] - first];
      add(s0, e0, s1 == s0 ? e1 + 1 : 0, s2 == s0 ? e2 + 1 : 0);
      add(s1, e1, s0 == s1 ? e0 + 1 : 0, s2 == s1 ? e2 + 1 : 0);
      add(s2, e2, s0 == s2 ? e0 + 1 : 0, s1 == s2 ? e1 + 1 : 0);
    }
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
  // One decoder state per thread, sized once for the largest stream and reused.
  size_t largest = 0;
  for (const StreamLayout& l : layouts) largest = std::max(largest, l.vertices.size());
  tbb::enumerable_thread_specific<PlaneState> scratch([largest] {
    PlaneState s;
    s.reserve(largest);
    return s;
  });
  tbb::parallel_for(size_t{0}, layouts.size(), [&](size_t s) {
    const StreamLayout& layout = layouts[s];
    if (bytes[s].empty()) return;  // nothing received: zeros
    // The stream's coefficients go straight to their vertices' entries.
    auto decoded = decode_coefficients_into(layout.tree, bytes[s], quantizer, layout.vertices,
                                            local, scratch.local(), &layout.layout);
    if (!decoded) {
      errors[s] = decoded.error();
      return;
    }
    out[s] = {decoded->bytes_read, decoded->complete_planes, decoded->complete};
  });
  for (size_t s = 0; s < layouts.size(); ++s)
    if (errors[s]) return *errors[s];
  return out;
}

std::vector<Vec3d> component_weights(std::span<const double> level_weights, double tangent_weight) {
  std::vector<Vec3d> out;
  for (double w : level_weights) out.push_back({w, w * tangent_weight, w * tangent_weight});
  return out;
}

std::vector<Vec3d> inverse_component_weights(std::span<const Vec3d> weights) {
  std::vector<Vec3d> out;
  for (const Vec3d& w : weights) out.push_back({1.0 / w.x, 1.0 / w.y, 1.0 / w.z});
  return out;
}

std::vector<Vec3d> reconstruct_positions(
    const SrHierarchy& h, const PatchTransform& transform, const Stencils& stencils,
    std::span<const Vec3d> base_positions, std::span<const Vec3d> local,
    std::span<const Vec3d> weights, const LiftingOptions& lifting, std::vector<Vec3d> scratch) {
  // The largest fresh allocation of a decode (24 bytes per SR vertex), unless the caller's
  // scratch has the room. Zero past the base either way (the normal sums rely on it).
  std::vector<Vec3d> data = std::move(scratch);
  data.clear();
  if (data.capacity() < h.total_vertex_count()) {
    data = {};
    srwave::detail::reserve_fresh(data, h.total_vertex_count());
  }
  data.resize(h.total_vertex_count());
  std::copy(base_positions.begin(), base_positions.end(), data.begin());
  CodecFrames frames(h, transform);
  const std::vector<Vec3d> inverse = inverse_component_weights(weights);
  // The decoded details are mostly zero at low rates: their frames are not made.
  struct DecodedDetails {
    const SrHierarchy& h;
    const Vec3d* local;
    bool vertex(uint32_t v) const { return local[v] != Vec3d{}; }
    bool level(int j) const {
      return std::any_of(local + h.first_odd(j), local + h.vertex_count[j],
                         [](const Vec3d& l) { return l != Vec3d{}; });
    }
  };
  reconstruct_levels(
      h, stencils, frames, data,
      [&](int j, uint32_t v, const LocalFrame& f) {
        const Vec3d l = local[v], s = inverse[j - 1];
        return from_local(f, {l.x * s.x, l.y * s.y, l.z * s.z});
      },
      lifting, /*zeroed=*/true, DecodedDetails{h, local.data()});
  return data;
}

}  // namespace srwave::codec
