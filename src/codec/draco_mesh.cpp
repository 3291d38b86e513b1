#include "srwave/draco_mesh.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <new>

namespace srwave {
namespace {

constexpr double kFloatMax = std::numeric_limits<float>::max();

Status check_encode_input(const TriMesh& mesh, const DracoOptions& options) {
  if (options.position_bits < 1 || options.position_bits > 30)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("draco: position_bits {} outside 1..30", options.position_bits));
  if (options.speed < 0 || options.speed > 10)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("draco: speed {} outside 0..10", options.speed));
  if (mesh.positions.empty() || mesh.triangles.empty())
    return make_error(ErrorCode::kInvalidMesh,
                      fmt::format("draco: empty mesh ({} vertices, {} triangles)",
                                  mesh.positions.size(), mesh.triangles.size()));
  // Draco stores indices and counts as int32 in places.
  constexpr size_t kMaxCount = std::numeric_limits<int32_t>::max() / 3;
  if (mesh.positions.size() > kMaxCount || mesh.triangles.size() > kMaxCount)
    return make_error(ErrorCode::kLimit,
                      fmt::format("draco: {} vertices / {} triangles exceed the limit of {}",
                                  mesh.positions.size(), mesh.triangles.size(), kMaxCount));
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3d& p = mesh.positions[i];
    for (int c = 0; c < 3; ++c) {
      // Finite doubles beyond the float range would become inf in the float attribute.
      if (!std::isfinite(p[c]) || std::abs(p[c]) > kFloatMax)
        return make_error(ErrorCode::kInvalidMesh,
                          fmt::format("draco: vertex {} has a non-finite or beyond-float "
                                      "coordinate",
                                      i));
    }
  }
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (uint32_t v : mesh.triangles[f])
      if (v >= mesh.positions.size())
        return make_error(ErrorCode::kInvalidMesh,
                          fmt::format("draco: triangle {} references vertex {} of {}", f, v,
                                      mesh.positions.size()));
  }
  return Ok{};
}

// A draco::Mesh with one float32 POSITION attribute mapped 1:1 to the points. Built by hand
// (not with TriangleSoupMeshBuilder, which deduplicates) so that every input vertex stays a
// point of its own, even when two share a position.
std::unique_ptr<draco::Mesh> to_draco(const TriMesh& mesh) {
  auto dm = std::make_unique<draco::Mesh>();
  const auto n = static_cast<uint32_t>(mesh.positions.size());
  dm->set_num_points(n);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false,
          sizeof(float) * 3, 0);
  const int att_id = dm->AddAttribute(ga, /*identity_mapping=*/true, n);
  draco::PointAttribute* att = dm->attribute(att_id);
  for (uint32_t i = 0; i < n; ++i) {
    const Vec3d& p = mesh.positions[i];
    const float xyz[3] = {static_cast<float>(p[0]), static_cast<float>(p[1]),
                          static_cast<float>(p[2])};
    att->SetAttributeValue(draco::AttributeValueIndex(i), xyz);
  }
  dm->SetNumFaces(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    dm->SetFace(draco::FaceIndex(static_cast<uint32_t>(f)),
                {draco::PointIndex(t[0]), draco::PointIndex(t[1]), draco::PointIndex(t[2])});
  }
  return dm;
}

Error corrupt(const std::string& what) {
  return make_error(ErrorCode::kCorrupt, "draco: " + what);
}

Result<TriMesh> from_draco(const draco::Mesh& dm) {
  const draco::PointAttribute* att = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (att == nullptr) return corrupt("the stream has no position attribute");
  if (att->data_type() != draco::DT_FLOAT32 || att->num_components() != 3)
    return corrupt("the position attribute is not three floats");
  const uint32_t n = dm.num_points();
  if (n == 0 || dm.num_faces() == 0) return corrupt("the decoded mesh is empty");
  // Draco sizes the buffer itself; check anyway before reading n entries through the mapping.
  if (!att->is_mapping_identity() && att->indices_map_size() < n)
    return corrupt("the position mapping is shorter than the point count");
  TriMesh out;
  out.positions.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    const draco::AttributeValueIndex vi = att->mapped_index(draco::PointIndex(i));
    if (vi.value() >= att->size()) return corrupt(fmt::format("point {} has no position", i));
    float xyz[3];
    att->GetValue(vi, xyz);
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(xyz[c])) return corrupt(fmt::format("point {} is not finite", i));
      out.positions[i][c] = xyz[c];
    }
  }
  out.triangles.resize(dm.num_faces());
  for (uint32_t f = 0; f < dm.num_faces(); ++f) {
    const draco::Mesh::Face& face = dm.face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = face[k].value();
      if (v >= n) return corrupt(fmt::format("face {} references point {} of {}", f, v, n));
      out.triangles[f][k] = v;
    }
  }
  return out;
}

