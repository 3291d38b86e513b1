// The base mesh chunk (src/codec/base_mesh_coder.h): Draco alone and with the normal refinement
// of container version 6. Round trips, the refinement's precision, its bytes against Draco at
// as many more bits, and every cut or damaged chunk an error.
#include <gtest/gtest.h>

#include <cmath>

#include "codec/base_mesh_coder.h"
#include "sr_test_util.h"
#include "srwave/mesh_codec.h"
#include "srwave/shapes.h"

namespace srwave::codec {
namespace {

using testing::SrMesh;

// A bumpy sphere of 642 base vertices (one subdivision level on top), off every grid.
SrMesh bumpy_base() {
  TriMesh base = shapes::sphere(3);
  for (Vec3d& p : base.positions)
    p = p * (1 + 0.1 * std::sin(5 * p.x + 0.3) * std::cos(4 * p.y - 0.2) + 0.03 * p.z);
  return testing::subdivide(base, 1, Predictor::kButterfly);
}

struct Split {
  double normal = 0, tangential = 0;  // largest offsets from the input along / across the normal
};
// Along and across the normals of `draco`, the refinement's directions.
Split offsets(const SrMesh& m, const EncodedBase& e, const EncodedBase& draco) {
  const std::vector<Vec3d> normals =
      vertex_normals(draco.base_positions, draco.hierarchy.base_triangles);
  Split s;
  for (uint32_t v = 0; v < e.base_positions.size(); ++v) {
    const Vec3d d = m.positions[e.source_vertex[v]] - e.base_positions[v];
    const double n = dot(d, normals[v]);
    s.normal = std::max(s.normal, std::abs(n));
    s.tangential = std::max(s.tangential, std::sqrt(std::max(squared_norm(d) - n * n, 0.0)));
  }
  return s;
}

// Every decoded base vertex maps to its own input vertex, below `count`.
void expect_one_to_one(const EncodedBase& e, size_t count) {
  std::vector<bool> seen(count, false);
  for (uint32_t v = 0; v < e.base_positions.size(); ++v) {
    const uint32_t source = e.source_vertex[v];
    ASSERT_LT(source, count) << v;
    EXPECT_FALSE(seen[source]) << v;
    seen[source] = true;
  }
}

// The whole codec on m at `max_bytes`: the file decodes to the encoder's reconstruction.
Result<EncodedMesh> expect_round_trip(const SrMesh& m, uint64_t max_bytes,
                                      int clusters = SegmentOptions{}.clusters) {
  EncodeOptions o;
  o.max_bytes = max_bytes;
  o.segment.clusters = clusters;
  auto e = encode_mesh(m.hierarchy, m.positions, o);
  EXPECT_TRUE(e.ok()) << e.error().message;
  if (!e) return e;
  auto d = decode_mesh(std::span(reinterpret_cast<const uint8_t*>(e->file.data()), e->file.size()));
  EXPECT_TRUE(d.ok()) << d.error().message;
  if (d) {
    EXPECT_EQ(d->positions, e->reconstruction);
  }
  return e;
}

TEST(BaseMesh, NormalRefinementRoundTripsAndRefinesTheNormalOnly) {
  const SrMesh m = bumpy_base();
  const uint32_t v = m.hierarchy.base_vertex_count();
  const auto f = static_cast<uint32_t>(m.hierarchy.base_triangles.size());
  auto draco = encode_base_mesh(m.hierarchy, m.positions, 8, 0);
  auto refined = encode_base_mesh(m.hierarchy, m.positions, 8, 3);
  auto finer = encode_base_mesh(m.hierarchy, m.positions, 11, 0);
  ASSERT_TRUE(draco.ok() && refined.ok() && finer.ok());
  EXPECT_EQ(refined->position_bits, 8);
  EXPECT_EQ(refined->normal_bits, 3);
  EXPECT_EQ(refined->draco_bytes, draco->bytes.size());

  // The decoder's positions are the encoder's, bit for bit.
  for (const EncodedBase* e : {&draco.value(), &refined.value()}) {
    auto d = decode_base_mesh(e->bytes, v, f, 1, 1u << 20, e->normal_bits, e->normal_step);
    ASSERT_TRUE(d.ok()) << d.error().message;
    ASSERT_EQ(d->base_positions.size(), e->base_positions.size());
    for (uint32_t i = 0; i < v; ++i) EXPECT_EQ(d->base_positions[i], e->base_positions[i]) << i;
  }

  // The normal offset is at most half a refinement step (and float rounding); the tangential
  // one stays Draco's, a grid step at most.
  const Split before = offsets(m, *draco, *draco), after = offsets(m, *refined, *draco);
  EXPECT_LE(after.normal, 0.5 * refined->normal_step * (1 + 1e-6));
  EXPECT_LT(after.normal, before.normal / 6);
  EXPECT_NEAR(after.tangential, before.tangential, 0.1 * before.tangential);
  // Three bits on the normal cost less than three bits on every axis.
  EXPECT_LT(refined->bytes.size(), finer->bytes.size());
  EXPECT_LT(refined->bytes.size() - draco->bytes.size(),
            (finer->bytes.size() - draco->bytes.size()) / 2);
}

// Distinct base vertices at one position (two parts touching at a point; remeshing a mesh with
// holes can make such bases): positions alone cannot tell which is which, the faces do.
TEST(BaseMesh, CoincidentVerticesAreMatchedByTheirFaces) {
  TriMesh two = shapes::icosahedron();
  const TriMesh other = shapes::icosahedron();
  const auto n = static_cast<uint32_t>(two.positions.size());
  // The second part's vertex 0 lands on the first part's vertex 3.
  const Vec3d shift = two.positions[3] - other.positions[0];
  for (const Vec3d& p : other.positions) two.positions.push_back(p + shift);
  for (const Tri& t : other.triangles) two.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  ASSERT_EQ(two.positions[3], two.positions[n]);
  SrMesh m = testing::subdivide(two, 2, Predictor::kButterfly);
  for (int normal_bits : {0, 3}) {
    auto e = encode_base_mesh(m.hierarchy, m.positions, 12, normal_bits);
    ASSERT_TRUE(e.ok()) << e.error().message;
    // Every decoded base vertex maps to an input vertex at its position, each input vertex once.
    expect_one_to_one(*e, 2 * n);
    for (uint32_t v = 0; v < e->base_positions.size(); ++v)
      EXPECT_LT(norm(m.positions[e->source_vertex[v]] - e->base_positions[v]), 1e-3) << v;
    // And the whole hierarchy maps one to one.
    std::vector<bool> all(m.positions.size(), false);
    for (uint32_t v = 0; v < e->source_vertex.size(); ++v) {
      ASSERT_FALSE(all[e->source_vertex[v]]) << v;
      all[e->source_vertex[v]] = true;
    }
  }
  // The whole codec, with the automatic base precision (which no longer raises the bits for
  // points that share every grid's cell): the file decodes to the encoder's reconstruction.
  testing::add_noise(m.positions, 0.01, 5);
  for (int clusters : {1, 2}) {
    auto e = expect_round_trip(m, 3000, clusters);
    ASSERT_TRUE(e.ok());
    EXPECT_LE(e->base_position_bits, 16);  // not raised to 24 for the shared position
  }
}

// A triangle soup (every face its own part, like a model made of panels): every vertex shares
// its position with the vertices of the neighbouring faces, so no vertex is matched by its
// position alone. A face's corner positions name it.
TEST(BaseMesh, PartsOfTiedVerticesAreMatchedByTheirFacesPositions) {
  const TriMesh solid = shapes::octahedron();
  TriMesh soup;
  for (const Tri& t : solid.triangles) {
    const auto n = static_cast<uint32_t>(soup.positions.size());
    for (uint32_t c : t) soup.positions.push_back(solid.positions[c]);
    soup.triangles.push_back({n, n + 1, n + 2});
  }
  SrMesh m = testing::subdivide(soup, 2, Predictor::kButterfly);
  for (int normal_bits : {0, 3}) {
    auto e = encode_base_mesh(m.hierarchy, m.positions, 12, normal_bits);
    ASSERT_TRUE(e.ok()) << e.error().message;
    expect_one_to_one(*e, soup.positions.size());
    // Each decoded base face is its input face: the same corners, so the same positions.
    const SrHierarchy& d = e->hierarchy;
    for (const Tri& t : d.base_triangles) {
      const uint32_t part = e->source_vertex[t[0]] / 3;
      for (uint32_t c : t) {
        EXPECT_EQ(e->source_vertex[c] / 3, part);
        EXPECT_LT(norm(m.positions[e->source_vertex[c]] - e->base_positions[c]), 1e-3);
      }
    }
  }
  testing::add_noise(m.positions, 0.01, 7);
  EXPECT_TRUE(expect_round_trip(m, 2000).ok());
}

// Far from the origin a fine grid's step is below float32's resolution, in which Draco decodes
// (CGAL's fold.off: coordinates near 43, a 0.4 extent, 16 bits): the vertices still match.
TEST(BaseMesh, FineGridsFarFromTheOriginMatch) {
  SrMesh m = bumpy_base();
  for (Vec3d& p : m.positions) p = 0.01 * p + Vec3d{1000, -2000, 500};
  const uint32_t v = m.hierarchy.base_vertex_count();
  for (int bits : {12, 16, 20}) {
    auto e = encode_base_mesh(m.hierarchy, m.positions, bits, 0);
    ASSERT_TRUE(e.ok()) << bits << ": " << e.error().message;
    EXPECT_EQ(e->position_bits, bits);
    expect_one_to_one(*e, v);
    for (uint32_t i = 0; i < v; ++i)  // within float32's resolution at 2000
      EXPECT_LT(norm(m.positions[e->source_vertex[i]] - e->base_positions[i]), 2e-4);
  }
  EXPECT_TRUE(expect_round_trip(m, 4000).ok());
}

TEST(BaseMesh, EveryCutOrDamagedRefinementIsAnError) {
  const SrMesh m = bumpy_base();
  const uint32_t v = m.hierarchy.base_vertex_count();
  const auto f = static_cast<uint32_t>(m.hierarchy.base_triangles.size());
  auto e = encode_base_mesh(m.hierarchy, m.positions, 8, 3);
  ASSERT_TRUE(e.ok());
  auto decode = [&](std::span<const uint8_t> bytes, int bits, float step) {
    return decode_base_mesh(bytes, v, f, 1, 1u << 20, bits, step);
  };
  for (size_t n = 0; n < e->bytes.size(); ++n) {
    auto d = decode(std::span(e->bytes).first(n), 3, e->normal_step);
    ASSERT_FALSE(d.ok()) << n;
    EXPECT_EQ(d.error().code, ErrorCode::kCorrupt) << n;
  }
  // A Draco length past the chunk, or a chunk read without its refinement.
  std::vector<uint8_t> bad = e->bytes;
  bad[3] = 0x7F;
  EXPECT_FALSE(decode(bad, 3, e->normal_step).ok());
  EXPECT_FALSE(decode(e->bytes, 0, 0).ok());
  // Header values no encoder writes.
  EXPECT_FALSE(decode(e->bytes, kMaxBaseNormalBits + 1, e->normal_step).ok());
  EXPECT_FALSE(decode(e->bytes, 3, 0).ok());
  EXPECT_FALSE(decode(e->bytes, 3, std::nanf("")).ok());
  EXPECT_FALSE(encode_base_mesh(m.hierarchy, m.positions, 8, kMaxBaseNormalBits + 1).ok());
}

}  // namespace
}  // namespace srwave::codec
