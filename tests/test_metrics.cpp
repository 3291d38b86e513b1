// Surface distance and MSDM2: analytic cases, determinism, the MSDM2 properties, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "shapes.h"
#include "srwave/metrics.h"
#include "test_support.h"

namespace srwave {
namespace {

TriMesh translated(TriMesh m, const Vec3d& t) {
  for (Vec3d& p : m.positions) p += t;
  return m;
}

TriMesh scaled(TriMesh m, double s) {
  for (Vec3d& p : m.positions) p *= s;
  return m;
}

std::vector<Vec3d> vertex_normals(const TriMesh& m) {
  std::vector<Vec3d> n(m.positions.size());
  for (const Tri& t : m.triangles) {
    const Vec3d fn =
        cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    for (uint32_t v : t) n[v] += fn;
  }
  for (Vec3d& v : n) v = normalized(v);
  return n;
}

// Every vertex moved along its normal by amplitude * u, u uniform in [-1, 1] from a fixed seed,
// so that larger amplitudes scale the same pattern.
TriMesh with_noise(const TriMesh& m, double amplitude, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Vec3d> n = vertex_normals(m);
  TriMesh out = m;
  for (size_t v = 0; v < m.positions.size(); ++v) out.positions[v] += (amplitude * u(rng)) * n[v];
  return out;
}

// Umbrella-operator smoothing, `iterations` steps of weight 1/2.
TriMesh smoothed(const TriMesh& m, int iterations) {
  std::vector<std::vector<uint32_t>> ring(m.positions.size());
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      ring[t[k]].push_back(t[(k + 1) % 3]);
      ring[t[k]].push_back(t[(k + 2) % 3]);
    }
  TriMesh out = m;
  for (int it = 0; it < iterations; ++it) {
    std::vector<Vec3d> next = out.positions;
    for (size_t v = 0; v < ring.size(); ++v) {
      Vec3d c;
      for (uint32_t w : ring[v]) c += out.positions[w];
      c *= 1.0 / static_cast<double>(ring[v].size());
      next[v] = 0.5 * out.positions[v] + 0.5 * c;
    }
    out.positions = std::move(next);
  }
  return out;
}

// A sphere with smooth bumps: features for smoothing to remove.
TriMesh bumpy_sphere(int levels) {
  TriMesh m = shapes::sphere(levels);
  for (Vec3d& p : m.positions)
    p *= 1.0 + 0.08 * std::sin(5 * p.x) * std::sin(5 * p.y) * std::sin(5 * p.z);
  return m;
}

double rms_between(const TriMesh& a, const TriMesh& b) {
  auto r = surface_distance(a, b);
  EXPECT_TRUE(r.ok());
  return r->rms;
}

// The vertex PSNR: half the vertices moved by d (RMS d / sqrt 2) against REF's box diagonal; the
// same positions give +inf; a peak given is used as it is.
TEST(VertexPsnr, KnownOffsetsAndThePeak) {
  std::vector<Vec3d> ref = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}, {0, 0, 12}};
  std::vector<Vec3d> test = ref;
  const double d = 0.01;
  test[1].x += d;
  test[3].y -= d;
  const double diagonal = 13;  // sqrt(3^2 + 4^2 + 12^2)
  EXPECT_NEAR(vertex_psnr_db(ref, test), 20 * std::log10(diagonal / (d / std::sqrt(2.0))), 1e-9);
  EXPECT_NEAR(vertex_psnr_db(ref, test, 1.0), 20 * std::log10(1.0 / (d / std::sqrt(2.0))), 1e-9);
  EXPECT_EQ(vertex_psnr_db(ref, ref), std::numeric_limits<double>::infinity());
  // The peak is REF's box: a TEST vertex far outside it does not raise it (RMS 100 / 2).
  test = ref;
  test[0] = {100, 0, 0};
  EXPECT_NEAR(vertex_psnr_db(ref, test), 20 * std::log10(diagonal / 50), 1e-9);
}

