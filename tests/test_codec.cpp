// The embedded entropy-coding core: arithmetic coder and bit-plane coefficient coder.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <random>

#include "codec/arithmetic_coder.h"
#include "codec/bitplane_coder.h"
#include "codec/patch_streams.h"
#include "sr_test_util.h"
#include "srwave/codec.h"
#include "srwave/shapes.h"

namespace srwave {
namespace {

using codec::ArithmeticDecoder;
using codec::ArithmeticEncoder;
using codec::BitModel;

// Codes `bits` with one adaptive model per context id `ctx[i]`.
std::vector<uint8_t> encode_bits(const std::vector<bool>& bits, const std::vector<int>& ctx) {
  ArithmeticEncoder enc;
  std::vector<BitModel> models(8);
  for (size_t i = 0; i < bits.size(); ++i) enc.encode(bits[i], models[ctx[i]]);
  return enc.finish();
}

std::vector<bool> random_bits(size_t n, double p1, unsigned seed, std::vector<int>* ctx) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution b(p1), c(0.5);
  std::vector<bool> bits(n);
  ctx->assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    (*ctx)[i] = c(rng) ? 1 : 0;
    bits[i] = (*ctx)[i] ? b(rng) : !b(rng);  // the two contexts skewed opposite ways
  }
  return bits;
}

void expect_round_trip(const std::vector<bool>& bits, const std::vector<int>& ctx) {
  const std::vector<uint8_t> bytes = encode_bits(bits, ctx);
  ArithmeticDecoder dec(bytes);
  std::vector<BitModel> models(8);
  for (size_t i = 0; i < bits.size(); ++i) {
    ASSERT_EQ(dec.decode(models[ctx[i]]), bits[i]) << "bit " << i;
    ASSERT_FALSE(dec.stopped()) << "bit " << i;
  }
  EXPECT_FALSE(dec.corrupt());
}

TEST(ArithmeticCoder, RoundTripsSkewedRandomBits) {
  for (double p : {0.5, 0.2, 0.05, 0.001}) {
    std::vector<int> ctx;
    expect_round_trip(random_bits(100000, p, 7, &ctx), ctx);
  }
}

TEST(ArithmeticCoder, RoundTripsLongRunsAndRawBits) {
  for (bool value : {false, true}) {
    std::vector<bool> bits(200000, value);
    bits[100000] = !value;  // one surprise in the middle of a long run
    expect_round_trip(bits, std::vector<int>(bits.size(), 0));
  }
  ArithmeticEncoder enc;
  enc.encode_raw_bits(0xDEADBEEF, 32);
  enc.encode_raw_bits(5, 3);
  const std::vector<uint8_t> bytes = enc.finish();
  ArithmeticDecoder dec(bytes);
  EXPECT_EQ(dec.decode_raw_bits(32), 0xDEADBEEFu);
  EXPECT_EQ(dec.decode_raw_bits(3), 5u);
  EXPECT_FALSE(dec.stopped());
}

// The masked decode (signs, refinement bits) reads the same bits, moves the same models and
// leaves the same state as the branching one, young models and saturated ones alike.
TEST(ArithmeticCoder, UnpredictableDecodeEqualsTheBranchingOne) {
  for (double p : {0.5, 0.2, 0.02}) {
    std::vector<int> ctx;
    const std::vector<bool> bits = random_bits(50000, p, 13, &ctx);
    std::vector<uint8_t> bytes = encode_bits(bits, ctx);
    // decode_fast reads the code register's four bytes ahead of the bits decoded so far.
    bytes.resize(bytes.size() + 4);
    const ArithmeticDecoder start(bytes);
    uint32_t range[2] = {start.range(), start.range()}, code[2] = {start.code(), start.code()};
    uint64_t pos[2] = {start.bytes_read(), start.bytes_read()};
    std::vector<BitModel> branching(8), masked(8);
    for (size_t i = 0; i < bits.size(); ++i) {
      const bool a = ArithmeticDecoder::decode_fast(range[0], code[0], pos[0], bytes.data(),
                                                    branching[ctx[i]]);
      const bool b = ArithmeticDecoder::decode_fast_unpredictable(range[1], code[1], pos[1],
                                                                  bytes.data(), masked[ctx[i]]);
      ASSERT_EQ(a, bits[i]) << "bit " << i;
      ASSERT_EQ(b, bits[i]) << "bit " << i;
      ASSERT_EQ(range[0], range[1]) << "bit " << i;
      ASSERT_EQ(code[0], code[1]) << "bit " << i;
      ASSERT_EQ(pos[0], pos[1]) << "bit " << i;
      ASSERT_EQ(branching[ctx[i]].p0, masked[ctx[i]].p0) << "bit " << i;
      ASSERT_EQ(branching[ctx[i]].seen, masked[ctx[i]].seen) << "bit " << i;
    }
  }
}

