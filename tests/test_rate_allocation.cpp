// Rate allocation over embedded streams and the codec's fixed payloads (header, segmentation,
// distortion table).
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "codec/codec_payloads.h"
#include "codec/rate_allocation.h"
#include "srwave/format.h"

namespace srwave::codec {
namespace {

// A random decreasing rate-distortion curve with some non-convex points.
RdCurve random_curve(std::mt19937& rng, int points) {
  std::uniform_int_distribution<int> step(1, 40);
  std::uniform_real_distribution<double> gain(0.0, 1.0);
  RdCurve c;
  c.bytes.push_back(0);
  c.distortion.push_back(100 * (1 + gain(rng)));
  for (int i = 1; i < points; ++i) {
    c.bytes.push_back(c.bytes.back() + step(rng));
    c.distortion.push_back(c.distortion.back() * (0.3 + 0.7 * gain(rng)));
  }
  return c;
}

TEST(RateAllocation, HullIsConvexAndBelowEveryPoint) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const RdCurve c = random_curve(rng, 2 + trial % 12);
    const std::vector<uint32_t> hull = lower_hull(c);
    ASSERT_EQ(hull.front(), 0u);
    double previous_slope = INFINITY;
    for (size_t k = 1; k < hull.size(); ++k) {
      const double slope = (c.distortion[hull[k - 1]] - c.distortion[hull[k]]) /
                           double(c.bytes[hull[k]] - c.bytes[hull[k - 1]]);
      EXPECT_GT(slope, 0);
      EXPECT_LT(slope, previous_slope);
      previous_slope = slope;
    }
    // Every point lies on or above the hull's piecewise-linear curve.
    for (size_t i = 0; i < c.bytes.size(); ++i) {
      size_t k = 0;
      while (k + 1 < hull.size() && c.bytes[hull[k + 1]] < c.bytes[i]) ++k;
      if (k + 1 == hull.size()) {
        EXPECT_GE(c.distortion[i], c.distortion[hull.back()] - 1e-9);
        continue;
      }
      const double t =
          double(c.bytes[i] - c.bytes[hull[k]]) / double(c.bytes[hull[k + 1]] - c.bytes[hull[k]]);
      const double on_hull =
          c.distortion[hull[k]] + t * (c.distortion[hull[k + 1]] - c.distortion[hull[k]]);
      EXPECT_GE(c.distortion[i], on_hull - 1e-9);
    }
  }
}

double brute_force(const std::vector<RdCurve>& curves, uint64_t budget, size_t s = 0,
                   uint64_t used = 0) {
  if (s == curves.size()) return 0;
  double best = INFINITY;
  for (size_t i = 0; i < curves[s].bytes.size(); ++i)
    if (used + curves[s].bytes[i] <= budget)
      best = std::min(best, curves[s].distortion[i] +
                                brute_force(curves, budget, s + 1, used + curves[s].bytes[i]));
  return best;
}

// At every slope threshold (budget = the bytes of the segments above it) the allocation is
// optimal among all cuts within that budget (Lagrangian theory); elsewhere it stays within
// the budget and uses more of it as the budget grows.
TEST(RateAllocation, OptimalAtThresholdsAndWithinBudget) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<RdCurve> curves;
    for (int s = 0; s < 3; ++s) curves.push_back(random_curve(rng, 2 + (trial + s) % 6));
    const Allocation all = allocate(curves, UINT64_MAX);
    uint64_t threshold_budget = 0;
    for (const Segment& seg : all.taken) {
      threshold_budget += seg.bytes;
      const Allocation a = allocate(curves, threshold_budget, UINT64_MAX);
      EXPECT_EQ(a.bytes, threshold_budget);
      EXPECT_LE(a.distortion, brute_force(curves, threshold_budget) + 1e-9);
    }
    double previous = INFINITY;
    for (uint64_t budget = 0; budget <= all.bytes + 5; budget += 7) {
      const Allocation a = allocate(curves, budget);
      EXPECT_LE(a.bytes, budget);
      EXPECT_LE(a.distortion, previous + 1e-9);
      previous = a.distortion;
      uint64_t sum = 0;
      for (uint32_t s = 0; s < curves.size(); ++s) sum += a.stream_bytes(curves, s);
      EXPECT_EQ(sum, a.bytes);
    }
  }
}

