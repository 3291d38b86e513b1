// Synthesis gains of the Butterfly transform, measured on a regular mesh.
//
// Based on: F. Payan, M. Antonini, "An efficient bit allocation for compressing normal meshes
// with an error-driven quantization", CAGD 22, 2005: the Butterfly lifting transform is not
// orthogonal, so an error e on a coefficient of level j becomes an error of energy G e^2 in the
// finest mesh, G growing with the number of synthesis steps that follow. The codec weights each
// level by sqrt(G) so that squared errors of all levels are comparable.
#include <algorithm>
#include <vector>

#include "srwave/shapes.h"
#include "srwave/wavelet.h"

namespace srwave {

namespace {
// measure_butterfly_synthesis_gains(6), rounded to 10 digits (tests/test_mesh_codec.cpp checks
// it). The ratio of successive gains tends to 4 (the finest mesh has 4 times the vertices of the
// level above and the limit function is smooth), reached to 1e-6 at L = 6.
constexpr double kGain[] = {1.0,        2.640625,    10.07763672, 40.164011,
                            160.615435, 642.4510042, 2569.80125};

// A measured table's gain, extended by the limit ratio 4 past its end.
template <int kSize>
double gain_of(const double (&table)[kSize], int later_levels) {
  if (later_levels < 0) later_levels = 0;
  if (later_levels < kSize) return table[later_levels];
  double g = table[kSize - 1];
  for (int l = kSize; l <= later_levels; ++l) g *= 4.0;
  return g;
}
}  // namespace

double butterfly_synthesis_gain(int later_levels) {
  return gain_of(kGain, later_levels);
}

namespace {
// measure_lifted_synthesis_gains(6), rounded to 10 digits (tests check it).
constexpr double kLiftedGain[] = {0.8432617188, 2.007102966, 7.540017724, 30.01220084,
                                  120.0077758,  480.0202491, 1920.078197};

// The energy in the finest mesh of a unit coefficient on an odd vertex of level 2 of a regular
// torus, after its own level's synthesis and `later_levels` more: the impulse's support stays
// far smaller than the torus.
std::vector<double> measure_gains(int later_levels, bool update) {
  constexpr int kImpulseLevel = 2;
  std::vector<double> gains;
  const TriMesh torus = shapes::torus(4, 4);
  auto h = build_hierarchy(torus.triangles, static_cast<uint32_t>(torus.vertex_count()),
                           kImpulseLevel + std::max(later_levels, 0), "torus");
  if (!h) return {1.0};
  const Stencils stencils = build_stencils(*h, Predictor::kButterfly);
  std::vector<Vec3d> data(h->total_vertex_count(), Vec3d{0, 0, 0});
  data[h->first_odd(kImpulseLevel) + h->odd_count(kImpulseLevel) / 2].x = 1.0;
  // Without the update the impulse's own level keeps it as it is: energy 1.
  const int first_step = update ? kImpulseLevel : kImpulseLevel + 1;
  if (!update) gains.push_back(1.0);
  for (int j = first_step; j <= h->levels(); ++j) {
    synthesize_level(*h, stencils, j, data, {.threads = 1, .update = update});
    double energy = 0;
    for (uint32_t v = 0; v < h->vertex_count[j]; ++v) energy += data[v].x * data[v].x;
    gains.push_back(energy);
  }
  return gains;
}
}  // namespace

double lifted_synthesis_gain(int later_levels) {
  return gain_of(kLiftedGain, later_levels);
}

std::vector<double> measure_lifted_synthesis_gains(int later_levels) {
  return measure_gains(later_levels, true);
}

std::vector<double> measure_butterfly_synthesis_gains(int later_levels) {
  return measure_gains(later_levels, false);
}

}  // namespace srwave