TEST(ArithmeticCoder, EmptyInput) {
  ArithmeticEncoder enc;
  EXPECT_TRUE(enc.finish().empty());
  ArithmeticDecoder dec(std::span<const uint8_t>{});
  BitModel m;
  EXPECT_FALSE(dec.decode(m));
  EXPECT_TRUE(dec.stopped());  // nothing is determined by no bytes
  EXPECT_FALSE(dec.corrupt());
}

TEST(ArithmeticCoder, CompressesBernoulliCloseToEntropy) {
  for (double p : {0.3, 0.1, 0.03}) {
    const size_t n = 1000000;
    std::mt19937 rng(11);
    std::bernoulli_distribution b(p);
    std::vector<bool> bits(n);
    for (size_t i = 0; i < n; ++i) bits[i] = b(rng);
    const double entropy = -(p * std::log2(p) + (1 - p) * std::log2(1 - p));
    const double rate = 8.0 * encode_bits(bits, std::vector<int>(n, 0)).size() / n;
    EXPECT_LT(rate, entropy * 1.03) << "p " << p;
    EXPECT_GT(rate, entropy * 0.98) << "p " << p;
  }
}

TEST(ArithmeticCoder, EveryPrefixDecodesOnlyBitsTheEncoderCoded) {
  std::vector<int> ctx;
  const std::vector<bool> bits = random_bits(3000, 0.15, 3, &ctx);
  const std::vector<uint8_t> bytes = encode_bits(bits, ctx);
  size_t last = 0;
  for (size_t len = 0; len <= bytes.size(); ++len) {
    ArithmeticDecoder dec(std::span<const uint8_t>(bytes).first(len));
    std::vector<BitModel> models(8);
    size_t i = 0;
    for (; i < bits.size(); ++i) {
      const bool b = dec.decode(models[ctx[i]]);
      if (dec.stopped()) break;
      ASSERT_EQ(b, bits[i]) << "prefix " << len << " bit " << i;
    }
    EXPECT_FALSE(dec.corrupt());
    EXPECT_GE(i, last);
    last = i;
  }
  EXPECT_EQ(last, bits.size());
}

TEST(ArithmeticCoder, GarbageNeverCrashesOrHangs) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> junk(rng() % 64);
    for (uint8_t& b : junk) b = static_cast<uint8_t>(rng());
    ArithmeticDecoder dec(junk);
    BitModel m[4];
    for (int i = 0; i < 5000 && !dec.stopped(); ++i) (void)dec.decode(m[i & 3]);
    EXPECT_TRUE(dec.stopped());  // 64 bytes cannot determine 5000 decisions of any skew
  }
}

// Coefficients of a real analysis: a sphere refined 3 times with Butterfly plus noise.
struct Sample {
  testing::SrMesh sr;
  CoefficientTree tree;
  std::vector<Vec3d> coefficients;
};

Sample make_sample(int base_levels, int levels, double noise) {
  Sample s;
  s.sr = testing::subdivide(shapes::sphere(base_levels), levels, Predictor::kButterfly);
  testing::add_noise(s.sr.positions, noise, 1);
  std::vector<Vec3d> data = s.sr.positions;
  analyze(s.sr.hierarchy, build_stencils(s.sr.hierarchy, Predictor::kButterfly), data);
  s.tree = coefficient_tree(s.sr.hierarchy);
  s.coefficients = local_coefficients(s.sr.hierarchy, s.sr.positions, data);
  return s;
}

// The stream coding of .srw format version 2, 3, 4 or 5 (the current one) with this quantiser.
QuantizerOptions coding(int version, double step, double rounding = 0) {
  return {.step = step,
          .rounding = rounding,
          .version3_coding = version >= 3,
          .neighbour_contexts = version >= 4,
          .quiet_groups = version >= 5};
}

