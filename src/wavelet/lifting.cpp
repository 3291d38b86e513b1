// Analysis and synthesis by lifting (the loops: wavelet/lifting.h).
#include "wavelet/lifting.h"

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
}

void synthesize_level(const SrHierarchy& h, const Stencils& s, int level, std::span<Vec3d> data,
                      const LiftingOptions& options) {
  lift_level<false>(h, s, level, data, options);
}

void analyze(const SrHierarchy& h, const Stencils& s, std::span<Vec3d> data,
             const LiftingOptions& options) {
  // Finest to coarsest. Without an update step the order does not change the result, but a
  // lifted (updated) transform will need it.
  for (int j = h.levels(); j >= 1; --j) analyze_level(h, s, j, data, options);
}

void synthesize(const SrHierarchy& h, const Stencils& s, std::span<Vec3d> data,
                const LiftingOptions& options) {
  for (int j = 1; j <= h.levels(); ++j) synthesize_level(h, s, j, data, options);
}

}  // namespace srwave
