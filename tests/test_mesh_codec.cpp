// The mesh codec end to end: round trips, budgets, progressive prefixes, patch independence,
// determinism, integrity and the golden file of format version 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>
#include <thread>

#include "sr_test_util.h"
#include "srwave/checksum.h"
#include "srwave/container.h"
#include "srwave/mesh_codec.h"
#include "srwave/metrics.h"
#include "srwave/shapes.h"

namespace srwave {
namespace {

using testing::SrMesh;

// An icosahedron refined 5 times onto the unit sphere, smooth on one side and rough on the
// other (so the segmentation finds patches of two clusters).
SrMesh half_rough_sphere(int levels = 5) {
  SrMesh sr = testing::subdivide(shapes::icosahedron(), levels, Predictor::kLazy);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (Vec3d& p : sr.positions) {
    p = normalized(p);
    const double bumps = 0.05 * std::sin(7 * p.x) * std::sin(5 * p.y);
    const double noise = p.z > 0.2 ? 0.01 * u(rng) : 0.0;
    p = p * (1 + bumps + noise);
  }
  return sr;
}

std::span<const uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// Computed here, apart from the library's vertex_psnr_db, as an independent check.
double psnr(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += squared_norm(a[i] - b[i]);
  const double diagonal = bounding_box(b).diagonal();
  return 20 * std::log10(diagonal / std::sqrt(sum / a.size()));
}

DecodeOptions prefix_options(uint64_t bytes) {
  DecodeOptions o;
  o.max_bytes = bytes;
  return o;
}

DecodeOptions thread_options(int threads) {
  DecodeOptions o;
  o.threads = threads;
  return o;
}

const SrMesh& sample() {
  static const SrMesh mesh = half_rough_sphere();
  return mesh;
}

// One cluster: one stream, so the encoder takes the lifted Butterfly (format version 7).
EncodeOptions one_cluster(uint64_t budget = 0) {
  EncodeOptions o;
  o.segment.clusters = 1;
  o.max_bytes = budget;
  return o;
}

const EncodedMesh& full_encoding() {
  static const EncodedMesh e = *encode_mesh(sample().hierarchy, sample().positions, {});
  return e;
}

// The encoder's table of Butterfly synthesis gains is the measured one (10 digits), and the
// gain grows by 4 per level in the limit.
TEST(MeshCodec, LiftedSynthesisGainTableMatchesMeasurement) {
  const std::vector<double> measured = measure_lifted_synthesis_gains(6);
  ASSERT_EQ(measured.size(), 7u);
  for (int l = 0; l <= 6; ++l) {
    EXPECT_NEAR(lifted_synthesis_gain(l), measured[l], 1e-8 * measured[l]) << l;
    // The update spreads a coefficient onto its edge's ends: less energy than the plain one.
    EXPECT_LT(measured[l], measure_butterfly_synthesis_gains(6)[l]) << l;
  }
  EXPECT_NEAR(measured[6] / measured[5], 4.0, 1e-4);
  EXPECT_DOUBLE_EQ(lifted_synthesis_gain(8), 16 * lifted_synthesis_gain(6));
}

TEST(MeshCodec, SynthesisGainTableMatchesMeasurement) {
  const std::vector<double> measured = measure_butterfly_synthesis_gains(6);
  ASSERT_EQ(measured.size(), 7u);
  for (int l = 0; l <= 6; ++l)
    EXPECT_NEAR(butterfly_synthesis_gain(l), measured[l], 1e-8 * measured[l]) << l;
  EXPECT_NEAR(measured[6] / measured[5], 4.0, 1e-5);
  EXPECT_DOUBLE_EQ(butterfly_synthesis_gain(9), 64 * butterfly_synthesis_gain(6));
  EXPECT_GT(measured[1], 1.0);  // not orthogonal: an error grows through synthesis
}

// The floor is q on the normal component and q / tau on the tangential ones (tau = 1: q on all).
TEST(MeshCodec, FullRateIsWithinTheQuantisationFloor) {
  EncodeOptions unit;
  unit.tangent_weight = 1;
  const auto e1 = encode_mesh(sample().hierarchy, sample().positions, unit);
  ASSERT_TRUE(e1.ok()) << e1.error().message;
  for (const EncodedMesh* e : {&full_encoding(), &*e1}) {
    const double tau = e->tangent_weight;
    ASSERT_GE(e->patch_count, 2u) << "the sample should have patches";
    auto decoded = decode_mesh(bytes_of(e->file));
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    ASSERT_EQ(decoded->positions.size(), e->sr_positions.size());
    // Every vertex of the finest level has error at most q/2 per component (q / (2 tau)
    // tangentially) at full rate before propagation; coarse errors spread through Butterfly
    // synthesis but are smaller (q / w_j).
    double sum = 0, worst = 0;
    for (size_t v = 0; v < e->sr_positions.size(); ++v) {
      const double d = norm(decoded->positions[v] - e->sr_positions[v]);
      sum += d * d;
      worst = std::max(worst, d);
    }
    const double rms = std::sqrt(sum / e->sr_positions.size());
    EXPECT_LT(rms, e->step / tau) << tau;
    EXPECT_LT(worst, 8 * e->step / tau) << tau;
    EXPECT_GT(psnr(decoded->positions, e->sr_positions), 96.0 + 20 * std::log10(tau)) << tau;
    // The decoder's hierarchy is the encoder's, and it equals the encoder's own reconstruction.
    EXPECT_EQ(decoded->hierarchy.vertex_count, e->hierarchy.vertex_count);
    EXPECT_EQ(decoded->positions, e->reconstruction);
  }
  // The default codes the tangential components coarser: a smaller whole stream.
  EXPECT_LT(full_encoding().tangent_weight, 1.0);
  EXPECT_LT(full_encoding().file.size(), e1->file.size());
}

// What the tangent weight is for: at the same budget the default (1/8) decodes closer to the
// SR mesh's surface than weight 1, whose bytes also go to sliding vertices within the surface.
TEST(MeshCodec, TangentWeightLowersTheSurfaceErrorAtEqualBytes) {
  const TriMesh reference = finest_mesh(sample().hierarchy, sample().positions);
  for (uint64_t budget : {uint64_t{3000}, uint64_t{8000}}) {
    double surface_psnr[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      EncodeOptions o;
      o.max_bytes = budget;
      if (k == 1) o.tangent_weight = 1;
      auto e = encode_mesh(sample().hierarchy, sample().positions, o);
      ASSERT_TRUE(e.ok()) << e.error().message;
      auto d = surface_distance(reference, finest_mesh(e->hierarchy, e->reconstruction),
                                {.samples = 200000});
      ASSERT_TRUE(d.ok()) << d.error().message;
      surface_psnr[k] = d->psnr_db;
    }
    EXPECT_GT(surface_psnr[0], surface_psnr[1] + 1.0) << budget;  // measured: +2.7, +5.2 dB
  }
}

TEST(MeshCodec, BudgetedFileDecodesToTheEncodersReconstruction) {
  const uint64_t whole = full_encoding().file.size();
  for (uint64_t budget : {uint64_t{2500}, uint64_t{6000}, whole * 3 / 4}) {
    EncodeOptions o;
    o.max_bytes = budget;
    auto e = encode_mesh(sample().hierarchy, sample().positions, o);
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_LE(e->file.size(), budget);
    EXPECT_GT(e->file.size(), budget * 8 / 10) << "the budget should be used";
    auto d = decode_mesh(bytes_of(e->file));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->positions, e->reconstruction);
  }
}

// Under a budget the encoder stops coding a stream where no allocation reaches (one nonempty
// pass past its cut): against coding every stream whole and then cutting, the file has the same
// size to within a chunk index's bytes and the same error to within 0.02 dB, over low to high
// rates, with one stream and with patches (small border and patch streams), on both
// transforms. Most files come out byte for byte the same (that is the rule's aim).
TEST(MeshCodec, EarlyStopMatchesCodingTheWholeStreams) {
  const uint64_t whole = full_encoding().file.size();
  int same = 0, cases = 0;
  for (int clusters : {1, 2})
    for (WaveletTransform transform : {WaveletTransform::kLifted, WaveletTransform::kButterfly})
      for (uint64_t budget :
           {uint64_t{1200}, uint64_t{2500}, uint64_t{6000}, whole / 4, whole / 2, whole * 9 / 10}) {
        EncodeOptions o;
        o.segment.clusters = clusters;
        o.transform = transform;
        o.max_bytes = budget;
        auto stopped = encode_mesh(sample().hierarchy, sample().positions, o);
        o.code_streams_whole = true;
        auto reference = encode_mesh(sample().hierarchy, sample().positions, o);
        ASSERT_TRUE(stopped.ok() && reference.ok()) << budget;
        ++cases;
        if (stopped->file == reference->file) {
          ++same;
          continue;
        }
        const double a = psnr(stopped->reconstruction, sample().positions);
        const double b = psnr(reference->reconstruction, sample().positions);
        EXPECT_NEAR(a, b, 0.02) << clusters << " clusters, budget " << budget;
        EXPECT_NEAR(double(stopped->file.size()), double(reference->file.size()), 16.0) << budget;
      }
  EXPECT_GE(same, cases * 3 / 4) << same << " of " << cases << " files the same";
  std::printf("early stop: %d of %d files the same as with the whole streams\n", same, cases);
}

// The automatic base precision (one encoding, a second one when the first guess is not the
// choice) is close to the best fixed one and still decodes to the encoder's reconstruction.
// With tangent weight 1 the allocation weighs every component alike, as the vertex PSNR does
// (with the default 1/8 it puts the tangential error last on purpose, and the normal
// refinement is then a candidate: what that gains is measured in docs/rd_settings.md).
TEST(MeshCodec, AutomaticBasePrecisionIsNearTheBestFixedOne) {
  for (uint64_t budget : {uint64_t{2500}, uint64_t{6000}, uint64_t{20000}, uint64_t{0}}) {
    EncodeOptions o;
    o.tangent_weight = 1;
    o.max_bytes = budget;
    auto e = encode_mesh(sample().hierarchy, sample().positions, o);
    ASSERT_TRUE(e.ok()) << e.error().message;
    auto d = decode_mesh(bytes_of(e->file));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->positions, e->reconstruction);
    const double automatic = psnr(e->reconstruction, e->sr_positions);
    double best = -INFINITY;
    for (int bits : {10, 12, 14, 16}) {
      o.base_position_bits = bits;
      auto fixed = encode_mesh(sample().hierarchy, sample().positions, o);
      ASSERT_TRUE(fixed.ok()) << fixed.error().message;
      best = std::max(best, psnr(fixed->reconstruction, fixed->sr_positions));
    }
    EXPECT_GE(automatic, best - 0.5) << budget << ": " << automatic << " dB, best " << best;
  }
}

