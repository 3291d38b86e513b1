// Closest-point index over a triangle soup: CGAL's AABB tree, built once and then only read,
// which CGAL supports from many threads at once (the hint KD-tree is built eagerly in build()).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "srwave/metrics.h"

namespace srwave {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;

constexpr size_t kMaxHintPoints = 1 << 18;

Point to_point(const Vec3d& p) {
  return {p.x, p.y, p.z};
}
Vec3d to_vec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}
}  // namespace

struct SurfaceIndex::Impl {
  std::vector<Triangle> triangles;  // positive-area triangles only
  std::vector<uint32_t> face_of;    // their index in the mesh
  Tree tree;

  Hit make_hit(const Vec3d& query, const Tree::Point_and_primitive_id& pp) const {
    const size_t k = static_cast<size_t>(pp.second - triangles.begin());
    const Vec3d point = to_vec(pp.first);
    return {point, face_of[k], norm(query - point)};
  }
};

SurfaceIndex::SurfaceIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SurfaceIndex::SurfaceIndex(SurfaceIndex&&) noexcept = default;
SurfaceIndex& SurfaceIndex::operator=(SurfaceIndex&&) noexcept = default;
SurfaceIndex::~SurfaceIndex() = default;

Result<SurfaceIndex> SurfaceIndex::build(const TriMesh& mesh, const char* name) {
  SRWAVE_TRY(check_measurable_mesh(mesh, name));
  auto impl = std::make_unique<Impl>();
  impl->triangles.reserve(mesh.triangles.size());
  impl->face_of.reserve(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    const Vec3d& a = mesh.positions[t[0]];
    const Vec3d& b = mesh.positions[t[1]];
    const Vec3d& c = mesh.positions[t[2]];
    // CGAL's point-triangle distance assumes a proper triangle; slivers of zero area add no
    // surface that their neighbours do not already cover.
    if (!(squared_norm(cross(b - a, c - a)) > 0)) continue;
    impl->triangles.emplace_back(to_point(a), to_point(b), to_point(c));
    impl->face_of.push_back(static_cast<uint32_t>(f));
  }
  impl->tree.insert(impl->triangles.cbegin(), impl->triangles.cend());
  impl->tree.build();
  // The hint KD-tree: on a large mesh one point of every k-th triangle, at most kMaxHintPoints
  // (the full tree took seconds to build and saved little per query). Any point on the surface is
  // a valid hint: the closest distance found is the same.
  const size_t n = impl->triangles.size(), k = (n + kMaxHintPoints - 1) / kMaxHintPoints;
  if (k <= 1) {
    impl->tree.accelerate_distance_queries();
  } else {
    std::vector<Tree::Point_and_primitive_id> hints;
    hints.reserve(n / k + 1);
    for (size_t i = 0; i < n; i += k)
      hints.emplace_back(impl->triangles[i].vertex(0), impl->triangles.cbegin() + i);
    impl->tree.accelerate_distance_queries(hints.begin(), hints.end());
  }
  return SurfaceIndex(std::move(impl));
}

SurfaceIndex::Hit SurfaceIndex::closest(const Vec3d& query) const {
  return impl_->make_hit(query, impl_->tree.closest_point_and_primitive(to_point(query)));
}

SurfaceIndex::Hit SurfaceIndex::closest(const Vec3d& query, const Hit& hint) const {
  // The hint must lie on the surface; a previous hit does. Find its primitive back by face id
  // through a binary search (face_of is increasing).
  const auto& face_of = impl_->face_of;
  const auto it = std::lower_bound(face_of.begin(), face_of.end(), hint.face);
  if (it == face_of.end() || *it != hint.face) return closest(query);
  const Tree::Point_and_primitive_id pp{to_point(hint.point),
                                        impl_->triangles.cbegin() + (it - face_of.begin())};
  return impl_->make_hit(query, impl_->tree.closest_point_and_primitive(to_point(query), pp));
}

size_t SurfaceIndex::crossed_faces(const Vec3d& from, const Vec3d& to, uint32_t* faces,
                                   size_t capacity) const {
  // A function output iterator that writes face ids and drops what does not fit.
  struct Out {
    const Impl* impl;
    uint32_t* faces;
    size_t capacity;
    size_t* count;
    Out& operator=(const Iterator& it) {
      if (*count < capacity) faces[(*count)++] = impl->face_of[it - impl->triangles.cbegin()];
      return *this;
    }
    Out& operator*() { return *this; }
    Out& operator++() { return *this; }
    Out operator++(int) { return *this; }
  };
  size_t count = 0;
  const Kernel::Segment_3 segment(to_point(from), to_point(to));
  impl_->tree.all_intersected_primitives(segment, Out{impl_.get(), faces, capacity, &count});
  return count;
}

Status check_measurable_mesh(const TriMesh& mesh, const char* name) {
  if (mesh.triangles.empty())
    return make_error(ErrorCode::kInvalidMesh, fmt::format("{}: mesh has no triangles", name));
  const size_t n = mesh.positions.size();
  for (size_t v = 0; v < n; ++v)
    if (!is_finite(mesh.positions[v]))
      return make_error(ErrorCode::kInvalidMesh,
                        fmt::format("{}: vertex {} has a non-finite coordinate", name, v));
  bool has_area = false;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    if (t[0] >= n || t[1] >= n || t[2] >= n)
      return make_error(ErrorCode::kInvalidMesh,
                        fmt::format("{}: triangle {} has a vertex index out of range", name, f));
    if (!has_area) {
      const Vec3d& a = mesh.positions[t[0]];
      has_area = squared_norm(cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a)) > 0;
    }
  }
  if (!has_area)
    return make_error(ErrorCode::kInvalidMesh, fmt::format("{}: mesh has zero area", name));
  return Ok{};
}

}  // namespace srwave
