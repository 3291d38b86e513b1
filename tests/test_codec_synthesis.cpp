// The decoder's synthesis (reconstruct_positions): skipping the frames of zero details and the
// normal sums of levels without details gives the positions of the full computation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "codec/codec_frames.h"
#include "codec/patch_streams.h"
#include "sr_test_util.h"
#include "srwave/patch.h"
#include "srwave/shapes.h"

namespace srwave::codec {
namespace {

// Positions of every level with every frame made (AllDetails), as the encoder's closed loop
// does: the reference for the decoder's sparse synthesis.
std::vector<Vec3d> full_synthesis(const SrHierarchy& h, const PatchTransform& t,
                                  std::span<const Vec3d> base, std::span<const Vec3d> local,
                                  std::span<const Vec3d> weights) {
  std::vector<Vec3d> data(h.total_vertex_count());
  std::copy(base.begin(), base.end(), data.begin());
  CodecFrames frames(h, t);
  const std::vector<Vec3d> inverse = inverse_component_weights(weights);
  reconstruct_levels(
      h, t.stencils, frames, data,
      [&](int j, uint32_t v, const LocalFrame& f) {
        const Vec3d l = local[v], s = inverse[j - 1];
        return from_local(f, {l.x * s.x, l.y * s.y, l.z * s.z});
      },
      {.threads = 1}, /*zeroed=*/true);
  return data;
}

// Details nonzero with probability `density`, none at all from level `empty_from_level` on.
std::vector<Vec3d> sparse_details(const SrHierarchy& h, double density, int empty_from_level,
                                  unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1e-2, 1e-2), coin(0, 1);
  std::vector<Vec3d> local(h.total_vertex_count());
  for (int j = 1; j <= h.levels(); ++j) {
    if (j >= empty_from_level) break;
    for (uint32_t v = h.first_odd(j); v < h.vertex_count[j]; ++v)
      if (coin(rng) < density) local[v] = {u(rng), u(rng), 0.2 * u(rng)};
  }
  return local;
}

// A PB-SYM transform of two patches at level 1: face f in patch 0 when f % period < share.
Result<PatchTransform> two_patch_transform(const SrHierarchy& h, size_t period, size_t share) {
  std::vector<uint32_t> face_patch(h.face_count[1]);
  for (size_t f = 0; f < face_patch.size(); ++f) face_patch[f] = f % period < share ? 0 : 1;
  return build_patch_transform(h, 1, face_patch, BorderRule::kPBSym);
}

TEST(CodecSynthesis, SkippingZeroDetailsGivesTheFullSynthesis) {
  const testing::SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kLazy);
  const SrHierarchy& h = sr.hierarchy;
  // Two patches at level 1 (PB-SYM: border vertices take their anchors' normals).
  auto t = two_patch_transform(h, 7, 3);
  ASSERT_TRUE(t.ok()) << t.error().message;
  const std::vector<Vec3d> base(sr.positions.begin(), sr.positions.begin() + h.vertex_count[0]);
  const std::vector<double> level_weights = {4.0, 2.0, 1.5, 1.0};
  const std::vector<Vec3d> weights = component_weights(level_weights, 0.125);
  int compared = 0;
  for (double density : {1.0, 0.3, 0.02, 0.0})
    for (int empty_from : {2, 3, 5}) {
      const std::vector<Vec3d> local = sparse_details(h, density, empty_from, 11 + compared);
      const std::vector<Vec3d> expected = full_synthesis(h, *t, base, local, weights);
      const std::vector<Vec3d> got =
          reconstruct_positions(h, *t, t->stencils, base, local, weights, {.threads = 1});
      ASSERT_EQ(got.size(), expected.size());
      // Equal as numbers (a skipped frame's detail is +0, so a zero may change sign).
      size_t differ = 0;
      for (size_t v = 0; v < got.size(); ++v) differ += !(got[v] == expected[v]);
      EXPECT_EQ(differ, 0u) << "density " << density << ", no details from level " << empty_from;
      ++compared;
    }
  EXPECT_EQ(compared, 12);
}

// frame_pair (two lanes with SSE2) gives the scalar frame() to the last bit (the sign of a zero
// too) on every level, at both offsets of a pair, with anchors (PB-SYM) and with degenerate
// tangents (a normal sum along the parent edge), which take the scalar path.
TEST(CodecSynthesis, TwoLaneFramesEqualTheScalarFrame) {
  const testing::SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kButterfly);
  const SrHierarchy& h = sr.hierarchy;
  auto t = two_patch_transform(h, 5, 2);
  ASSERT_TRUE(t.ok()) << t.error().message;
  // Positions with a ripple, so normals and edges are not all alike.
  std::vector<Vec3d> data = sr.positions;
  for (size_t v = 0; v < data.size(); ++v) data[v] *= 1 + 0.05 * std::sin(0.7 * double(v));
  CodecFrames pair_frames(h, *t), scalar_frames(h, *t);
  auto same = [](const LocalFrame& a, const LocalFrame& b) {
    return std::memcmp(&a, &b, sizeof(LocalFrame)) == 0;
  };
  size_t compared = 0, degenerate = 0;
  for (int j = 1; j <= h.levels(); ++j) {
    std::vector<Vec3d> sums = data;
    pair_frames.sum_normals(j, sums);
    const uint32_t first = h.first_odd(j), n = h.odd_count(j);
    for (uint32_t i = 0; i < n; i += 13) {  // a normal along the parent edge: no tangent
      const auto& [a, b] = h.parent(first + i);
      sums[first + i] = sums[b] - sums[a];
      ++degenerate;
    }
    // Both objects record the anchors' normals at level c + 1 as a decoder does: every frame.
    std::vector<LocalFrame> scalar(n);
    for (uint32_t i = 0; i < n; ++i) {
      scalar[i] = scalar_frames.frame(j, first + i, sums);
      pair_frames.frame(j, first + i, sums);
    }
    for (uint32_t i = 0; i + 2 <= n; ++i) {
      LocalFrame f[2];
      pair_frames.frame_pair(j, first + i, sums, f);
      for (int k = 0; k < 2; ++k) EXPECT_TRUE(same(f[k], scalar[i + k])) << j << " " << i + k;
      compared += 2;
    }
  }
  EXPECT_GT(compared, 1000u);
  EXPECT_GT(degenerate, 50u);
}

}  // namespace
}  // namespace srwave::codec
