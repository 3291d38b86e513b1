// Base mesh chunk: Draco coding and the map from the encoder's hierarchy to the decoder's.
#include "codec/base_mesh_coder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "codec/arithmetic_coder.h"
#include "mesh/little_endian.h"
#include "srwave/draco_mesh.h"

namespace srwave::codec {
namespace {

struct FaceMatch {
  uint32_t face;
  uint8_t rotation;  // decoded corner k is corner (k + rotation) % 3 of the encoder's face
};

// For every point, the first point at its position.
std::vector<uint32_t> first_at_position(std::span<const Vec3d> points) {
  std::vector<uint32_t> order(points.size());
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    const Vec3d &p = points[a], &q = points[b];
    return std::tie(p.x, p.y, p.z, a) < std::tie(q.x, q.y, q.z, b);
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<uint32_t> first(points.size());
  for (size_t i = 0; i < order.size(); ++i)
    first[order[i]] =
        i > 0 && points[order[i]] == points[order[i - 1]] ? first[order[i - 1]] : order[i];
  return first;
}

// Nearest encoder base vertex of every decoded vertex, through a hash grid of cell `cell`.
// Where several encoder vertices share the nearest position, the faces decide: a decoded face
// whose corners' positions are those of a single encoder face (in order) is that face, and one
// whose two other corners are matched names the third. Fails when two decoded vertices pick the
// same one, one finds none within `cell`, or the faces leave a tie.
Result<std::vector<uint32_t>> match_vertices(std::span<const Vec3d> original,
                                             std::span<const Tri> original_faces,
                                             std::span<const Vec3d> decoded,
                                             std::span<const Tri> decoded_faces, double cell) {
  auto key_of = [cell](const Vec3d& p, int dx, int dy, int dz) {
    const auto c = [cell](double x, int d) {
      return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / cell)) + d) & 0x1FFFFF;
    };
    return c(p.x, dx) | c(p.y, dy) << 21 | c(p.z, dz) << 42;
  };
  const Error ambiguous{ErrorCode::kInvalidMesh, "base vertices closer than the quantisation step"};
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  for (uint32_t i = 0; i < original.size(); ++i) grid[key_of(original[i], 0, 0, 0)].push_back(i);
  std::vector<uint32_t> match(decoded.size(), UINT32_MAX);
  // The nearest input position of every decoded vertex, as the first input vertex there.
  std::vector<uint32_t> nearest(decoded.size(), UINT32_MAX);
  std::vector<bool> taken(original.size(), false);
  // Decoded vertices whose nearest input vertex shares its position with others: the faces
  // decide among them below.
  std::vector<uint32_t> tied;
  for (uint32_t i = 0; i < decoded.size(); ++i) {
    double best = cell * cell;
    uint32_t copies = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(key_of(decoded[i], dx, dy, dz));
          if (it == grid.end()) continue;
          for (uint32_t o : it->second) {
            const double d = squared_norm(original[o] - decoded[i]);
            if (d > best) continue;
            if (match[i] != UINT32_MAX && original[o] == original[match[i]]) {
              ++copies;  // another input vertex at the nearest position
              match[i] = std::min(match[i], o);
            } else {
              best = d, match[i] = o, copies = 1;
            }
          }
        }
    if (match[i] == UINT32_MAX) return ambiguous;
    nearest[i] = match[i];
    if (copies > 1) {
      tied.push_back(i);
      match[i] = UINT32_MAX;
      continue;
    }
    if (taken[match[i]]) return ambiguous;
    taken[match[i]] = true;
  }
  if (tied.empty()) return match;
  // Input faces by their corners' positions (the first input vertex at each), in each of their
  // three rotations; UINT32_MAX where two faces share them.
  const std::vector<uint32_t> first_at = first_at_position(original);
  auto position_key = [](uint32_t a, uint32_t b, uint32_t c) { return std::array{a, b, c}; };
  std::map<std::array<uint32_t, 3>, uint32_t> by_positions;  // -> 3 * face + rotation
  for (uint32_t f = 0; f < original_faces.size(); ++f) {
    const Tri& t = original_faces[f];
    std::array<uint32_t, 3> at{};
    for (int k = 0; k < 3; ++k) at[k] = first_at[t[k]];
    for (uint32_t r = 0; r < 3; ++r) {
      auto [it, fresh] =
          by_positions.emplace(position_key(at[r], at[(r + 1) % 3], at[(r + 2) % 3]), 3 * f + r);
      if (!fresh) it->second = UINT32_MAX;
    }
  }
  // An input face (a, b, c) is the only one with the directed edge a -> b: a decoded face with
  // two matched corners names its third among the tied input vertices.
  std::unordered_map<uint64_t, uint32_t> third;
  for (const Tri& t : original_faces)
    for (int k = 0; k < 3; ++k) third[uint64_t{t[k]} << 32 | t[(k + 1) % 3]] = t[(k + 2) % 3];
  auto assign = [&](uint32_t d, uint32_t o) {
    if (match[d] == o) return true;
    if (match[d] != UINT32_MAX || taken[o] ||
        !(squared_norm(original[o] - decoded[d]) <= cell * cell))
      return false;
    match[d] = o;
    taken[o] = true;
    return true;
  };
  for (bool progress = true; progress;) {
    progress = false;
    for (const Tri& t : decoded_faces) {
      if (match[t[0]] != UINT32_MAX && match[t[1]] != UINT32_MAX && match[t[2]] != UINT32_MAX)
        continue;
      auto it = by_positions.find(position_key(nearest[t[0]], nearest[t[1]], nearest[t[2]]));
      if (it != by_positions.end() && it->second != UINT32_MAX) {
        const Tri& o = original_faces[it->second / 3];
        const uint32_t r = it->second % 3;
        for (uint32_t k = 0; k < 3; ++k)
          if (!assign(t[k], o[(r + k) % 3])) return ambiguous;
        progress = true;
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = match[t[k]], b = match[t[(k + 1) % 3]], c = t[(k + 2) % 3];
        if (a == UINT32_MAX || b == UINT32_MAX || match[c] != UINT32_MAX) continue;
        auto named = third.find(uint64_t{a} << 32 | b);
        if (named == third.end() || !assign(c, named->second)) return ambiguous;
        progress = true;
      }
    }
  }
  for (uint32_t i : tied)
    if (match[i] == UINT32_MAX) return ambiguous;  // a part with only tied vertices
  return match;
}

