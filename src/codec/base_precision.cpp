// Automatic base precision (base_precision.h).
#include "codec/base_precision.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "codec/base_mesh_coder.h"
#include "srwave/draco_mesh.h"
#include "srwave/wavelet.h"

namespace srwave::codec {

namespace {

// A second coding of the coefficients doubles the encoder's time: only for 0.1 dB or more.
constexpr double kSwitchDb = 0.1;

// Whether two of the points at distinct positions round to the same point of Draco's grid at
// `bits` (points at one position share every grid's cell; the base coder tells them apart by
// their faces).
bool shares_a_cell(std::span<const Vec3d> points, const DracoBase& grid, int bits) {
  std::vector<std::pair<std::array<int64_t, 3>, std::array<double, 3>>> cells;
  for (const Vec3d& p : points) cells.push_back({grid.cell(p, bits), {p.x, p.y, p.z}});
  std::sort(cells.begin(), cells.end());
  for (size_t i = 1; i < cells.size(); ++i)
    if (cells[i].first == cells[i - 1].first && cells[i].second != cells[i - 1].second) return true;
  return false;
}

// The weight of a base vertex's tangential error against its normal error. A tangential move t
// of the vertex moves the plane of an adjacent face f by about t . (n_f - n_v) (t is normal to
// n_v), which averages to |t|^2 |P(n_f - n_v)|^2 / 2 over the directions of t in the tangent
// plane (P: the projection onto it): on a flat part the vertex slides within the surface, on a
// curved coarse base it bends it. The finer levels' details take up part of the bend, and
// kBend = 1/8 instead of that 1/2 is measured (docs/rd_settings.md: 1/2 gave up lion-head's
// gain, 1/32 kept camel remeshed's loss). Plus tau^2, the coefficients' own tangential weight.
constexpr double kBend = 1.0 / 8;
std::vector<double> tangential_weights(const TriMesh& base, std::span<const Vec3d> normals,
                                       double tau2) {
  std::vector<double> sum(base.positions.size(), 0.0);
  std::vector<uint32_t> count(base.positions.size(), 0);
  for (const Tri& t : base.triangles) {
    const Vec3d& a = base.positions[t[0]];
    const Vec3d face = normalized(cross(base.positions[t[1]] - a, base.positions[t[2]] - a));
    for (uint32_t v : t) {
      const Vec3d d = face - normals[v];
      const Vec3d in_plane = d - dot(d, normals[v]) * normals[v];
      sum[v] += kBend * squared_norm(in_plane);
      ++count[v];
    }
  }
  for (size_t v = 0; v < sum.size(); ++v) sum[v] = tau2 + (count[v] ? sum[v] / count[v] : 0.0);
  return sum;
}

}  // namespace

int balanced_normal_bits(double tangent_weight) {
  const double bits = std::round(-std::log2(tangent_weight));
  return static_cast<int>(std::clamp(bits, 0.0, double(kMaxBaseNormalBits)));
}

BasePrecision choose_base_precision(const SrHierarchy& h, std::span<const Vec3d> positions,
                                    std::span<const RdCurve> curves, bool streams_whole,
                                    const Allocation& a, int64_t coefficient_room,
                                    const EncodedBase& current, double tangent_weight, bool lifted,
                                    std::span<const int> position_bits,
                                    std::span<const int> normal_bits,
                                    std::vector<uint8_t>* chosen_bytes) {
  // Everything coded: the error stays on the base vertices. Else the fine details near a base
  // vertex, which would absorb its error, are mostly cut (their coded precision is coarser than
  // that error): it spreads with the synthesis gain of every level, and the coded coarse details
  // spend bytes on it, about as much again (the factor 2 is measured: on fandisk and elephant
  // at three rates each it picked the best of 10..16 bits or one within 0.1 dB, docs/codec.md;
  // 1 and 0.5 tried since, docs/rd_settings.md).
  // With the lifted transform the base error spreads even when everything is coded (the
  // details cannot absorb it: the analysis starts from the input, not from the coded base). Its
  // gain is the plain one's: the update moves only details, so the lifted synthesis of a coarse
  // value alone is the plain Butterfly's.
  const double spread_gain = 2 * butterfly_synthesis_gain(h.levels());
  const double kept_gain = lifted ? butterfly_synthesis_gain(h.levels()) : 1.0;
  // Whether an allocation keeps every stream whole (a truncated coding's end is a cut too).
  auto keeps_everything = [&](const Allocation& x) {
    return streams_whole && x.keeps_everything(curves);
  };
  const double gain = keeps_everything(a) ? kept_gain : spread_gain;
  const bool budgeted = coefficient_room != kNoCoefficientBudget;
  const double slope = a.taken.empty() ? INFINITY : a.taken.back().slope;
  const double tau2 = tangent_weight * tangent_weight;

  const DracoBase grid = draco_base(h, positions);
  const TriMesh& base = grid.mesh;
  const std::vector<Vec3d> normals = vertex_normals(base.positions, base.triangles);
  const std::vector<double> tangential = tangential_weights(base, normals, tau2);
  if (position_bits.empty()) position_bits = kBasePositionBitsCandidates;
  // The bits encode_base_mesh will use: raised while two vertices share a grid cell.
  std::vector<int> effective_bits;
  for (int bits : position_bits) {
    while (bits < kMaxBasePositionBits && shares_a_cell(base.positions, grid, bits))
      bits += kBaseBitsRaise;
    if (std::find(effective_bits.begin(), effective_bits.end(), bits) == effective_bits.end())
      effective_bits.push_back(bits);
  }
  position_bits = effective_bits;

  struct Candidate {
    BasePrecision precision;
    size_t bits_index;
    double error = 0;    // weighted squared error on the base vertices
    uint64_t extra = 0;  // refinement bytes (with the Draco length)
    double cost = INFINITY;
    uint64_t overflow = 0;  // bytes past the budget (its fixed part alone is too large)
    // The better of two evaluated candidates: the one that fits, then the lower cost.
    bool better_than(const Candidate& o) const {
      return overflow != o.overflow ? overflow < o.overflow : cost < o.cost;
    }
  };
  std::vector<Candidate> candidates;
  for (size_t i = 0; i < position_bits.size(); ++i) {
    // Draco rounds to a grid of step range / (2^bits - 1) from the box's corner: the error of
    // each vertex, its normal part refined (k > 0) to a multiple of step / 2^k, as the encoder
    // would (from Draco's decoded normals, which these approximate).
    std::vector<Vec3d> rounding(base.positions.size());
    for (size_t v = 0; v < rounding.size(); ++v)
      rounding[v] = grid.rounding_error(base.positions[v], position_bits[i]);
    for (int k : normal_bits) {
      Candidate c{{position_bits[i], k}, i};
      const double refined_step = normal_refinement_step(grid.step(position_bits[i]), k);
      std::vector<int32_t> values;
      for (size_t v = 0; v < base.positions.size(); ++v) {
        const Vec3d& e = rounding[v];
        const double normal = dot(e, normals[v]), all = squared_norm(e);
        double left = normal;
        if (k > 0 && normals[v] != Vec3d{}) {
          values.push_back(normal_refinement_value(normal, refined_step, k));
          left = normal - values.back() * refined_step;
        }
        c.error += left * left + tangential[v] * std::max(all - normal * normal, 0.0);
      }
      if (k > 0) c.extra = 4 + encode_normal_refinement(values, k).size();
      candidates.push_back(c);
    }
  }

  // The current base's size is known, and a candidate whose error term alone costs more than
  // the best so far cannot win (slope * bytes >= 0): it needs no Draco run. Each cost is the
  // number the full search computes, and ties still go to the first candidate.
  const bool weighted = std::isfinite(slope) && slope >= 0;
  std::vector<std::vector<uint8_t>> draco(position_bits.size());
  std::vector<int64_t> draco_size(position_bits.size(), -1);
  double best_cost = INFINITY;
  const std::vector<Segment> segments = budgeted ? sorted_segments(curves) : std::vector<Segment>{};
  auto evaluate = [&](Candidate& c) {
    const uint64_t bytes = uint64_t(draco_size[c.bits_index]) + c.extra;
    if (budgeted) {
      // The coefficients get the bytes this base leaves; their distortion is read off the
      // curves of the current coding (which another base changes little).
      const int64_t room = coefficient_room + int64_t(current.bytes.size()) - int64_t(bytes);
      if (room < 0) {
        c.overflow = uint64_t(-room);
        c.cost = double(c.overflow);
        return;
      }
      const Allocation left = allocate(curves, segments, uint64_t(room));
      c.cost = (keeps_everything(left) ? kept_gain : spread_gain) * c.error + left.distortion;
    } else {
      // No segment fits the budget: only the fixed part's size matters.
      c.cost = std::isfinite(slope) ? gain * c.error + slope * double(bytes) : double(bytes);
    }
    best_cost = std::min(best_cost, c.cost);
  };
  for (size_t i = 0; i < position_bits.size(); ++i)
    if (position_bits[i] == current.position_bits) draco_size[i] = int64_t(current.draco_bytes);
  for (Candidate& c : candidates)
    if (draco_size[c.bits_index] >= 0) evaluate(c);
  for (size_t n = candidates.size(); n-- > 0;) {  // finest grid (least error) first
    Candidate& c = candidates[n];
    // The error term alone (its gain at least kept_gain with a budget) already costs more.
    const double bound = (budgeted ? kept_gain : gain) * c.error;
    if (std::isfinite(c.cost) || ((budgeted || weighted) && bound > best_cost)) continue;
    if (draco_size[c.bits_index] < 0) {
      auto bytes = draco_encode(base, {.position_bits = c.precision.position_bits});
      if (!bytes) continue;
      draco_size[c.bits_index] = int64_t(bytes->size());
      draco[c.bits_index] = std::move(bytes.value());
    }
    evaluate(c);
  }
  const BasePrecision kept{current.position_bits, current.normal_bits};
  const Candidate* pick = nullptr;
  const Candidate* now = nullptr;
  for (const Candidate& c : candidates) {
    if (!std::isfinite(c.cost)) continue;
    if (c.precision.position_bits == current.position_bits &&
        c.precision.normal_bits == current.normal_bits)
      now = &c;
    if (!pick || c.better_than(*pick)) pick = &c;
  }
  if (!pick) return kept;
  // Another precision costs another coding of every coefficient: worth it only when it lowers
  // the distortion (with a budget: the one predicted; else the Lagrangian cost, distortion at
  // equal rate to first order) by kSwitchDb of the file's.
  const double switch_share = 1 - std::pow(10.0, -kSwitchDb / 10);
  if (now && budgeted && now->overflow == pick->overflow &&
      now->cost - pick->cost <= switch_share * now->cost)
    return kept;
  if (now && !budgeted && std::isfinite(slope) &&
      now->cost - pick->cost <= switch_share * (a.distortion + gain * now->error))
    return kept;
  if (chosen_bytes) *chosen_bytes = draco[pick->bits_index];
  return pick->precision;
}

}  // namespace srwave::codec