TEST(MeshCodec, MoreBytesGiveLessError) {
  double previous = 0;
  for (uint64_t budget : {2500, 5000, 10000, 20000}) {
    EncodeOptions o;
    o.max_bytes = budget;
    auto e = encode_mesh(sample().hierarchy, sample().positions, o);
    ASSERT_TRUE(e.ok()) << e.error().message;
    const double p = psnr(e->reconstruction, e->sr_positions);
    EXPECT_GT(p, previous) << budget;
    previous = p;
  }
}

TEST(MeshCodec, SameBytesForAnyThreadCount) {
  for (uint64_t budget : {uint64_t{0}, uint64_t{8000}}) {
    EncodeOptions one, two;
    one.max_bytes = two.max_bytes = budget;
    one.threads = 1;
    two.threads = 2;
    auto a = encode_mesh(sample().hierarchy, sample().positions, one);
    auto b = encode_mesh(sample().hierarchy, sample().positions, two);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->file, b->file);
    auto da = decode_mesh(bytes_of(a->file), thread_options(1));
    auto db = decode_mesh(bytes_of(a->file), thread_options(2));
    ASSERT_TRUE(da.ok() && db.ok());
    EXPECT_EQ(da->positions, db->positions);
  }
}

// reconstruct = false skips the decoder's result and nothing else: the same file and figures,
// an empty reconstruction (also after a PSNR search, which measures trial reconstructions).
TEST(MeshCodec, SameBytesWithoutReconstruction) {
  struct Case {
    uint64_t max_bytes = 0;
    double target_psnr = 0;
    int base_bits = 0;
  };
  for (const Case& c : {Case{}, Case{8000}, Case{2500}, Case{6000, 0, 12}, Case{0, 70}}) {
    EncodeOptions with, without;
    with.max_bytes = without.max_bytes = c.max_bytes;
    with.target_psnr = without.target_psnr = c.target_psnr;
    with.base_position_bits = without.base_position_bits = c.base_bits;
    without.reconstruct = false;
    auto a = encode_mesh(sample().hierarchy, sample().positions, with);
    auto b = encode_mesh(sample().hierarchy, sample().positions, without);
    ASSERT_TRUE(a.ok() && b.ok()) << c.max_bytes << " " << c.target_psnr;
    EXPECT_EQ(a->file, b->file) << c.max_bytes << " " << c.target_psnr;
    EXPECT_EQ(a->reconstruction.size(), a->sr_positions.size());
    EXPECT_TRUE(b->reconstruction.empty());
    EXPECT_EQ(a->sr_positions, b->sr_positions);
    EXPECT_EQ(a->input_vertex, b->input_vertex);
    EXPECT_EQ(a->estimated_distortion, b->estimated_distortion);
    EXPECT_EQ(a->coefficient_bytes, b->coefficient_bytes);
    EXPECT_EQ(a->layers, b->layers);
    ASSERT_EQ(a->streams.size(), b->streams.size());
    for (size_t s = 0; s < a->streams.size(); ++s)
      EXPECT_EQ(a->streams[s].coded_bytes, b->streams[s].coded_bytes) << s;
    auto d = decode_mesh(bytes_of(b->file));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->positions, a->reconstruction);
  }
}