TEST(RateAllocation, LayersGrowToTheAllocation) {
  std::mt19937 rng(3);
  std::vector<RdCurve> curves;
  for (int s = 0; s < 5; ++s) curves.push_back(random_curve(rng, 10));
  const Allocation a = allocate(curves, 300);
  for (int layers : {1, 3, 8}) {
    const auto cuts = quality_layers(curves, a, layers);
    ASSERT_EQ(cuts.size(), size_t(layers));
    for (uint32_t s = 0; s < curves.size(); ++s) {
      for (int l = 1; l < layers; ++l) EXPECT_LE(cuts[l - 1][s], cuts[l][s]);
      EXPECT_EQ(cuts.back()[s], a.stream_bytes(curves, s));
    }
  }
}

TEST(CodecPayloads, HeaderRoundTripAndValidation) {
  CodecHeader h;
  h.levels = 4;
  h.border = BorderRule::kPB;
  h.segmentation_level = 1;
  h.base_position_bits = 12;
  h.step = 1e-5;
  h.base_vertices = 100;
  h.base_faces = 196;
  h.reference_vertex_count = 6475;
  h.level_weights = {25.3f, 12.7f, 3.2f, 1.0f};
  h.tangent_weight = 0.25f;
  const std::vector<uint8_t> bytes = write_codec_header(h);
  const uint16_t version = format::kContainerVersion;
  auto back = read_codec_header(bytes, version);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->levels, 4);
  EXPECT_EQ(back->border, BorderRule::kPB);
  EXPECT_EQ(back->segmentation_level, 1);
  EXPECT_EQ(back->step, 1e-5);
  EXPECT_EQ(back->base_faces, 196u);
  EXPECT_EQ(back->reference_vertex_count, 6475u);
  EXPECT_EQ(back->level_weights, h.level_weights);
  EXPECT_EQ(back->tangent_weight, 0.25f);
  for (size_t n = 0; n < bytes.size(); ++n)
    EXPECT_FALSE(read_codec_header(std::span(bytes).first(n), version).ok()) << n;
  // A version-2 header has no tangent weight: these bytes are 4 too long for it.
  EXPECT_FALSE(read_codec_header(bytes, 2).ok());
  auto bad = bytes;
  bad[2] = 4;  // segmentation level = levels
  EXPECT_FALSE(read_codec_header(bad, version).ok());
  bad = bytes;
  bad[1] = 3;  // unknown rule
  EXPECT_FALSE(read_codec_header(bad, version).ok());
  for (float tau : {0.0f, -0.5f, 1.5f, 1e-4f, std::nanf(""), INFINITY}) {
    CodecHeader t = h;
    t.tangent_weight = tau;
    EXPECT_FALSE(read_codec_header(write_codec_header(t), version).ok()) << tau;
  }
}

// A two-level header with a tangent weight and a base refinement.
CodecHeader refined_header() {
  CodecHeader h;
  h.levels = 2;
  h.step = 1e-4;
  h.base_vertices = 12;
  h.base_faces = 20;
  h.level_weights = {1.6f, 1.0f};
  h.tangent_weight = 0.5f;
  h.base_normal_bits = 3;
  h.base_normal_step = 0.25f;
  return h;
}

// Version 2 headers (no tangent weight) still read, with tau = 1.
TEST(CodecPayloads, Version2HeaderHasUnitTangentWeight) {
  const CodecHeader h = refined_header();
  std::vector<uint8_t> bytes = write_codec_header(h);
  bytes.erase(bytes.begin() + 32, bytes.begin() + 42);  // the version-2 layout
  auto back = read_codec_header(bytes, 2);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->tangent_weight, 1.0f);
  EXPECT_EQ(back->base_normal_bits, 0);
  EXPECT_EQ(back->level_weights, h.level_weights);
}

// Version 6 adds the base mesh's normal refinement; values no encoder writes are errors.
// The version-6 layout of a header: the current one without version 7's transform byte.
std::vector<uint8_t> version6_header(const CodecHeader& h) {
  std::vector<uint8_t> bytes = write_codec_header(h);
  bytes.erase(bytes.begin() + 41);
  return bytes;
}