TEST(SurfaceDistance, MeshAgainstItselfIsZero) {
  const TriMesh m = shapes::torus(40, 20);
  auto r = surface_distance(m, m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->rms, 0.0);
  EXPECT_EQ(r->hausdorff, 0.0);
  EXPECT_EQ(r->ref_to_test.mean, 0.0);
  EXPECT_TRUE(std::isinf(r->psnr_db));
}

TEST(SurfaceDistance, PlaneMovedAlongNormalGivesT) {
  const TriMesh ref = shapes::plane_grid(16, 16, 2.0, 1.0);
  const double t = 0.0125;
  const TriMesh test = translated(ref, {0, 0, t});
  DistanceOptions options;
  options.samples = 50'000;
  auto r = surface_distance(ref, test, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const DirectedDistance* d : {&r->ref_to_test, &r->test_to_ref}) {
    EXPECT_NEAR(d->rms, t, 1e-12);
    EXPECT_NEAR(d->mean, t, 1e-12);
    EXPECT_NEAR(d->max, t, 1e-12);
    EXPECT_NEAR(d->area, 2.0, 1e-12);
    EXPECT_EQ(d->area_samples, 50'000u);
    EXPECT_EQ(d->vertex_samples, 17u * 17u);
  }
  EXPECT_NEAR(r->rms, t, 1e-12);
  EXPECT_NEAR(r->hausdorff, t, 1e-12);
  // PSNR follows exactly from the RMS and REF's bounding-box diagonal.
  EXPECT_DOUBLE_EQ(r->bbox_diagonal, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(r->psnr_db, 20 * std::log10(std::sqrt(5.0) / r->rms));
  EXPECT_DOUBLE_EQ(r->rms_relative, r->rms / std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(r->hausdorff_relative, r->hausdorff / std::sqrt(5.0));
}

TEST(SurfaceDistance, ConcentricSpheresGiveDelta) {
  const double radius = 2.0, delta = 0.02;
  const TriMesh ref = shapes::sphere(5, radius);
  const TriMesh test = shapes::sphere(5, radius + delta);
  auto r = surface_distance(ref, test);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->rms, delta, 0.01 * delta);
  EXPECT_NEAR(r->ref_to_test.mean, delta, 0.01 * delta);
  EXPECT_NEAR(r->test_to_ref.mean, delta, 0.01 * delta);
  EXPECT_NEAR(r->hausdorff, delta, 0.01 * delta);
  EXPECT_DOUBLE_EQ(r->psnr_db, 20 * std::log10(r->bbox_diagonal / r->rms));
  EXPECT_NEAR(r->bbox_diagonal, 2 * radius * std::sqrt(3.0), 1e-9);
}

// REF's index built once, for several TEST meshes: the same reports as building both.
TEST(SurfaceDistance, WithTheReferenceIndexBuilt) {
  const TriMesh ref = shapes::sphere(4, 1.0);
  auto index = SurfaceIndex::build(ref, "REF");
  ASSERT_TRUE(index.ok());
  for (double radius : {1.01, 1.05}) {
    const TriMesh test = shapes::sphere(3, radius);
    auto both = surface_distance(ref, test);
    auto once = surface_distance(ref, *index, test);
    ASSERT_TRUE(both.ok() && once.ok());
    EXPECT_EQ(once->rms, both->rms);
    EXPECT_EQ(once->hausdorff, both->hausdorff);
    EXPECT_EQ(once->psnr_db, both->psnr_db);
    EXPECT_GT(once->rms, 0.5 * (radius - 1));
  }
  TriMesh bad = shapes::sphere(2, 1.0);
  bad.positions[0].x = NAN;  // TEST's index refuses it
  EXPECT_FALSE(surface_distance(ref, *index, bad).ok());
}

TEST(SurfaceDistance, DifferentConnectivityOfTheSameSurfaceIsSmall) {
  // Two tessellations of one sphere: the distance is the chordal error, well below the edge.
  auto r = surface_distance(shapes::sphere(4), shapes::sphere(5));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(r->rms, 0.0);
  EXPECT_LT(r->hausdorff, 0.005);
}

TEST(SurfaceDistance, DeterministicAcrossThreadCounts) {
  const TriMesh ref = shapes::torus(60, 30);
  const TriMesh test = with_noise(ref, 0.01);
  DistanceOptions options;
  options.samples = 100'000;
  options.seed = 42;
  options.per_vertex_distance = true;
  options.threads = 1;
  auto one = surface_distance(ref, test, options);
  options.threads = 2;
  auto two = surface_distance(ref, test, options);
  options.threads = 0;
  auto all = surface_distance(ref, test, options);
  ASSERT_TRUE(one.ok() && two.ok() && all.ok());
  for (const auto* r : {&*two, &*all}) {
    EXPECT_EQ(one->ref_to_test.rms, r->ref_to_test.rms);
    EXPECT_EQ(one->test_to_ref.rms, r->test_to_ref.rms);
    EXPECT_EQ(one->ref_to_test.mean, r->ref_to_test.mean);
    EXPECT_EQ(one->hausdorff, r->hausdorff);
    EXPECT_EQ(one->test_vertex_distance, r->test_vertex_distance);
  }
  // Another seed draws other points but, at this density, the same RMS to well within 1 %.
  options.seed = 43;
  auto other = surface_distance(ref, test, options);
  ASSERT_TRUE(other.ok());
  EXPECT_NE(other->ref_to_test.rms, one->ref_to_test.rms);
  EXPECT_NEAR(other->rms, one->rms, 0.01 * one->rms);
}

TEST(SurfaceDistance, PerVertexDistancesOfTest) {
  const TriMesh ref = shapes::plane_grid(8, 8);
  TriMesh test = ref;
  test.positions[40].z = 0.1;  // an interior vertex lifted
  DistanceOptions options;
  options.per_vertex_distance = true;
  options.samples = 10'000;
  auto r = surface_distance(ref, test, options);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->test_vertex_distance.size(), test.positions.size());
  EXPECT_DOUBLE_EQ(r->test_vertex_distance[40], 0.1);
  EXPECT_EQ(r->test_vertex_distance[0], 0.0);
  EXPECT_DOUBLE_EQ(r->test_to_ref.max, 0.1);  // the vertex sample finds the peak
}

TEST(SurfaceDistance, DefaultSampleCount) {
  const TriMesh m = shapes::sphere(3);  // 1280 faces: the minimum applies
  auto r = surface_distance(m, m);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->ref_to_test.area_samples, kMinDefaultSamples);
}