TEST(MeshCodec, PsnrTargetIsReachedWithASmallerFile) {
  EncodeOptions o;
  o.target_psnr = 70;
  auto e = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_GE(psnr(e->reconstruction, e->sr_positions), 70.0);
  EXPECT_LT(e->file.size(), full_encoding().file.size());
  o.target_psnr = 200;
  auto impossible = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_FALSE(impossible.ok());
  EXPECT_NE(impossible.error().message.find("floor"), std::string::npos);
}

// Every prefix from the end of the segmentation chunk on decodes to a valid mesh whose error
// against the original does not grow with the prefix (0.1 dB tolerance for single refinement
// bits). The error is the one the codec minimises: with the default tangent weight, the surface
// distance, which tangential drift barely changes. (The vertex PSNR of that file dips by up to
// 0.2 dB inside the coarse stream's parts, where normal bits of coarse vertices arrive before
// the tangential ones they are weighted against.) With tangent weight 1 the vertex error is the
// measure, and it too never grows.
TEST(MeshCodec, EveryPrefixDecodesProgressively) {
  const TriMesh original = finest_mesh(sample().hierarchy, sample().positions);
  struct Case {
    double tangent_weight;
    int clusters;  // 1: one stream; 2: several (the lifted Butterfly stream by stream)
    bool lifted = true;
  };
  for (const Case c :
       {Case{EncodeOptions{}.tangent_weight, 2}, Case{1.0, 2},
        Case{EncodeOptions{}.tangent_weight, 1}, Case{EncodeOptions{}.tangent_weight, 2, false}}) {
    SCOPED_TRACE(::testing::Message() << c.tangent_weight << " " << c.clusters << " " << c.lifted);
    const bool surface = c.tangent_weight != 1.0;
    EncodeOptions o;
    o.max_bytes = 30000;
    o.tangent_weight = c.tangent_weight;
    o.segment.clusters = c.clusters;
    o.transform = c.lifted ? WaveletTransform::kLifted : WaveletTransform::kButterfly;
    auto e = encode_mesh(sample().hierarchy, sample().positions, o);
    ASSERT_TRUE(e.ok()) << e.error().message;
    auto view = read_container(bytes_of(e->file));
    ASSERT_TRUE(view.ok());
    const uint64_t start = view->chunks[2].offset + view->chunks[2].length;
    const uint64_t size = e->file.size();
    double best = 0;
    int count = 0;
    for (uint64_t n = start; n <= size; n += std::max<uint64_t>(1, (size - start) / 300)) {
      auto d = decode_mesh(bytes_of(e->file), prefix_options(n));
      ASSERT_TRUE(d.ok()) << n << ": " << d.error().message;
      ASSERT_EQ(d->positions.size(), e->sr_positions.size());
      for (const Vec3d& p : d->positions) ASSERT_TRUE(is_finite(p));
      double p = psnr(d->positions, e->sr_positions);
      if (surface) {
        DistanceOptions distance;
        distance.samples = 20000;
        auto r = surface_distance(original, finest_mesh(d->hierarchy, d->positions), distance);
        ASSERT_TRUE(r.ok()) << r.error().message;
        p = r->psnr_db;
      }
      EXPECT_GE(p, best - 0.1) << "prefix " << n;
      best = std::max(best, p);
      ++count;
    }
    EXPECT_GE(count, 250);
    // A prefix that ends inside the fixed chunks is a clear error.
    auto cut = decode_mesh(bytes_of(e->file), prefix_options(start - 1));
    ASSERT_FALSE(cut.ok());
    EXPECT_NE(cut.error().message.find("ends before"), std::string::npos);
  }
}

// PB and PB-SYM: a patch decoded alone (global, border and its own stream) reproduces its part
// of the full decode exactly.
// Patch p decoded alone (no other patch's data): how many of the vertices it decodes differ from
// the full decode `full` (and how many it decodes, in `checked`); SIZE_MAX if it fails.
size_t differs_alone(const std::string& file, const PatchTransform& transform,
                     const DecodedMesh& full, uint32_t p, size_t* checked) {
  DecodeOptions alone;
  alone.default_patch_bytes = 0;
  alone.patch_bytes = {{p, UINT64_MAX}};
  auto d = decode_mesh(bytes_of(file), alone);
  if (!d.ok()) return SIZE_MAX;
  size_t differ = 0;
  *checked = 0;
  for (uint32_t v = 0; v < d->positions.size(); ++v) {
    if (!decodes_with(transform, v, p)) continue;
    ++*checked;
    differ += d->positions[v] != full.positions[v];
  }
  return differ;
}

TEST(MeshCodec, PatchesDecodeIndependently) {
  for (BorderRule rule : {BorderRule::kPB, BorderRule::kPBSym})
    for (bool lifted : {false, true}) {
      EncodeOptions o;
      o.border = rule;
      o.transform = lifted ? WaveletTransform::kLifted
                           : WaveletTransform::kButterfly;  // lifted: each stream updates its own
                                                            // vertices (format version 8)
      auto e = encode_mesh(sample().hierarchy, sample().positions, o);
      ASSERT_TRUE(e.ok()) << e.error().message;
      EXPECT_EQ(e->lifted, lifted);
      auto full = decode_mesh(bytes_of(e->file));
      ASSERT_TRUE(full.ok());
      auto transform =
          build_patch_transform(full->hierarchy, full->segmentation_level, full->face_patch, rule);
      ASSERT_TRUE(transform.ok());
      ASSERT_GE(transform->patch_count, 2u);
      for (uint32_t p = 0; p < transform->patch_count; ++p) {
        size_t checked = 0;
        const size_t differ = differs_alone(e->file, *transform, *full, p, &checked);
        EXPECT_GT(checked, 0u);
        EXPECT_EQ(differ, 0u) << border_rule_name(rule) << (lifted ? " lifted" : "") << " patch "
                              << p;
      }
    }
}