// Walks both hierarchies face by face: children of matched faces match with the same rotation
// (the canonical child order is symmetric under rotating the parent's corners).
std::vector<uint32_t> map_hierarchy(const SrHierarchy& from, const SrHierarchy& to,
                                    std::span<const uint32_t> base_match,
                                    std::vector<FaceMatch> faces) {
  std::vector<uint32_t> source(to.total_vertex_count());
  std::copy(base_match.begin(), base_match.end(), source.begin());
  for (int j = 0; j < to.levels(); ++j) {
    const std::vector<uint32_t>& to_edge = to.edge_vertex[j];
    const std::vector<uint32_t>& from_edge = from.edge_vertex[j];
    for (size_t f = 0; f < faces.size(); ++f) {
      const FaceMatch m = faces[f];
      for (int k = 0; k < 3; ++k)
        source[to_edge[3 * f + k]] = from_edge[3 * size_t(m.face) + (k + m.rotation) % 3];
    }
    if (j + 1 == to.levels()) break;
    std::vector<FaceMatch> next(4 * faces.size());
    for (size_t f = 0; f < faces.size(); ++f) {
      const FaceMatch m = faces[f];
      for (int c = 0; c < 4; ++c)
        next[4 * f + c] = {4 * m.face + (c < 3 ? (c + m.rotation) % 3 : 3), m.rotation};
    }
    faces = std::move(next);
  }
  return source;
}

