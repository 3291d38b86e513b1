// The lifting wavelet transform on an SR hierarchy, over flat arrays.
//
// Based on: W. Sweldens, "The lifting scheme: a custom-design construction of biorthogonal
// wavelets", 1996; M. Lounsbery, T. DeRose, J. Warren, "Multiresolution analysis for surfaces of
// arbitrary topological type", ACM TOG 1997; P. Schroeder, W. Sweldens, "Spherical wavelets",
// SIGGRAPH 1995. Analysis runs from the finest level to the coarsest: detail = odd - P(even).
// Synthesis runs the same steps in reverse order with opposite signs, so it is exact whatever P.
//
// Data layout: one array of Vec3d indexed by hierarchy vertex id. Analysis works in place: the
// entries of the base vertices keep their positions and every odd vertex's entry becomes its
// wavelet coefficient; synthesis turns that back into positions.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "srwave/hierarchy.h"

namespace srwave {

enum class Predictor : uint8_t { kLazy = 0, kButterfly = 1 };
const char* predictor_name(Predictor p);
Result<Predictor> parse_predictor(const std::string& name);

// How an odd vertex is predicted (for tests, statistics and documentation).
enum class StencilKind : uint8_t {
  kMidpoint,            // lazy: (a + b) / 2
  kRegular,             // 8-point Butterfly, both ends of valence 6
  kOneExtraordinary,    // Zorin: one end of valence != 6
  kTwoExtraordinary,    // Zorin: average of the two ends' predictions
  kBoundary,            // 4-point rule on a boundary edge
  kTouchesBoundary,     // interior edge with one end on the boundary: Zorin from the interior end
  kBothEndsOnBoundary,  // interior edge, both ends on the boundary: 8-point with reflected wings
  kPatchBorder,         // patch stage: 4-point rule along a border between two patches
  kGhostButterfly       // patch stage (PB-SYM): 8-point rule with ghosts for missing vertices
};
inline constexpr int kStencilKindCount = 9;
const char* stencil_kind_name(StencilKind kind);

// A distinct set of weights; many odd vertices share one. w_a, w_b weigh the parent edge's ends,
// weights[0..count) the row's extra vertex ids.
struct StencilShape {
  double wa = 0.5, wb = 0.5;
  uint32_t first_weight = 0, count = 0;
  StencilKind kind = StencilKind::kMidpoint;
};

// Prediction of the odd vertices of one level (odd i = first_odd + row).
struct LevelStencils {
  uint32_t first_odd = 0, odd_count = 0;
  std::vector<uint32_t> row_start;  // odd_count + 1 offsets into extra_ids (empty for lazy)
  std::vector<uint16_t> row_shape;  // shape of each row (empty for lazy)
  std::vector<uint32_t> extra_ids;
};

struct Stencils {
  Predictor predictor = Predictor::kLazy;
  std::vector<LevelStencils> levels;  // index j - 1 for level j
  std::vector<StencilShape> shapes;   // shape 0 is the regular Butterfly when predicting
  std::vector<double> weights;