size_t varint_size(size_t value) {
  size_t n = 1;
  for (; value >= 0x80; value >>= 7) ++n;
  return n;
}

bool decodes_with_counts(const std::vector<uint8_t>& bytes, const TriMesh& mesh) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  return decoded.ok() && decoded.value() != nullptr &&
         decoded.value()->num_points() == mesh.positions.size() &&
         decoded.value()->num_faces() == mesh.triangles.size();
}

}  // namespace

Result<std::vector<uint8_t>> draco_encode(const TriMesh& mesh, const DracoOptions& options) {
  SRWAVE_TRY(check_encode_input(mesh, options));
  try {
    const std::unique_ptr<draco::Mesh> dm = to_draco(mesh);
    // Sequential coding stores the indices raw or delta + entropy coded ("compress_connectivity",
    // off by default in Draco). Coded is about half the size on CGAL samples, raw about 3 %
    // smaller on small meshes, so try both and keep the smaller. Draco's decoder rejects a coded
    // stream with fewer than 3 bytes per face after the counts (a sanity check written for raw
    // indices; plane grids, for one, fail it). The decoder ignores trailing bytes, so such a
    // stream is padded with zeros up to that size; it is kept only if it then decodes.
    const int variants = options.preserve_order ? 2 : 1;
    std::vector<uint8_t> best;
    for (int variant = 0; variant < variants; ++variant) {
      draco::Encoder encoder;
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
      encoder.SetSpeedOptions(options.speed, options.speed);
      encoder.SetEncodingMethod(options.preserve_order ? draco::MESH_SEQUENTIAL_ENCODING
                                                       : draco::MESH_EDGEBREAKER_ENCODING);
      if (variant == 1) encoder.options().SetGlobalBool("compress_connectivity", true);
      encoder.SetTrackEncodedProperties(true);
      draco::EncoderBuffer buffer;
      const draco::Status status = encoder.EncodeMeshToBuffer(*dm, &buffer);
      if (!status.ok())
        return make_error(ErrorCode::kInvalidMesh,
                          fmt::format("draco: encoding failed: {}", status.error_msg_string()));
      // The sequential coder keeps both counts; fail loudly if a Draco version ever does not.
      if (options.preserve_order && (encoder.num_encoded_points() != mesh.positions.size() ||
                                     encoder.num_encoded_faces() != mesh.triangles.size()))
        return make_error(ErrorCode::kUnsupported,
                          fmt::format("draco: sequential coding kept {} of {} vertices and {} of "
                                      "{} faces",
                                      encoder.num_encoded_points(), mesh.positions.size(),
                                      encoder.num_encoded_faces(), mesh.triangles.size()));
      std::vector<uint8_t> bytes(buffer.data(), buffer.data() + buffer.size());
      if (variant == 1) {
        // Draco header (11 bytes), the face and point counts (varints), 3 bytes per face.
        const size_t needed = 11 + varint_size(mesh.triangles.size()) +
                              varint_size(mesh.positions.size()) + 3 * mesh.triangles.size();
        if (bytes.size() < needed) bytes.resize(needed, 0);
        if (bytes.size() >= best.size() || !decodes_with_counts(bytes, mesh)) continue;
      }
      best = std::move(bytes);
    }
    return best;
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::kLimit, "draco: out of memory while encoding");
  }
}

Result<TriMesh> draco_decode(std::span<const uint8_t> bytes) {
  if (bytes.empty()) return make_error(ErrorCode::kParse, "draco: empty stream");
  try {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
      return make_error(ErrorCode::kParse,
                        fmt::format("draco: {}", decoded.status().error_msg_string()));
    const std::unique_ptr<draco::Mesh>& dm = decoded.value();
    if (dm == nullptr) return corrupt("the stream holds no mesh");
    return from_draco(*dm);
  } catch (const std::exception& e) {
    // A corrupt header can declare counts that make Draco's own allocations fail.
    return corrupt(fmt::format("decoding failed ({})", e.what()));
  }
}

}  // namespace srwave