double squared_error(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e += squared_norm(a[i] - b[i]);
  return e;
}

// skip_unrefined (sixteen entries at a time with SSE2) finds what a scan entry by entry finds:
// the next entry with something significant above the plane, at every start and end.
TEST(BitplaneCoder, SkipUnrefinedFindsTheNextRefinedEntry) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> plane_of(0, 12), coin(0, 9);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<uint8_t> entry_plane(150);
    // Mostly insignificant or at or below the plane, some above: runs longer than sixteen.
    for (uint8_t& e : entry_plane)
      e = coin(rng) < 6 ? codec::kInsignificant : static_cast<uint8_t>(plane_of(rng));
    const int plane = trial % 12;
    auto refined = [&](uint32_t i) {
      return entry_plane[i] != codec::kInsignificant && entry_plane[i] > plane;
    };
    for (uint32_t begin = 0; begin < entry_plane.size(); begin += 7)
      for (uint32_t end = begin; end <= entry_plane.size(); end += 11) {
        uint32_t expected = begin;
        while (expected < end && !refined(expected)) ++expected;
        ASSERT_EQ(codec::skip_unrefined(entry_plane.data(), begin, end, plane), expected)
            << "trial " << trial << " [" << begin << ", " << end << ")";
      }
  }
}

TEST(CoefficientTree, ParentsAreOddVerticesOneLevelCoarser) {
  const Sample s = make_sample(0, 4, 0.01);
  const SrHierarchy& h = s.sr.hierarchy;
  const uint32_t n0 = h.base_vertex_count();
  for (uint32_t i = 0; i < s.tree.size(); ++i) {
    const uint32_t p = s.tree.parent[i];
    if (s.tree.level[i] == 1) {
      EXPECT_EQ(p, kNoParent);
      continue;
    }
    ASSERT_NE(p, kNoParent);
    ASSERT_LT(p, i);
    EXPECT_EQ(s.tree.level[p] + 1, s.tree.level[i]);
    const auto [a, b] = h.parent(i + n0);
    const uint32_t pv = p + n0;
    if (pv != a && pv != b) {
      // An edge inside a coarse face: the parent is the midpoint of the parallel coarse edge,
      // so it shares no end with (a, b) but both ends' parent edges touch it.
      EXPECT_TRUE(h.parent(a)[0] != pv && h.parent(b)[0] != pv);
    }
  }
}

// Neighbours: the odd vertices of the same level on the other edges of the faces of the parent
// level that hold the entry's edge; a closed mesh has two such faces on every edge, so four.
TEST(CoefficientTree, NeighboursShareAFaceOfTheParentLevel) {
  const Sample s = make_sample(0, 4, 0.01);
  const SrHierarchy& h = s.sr.hierarchy;
  const uint32_t n0 = h.base_vertex_count();
  ASSERT_EQ(s.tree.neighbours.size(), kTreeNeighbours * s.tree.size());
  std::vector<std::vector<Tri>> faces;
  for (int j = 0; j <= h.levels(); ++j) faces.push_back(level_triangles(h, j));
  auto on_face = [](const Tri& t, uint32_t a, uint32_t b) {
    auto has = [&](uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; };
    return has(a) && has(b);
  };
  for (uint32_t i = 0; i < s.tree.size(); ++i) {
    const int level = s.tree.level[i];
    const auto [a, b] = h.parent(i + n0);
    for (int k = 0; k < kTreeNeighbours; ++k) {
      const uint32_t q = s.tree.neighbours[kTreeNeighbours * i + k];
      ASSERT_GT(q, 0u) << i;  // closed: every slot filled
      const uint32_t u = q - 1;
      ASSERT_NE(u, i);
      EXPECT_EQ(s.tree.level[u], level);
      const auto [c, d] = h.parent(u + n0);
      bool shared = false;
      for (const Tri& t : faces[level - 1])
        shared = shared || (on_face(t, a, b) && on_face(t, c, d));
      EXPECT_TRUE(shared) << i << " " << u;
      // Symmetric: u counts i among its neighbours.
      const uint32_t* back = s.tree.neighbours.data() + kTreeNeighbours * u;
      EXPECT_NE(std::find(back, back + kTreeNeighbours, i + 1), back + kTreeNeighbours);
    }
  }
}