// A cube subdivided 5 times whose six sides bulge out smoothly (zero at the cube's edges): a
// surface with 90-degree creases along 12 base edges and smooth elsewhere.
SrMesh bulging_cube() {
  SrMesh sr = testing::subdivide(shapes::cube(), 5, Predictor::kLazy);
  for (Vec3d& p : sr.positions) {
    double c[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      if (c[k] != 0 && c[k] != 1) continue;
      const double u = c[(k + 1) % 3], w = c[(k + 2) % 3];
      c[k] += (c[k] == 0 ? -0.08 : 0.08) * std::sin(std::numbers::pi * u) *
              std::sin(std::numbers::pi * w);
      break;
    }
    p = {c[0], c[1], c[2]};
  }
  return sr;
}

// Crease patches: the six sides are the patches, the file decodes to the encoder's
// reconstruction and each side alone (PB) to its part of it, and at equal bytes the error is
// lower than with one patch, whose smooth prediction spends bytes across the creases.
TEST(MeshCodec, CreasePatchesFollowTheCreases) {
  const SrMesh cube = bulging_cube();
  EncodeOptions o = one_cluster(1500);
  o.border = BorderRule::kPB;
  o.crease_angle_degrees = 30;
  auto creased = encode_mesh(cube.hierarchy, cube.positions, o);
  ASSERT_TRUE(creased.ok()) << creased.error().message;
  EXPECT_EQ(creased->patch_count, 6u);
  EXPECT_EQ(creased->segmentation_level, 0);
  auto full = decode_mesh(bytes_of(creased->file));
  ASSERT_TRUE(full.ok()) << full.error().message;
  EXPECT_EQ(full->positions, creased->reconstruction);
  auto transform =
      build_patch_transform(full->hierarchy, full->segmentation_level, full->face_patch, o.border);
  ASSERT_TRUE(transform.ok());
  for (uint32_t p = 0; p < transform->patch_count; ++p) {
    size_t checked = 0;
    const size_t differ = differs_alone(creased->file, *transform, *full, p, &checked);
    EXPECT_GT(checked, 0u);
    EXPECT_EQ(differ, 0u) << "patch " << p;
  }
  o.crease_angle_degrees = 0;
  auto smooth = encode_mesh(cube.hierarchy, cube.positions, o);
  ASSERT_TRUE(smooth.ok()) << smooth.error().message;
  EXPECT_EQ(smooth->patch_count, 1u);
  const double with = psnr(creased->reconstruction, creased->sr_positions);
  const double without = psnr(smooth->reconstruction, smooth->sr_positions);
  EXPECT_GT(with, without + 10) << with << " " << without;  // measured 84.2, 61.6 dB
  // The whole streams: the creases' coefficients are what the smooth prediction adds.
  o.max_bytes = 0;
  o.crease_angle_degrees = 30;
  auto creased_full = encode_mesh(cube.hierarchy, cube.positions, o);
  o.crease_angle_degrees = 0;
  auto smooth_full = encode_mesh(cube.hierarchy, cube.positions, o);
  ASSERT_TRUE(creased_full.ok() && smooth_full.ok());
  EXPECT_LT(creased_full->file.size(), 0.7 * smooth_full->file.size());  // measured 2072, 4550
  // The automatic choice (the default) takes the creases: the cube's edges are long chains.
  o.crease_angle_degrees = -1;
  auto automatic = encode_mesh(cube.hierarchy, cube.positions, o);
  ASSERT_TRUE(automatic.ok()) << automatic.error().message;
  EXPECT_EQ(automatic->crease_angle_degrees, kAutoCreaseAngle);
  EXPECT_EQ(automatic->patch_count, 6u);
  EXPECT_EQ(EncodeOptions{}.crease_angle_degrees, -1.0);
  for (double angle : {180.0, std::nan("")}) {
    o.crease_angle_degrees = angle;
    EXPECT_EQ(encode_mesh(cube.hierarchy, cube.positions, o).error().code,
              ErrorCode::kInvalidArgument);
  }
}

// A decoder opened once on the fixed chunks decodes growing prefixes (a stream arriving) and
// per-patch budgets to exactly what decode_mesh gives for each.
TEST(ProgressiveDecoder, EveryPrefixMatchesTheOneShotDecode) {
  EncodeOptions o;
  o.max_bytes = 30000;
  auto e = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(e.ok()) << e.error().message;
  const std::span<const uint8_t> file = bytes_of(e->file);
  auto view = read_container(file);
  ASSERT_TRUE(view.ok());
  const uint64_t start = view->chunks[2].offset + view->chunks[2].length;
  auto decoder = ProgressiveDecoder::open(file.first(start));  // the fixed chunks alone
  ASSERT_TRUE(decoder.ok()) << decoder.error().message;
  EXPECT_EQ(decoder->hierarchy().total_vertex_count(), e->sr_positions.size());
  int count = 0;
  for (uint64_t n = start; n <= file.size(); n += (file.size() - start) / 20) {
    auto progressive = decoder->decode(file.first(n));
    auto one_shot = decode_mesh(file, prefix_options(n));
    ASSERT_TRUE(progressive.ok() && one_shot.ok()) << n;
    ASSERT_EQ(progressive->positions, one_shot->positions) << "prefix " << n;
    EXPECT_EQ(progressive->bytes_used, one_shot->bytes_used);
    EXPECT_EQ(progressive->truncated, one_shot->truncated);
    ASSERT_EQ(progressive->streams.size(), one_shot->streams.size());
    for (size_t s = 0; s < one_shot->streams.size(); ++s)
      EXPECT_EQ(progressive->streams[s].coded_bytes, one_shot->streams[s].coded_bytes);
    ++count;
  }
  EXPECT_GE(count, 20);
  // Options apply per decode: a prefix length, and one patch alone.
  auto cut = decoder->decode(file, prefix_options(start + 100));
  ASSERT_TRUE(cut.ok());
  EXPECT_EQ(cut->positions, decode_mesh(file, prefix_options(start + 100))->positions);
  DecodeOptions alone;
  alone.default_patch_bytes = 0;
  alone.patch_bytes = {{0, UINT64_MAX}};
  auto patch = decoder->decode(file, alone);
  ASSERT_TRUE(patch.ok());
  EXPECT_EQ(patch->positions, decode_mesh(file, alone)->positions);
  EXPECT_EQ(decoder->border(), decode_mesh(file)->border);
  EXPECT_EQ(std::vector<uint32_t>(decoder->face_patch().begin(), decoder->face_patch().end()),
            decode_mesh(file)->face_patch);
}