Result<std::vector<FaceMatch>> match_faces(std::span<const Tri> original,
                                           std::span<const Tri> decoded,
                                           std::span<const uint32_t> vertex_match) {
  auto sorted = [](Tri t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  std::map<Tri, uint32_t> index;
  for (uint32_t f = 0; f < original.size(); ++f) index.emplace(sorted(original[f]), f);
  std::vector<FaceMatch> match(decoded.size());
  for (size_t f = 0; f < decoded.size(); ++f) {
    const Tri mapped = {vertex_match[decoded[f][0]], vertex_match[decoded[f][1]],
                        vertex_match[decoded[f][2]]};
    auto it = index.find(sorted(mapped));
    if (it == index.end())
      return make_error(ErrorCode::kUnsupported, "Draco changed the base mesh connectivity");
    const Tri& o = original[it->second];
    int rotation = -1;
    for (int r = 0; r < 3 && rotation < 0; ++r)
      if (o[r] == mapped[0] && o[(r + 1) % 3] == mapped[1] && o[(r + 2) % 3] == mapped[2])
        rotation = r;
    if (rotation < 0)
      return make_error(ErrorCode::kUnsupported, "Draco flipped a base face's orientation");
    match[f] = {it->second, static_cast<uint8_t>(rotation)};
  }
  return match;
}

// The refinement's values go through a binary tree of 2^(k+2) - 1 models (node 1 the root),
// each value as m + 2^(k+1) in k + 2 bits from the highest.
struct RefinementModels {
  explicit RefinementModels(int bits) : bits(bits + 2), tree(size_t{1} << (bits + 2)) {}
  int bits;
  std::vector<BitModel> tree;
};

// Draco's part and the refinement's of a version-6 chunk with refinement: u32 Draco length, the
// Draco stream, the refinement (the rest).
Result<std::pair<std::span<const uint8_t>, std::span<const uint8_t>>> split_chunk(
    std::span<const uint8_t> bytes) {
  if (bytes.size() < 4) return make_error(ErrorCode::kCorrupt, "base mesh chunk too short");
  const auto draco = le::get<uint32_t>(bytes.data());
  if (draco > bytes.size() - 4)
    return make_error(
        ErrorCode::kCorrupt,
        fmt::format("base mesh: Draco part of {} bytes in a chunk of {}", draco, bytes.size()));
  return std::pair{bytes.subspan(4, draco), bytes.subspan(4 + draco)};
}

// Moves every vertex along its normal by its value times the step (the same arithmetic on both
// sides).
void apply_normal_refinement(std::span<Vec3d> positions, std::span<const Vec3d> normals,
                             std::span<const int32_t> values, float step) {
  for (size_t i = 0; i < positions.size(); ++i)
    positions[i] += (double(values[i]) * double(step)) * normals[i];
}

Result<std::vector<int32_t>> decode_normal_refinement(std::span<const uint8_t> bytes,
                                                      std::span<const Vec3d> normals, int bits) {
  RefinementModels m(bits);
  ArithmeticDecoder decoder(bytes);
  std::vector<int32_t> values(normals.size(), 0);
  const int32_t offset = int32_t{1} << (bits + 1);
  for (size_t i = 0; i < normals.size(); ++i) {
    if (normals[i] == Vec3d{}) continue;
    uint32_t node = 1;
    for (int b = 0; b < m.bits; ++b) node = 2 * node + decoder.decode(m.tree[node]);
    if (decoder.stopped() || decoder.corrupt())
      return make_error(ErrorCode::kCorrupt, "base mesh: the normal refinement is cut or corrupt");
    values[i] = static_cast<int32_t>(node - (1u << m.bits)) - offset;
  }
  return values;
}

}  // namespace