// Every coding still decoded: version 4's (neighbour contexts), 3's (tangential pair
// decisions) and 2's.
TEST(BitplaneCoder, RoundTripIsExactAtFullRate) {
  const Sample s = make_sample(1, 3, 0.01);
  for (auto [rounding, version] :
       {std::pair{0.0, 4}, std::pair{0.5, 4}, std::pair{0.0, 3}, std::pair{0.0, 2}}) {
    const QuantizerOptions q = coding(version, 1e-4, rounding);
    auto enc = encode_coefficients(s.tree, s.coefficients, q);
    ASSERT_TRUE(enc.ok()) << enc.error().message;
    auto dec = decode_coefficients(s.tree, enc->bytes, q);
    ASSERT_TRUE(dec.ok()) << dec.error().message;
    EXPECT_TRUE(dec->complete);
    EXPECT_FALSE(dec->corrupt);
    EXPECT_EQ(dec->planes, enc->planes);
    EXPECT_EQ(dec->complete_planes, enc->planes);
    EXPECT_GT(enc->planes, 4);
    for (size_t i = 0; i < s.tree.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        const double x = s.coefficients[i][c];
        const auto m = static_cast<int32_t>(std::floor(std::abs(x) / q.step + rounding));
        ASSERT_EQ(dec->quantized[3 * i + c], x < 0 ? -m : m) << i << " " << c;
        const double err = std::abs(dec->coefficients[i][c] - x);
        // Dead zone: zeros may be off by up to q; everything else by at most q / 2.
        const double bound = (m == 0 && rounding == 0) ? q.step : 0.5 * q.step;
        ASSERT_LE(err, bound * (1 + 1e-9)) << i << " " << c;
      }
    }
    const double err = squared_error(dec->coefficients, s.coefficients);
    EXPECT_NEAR(err, enc->truncation_points.back().distortion, 1e-9 * enc->initial_distortion);
  }
}

TEST(BitplaneCoder, IsDeterministic) {
  const Sample s = make_sample(1, 3, 0.01);
  const QuantizerOptions q{.step = 3e-4};
  auto a = encode_coefficients(s.tree, s.coefficients, q);
  auto b = encode_coefficients(s.tree, s.coefficients, q);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->bytes, b->bytes);
}

// The tangential pair decision of version 3 codes the same bits in fewer decisions: a
// different stream, never a longer one by more than a few bytes on this sample, which has as
// much tangential as normal energy.
TEST(BitplaneCoder, VersionsCodeTheSameBitsDifferently) {
  const Sample s = make_sample(1, 3, 0.01);
  auto v3 = encode_coefficients(s.tree, s.coefficients, coding(3, 1e-4));
  auto v2 = encode_coefficients(s.tree, s.coefficients, coding(2, 1e-4));
  ASSERT_TRUE(v3.ok() && v2.ok());
  EXPECT_NE(v3->bytes, v2->bytes);
  EXPECT_LE(v3->bytes.size(), v2->bytes.size() * 102 / 100);
  EXPECT_EQ(v3->truncation_points.back().distortion, v2->truncation_points.back().distortion);
}

// A sphere (one subdivision of the base, four levels) rough above height z only: its vertices
// there moved radially by up to 1 %.
Sample rough_above(double z, unsigned seed) {
  Sample s = make_sample(1, 4, 0);
  testing::SrMesh& sr = s.sr;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (Vec3d& p : sr.positions)
    if (p.z > z) p = p * (1 + 0.01 * u(rng));
  std::vector<Vec3d> data = sr.positions;
  analyze(sr.hierarchy, build_stencils(sr.hierarchy, Predictor::kButterfly), data);
  s.coefficients = local_coefficients(sr.hierarchy, sr.positions, data);
  return s;
}