// decode() leaves the decoder unchanged: two threads decoding different prefixes at once get
// what each prefix decodes to alone.
TEST(ProgressiveDecoder, ConcurrentDecodesAgree) {
  const EncodedMesh& e = full_encoding();
  const std::span<const uint8_t> file = bytes_of(e.file);
  auto decoder = ProgressiveDecoder::open(file);
  ASSERT_TRUE(decoder.ok());
  const uint64_t sizes[2] = {file.size() / 2, file.size()};
  std::vector<Vec3d> got[2];
  std::thread threads[2];
  for (int k = 0; k < 2; ++k)
    threads[k] = std::thread([&, k] {
      for (int round = 0; round < 3; ++round) {
        auto d = decoder->decode(file, prefix_options(sizes[k]));
        if (d) got[k] = std::move(d->positions);
      }
    });
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < 2; ++k)
    EXPECT_EQ(got[k], decode_mesh(file, prefix_options(sizes[k]))->positions) << sizes[k];
  EXPECT_EQ(got[1], e.reconstruction);
}

TEST(ProgressiveDecoder, RejectsAnotherFileAndBadPrefixes) {
  const EncodedMesh& e = full_encoding();
  const std::span<const uint8_t> file = bytes_of(e.file);
  auto decoder = ProgressiveDecoder::open(file);
  ASSERT_TRUE(decoder.ok());
  // Another file: the same mesh with other options (other fixed chunks).
  EncodeOptions o;
  o.border = BorderRule::kPB;
  auto other = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(other.ok());
  auto wrong = decoder->decode(bytes_of(other->file));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("not a prefix of the file"), std::string::npos);
  // A prefix that ends inside the fixed chunks, for open() and for decode().
  auto view = read_container(file);
  ASSERT_TRUE(view.ok());
  const uint64_t start = view->chunks[2].offset + view->chunks[2].length;
  EXPECT_FALSE(ProgressiveDecoder::open(file.first(start - 1)).ok());
  EXPECT_FALSE(decoder->decode(file.first(start - 1)).ok());
  EXPECT_FALSE(ProgressiveDecoder::open({}).ok());
  // A flipped coefficient byte is reported, and the decoder still decodes the intact file.
  ASSERT_GT(view->chunks.size(), 3u);
  ASSERT_EQ(view->chunks[3].type, ChunkType::kCoefficients);
  std::string damaged = e.file;
  damaged[view->chunks[3].offset + view->chunks[3].length / 2] ^= 0x5A;
  auto bad = decoder->decode(bytes_of(damaged));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("checksum"), std::string::npos) << bad.error().message;
  auto intact = decoder->decode(file);
  ASSERT_TRUE(intact.ok());
  EXPECT_EQ(intact->positions, e.reconstruction);
}

// A file decoded without any patch data, its patches predicted by Butterfly and by midpoints,
// and the patch transform of the file (the streams of its vertices).
struct WithoutPatches {
  Result<DecodedMesh> butterfly, midpoint;
  Result<PatchTransform> transform;
};
WithoutPatches decode_without_patches(const std::string& file) {
  DecodeOptions none;
  none.default_patch_bytes = 0;
  auto butterfly = decode_mesh(bytes_of(file), none);
  none.undecoded = UndecodedPrediction::kMidpoint;
  auto midpoint = decode_mesh(bytes_of(file), none);
  Result<PatchTransform> transform = make_error(ErrorCode::kInvalidArgument, "not decoded");
  if (midpoint)
    transform = build_patch_transform(midpoint->hierarchy, midpoint->segmentation_level,
                                      midpoint->face_patch, midpoint->border);
  return {std::move(butterfly), std::move(midpoint), std::move(transform)};
}

TEST(MeshCodec, UndecodedPatchesGetMidpointsOrButterfly) {
  // The plain Butterfly: a patch's odd vertices end at their parents' midpoints (the lifted one
  // predicts from its coarse values, which the update of finer levels then moves).
  EncodeOptions plain;
  plain.transform = WaveletTransform::kButterfly;
  const auto encoded = encode_mesh(sample().hierarchy, sample().positions, plain);
  ASSERT_TRUE(encoded.ok()) << encoded.error().message;
  auto [butterfly, midpoint, t] = decode_without_patches(encoded->file);
  ASSERT_TRUE(butterfly.ok() && midpoint.ok() && t.ok());
  EXPECT_NE(butterfly->positions, midpoint->positions);
  // Midpoints: every odd vertex of a patch stream is the midpoint of its parent edge.
  const SrHierarchy& h = midpoint->hierarchy;
  size_t patch_vertices = 0;
  for (uint32_t v = h.base_vertex_count(); v < h.total_vertex_count(); ++v) {
    if (t->vertex_stream[v] >= t->patch_count) continue;
    ++patch_vertices;
    const auto& [a, b] = h.parent(v);
    const Vec3d mid = 0.5 * (midpoint->positions[a] + midpoint->positions[b]);
    ASSERT_LT(norm(midpoint->positions[v] - mid), 1e-12);
  }
  EXPECT_GT(patch_vertices, 0u);
}

// The lifted Butterfly with several streams: an undecoded patch's prediction changes only its
// own vertices; the global and border vertices, whose updates come from their own streams, are
// the same with either prediction.
TEST(MeshCodec, UndecodedLiftedPatchesLeaveTheOtherStreamsAlone) {
  const EncodedMesh& e = full_encoding();
  ASSERT_TRUE(e.lifted);
  ASSERT_GE(e.streams.size(), 3u);
  auto [butterfly, midpoint, t] = decode_without_patches(e.file);
  ASSERT_TRUE(butterfly.ok() && midpoint.ok() && t.ok());
  size_t shared = 0, patch_differ = 0;
  for (uint32_t v = 0; v < midpoint->positions.size(); ++v) {
    if (t->vertex_stream[v] < t->patch_count) {
      patch_differ += butterfly->positions[v] != midpoint->positions[v];
      continue;
    }
    ++shared;
    ASSERT_EQ(butterfly->positions[v], midpoint->positions[v]) << v;
  }
  EXPECT_GT(shared, 0u);
  EXPECT_GT(patch_differ, 0u);
}

