// The flat bounding-volume hierarchy behind SurfaceIndex: its arrays and its build
// (src/metrics/bvh_build.cpp); the queries are in surface_index.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <vector>

#include "srwave/mesh.h"

namespace srwave::bvh_detail {

constexpr uint32_t kLeafSize = 4;     // at most this many triangles in a leaf
constexpr int kMaxSahDepth = 40;      // below it, median splits (bounds the depth)
constexpr int kStackSize = 128;       // traversal stack: > kMaxSahDepth + log2(2^32) levels
constexpr uint32_t kLeaf = 1u << 31;  // child reference flag: a leaf (first triangle)
constexpr uint32_t kNone = ~0u;
constexpr uint32_t kSliver = 1u << 31;  // face flag: all angles' sines below kSliverSine
constexpr double kSliverSine = 0.01;    // the region tests' rounding grows as 1 / sine^2

struct Box {
  float lo[3], hi[3];
};

// Both children's boxes in the parent: one cache line decides which children to visit. Bounds
// are stored pairwise per axis (lo[axis][child]) so that both children are measured at once.
// Float bounds are rounded outwards from the doubles: conservative at half the memory traffic.
struct alignas(64) Node {
  float lo[3][2], hi[3][2];
  uint32_t child[2];  // inner: node index; leaf: kLeaf | first triangle
  uint32_t count[2];  // leaf: number of triangles (0 for the empty second child of a tiny tree)
};
static_assert(sizeof(Node) == 64);

inline Box box_of(const Node& n, int c) {
  return {{n.lo[0][c], n.lo[1][c], n.lo[2][c]}, {n.hi[0][c], n.hi[1][c], n.hi[2][c]}};
}

// Vertex a is opposite the longest edge: the angle of largest sine, where the closest-point
// region tests and the normal are computed best.
struct Triangle {
  Vec3d a, b, c;
};
// The triangle of p0, p1, p2 in that order (a opposite the longest edge, the cycle kept), and
// whether it is a sliver (all angles' sines below kSliverSine).
inline Triangle ordered_triangle(const Vec3d& p0, const Vec3d& p1, const Vec3d& p2) {
  const Vec3d p[3] = {p0, p1, p2};
  double len2[3];
  for (int k = 0; k < 3; ++k) len2[k] = squared_norm(p[(k + 2) % 3] - p[(k + 1) % 3]);
  const int a = len2[1] > len2[0] ? (len2[2] > len2[1] ? 2 : 1) : (len2[2] > len2[0] ? 2 : 0);
  return {p[a], p[(a + 1) % 3], p[(a + 2) % 3]};
}
inline bool is_sliver(const Triangle& t) {
  const double sine2 = squared_norm(cross(t.b - t.a, t.c - t.a)) /
                       (squared_norm(t.b - t.a) * squared_norm(t.c - t.a));
  return sine2 < kSliverSine * kSliverSine;
}

// Arrays that the build fills in parallel without value-initialising them first (zeroing them
// was a seventh of the build time). The element types are implicit-lifetime aggregates.
template <class T>
struct FreeArray {
  void operator()(T* p) const { ::operator delete[](p, std::align_val_t{alignof(T)}); }
};
template <class T>
using Array = std::unique_ptr<T[], FreeArray<T>>;
template <class T>
Array<T> uninitialized(size_t n) {
  return Array<T>(static_cast<T*>(::operator new[](n * sizeof(T), std::align_val_t{alignof(T)})));
}

struct Bvh {
  Array<Node> nodes;           // root at 0
  Array<Triangle> triangles;   // positive-area triangles in leaf order
  Array<uint32_t> face;        // their mesh face, | kSliver for flat slivers
  std::vector<uint32_t> slot;  // per mesh face: its position in `triangles`, or kNone
};

// The hierarchy over the positive-area triangles of a measurable mesh (check_measurable_mesh)
// of fewer than 2^31 triangles: binned SAH, the large subtrees built in parallel (TBB).
Bvh build_bvh(const TriMesh& mesh);

}  // namespace srwave::bvh_detail