// Codes `s` with the stream coding of two format versions into `newer` and `older`: they must
// code the same passes (the same distortion at every truncation point), and the newer stream
// must decode to its final distortion. The caller compares their bytes.
void code_both_versions(const Sample& s, int newer_version, int older_version, double step,
                        EncodedCoefficients& newer, EncodedCoefficients& older) {
  auto n = encode_coefficients(s.tree, s.coefficients, coding(newer_version, step));
  auto o = encode_coefficients(s.tree, s.coefficients, coding(older_version, step));
  ASSERT_TRUE(n.ok() && o.ok());
  newer = std::move(n.value());
  older = std::move(o.value());
  ASSERT_EQ(newer.truncation_points.size(), older.truncation_points.size());
  for (size_t k = 0; k < newer.truncation_points.size(); ++k)
    EXPECT_EQ(newer.truncation_points[k].distortion, older.truncation_points[k].distortion) << k;
  auto dec = decode_coefficients(s.tree, newer.bytes, coding(newer_version, step));
  ASSERT_TRUE(dec.ok() && dec->complete);
  EXPECT_NEAR(squared_error(dec->coefficients, s.coefficients),
              newer.truncation_points.back().distortion, 1e-9 * newer.initial_distortion);
  ::testing::Test::RecordProperty("older_bytes", static_cast<int>(older.bytes.size()));
  ::testing::Test::RecordProperty("newer_bytes", static_cast<int>(newer.bytes.size()));
}

// At every truncation point where the older stream has more than `from` and fewer than `until`
// bytes, the newer one has fewer than (100 - percent) % of them.
void expect_shorter(const EncodedCoefficients& newer, const EncodedCoefficients& older,
                    uint64_t from, uint64_t until, uint64_t percent) {
  for (size_t k = 0; k < newer.truncation_points.size(); ++k) {
    const uint64_t a = newer.truncation_points[k].bytes, b = older.truncation_points[k].bytes;
    if (b > from && b < until) {
      EXPECT_LT(a, b * (100 - percent) / 100) << k;
    }
  }
}

// Version 4's neighbour contexts on detail that clusters in space (the sphere is rough on one
// side only): the same bits, at least 2 % fewer bytes than version 3 at every truncation point
// past the first 500 bytes (3.4 % over the whole stream; 5-9 % in the middle planes).
TEST(BitplaneCoder, NeighbourContextsShortenClusteredDetail) {
  EncodedCoefficients v4, v3;
  code_both_versions(rough_above(0.2, 3), 4, 3, 1e-4, v4, v3);
  if (HasFatalFailure()) return;
  expect_shorter(v4, v3, 500, UINT64_MAX, 2);
}

// Detail on a small part of the surface (a cap), nothing elsewhere: most groups of eight
// entries stay quiet for many planes, and one decision codes each of them (version 5). The same
// passes in fewer bytes: 2.7-5.5 % in the first kilobyte, where most of the surface is still
// quiet, 1 % over the whole stream.
TEST(BitplaneCoder, QuietGroupsShortenSparseDetail) {
  EncodedCoefficients v5, v4;
  code_both_versions(rough_above(0.8, 5), 5, 4, 1e-5, v5, v4);
  if (HasFatalFailure()) return;
  expect_shorter(v5, v4, 300, UINT64_MAX, 0);
  expect_shorter(v5, v4, 300, 1000, 2);
}

TEST(BitplaneCoder, EveryPrefixIsACoarserQuantisation) {
  const Sample s = make_sample(0, 3, 0.02);
  for (int version : {5, 4, 3, 2}) {
    const QuantizerOptions q = coding(version, 1e-3);
    auto enc = encode_coefficients(s.tree, s.coefficients, q);
    ASSERT_TRUE(enc.ok());
    const std::vector<uint8_t>& bytes = enc->bytes;
    ASSERT_GT(bytes.size(), 100u);
    RecordProperty("stream_bytes", static_cast<int>(bytes.size()));
    double previous = enc->initial_distortion;
    std::vector<int32_t> previous_q(3 * s.tree.size(), 0);
    for (size_t len = 0; len <= bytes.size(); ++len) {
      auto dec = decode_coefficients(s.tree, std::span(bytes).first(len), q);
      ASSERT_TRUE(dec.ok()) << len;
      EXPECT_FALSE(dec->corrupt);
      if (len == bytes.size()) {
        EXPECT_TRUE(dec->complete);
      }
      const double err = squared_error(dec->coefficients, s.coefficients);
      // The tolerance (0.1 dB): a refinement bit may move one midpoint away from x.
      EXPECT_LE(err, previous * 1.0233) << "prefix " << len;
      EXPECT_LE(err, enc->initial_distortion * (1 + 1e-12));
      previous = std::min(previous, err);
      // Nested: the known bits of a longer prefix extend those of a shorter one.
      for (size_t k = 0; k < previous_q.size(); ++k) {
        const int32_t a = previous_q[k], b = dec->quantized[k];
        if (a == 0) continue;
        ASSERT_TRUE((a > 0) == (b > 0)) << len << " " << k;
        const uint32_t ua = std::abs(a), ub = std::abs(b);
        ASSERT_EQ(ub & ~((uint32_t{1} << std::countr_zero(ua)) - 1), ua) << len << " " << k;
      }
      previous_q = dec->quantized;
    }
  }
}