TEST(MeshCodec, FlippedBytesAreDetected) {
  EncodeOptions o;
  o.max_bytes = 8000;
  auto e = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(e.ok());
  auto view = read_container(bytes_of(e->file));
  ASSERT_TRUE(view.ok());
  std::mt19937 rng(3);
  for (const ChunkView& c : view->chunks)
    for (int k = 0; k < 4; ++k) {
      std::string damaged = e->file;
      const uint64_t at = c.offset + rng() % std::max<uint32_t>(c.length, 1);
      damaged[at] = static_cast<char>(damaged[at] ^ (1 << (rng() % 8)));
      auto d = decode_mesh(bytes_of(damaged));
      ASSERT_FALSE(d.ok()) << "flip at " << at << " not detected";
      EXPECT_NE(d.error().message.find("checksum"), std::string::npos) << d.error().message;
    }
  // Flips in the container header and index too.
  for (uint64_t at = 0; at < view->chunks[0].offset; ++at) {
    std::string damaged = e->file;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
    EXPECT_FALSE(decode_mesh(bytes_of(damaged)).ok()) << at;
  }
}

// Rewrites one fixed chunk's payload (with a valid CRC) to test the payload readers.
std::string with_payload(const std::string& file, ChunkType type,
                         const std::function<void(std::vector<uint8_t>&)>& edit) {
  auto view = read_container(bytes_of(file));
  std::vector<Chunk> chunks;
  for (const ChunkView& c : view->chunks) {
    Chunk chunk{c.type, c.part, c.stream, {c.bytes.begin(), c.bytes.end()}};
    if (c.type == type) edit(chunk.payload);
    chunks.push_back(std::move(chunk));
  }
  return *write_container(chunks);
}

TEST(MeshCodec, HostileHeadersGiveClearErrors) {
  const std::string& file = full_encoding().file;
  auto expect_error = [](const std::string& bytes, const std::string& what) {
    auto d = decode_mesh(bytes_of(bytes));
    ASSERT_FALSE(d.ok()) << what;
    EXPECT_NE(d.error().message.find(what), std::string::npos) << d.error().message;
  };
  expect_error(file.substr(0, 10), "truncated header");
  expect_error("SRWX" + file.substr(4), "bad magic");
  std::string future = file;
  future[4] = 9;
  const uint32_t crc = crc32c(future.data(), 16);
  std::memcpy(future.data() + 16, &crc, 4);
  expect_error(future, "version 9");
  // Absurd level count, base size, weights and segmentation.
  expect_error(with_payload(file, ChunkType::kHeader, [](auto& p) { p[0] = 40; }), "levels");
  expect_error(with_payload(file, ChunkType::kHeader,
                            [](auto& p) {
                              const int levels = p[0];
                              p[0] = 16;
                              for (int j = levels; j < 16; ++j)
                                p.insert(p.end(), p.end() - 4, p.end());
                            }),
               "limit");
  expect_error(
      with_payload(file, ChunkType::kHeader, [](auto& p) { std::memset(p.data() + 24, 0x7F, 4); }),
      "limit");
  expect_error(with_payload(file, ChunkType::kHeader, [](auto& p) { p.resize(p.size() - 4); }),
               "codec header");
  expect_error(with_payload(file, ChunkType::kHeader,
                            [](auto& p) { std::memset(p.data() + p.size() - 4, 0xFF, 4); }),
               "weight");
  expect_error(with_payload(file, ChunkType::kBaseMesh, [](auto& p) { p.resize(p.size() / 2); }),
               "base mesh");
  expect_error(
      with_payload(file, ChunkType::kSegmentation, [](auto& p) { std::memset(p.data(), 0xFF, 4); }),
      "patches");
  expect_error(with_payload(file, ChunkType::kSegmentation, [](auto& p) { p.resize(6); }),
               "segmentation");
  // An unknown transform, and the lifted transform in a file of several streams that says it
  // is of version 7 (where it was for one stream only).
  ASSERT_GE(full_encoding().streams.size(), 2u);
  ASSERT_TRUE(full_encoding().lifted);
  expect_error(with_payload(file, ChunkType::kHeader, [](auto& p) { p[41] = 2; }),
               "unknown transform");
  std::string seven = file;
  seven[4] = 7;
  const uint32_t seven_crc = crc32c(seven.data(), 16);
  std::memcpy(seven.data() + 16, &seven_crc, 4);
  expect_error(seven, "before version 8");
}

TEST(MeshCodec, RejectsBadInputAndOptions) {
  const SrMesh& s = sample();
  std::vector<Vec3d> nan = s.positions;
  nan[5].x = NAN;
  EXPECT_EQ(encode_mesh(s.hierarchy, nan).error().code, ErrorCode::kInvalidMesh);
  EncodeOptions both;
  both.max_bytes = 1000;
  both.target_psnr = 50;
  EXPECT_EQ(encode_mesh(s.hierarchy, s.positions, both).error().code, ErrorCode::kInvalidArgument);
  EncodeOptions tiny;
  tiny.max_bytes = 100;
  auto e = encode_mesh(s.hierarchy, s.positions, tiny);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kBudgetTooSmall);
  EXPECT_STREQ(error_code_name(e.error().code), "budget-too-small");
  EXPECT_NE(e.error().message.find("below"), std::string::npos);
  for (double tau : {0.0, -1.0, 1.5, 1e-4, double(NAN)}) {
    EncodeOptions o;
    o.tangent_weight = tau;
    EXPECT_EQ(encode_mesh(s.hierarchy, s.positions, o).error().code, ErrorCode::kInvalidArgument)
        << tau;
  }
}

// One patch is coded as a segmentation of level 0 (one stream) unless the level was asked for;
// at the same budget that loses nothing against the two streams of level J - 3.
TEST(MeshCodec, OnePatchIsOneStream) {
  EncodeOptions o;
  o.segment.clusters = 1;
  o.max_bytes = 6000;
  auto one = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(one.ok()) << one.error().message;
  EXPECT_EQ(one->patch_count, 1u);
  EXPECT_EQ(one->segmentation_level, 0);
  EXPECT_EQ(one->streams.size(), 1u);
  o.segment.level = sample().hierarchy.levels() - 3;
  auto two = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_EQ(two->segmentation_level, o.segment.level);
  EXPECT_EQ(two->streams.size(), 2u);
  EXPECT_GE(psnr(one->reconstruction, one->sr_positions),
            psnr(two->reconstruction, two->sr_positions));
  auto d = decode_mesh(bytes_of(one->file));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->positions, one->reconstruction);
}

