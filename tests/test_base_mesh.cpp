// The base mesh chunk (src/codec/base_mesh_coder.h): Draco alone and with the normal refinement
// of container version 6. Round trips, the refinement's precision, its bytes against Draco at
// as many more bits, and every cut or damaged chunk an error.
#include <gtest/gtest.h>

#include <cmath>

#include "codec/base_mesh_coder.h"
#include "sr_test_util.h"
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