TEST(BitplaneCoder, TruncationPointsDecodeTheirPassAndReportItsDistortion) {
  const Sample s = make_sample(1, 3, 0.01);
  const QuantizerOptions q{.step = 2e-4};
  auto enc = encode_coefficients(s.tree, s.coefficients, q);
  ASSERT_TRUE(enc.ok());
  double last = enc->initial_distortion;
  for (const TruncationPoint& t : enc->truncation_points) {
    EXPECT_LE(t.distortion, last * (1 + 1e-12));
    last = t.distortion;
    auto dec = decode_coefficients(s.tree, std::span(enc->bytes).first(t.bytes), q);
    ASSERT_TRUE(dec.ok());
    const double err = squared_error(dec->coefficients, s.coefficients);
    if (t.pass == PassKind::kRefinement) {
      EXPECT_GE(dec->complete_planes, enc->planes - t.plane) << t.plane;
    }
    // At least this pass is decoded; a few more symbols may be (the offset is an upper bound).
    EXPECT_LE(err, t.distortion * 1.0233 + 1e-30) << t.plane << " " << int(t.pass);
  }
  EXPECT_EQ(enc->truncation_points.back().bytes, enc->bytes.size());
}

// A stream stopped early against the whole one: the same truncation points (bytes: up to the
// flushed size), and the same bytes up to the start of its last `last_passes` passes (those
// emitted before them are final: the coder holds back only a few).
void expect_prefix_of_whole(const EncodedCoefficients& part, const EncodedCoefficients& whole,
                            size_t last_passes) {
  ASSERT_GT(part.truncation_points.size(), last_passes);
  for (size_t i = 0; i < part.truncation_points.size(); ++i) {
    const TruncationPoint &a = part.truncation_points[i], &b = whole.truncation_points[i];
    EXPECT_EQ(a.plane, b.plane);
    EXPECT_EQ(a.pass, b.pass);
    EXPECT_EQ(a.distortion, b.distortion);
    EXPECT_EQ(a.bytes, std::min<uint64_t>(b.bytes, part.bytes.size()));
  }
  const uint64_t shared = std::min<uint64_t>(
      part.truncation_points[part.truncation_points.size() - 1 - last_passes].bytes,
      part.bytes.size() > 8 ? part.bytes.size() - 8 : 0);
  EXPECT_TRUE(std::equal(part.bytes.begin(), part.bytes.begin() + shared, whole.bytes.begin()));
}

// A budgeted mesh encoder stops coding a stream after some passes (here whole planes): the
// flushed stream must decode those planes, report the same truncation points as the whole
// stream, and share its bytes up to the last plane.
TEST(BitplaneCoder, StreamStoppedEarlyIsAPrefixOfTheWholeOne) {
  const Sample s = make_sample(1, 3, 0.01);
  const QuantizerOptions q{.step = 2e-4};
  auto whole = encode_coefficients(s.tree, s.coefficients, q);
  ASSERT_TRUE(whole.ok());
  ASSERT_GE(whole->planes, 4);
  for (int planes = 1; planes < whole->planes; ++planes) {
    codec::StreamEncoder encoder;
    ASSERT_TRUE(encoder.start(s.tree, s.coefficients, q).ok());
    for (int k = 0; k < planes; ++k) encoder.code_plane();
    EXPECT_EQ(encoder.next_plane(), whole->planes - 1 - planes);
    const EncodedCoefficients part = encoder.finish();
    ASSERT_EQ(part.truncation_points.size(), size_t(1 + 2 * planes));
    expect_prefix_of_whole(part, *whole, 2);  // the last plane: two passes
    auto dec = decode_coefficients(s.tree, part.bytes, q);
    ASSERT_TRUE(dec.ok());
    EXPECT_GE(dec->complete_planes, planes);
    EXPECT_LE(squared_error(dec->coefficients, s.coefficients),
              part.truncation_points.back().distortion * 1.0233 + 1e-30);
  }
}