std::vector<Vec3d> vertex_normals(std::span<const Vec3d> positions,
                                  std::span<const Tri> triangles) {
  std::vector<Vec3d> normals(positions.size());
  for (const Tri& t : triangles) {
    const Vec3d n = cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    for (uint32_t v : t) normals[v] += n;
  }
  for (Vec3d& n : normals) n = normalized(n);
  return normals;
}

int32_t normal_refinement_value(double r, double step, int bits) {
  const double limit = std::ldexp(1.0, bits + 1);
  return static_cast<int32_t>(std::clamp(std::round(r / step), -limit, limit - 1));
}

std::vector<uint8_t> encode_normal_refinement(std::span<const int32_t> values, int bits) {
  RefinementModels m(bits);
  ArithmeticEncoder coder;
  const int32_t offset = int32_t{1} << (bits + 1);
  for (int32_t v : values) {
    const auto u = static_cast<uint32_t>(v + offset);
    uint32_t node = 1;
    for (int b = m.bits - 1; b >= 0; --b) {
      const bool bit = (u >> b) & 1;
      coder.encode(bit, m.tree[node]);
      node = 2 * node + bit;
    }
  }
  return coder.finish();
}

DracoBase draco_base(const SrHierarchy& h, std::span<const Vec3d> positions) {
  DracoBase b;
  b.mesh.positions.assign(positions.begin(), positions.begin() + h.base_vertex_count());
  b.mesh.triangles = h.base_triangles;
  b.box = bounding_box(b.mesh.positions);
  const Vec3d extent = b.box.max - b.box.min;
  b.range = std::max({extent.x, extent.y, extent.z, 1e-300});
  return b;
}

Result<EncodedBase> encode_base_mesh(const SrHierarchy& h, std::span<const Vec3d> positions,
                                     int position_bits, int normal_bits, EncodedBase* previous,
                                     std::vector<uint8_t> coded) {
  if (normal_bits < 0 || normal_bits > kMaxBaseNormalBits)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("base normal bits must be in [0, {}]", kMaxBaseNormalBits));
  const DracoBase grid = draco_base(h, positions);
  const TriMesh& base = grid.mesh;
  Error last{ErrorCode::kInvalidMesh, "no attempt"};
  for (int bits = position_bits; bits <= kMaxBasePositionBits; bits += kBaseBitsRaise) {
    auto bytes = bits == position_bits && !coded.empty()
                     ? Result<std::vector<uint8_t>>(std::move(coded))
                     : draco_encode(base, {.position_bits = bits});
    if (!bytes) return bytes.error();
    auto decoded = draco_decode(*bytes);
    if (!decoded) return decoded.error();
    if (decoded->vertex_count() != base.vertex_count() ||
        decoded->face_count() != base.face_count()) {
      last = make_error(ErrorCode::kUnsupported, "Draco changed the base mesh's size");
      continue;
    }
    const double step = grid.step(bits);
    auto vertex_match = match_vertices(base.positions, base.triangles, decoded->positions,
                                       decoded->triangles, grid.match_radius(bits));
    if (!vertex_match) {
      last = vertex_match.error();
      continue;
    }
    // A match the faces contradict (two positions within the radius): finer bits may part them.
    auto face_match = match_faces(base.triangles, decoded->triangles, *vertex_match);
    if (!face_match) {
      last = face_match.error();
      continue;
    }
    const auto vertices = static_cast<uint32_t>(decoded->vertex_count());
    EncodedBase out;
    out.bytes = std::move(bytes.value());
    out.draco_bytes = out.bytes.size();
    out.position_bits = bits;
    out.base_positions = std::move(decoded->positions);
    if (normal_bits > 0) {
      out.normal_bits = normal_bits;
      out.normal_step = normal_refinement_step(step, normal_bits);
      const std::vector<Vec3d> normals = vertex_normals(out.base_positions, decoded->triangles);
      // Vertices without a normal code nothing (the decoder skips them too).
      std::vector<int32_t> values(vertices, 0), coded_values;
      for (uint32_t i = 0; i < vertices; ++i) {
        if (normals[i] == Vec3d{}) continue;
        const Vec3d offset = base.positions[(*vertex_match)[i]] - out.base_positions[i];
        values[i] = normal_refinement_value(dot(offset, normals[i]), out.normal_step, normal_bits);
        coded_values.push_back(values[i]);
      }
      apply_normal_refinement(out.base_positions, normals, values, out.normal_step);
      const std::vector<uint8_t> refinement = encode_normal_refinement(coded_values, normal_bits);
      std::string length;
      le::put<uint32_t>(length, static_cast<uint32_t>(out.draco_bytes));
      out.bytes.insert(out.bytes.begin(), length.begin(), length.end());
      out.bytes.insert(out.bytes.end(), refinement.begin(), refinement.end());
    }
    // The hierarchy depends on the decoded faces only, the map on them and the vertex match.
    if (previous && decoded->triangles == previous->hierarchy.base_triangles &&
        previous->source_vertex.size() >= vertex_match->size() &&
        std::equal(vertex_match->begin(), vertex_match->end(), previous->source_vertex.begin())) {
      out.hierarchy = std::move(previous->hierarchy);
      out.source_vertex = std::move(previous->source_vertex);
      out.kept_previous = true;
      return out;
    }
    auto hierarchy = build_hierarchy(decoded->triangles, vertices, h.levels(), "decoded base mesh");
    if (!hierarchy) return hierarchy.error();
    out.source_vertex = map_hierarchy(h, *hierarchy, *vertex_match, std::move(face_match.value()));
    out.hierarchy = std::move(hierarchy.value());
    return out;
  }
  return make_error(last.code,
                    fmt::format("cannot code the base mesh with Draco: {}", last.message));
}