TEST(SurfaceSampling, StratifiedByAreaAndOnTheSurface) {
  TriMesh m;  // two triangles of areas 1 and 3
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {10, 0, 0}, {16, 0, 0}, {10, 1, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const SurfaceSamples s = sample_surface(m, 1000, 5);
  ASSERT_EQ(s.points.size(), 1000u);
  size_t first = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    const Vec3d& p = s.points[i];
    if (s.face[i] == 0) {
      ++first;
      EXPECT_GE(p.x, 0.0);
      EXPECT_GE(p.y, 0.0);
      EXPECT_LE(p.x / 2 + p.y, 1.0 + 1e-12);
    } else {
      EXPECT_GE(p.x, 10.0);
      EXPECT_LE((p.x - 10) / 6 + p.y, 1.0 + 1e-12);
    }
    EXPECT_EQ(p.z, 0.0);
  }
  EXPECT_EQ(first, 250u);
  // Same seed, same points; another seed, other points.
  EXPECT_EQ(sample_surface(m, 1000, 5).points, s.points);
  EXPECT_NE(sample_surface(m, 1000, 6).points, s.points);
}

TEST(SurfaceDistance, BadInput) {
  const TriMesh good = shapes::cube();
  TriMesh empty;
  auto r = surface_distance(empty, good);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidMesh);
  EXPECT_NE(r.error().message.find("REF"), std::string::npos);

  TriMesh nan = good;
  nan.positions[3].y = std::nan("");
  r = surface_distance(good, nan);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidMesh);
  EXPECT_NE(r.error().message.find("TEST"), std::string::npos);

  TriMesh out_of_range = good;
  out_of_range.triangles[0][1] = 99;
  EXPECT_FALSE(surface_distance(good, out_of_range).ok());

  TriMesh flat = good;
  for (Vec3d& p : flat.positions) p = {1, 2, 3};
  r = surface_distance(flat, good);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("zero area"), std::string::npos);

  DistanceOptions options;
  options.threads = -1;
  r = surface_distance(good, good, options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);

  EXPECT_FALSE(msdm2(empty, good).ok());
  EXPECT_FALSE(msdm2(good, nan).ok());
}

