// TriMesh: positions and triangles in plain arrays, optional per-vertex colours.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "srwave/vec3.h"

namespace srwave {

using Tri = std::array<uint32_t, 3>;

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

struct TriMesh {
  std::vector<Vec3d> positions;
  std::vector<Tri> triangles;
  std::vector<Rgb8> colors;  // empty, or one per vertex

  size_t vertex_count() const { return positions.size(); }
  size_t face_count() const { return triangles.size(); }
};

struct BoundingBox {
  Vec3d min, max;
  double diagonal() const;
};

// Bounding box of all positions (of an empty mesh: zero box).
BoundingBox bounding_box(std::span<const Vec3d> positions);

}  // namespace srwave