Result<DecodedBase> decode_base_mesh(std::span<const uint8_t> bytes, uint32_t vertices,
                                     uint32_t faces, int levels, uint64_t max_faces,
                                     int normal_bits, float normal_step) {
  if (levels < 0 || levels > kMaxLevels || uint64_t{faces} > (max_faces >> (2 * levels)))
    return make_error(ErrorCode::kLimit,
                      fmt::format("{} base faces and {} levels exceed the limit of {} faces", faces,
                                  levels, max_faces));
  if (normal_bits < 0 || normal_bits > kMaxBaseNormalBits ||
      (normal_bits > 0 && !(std::isfinite(normal_step) && normal_step > 0)))
    return make_error(ErrorCode::kCorrupt,
                      fmt::format("base mesh: normal refinement of {} bits and step {}",
                                  normal_bits, normal_step));
  std::span<const uint8_t> refinement;
  if (normal_bits > 0) {
    auto parts = split_chunk(bytes);
    if (!parts) return parts.error();
    bytes = parts->first;
    refinement = parts->second;
  }
  auto mesh = draco_decode(bytes);
  if (!mesh) return make_error(ErrorCode::kCorrupt, "base mesh: " + mesh.error().message);
  if (mesh->vertex_count() != vertices || mesh->face_count() != faces)
    return make_error(
        ErrorCode::kCorrupt,
        fmt::format("base mesh has {} vertices and {} faces, the header says {} and {}",
                    mesh->vertex_count(), mesh->face_count(), vertices, faces));
  auto hierarchy = build_hierarchy(mesh->triangles, vertices, levels, "base mesh");
  if (!hierarchy) return make_error(ErrorCode::kCorrupt, hierarchy.error().message);
  if (normal_bits > 0) {
    const std::vector<Vec3d> normals = vertex_normals(mesh->positions, mesh->triangles);
    auto values = decode_normal_refinement(refinement, normals, normal_bits);
    if (!values) return values.error();
    apply_normal_refinement(mesh->positions, normals, *values, normal_step);
  }
  return DecodedBase{std::move(hierarchy.value()), std::move(mesh->positions)};
}

}  // namespace srwave::codec
