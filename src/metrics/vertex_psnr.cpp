// The vertex PSNR of two position arrays (metrics.h).
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "srwave/metrics.h"

namespace srwave {

double vertex_psnr_db(std::span<const Vec3d> ref, std::span<const Vec3d> test, double diagonal) {
  assert(ref.size() == test.size());
  const size_t n = std::min(ref.size(), test.size());  // in release builds too, in bounds
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += squared_norm(test[i] - ref[i]);
  const double rms = std::sqrt(sum / double(std::max<size_t>(n, 1)));
  return rms > 0 ? 20 * std::log10(diagonal / rms) : std::numeric_limits<double>::infinity();
}

double vertex_psnr_db(std::span<const Vec3d> ref, std::span<const Vec3d> test) {
  return vertex_psnr_db(ref, test, bounding_box(ref).diagonal());
}

}  // namespace srwave