  size_t memory_bytes() const;
  // The prediction of odd vertex `v` of level j as (vertex id, weight) pairs, a and b first.
  std::vector<std::pair<uint32_t, double>> stencil_of(const SrHierarchy& h, uint32_t v) const;
  StencilKind kind_of(const SrHierarchy& h, uint32_t v) const;
};

// Precomputes the stencil tables of every level.
Stencils build_stencils(const SrHierarchy& hierarchy, Predictor predictor);

struct LiftingOptions {
  int threads = 0;  // 0: all cores (TBB); 1: sequential. Results are identical either way.
  // The lifted (updated) Butterfly: after a level's prediction, each even vertex v gets
  // kUpdateScale / k_v of the coefficient of each of its k_v edges (update_level).
  bool update = false;
  // With update and a stream per vertex (hierarchy ids; empty: none): an odd vertex updates
  // only the ends of its edge that are in its own stream, so that streams decoded apart stay
  // exact (the codec's patches: PatchTransform::vertex_stream). k_v still counts every edge.
  std::span<const uint32_t> update_streams = {};
};

// The update step of the lifted Butterfly. Analysis, after level j's coefficients d are made:
// x_a += (3/4) / k_a * d_m for each odd vertex m of level j on edge (a, b) (and likewise b),
// k_a the number of level-j edges of a; synthesis subtracts the same before predicting. With
// 3/4 the wavelets have a vanishing integral on a regular mesh (each fine scaling function has
// a quarter of a coarse one's integral, shared by the edge's two ends: 1/8 = (3/4) / 6).
// Based on: P. Schröder, W. Sweldens, "Spherical wavelets", SIGGRAPH 1995 (the lifted
// Butterfly, s = I_fine / (2 I_coarse)); W. Sweldens, "The lifting scheme", 1995.
inline constexpr double kUpdateScale = 0.75;
// data[a] += sign * kUpdateScale / k_a * data[m] over the odd vertices m of `level` (which
// hold their coefficients), sign +1 for analysis, -1 for synthesis; with `streams`, only where
// streams[a] == streams[m] (LiftingOptions::update_streams). Sequential: even vertices take
// sums from several rows, always in the same order.
void update_level(const SrHierarchy& hierarchy, int level, std::span<Vec3d> data, double sign,
                  std::span<const uint32_t> streams = {});

// In place, positions -> [base positions | coefficients], levels J..1.
void analyze(const SrHierarchy& hierarchy, const Stencils& stencils, std::span<Vec3d> data,
             const LiftingOptions& options = {});
// In place, [base positions | coefficients] -> positions, levels 1..J.
void synthesize(const SrHierarchy& hierarchy, const Stencils& stencils, std::span<Vec3d> data,
                const LiftingOptions& options = {});
// Analysis / synthesis of a single level (used by later stages decoding level by level).
void analyze_level(const SrHierarchy& hierarchy, const Stencils& stencils, int level,
                   std::span<Vec3d> data, const LiftingOptions& options = {});
void synthesize_level(const SrHierarchy& hierarchy, const Stencils& stencils, int level,
                      std::span<Vec3d> data, const LiftingOptions& options = {});

// Local frames. The frame of odd vertex v on parent edge (a, b) of level j - 1 comes from data
// the decoder already has, the positions of level j - 1: normal n = normalised sum of the
// (area-weighted) normals of the faces of level j - 1 on edge (a, b); tangent t = (b - a) made
// orthogonal to n; bitangent = n x t.
struct LocalFrame {
  Vec3d normal, tangent, bitangent;
};
// Frames of the odd vertices of `level`, from positions of levels < level (entries of `positions`
// for ids >= first_odd(level) are not read).
std::vector<LocalFrame> local_frames(const SrHierarchy& hierarchy, int level,
                                     std::span<const Vec3d> positions);
inline Vec3d to_local(const LocalFrame& f, const Vec3d& d) {
  return {dot(d, f.normal), dot(d, f.tangent), dot(d, f.bitangent)};
}
inline Vec3d from_local(const LocalFrame& f, const Vec3d& l) {
  return l.x * f.normal + l.y * f.tangent + l.z * f.bitangent;
}

// Energy in the finest mesh of a unit coefficient followed by `later_levels` Butterfly synthesis
// steps on a regular mesh (valence 6 everywhere): result[L] for L = 0..later_levels, result[0]
// = 1. docs/codec.md lists the values; the codec stores its weights in the file.
std::vector<double> measure_butterfly_synthesis_gains(int later_levels);
// The same from a table (extrapolated by 4 per level past it): what the encoder uses.
double butterfly_synthesis_gain(int later_levels);
// The same for the lifted Butterfly (update_level): the unit coefficient's own synthesis
// spreads it onto its edge's ends first, so result[0] < 1.
std::vector<double> measure_lifted_synthesis_gains(int later_levels);
double lifted_synthesis_gain(int later_levels);

// Per-level statistics of the coefficients in `data` (after analysis).
struct LevelStatistics {
  int level = 0;
  uint32_t count = 0;
  double mean_norm = 0, max_norm = 0, rms_norm = 0;
  double normal_energy_share = 0;  // sum (d . n)^2 / sum |d|^2 (1 when all coefficients are zero)
};
// `positions` are the original positions (for the frames); `coefficients` the analysed data.
std::vector<LevelStatistics> coefficient_statistics(const SrHierarchy& hierarchy,
                                                    std::span<const Vec3d> positions,
                                                    std::span<const Vec3d> coefficients);

}  // namespace srwave