TEST(ErrorColor, BlueToRed) {
  EXPECT_EQ(error_color(0), (Rgb8{0, 0, 255}));
  EXPECT_EQ(error_color(0.5), (Rgb8{0, 255, 0}));
  EXPECT_EQ(error_color(1), (Rgb8{255, 0, 0}));
  EXPECT_EQ(error_color(7), (Rgb8{255, 0, 0}));
  EXPECT_EQ(error_color(std::nan("")), (Rgb8{0, 0, 255}));
}

TEST(Msdm2, IdenticalMeshesGiveZero) {
  const TriMesh m = bumpy_sphere(4);
  MsdmOptions options;
  options.per_vertex = true;
  auto r = msdm2(m, m, options);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->msdm2, 1e-9);
  ASSERT_EQ(r->test_vertex_distortion.size(), m.positions.size());
}

TEST(Msdm2, GrowsWithNoiseAmplitude) {
  const TriMesh ref = bumpy_sphere(4);
  double previous = 0;
  for (double amplitude : {0.001, 0.002, 0.004, 0.008, 0.016}) {
    auto r = msdm2(ref, with_noise(ref, amplitude));
    ASSERT_TRUE(r.ok());
    EXPECT_GT(r->msdm2, previous) << "amplitude " << amplitude;
    EXPECT_LT(r->msdm2, 1.0);
    previous = r->msdm2;
  }
}

TEST(Msdm2, NoiseIsWorseThanSmoothingOfTheSameRms) {
  const TriMesh ref = bumpy_sphere(4);
  const TriMesh smooth = smoothed(ref, 4);
  const double target = rms_between(ref, smooth);
  // Noise RMS is linear in the amplitude: calibrate on one amplitude, then check.
  const double a0 = 0.01;
  const double amplitude = a0 * target / rms_between(ref, with_noise(ref, a0));
  const TriMesh noisy = with_noise(ref, amplitude);
  EXPECT_NEAR(rms_between(ref, noisy), target, 0.05 * target);
  auto s = msdm2(ref, smooth);
  auto n = msdm2(ref, noisy);
  ASSERT_TRUE(s.ok() && n.ok());
  EXPECT_GT(n->msdm2, 1.5 * s->msdm2) << "noise " << n->msdm2 << " smoothing " << s->msdm2;
}

TEST(Msdm2, RemeshingTheSameSurfaceScoresLowerThanNoise) {
  const TriMesh coarse = shapes::sphere(4), fine = shapes::sphere(5);
  auto remeshed = msdm2(fine, coarse);
  auto noisy = msdm2(fine, with_noise(fine, 0.004));
  ASSERT_TRUE(remeshed.ok() && noisy.ok());
  EXPECT_LT(remeshed->msdm2, noisy->msdm2);
}

TEST(Msdm2, ScaleInvariantAndThreadIndependent) {
  const TriMesh ref = bumpy_sphere(3);
  const TriMesh test = with_noise(ref, 0.005);
  MsdmOptions options;
  options.threads = 1;
  auto a = msdm2(ref, test, options);
  options.threads = 2;
  auto b = msdm2(ref, test, options);
  auto c = msdm2(scaled(ref, 10.0), scaled(test, 10.0));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->msdm2, b->msdm2);
  EXPECT_NEAR(c->msdm2, a->msdm2, 1e-6);
}

}  // namespace
}  // namespace srwave