// One cluster takes the lifted Butterfly: its files decode to the encoder's reconstruction at
// every budget, the whole stream within the quantisation floor (the base's error now spreads
// through the synthesis, but the base is coded finely enough); the plain Butterfly
// (WaveletTransform::kButterfly, --no-update) gives the plain one.
TEST(MeshCodec, OneClusterTakesTheLiftedButterfly) {
  for (uint64_t budget : {uint64_t{0}, uint64_t{2500}, uint64_t{8000}}) {
    auto e = encode_mesh(sample().hierarchy, sample().positions, one_cluster(budget));
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_TRUE(e->lifted) << budget;
    EXPECT_EQ(e->streams.size(), 1u);
    auto d = decode_mesh(bytes_of(e->file));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->positions, e->reconstruction) << budget;
    auto s = summarize_mesh_file(bytes_of(e->file));
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_TRUE(s->lifted);
    if (budget > 0) {
      EXPECT_LE(e->file.size(), budget);
      continue;
    }
    const double tau = e->tangent_weight;
    double sum = 0;
    for (size_t v = 0; v < e->sr_positions.size(); ++v)
      sum += squared_norm(d->positions[v] - e->sr_positions[v]);
    EXPECT_LT(std::sqrt(sum / e->sr_positions.size()), e->step / tau);
    EXPECT_GT(psnr(d->positions, e->sr_positions), 96.0 + 20 * std::log10(tau));
  }
  EncodeOptions plain = one_cluster(8000);
  plain.transform = WaveletTransform::kButterfly;
  auto p = encode_mesh(sample().hierarchy, sample().positions, plain);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_FALSE(p->lifted);
  auto d = decode_mesh(bytes_of(p->file));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->positions, p->reconstruction);
}

// WaveletTransform::kAuto: the file is one of the two transforms' own. Under a budget that cuts
// a stream, the one whose reconstruction is nearer the SR input (by the allocation's weighing of
// the normal and tangential errors); else (no budget, whole streams, a PSNR target) the smaller
// one. On a noisy cube (flat faces and sharp edges, like fandisk) the plain Butterfly wins some
// budgets and the lifted one others, so both choices are exercised.
TEST(MeshCodec, AutoTransformKeepsTheBetterCoding) {
  SrMesh cube = testing::subdivide(shapes::cube(), 5, Predictor::kLazy);
  testing::add_noise(cube.positions, 0.002, 5);
  auto encode = [&](EncodeOptions o, WaveletTransform t) {
    o.transform = t;
    o.crease_angle_degrees = 0;  // the roughness segmentation (the automatic choice: the sides)
    return encode_mesh(cube.hierarchy, cube.positions, o);
  };
  auto coded = [&](EncodeOptions o, WaveletTransform t) {
    auto e = encode(o, t);
    EXPECT_TRUE(e.ok()) << e.error().message;
    return e ? std::move(*e) : EncodedMesh{};
  };
  // The weighted error: normal component in full, tangential times tau^2, against the
  // area-weighted vertex normals of the SR input.
  std::vector<Vec3d> normal(cube.positions.size());
  for (const Tri& t : level_triangles(cube.hierarchy, cube.hierarchy.levels())) {
    const Vec3d* p = cube.positions.data();
    for (uint32_t v : t) normal[v] += cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
  }
  auto error = [&](const EncodedMesh& e) {
    double sum = 0;
    for (size_t v = 0; v < e.reconstruction.size(); ++v) {
      const uint32_t u = e.input_vertex[v];
      const Vec3d d = e.reconstruction[v] - cube.positions[u];
      const double along = dot(d, normalized(normal[u]));
      sum +=
          along * along + e.tangent_weight * e.tangent_weight * (squared_norm(d) - along * along);
    }
    return sum;
  };
  auto whole = [](const EncodedMesh& e) {
    for (const StreamSummary& s : e.streams)
      if (s.stopped_early || s.coded_bytes != s.full_bytes) return false;
    return true;
  };
  std::map<bool, int> chosen;
  for (uint64_t budget : {uint64_t{0}, uint64_t{1500}, uint64_t{3000}, uint64_t{6000},
                          uint64_t{12000}, uint64_t{24000}}) {
    EncodeOptions o = one_cluster(budget);
    const EncodedMesh lifted = coded(o, WaveletTransform::kLifted);
    const EncodedMesh plain = coded(o, WaveletTransform::kButterfly);
    const EncodedMesh best = coded(o, WaveletTransform::kAuto);
    const bool by_size = budget == 0 || (whole(lifted) && whole(plain));
    const bool plain_better =
        by_size ? plain.file.size() < lifted.file.size() : error(plain) < error(lifted);
    const EncodedMesh& expected = plain_better ? plain : lifted;
    EXPECT_EQ(best.file, expected.file) << budget;
    EXPECT_EQ(best.lifted, !plain_better) << budget;
    EXPECT_EQ(best.reconstruction, expected.reconstruction) << budget;
    ++chosen[best.lifted];
    o.threads = 1;  // the same choice and bytes on one thread
    EXPECT_EQ(coded(o, WaveletTransform::kAuto).file, best.file) << budget;
  }
  EXPECT_GT(chosen[true], 0);
  EXPECT_GT(chosen[false], 0);
  // Without the reconstruction: the same choice and file.
  EncodeOptions o = one_cluster(6000);
  o.reconstruct = false;
  const EncodedMesh quick = coded(o, WaveletTransform::kAuto);
  EXPECT_TRUE(quick.reconstruction.empty());
  o.reconstruct = true;
  EXPECT_EQ(quick.file, coded(o, WaveletTransform::kAuto).file);
  // A PSNR target: the smaller of the two files that reach it.
  o = one_cluster();
  o.target_psnr = 75;
  const EncodedMesh lifted = coded(o, WaveletTransform::kLifted);
  const EncodedMesh plain = coded(o, WaveletTransform::kButterfly);
  EXPECT_EQ(coded(o, WaveletTransform::kAuto).file,
            (plain.file.size() < lifted.file.size() ? plain : lifted).file);
  // Budgets near the fixed parts (the two transforms' base meshes differ): where only one
  // transform fits, auto gives its file; where neither does, the error is the budget's.
  int one_fits = 0;
  for (uint64_t budget = 200; budget < 400 && one_fits == 0; ++budget) {
    const EncodeOptions b = one_cluster(budget);
    auto l = encode(b, WaveletTransform::kLifted), p = encode(b, WaveletTransform::kButterfly);
    auto best = encode(b, WaveletTransform::kAuto);
    ASSERT_EQ(best.ok(), l.ok() || p.ok()) << budget;
    if (!best) {
      EXPECT_EQ(best.error().code, ErrorCode::kBudgetTooSmall) << budget;
    } else if (l.ok() != p.ok()) {
      EXPECT_EQ(best->file, (l ? *l : *p).file) << budget;
      ++one_fits;
    }
  }
  EXPECT_GT(one_fits, 0);
  // An unknown transform is refused.
  o = one_cluster(6000);
  o.transform = static_cast<WaveletTransform>(7);
  EXPECT_FALSE(encode_mesh(cube.hierarchy, cube.positions, o).ok());
}