// Pass by pass (what a budgeted encoder does): the keys count down one per pass, significance
// (odd) before refinement (even) of each plane, one truncation point each, and a stream stopped
// after a significance pass decodes at least what that point promises.
TEST(BitplaneCoder, StreamCodedPassByPass) {
  const Sample s = make_sample(1, 3, 0.01);
  const QuantizerOptions q{.step = 2e-4};
  auto whole = encode_coefficients(s.tree, s.coefficients, q);
  ASSERT_TRUE(whole.ok());
  const int passes = 2 * whole->planes;
  for (int coded = 1; coded < passes; coded += 3) {
    codec::StreamEncoder encoder;
    ASSERT_TRUE(encoder.start(s.tree, s.coefficients, q).ok());
    for (int k = 0; k < coded; ++k) {
      const int key = encoder.next_pass();
      ASSERT_EQ(key, passes - 1 - k);
      EXPECT_EQ(encoder.next_plane(), key / 2);
      encoder.code_pass();
    }
    EXPECT_EQ(encoder.next_pass(), passes - 1 - coded);
    const EncodedCoefficients part = encoder.finish();
    ASSERT_EQ(part.truncation_points.size(), size_t(1 + coded));
    expect_prefix_of_whole(part, *whole, 1);
    const TruncationPoint& last = part.truncation_points.back();
    EXPECT_EQ(last.pass, coded % 2 ? PassKind::kSignificance : PassKind::kRefinement);
    auto dec = decode_coefficients(s.tree, part.bytes, q);
    ASSERT_TRUE(dec.ok());
    EXPECT_LE(squared_error(dec->coefficients, s.coefficients), last.distortion * 1.0233 + 1e-30);
  }
  // code_plane after a significance pass codes only the refinement pass left.
  codec::StreamEncoder encoder;
  ASSERT_TRUE(encoder.start(s.tree, s.coefficients, q).ok());
  encoder.code_pass();
  encoder.code_plane();
  EXPECT_EQ(encoder.next_pass(), passes - 3);
  EXPECT_EQ(encoder.finish().truncation_points.size(), 3u);
}

TEST(BitplaneCoder, GarbageNeverCrashes) {
  const Sample s = make_sample(0, 3, 0.01);
  const QuantizerOptions q{.step = 1e-3};
  auto enc = encode_coefficients(s.tree, s.coefficients, q);
  ASSERT_TRUE(enc.ok());
  std::mt19937 rng(9);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bytes;
    if (trial % 2) {
      bytes = enc->bytes;  // one flipped byte in a valid stream
      bytes[rng() % bytes.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
    } else {
      bytes.resize(rng() % 400);
      for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    }
    auto dec = decode_coefficients(s.tree, bytes, q);
    if (!dec.ok()) {
      EXPECT_EQ(dec.error().code, ErrorCode::kCorrupt);
      continue;
    }
    for (const Vec3d& c : dec->coefficients) ASSERT_TRUE(is_finite(c));
  }
}