TEST(CodecPayloads, Version6HeaderHasTheBaseRefinement) {
  CodecHeader h = refined_header();
  const std::vector<uint8_t> bytes = version6_header(h);
  auto back = read_codec_header(bytes, 6);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->base_normal_bits, 3);
  EXPECT_EQ(back->base_normal_step, 0.25f);
  EXPECT_EQ(back->level_weights, h.level_weights);
  // Version 5 reads the same bytes as 5 bytes too many.
  EXPECT_FALSE(read_codec_header(bytes, 5).ok());
  for (auto [bits, step] : {std::pair{9, 0.25f}, std::pair{3, 0.0f}, std::pair{3, -1.0f},
                            std::pair{3, std::numeric_limits<float>::quiet_NaN()}}) {
    h.base_normal_bits = bits;
    h.base_normal_step = step;
    auto bad = read_codec_header(version6_header(h), 6);
    ASSERT_FALSE(bad.ok()) << bits << " " << step;
    EXPECT_EQ(bad.error().code, ErrorCode::kCorrupt);
  }
}

// Version 7 adds the transform: plain (0) or lifted (1) Butterfly; other values are errors.
TEST(CodecPayloads, Version7HeaderHasTheTransform) {
  CodecHeader h = refined_header();
  for (bool lifted : {false, true}) {
    h.lifted = lifted;
    const std::vector<uint8_t> bytes = write_codec_header(h);
    auto back = read_codec_header(bytes, 7);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->lifted, lifted);
    EXPECT_EQ(back->base_normal_bits, 3);
    EXPECT_EQ(back->level_weights, h.level_weights);
    EXPECT_FALSE(read_codec_header(bytes, 6).ok());  // one byte too many for version 6
  }
  EXPECT_FALSE(read_codec_header(version6_header(h), 6)->lifted);
  std::vector<uint8_t> bytes = write_codec_header(h);
  bytes[41] = 2;
  auto bad = read_codec_header(bytes, 7);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kCorrupt);
}

TEST(CodecPayloads, SegmentationRoundTripAndEveryPrefix) {
  std::mt19937 rng(4);
  for (int level : {0, 1, 3}) {
    const uint32_t base_faces = 12;
    SegmentationPayload s;
    s.patch_count = 5;
    s.clusters = 3;
    s.patch_cluster = {0, 2, 1, 1, 0};
    // Patches as runs of base faces, with some mixed base faces.
    const size_t per_base = size_t{1} << (2 * level);
    for (uint32_t f = 0; f < base_faces; ++f)
      for (size_t k = 0; k < per_base; ++k)
        s.face_patch.push_back(f % 5 == 4 && k % 3 == 1 ? rng() % 5 : f % 5);
    for (uint32_t p = 0; p < 5; ++p) s.face_patch[p] = p;  // every patch used
    const std::vector<uint8_t> bytes = write_segmentation(s, base_faces);
    auto back = read_segmentation(bytes, base_faces, level);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->face_patch, s.face_patch);
    EXPECT_EQ(back->patch_cluster, s.patch_cluster);
    for (size_t n = 0; n < bytes.size(); ++n)
      EXPECT_FALSE(read_segmentation(std::span(bytes).first(n), base_faces, level).ok()) << n;
  }
}

TEST(CodecPayloads, DistortionTableKeepsThreeDigits) {
  DistortionTable t;
  t.stream_initial = {13.35, 0.0852, 0};
  t.after_part = {1.818, 2.273e-7, 5e-30};
  const auto bytes = write_distortion_table(t);
  EXPECT_EQ(bytes.size(), 12u);
  auto back = read_distortion_table(bytes, 3, 3);
  ASSERT_TRUE(back.ok());
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(back->stream_initial[i], t.stream_initial[i], 0.0014 * t.stream_initial[i]);
    EXPECT_NEAR(back->after_part[i], t.after_part[i], 0.0014 * t.after_part[i]);
  }
  EXPECT_FALSE(read_distortion_table(bytes, 3, 2).ok());
}

}  // namespace
}  // namespace srwave::codec