// A mesh of two parts makes two patches even with one cluster: the lifted Butterfly, each
// stream updating its own vertices (before format version 8: the plain one).
TEST(MeshCodec, SeveralPartsTakeTheLiftedButterflyStreamByStream) {
  TriMesh two = shapes::icosahedron();
  const TriMesh other = shapes::icosahedron();
  const uint32_t n = static_cast<uint32_t>(two.positions.size());
  for (const Vec3d& p : other.positions) two.positions.push_back(p + Vec3d{3, 0, 0});
  for (const Tri& t : other.triangles) two.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  SrMesh sr = testing::subdivide(two, 3, Predictor::kButterfly);
  testing::add_noise(sr.positions, 0.01, 3);
  auto e = encode_mesh(sr.hierarchy, sr.positions, one_cluster(4000));
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_GE(e->streams.size(), 2u);
  EXPECT_TRUE(e->lifted);
  auto d = decode_mesh(bytes_of(e->file));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->positions, e->reconstruction);
}

TEST(MeshCodec, SummaryListsStreamsAndTruncationPoints) {
  EncodeOptions o;
  o.max_bytes = 12000;
  auto e = encode_mesh(sample().hierarchy, sample().positions, o);
  ASSERT_TRUE(e.ok());
  auto s = summarize_mesh_file(bytes_of(e->file));
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->file_bytes, e->file.size());
  EXPECT_EQ(s->patch_count, e->patch_count);
  EXPECT_EQ(s->vertices, sample().hierarchy.total_vertex_count());
  uint64_t coded = 0;
  for (const StreamSummary& st : s->streams) coded += st.coded_bytes;
  EXPECT_EQ(coded, e->coefficient_bytes);
  ASSERT_FALSE(s->parts.empty());
  // Per stream, the estimated distortion falls part after part.
  std::map<uint32_t, double> last;
  for (const FileSummary::Part& p : s->parts) {
    ASSERT_GE(p.distortion, 0);
    if (last.count(p.stream)) {
      EXPECT_LE(p.distortion, last[p.stream]);
    }
    last[p.stream] = p.distortion;
  }
}

std::string read_golden(const std::string& name) {
  std::ifstream in(std::string(SRWAVE_TEST_DATA) + "/golden/" + name + ".srw", std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A golden file decodes forever to its stored positions.
void expect_golden_decodes(const std::string& name) {
  const std::string dir = std::string(SRWAVE_TEST_DATA) + "/golden/";
  const std::string file = read_golden(name);
  ASSERT_FALSE(file.empty()) << name;
  auto d = decode_mesh(bytes_of(file), {}, name);
  ASSERT_TRUE(d.ok()) << d.error().message;
  std::ifstream expected(dir + name + "_decoded.txt");
  size_t n = 0;
  Vec3d p;
  while (expected >> p.x >> p.y >> p.z) {
    ASSERT_LT(n, d->positions.size());
    EXPECT_LT(norm(d->positions[n] - p), 1e-12) << n;
    ++n;
  }
  EXPECT_EQ(n, d->positions.size());
}

// Format version 2 (no tangent weight: tau = 1), written by srwave before version 3.
TEST(MeshCodec, GoldenVersion2) {
  expect_golden_decodes("mesh_v2");
}

// Format version 3 (no neighbour contexts), written by srwave before version 4.
TEST(MeshCodec, GoldenVersion3) {
  expect_golden_decodes("mesh_v3");
}

// Format version 4 (no quiet groups), written by srwave before version 5.
TEST(MeshCodec, GoldenVersion4) {
  expect_golden_decodes("mesh_v4");
}

// Format version 5 (no base normal refinement), written by srwave before version 6.
TEST(MeshCodec, GoldenVersion5) {
  expect_golden_decodes("mesh_v5");
}

// Format version 6 (the plain Butterfly only), written by srwave before version 7: a file with
// a base normal refinement of 3 bits.
TEST(MeshCodec, GoldenVersion6) {
  expect_golden_decodes("mesh_v6");
  auto s = summarize_mesh_file(bytes_of(read_golden("mesh_v6")));
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->container_version, 6);
  EXPECT_EQ(s->tangent_weight, 0.125);
  EXPECT_EQ(s->base_normal_bits, 3);
  EXPECT_FALSE(s->lifted);
}

// Format version 7 (the lifted Butterfly with one stream only), written by srwave before
// version 8: one cluster, the lifted Butterfly, a base normal refinement of 3 bits.
TEST(MeshCodec, GoldenVersion7) {
  expect_golden_decodes("mesh_v7");
  auto s = summarize_mesh_file(bytes_of(read_golden("mesh_v7")));
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->container_version, 7);
  EXPECT_EQ(s->base_normal_bits, 3);
  EXPECT_TRUE(s->lifted);
}

// Format version 8, the current one: SRWAVE_WRITE_GOLDEN=1 rewrites it (only for a new version).
// Two clusters: several streams with the lifted Butterfly.
TEST(MeshCodec, GoldenVersion8) {
  const std::string dir = std::string(SRWAVE_TEST_DATA) + "/golden/";
  if (std::getenv("SRWAVE_WRITE_GOLDEN")) {
    SrMesh small = half_rough_sphere(3);
    EncodeOptions o;
    o.max_bytes = 4000;
    o.segment.level = 1;  // patches of level 1 even where they would merge into one
    auto e = encode_mesh(small.hierarchy, small.positions, o);
    ASSERT_TRUE(e.ok()) << e.error().message;
    ASSERT_TRUE(e->lifted);
    ASSERT_GE(e->streams.size(), 3u);
    std::ofstream(dir + "mesh_v8.srw", std::ios::binary) << e->file;
    std::ofstream out(dir + "mesh_v8_decoded.txt");
    out.precision(17);
    for (const Vec3d& p : e->reconstruction) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
  }
  expect_golden_decodes("mesh_v8");
  auto s = summarize_mesh_file(bytes_of(read_golden("mesh_v8")));
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->container_version, 8);
  EXPECT_TRUE(s->lifted);
  EXPECT_GE(s->streams.size(), 3u);
}

}  // namespace
}  // namespace srwave