TEST(BitplaneCoder, RejectsBadArguments) {
  const Sample s = make_sample(0, 2, 0.01);
  EXPECT_EQ(encode_coefficients(s.tree, s.coefficients, {.step = 0}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(encode_coefficients(s.tree, s.coefficients, {.step = 1e-300}).error().code,
            ErrorCode::kLimit);
  CoefficientTree bad = s.tree;
  bad.parent.back() = static_cast<uint32_t>(bad.size());  // parent after the child
  EXPECT_EQ(encode_coefficients(bad, s.coefficients, {.step = 1e-3}).error().code,
            ErrorCode::kInvalidArgument);
  // Neighbour contexts need the neighbour table, with entries in range.
  CoefficientTree bare = s.tree;
  bare.neighbours.clear();
  EXPECT_EQ(encode_coefficients(bare, s.coefficients, {.step = 1e-3}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(decode_coefficients(bare, std::vector<uint8_t>(8, 0), {.step = 1e-3}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_TRUE(encode_coefficients(bare, s.coefficients, coding(3, 1e-3)).ok());
  CoefficientTree far = s.tree;
  far.neighbours.back() = static_cast<uint32_t>(far.size()) + 1;
  EXPECT_EQ(encode_coefficients(far, s.coefficients, {.step = 1e-3}).error().code,
            ErrorCode::kInvalidArgument);
  std::vector<Vec3d> nan = s.coefficients;
  nan[0].x = std::nan("");
  EXPECT_FALSE(encode_coefficients(s.tree, nan, {.step = 1e-3}).ok());
}

TEST(BitplaneCoder, EmptyStream) {
  const CoefficientTree tree;
  auto enc = encode_coefficients(tree, {}, {.step = 1});
  ASSERT_TRUE(enc.ok());
  EXPECT_TRUE(enc->bytes.empty());
  auto dec = decode_coefficients(tree, enc->bytes, {.step = 1});
  ASSERT_TRUE(dec.ok());
  EXPECT_TRUE(dec->complete);
}

// The layouts stream_layouts records are what make_layout computes from the streams' trees, and
// each stream's neighbours are the whole tree's neighbours in that stream.
// Three patches at level 1 (global, border and patch streams), and one patch at level 0 (a
// single stream with every odd vertex, which has its own path).
TEST(StreamLayouts, LayoutsAreThoseOfTheTrees) {
  const testing::SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kLazy);
  std::vector<uint32_t> labels(sr.hierarchy.face_count[1]);
  for (uint32_t f = 0; f < labels.size(); ++f) labels[f] = f % 3;
  const std::vector<uint32_t> one_patch(sr.hierarchy.face_count[0], 0);
  for (int variant = 0; variant < 4; ++variant) {
    const bool single = variant == 3;
    const BorderRule rule = single ? BorderRule::kPBSym : static_cast<BorderRule>(variant);
    auto t = single ? build_patch_transform(sr.hierarchy, 0, one_patch, rule)
                    : build_patch_transform(sr.hierarchy, 1, labels, rule);
    ASSERT_TRUE(t.ok()) << t.error().message;
    const auto layouts = codec::stream_layouts(sr.hierarchy, *t);
    ASSERT_EQ(layouts.size() == 1, single);
    ASSERT_GE(layouts.size(), single ? 1u : 3u);
    const CoefficientTree whole = coefficient_tree(sr.hierarchy);
    const uint32_t n0 = sr.hierarchy.base_vertex_count();
    size_t cut = 0;
    for (const codec::StreamLayout& l : layouts) {
      std::map<uint32_t, uint32_t> entry_of;  // vertex -> entry of this stream
      for (uint32_t k = 0; k < l.vertices.size(); ++k) entry_of[l.vertices[k]] = k;
      for (uint32_t k = 0; k < l.vertices.size(); ++k) {
        std::vector<uint32_t> expected, got;
        for (int m = 0; m < kTreeNeighbours; ++m) {
          const uint32_t q = whole.neighbours[kTreeNeighbours * (l.vertices[k] - n0) + m];
          if (q == 0) continue;
          const auto it = entry_of.find(q - 1 + n0);
          if (it != entry_of.end())
            expected.push_back(it->second + 1);
          else
            ++cut;
          const uint32_t r = l.tree.neighbours[kTreeNeighbours * k + m];
          if (r != 0) got.push_back(r);
        }
        std::sort(expected.begin(), expected.end());
        std::sort(got.begin(), got.end());
        ASSERT_EQ(got, expected) << l.id << " " << k;
      }
      auto made = codec::make_layout(l.tree);
      ASSERT_TRUE(made.ok()) << made.error().message;
      EXPECT_EQ(l.layout.max_level, made->max_level);
      EXPECT_EQ(l.layout.present, made->present);
      ASSERT_EQ(l.layout.runs.size(), made->runs.size());
      for (size_t r = 0; r < made->runs.size(); ++r) {
        EXPECT_EQ(l.layout.runs[r].begin, made->runs[r].begin);
        EXPECT_EQ(l.layout.runs[r].end, made->runs[r].end);
        EXPECT_EQ(l.layout.runs[r].level, made->runs[r].level);
      }
    }
    EXPECT_EQ(cut > 0, !single);  // several streams cut neighbourhoods
  }
}

}  // namespace
}  // namespace srwave
