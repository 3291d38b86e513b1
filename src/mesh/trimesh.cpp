#include <algorithm>
#include <limits>

#include "srwave/mesh.h"
#include "srwave/result.h"

namespace srwave {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kParse:
      return "parse";
    case ErrorCode::kInvalidMesh:
      return "invalid-mesh";
    case ErrorCode::kNonManifold:
      return "non-manifold";
    case ErrorCode::kNotSemiRegular:
      return "not-semi-regular";
    case ErrorCode::kUnsupported:
      return "unsupported";
    case ErrorCode::kCorrupt:
      return "corrupt";
    case ErrorCode::kLimit:
      return "limit";
    case ErrorCode::kInvalidArgument:
      return "invalid-argument";
    case ErrorCode::kBudgetTooSmall:
      return "budget-too-small";
  }
  return "unknown";
}

double BoundingBox::diagonal() const {
  return norm(max - min);
}

BoundingBox bounding_box(std::span<const Vec3d> positions) {
  if (positions.empty()) return {};
  constexpr double inf = std::numeric_limits<double>::infinity();
  BoundingBox box{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (const Vec3d& p : positions) {
    box.min = {std::min(box.min.x, p.x), std::min(box.min.y, p.y), std::min(box.min.z, p.z)};
    box.max = {std::max(box.max.x, p.x), std::max(box.max.y, p.y), std::max(box.max.z, p.z)};
  }
  return box;
}

}  // namespace srwave
