// Analysis and synthesis by lifting (the loops: wavelet/lifting.h).
#include "wavelet/lifting.h"

#include "hierarchy/fresh_array.h"

namespace srwave {
namespace {

template <bool kAnalysis>
void lift_level(const SrHierarchy& h, const Stencils& s, int level, std::span<Vec3d> data,
                const LiftingOptions& options) {
  Vec3d* const odd = data.data() + s.levels[level - 1].first_odd;
  auto row = [odd](uint32_t i, const Vec3d& p) {
    if constexpr (kAnalysis)
      odd[i] -= p;
    else
      odd[i] += p;
  };
  detail::for_each_row_block(s.levels[level - 1].odd_count, options,
                             [&](uint32_t begin, uint32_t end) {
                               detail::predict_rows(h, s, level, data.data(), begin, end, row);
                             });
}

}  // namespace

void analyze_level(const SrHierarchy& h, const Stencils& s, int level, std::span<Vec3d> data,
                   const LiftingOptions& options) {
  lift_level<true>(h, s, level, data, options);
  if (options.update) update_level(h, level, data, 1.0, options.update_streams);
}

void update_level(const SrHierarchy& h, int level, std::span<Vec3d> data, double sign,
                  std::span<const uint32_t> streams) {
  const uint32_t first = h.first_odd(level), n = h.odd_count(level);
  const std::array<uint32_t, 2>* parent = h.parent_edge.data() + (first - h.vertex_count[0]);
  // Edges, then the share. Fresh memory: a vector's zeros would fault its pages in one by one.
  const detail::FreshArray<double> shares(h.vertex_count[level - 1]);
  const std::span<double> share = shares.span();
  for (uint32_t i = 0; i < n; ++i) {
    share[parent[i][0]] += 1;
    share[parent[i][1]] += 1;
  }
  for (double& k : share)
    if (k > 0) k = sign * kUpdateScale / k;
  Vec3d* const x = data.data();
  // updates(i, end): whether odd vertex i updates that end of its edge.
  auto scatter = [&](auto updates) {
    for (uint32_t i = 0; i < n; ++i) {
      const Vec3d& d = x[first + i];
      if (d.x == 0 && d.y == 0 && d.z == 0) continue;  // most of a low-rate decode
      for (uint32_t end : parent[i])
        if (updates(i, end)) x[end] += share[end] * d;
    }
  };
  if (streams.empty())
    scatter([](uint32_t, uint32_t) { return true; });
  else
    scatter([&](uint32_t i, uint32_t end) { return streams[end] == streams[first + i]; });
}

void synthesize_level(const SrHierarchy& h, const Stencils& s, int level, std::span<Vec3d> data,
                      const LiftingOptions& options) {
  if (options.update) update_level(h, level, data, -1.0, options.update_streams);
  lift_level<false>(h, s, level, data, options);
}

void analyze(const SrHierarchy& h, const Stencils& s, std::span<Vec3d> data,
             const LiftingOptions& options) {
  // Finest to coarsest: with the update step each level analyses the updated coarser one.
  for (int j = h.levels(); j >= 1; --j) analyze_level(h, s, j, data, options);
}

void synthesize(const SrHierarchy& h, const Stencils& s, std::span<Vec3d> data,
                const LiftingOptions& options) {
  for (int j = 1; j <= h.levels(); ++j) synthesize_level(h, s, j, data, options);
}

}  // namespace srwave
