// Regions of the input surface (per input face: the base triangle it projects to) and the
// piercing queries that stay inside them.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <iterator>

#include "remesh_internal.h"
#include "srwave/topology.h"

namespace srwave::remesh_detail {

Regions assign_regions(const TriMesh& input, const TriMesh& base, const SurfaceIndex& base_index,
                       const std::vector<uint32_t>& side) {
  Regions r;
  r.face_region.resize(input.triangles.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, input.triangles.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& range) {
                      for (size_t f = range.begin(); f < range.end(); ++f) {
                        const Tri& t = input.triangles[f];
                        const Vec3d c = (1.0 / 3) * (input.positions[t[0]] + input.positions[t[1]] +
                                                     input.positions[t[2]]);
                        r.face_region[f] = base_index.closest(c).face;
                      }
                    });
  const size_t faces = base.triangles.size();
  r.words = static_cast<uint32_t>((faces + 63) / 64);
  r.masks.assign(faces * r.words, 0);
  std::vector<std::vector<uint32_t>> around(base.positions.size());
  for (uint32_t f = 0; f < faces; ++f)
    for (uint32_t v : base.triangles[f]) around[v].push_back(f);
  for (uint32_t f = 0; f < faces; ++f) {
    uint64_t* m = r.masks.data() + size_t{r.words} * f;
    for (uint32_t v : base.triangles[f])
      for (uint32_t g : around[v])
        if (side.empty() || side[g] == side[f]) m[g / 64] |= uint64_t{1} << (g % 64);
  }
  return r;
}

std::vector<uint32_t> crease_sides(const TriMesh& base,
                                   const std::vector<std::array<uint32_t, 2>>& crease_edges) {
  auto c = build_connectivity(base.triangles, static_cast<uint32_t>(base.positions.size()));
  // A base complex is manifold; were it not, one side (no restriction) is the safe answer.
  if (!c) return std::vector<uint32_t>(base.triangles.size(), 0);
  return face_regions(*c, crease_edges);
}

struct PiercingIndex::Impl {
  const Regions* regions = nullptr;
  const SurfaceIndex* input_index = nullptr;  // the segment queries
  std::vector<Vec3d> a, normal;               // per input face, for the exact line parameter
  const TriMesh* input = nullptr;
  const TriMesh* param_mesh = nullptr;
};

PiercingIndex::PiercingIndex(const TriMesh& input, const Regions& regions,
                             const SurfaceIndex& input_index, const TriMesh* param_mesh)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.input = &input;
  m.param_mesh = param_mesh;
  m.regions = &regions;
  m.input_index = &input_index;
  m.a.resize(input.triangles.size());
  m.normal.resize(input.triangles.size());
  for (size_t f = 0; f < input.triangles.size(); ++f) {
    const Tri& t = input.triangles[f];
    const Vec3d &a = input.positions[t[0]], &b = input.positions[t[1]], &c = input.positions[t[2]];
    m.a[f] = a;
    m.normal[f] = normalized(cross(b - a, c - a));  // zero-area faces are not in the index
  }
}

PiercingIndex::~PiercingIndex() = default;

namespace {

// Whether the parameter point of `hit` (on input face f) is within `radius` of `param`: the hit
// then lies in the part of the input that maps near the vertex, not on another sheet or a
// feature that belongs to a neighbouring vertex (Normal meshes' parameter-domain check).
bool near_in_parameter(const PiercingIndex::Impl& m, uint32_t f, const Vec3d& hit,
                       const Vec3d& param, double radius) {
  const Tri& t = m.input->triangles[f];
  const Vec3d &a = m.input->positions[t[0]], &b = m.input->positions[t[1]],
              &c = m.input->positions[t[2]];
  const Vec3d n = cross(b - a, c - a);
  const double area = squared_norm(n);
  if (!(area > 0)) return false;
  const double wb = dot(cross(hit - a, c - a), n) / area;
  const double wc = dot(cross(b - a, hit - a), n) / area;
  const std::vector<Vec3d>& q = m.param_mesh->positions;
  const Vec3d at = (1 - wb - wc) * q[t[0]] + wb * q[t[1]] + wc * q[t[2]];
  return squared_norm(at - param) <= radius * radius;
}

}  // namespace

bool PiercingIndex::pierce(const Vec3d& p, const Vec3d& n, double reach, uint32_t base_a,
                           uint32_t base_b, double* t_out, const Vec3d* param,
                           double param_radius) const {
  const Impl& m = *impl_;
  // The usual handful of hits, on the stack.
  uint32_t hits[64];
  const size_t count = m.input_index->crossed_faces(p - reach * n, p + reach * n, hits, 64);
  const uint64_t* mask_a = m.regions->mask(base_a);
  const uint64_t* mask_b = m.regions->mask(base_b);
  bool found = false;
  double best = 0;
  for (size_t i = 0; i < count; ++i) {
    const uint32_t f = hits[i];
    if (dot(m.normal[f], n) <= 0) continue;  // the far side of a thin part
    const uint32_t region = m.regions->face_region[f];
    const uint64_t bit = uint64_t{1} << (region % 64);
    if (!(mask_a[region / 64] & bit) && !(mask_b[region / 64] & bit)) continue;
    // Line-plane parameter: the hit is inside the triangle (the tree said so, up to rounding).
    const double t = dot(m.normal[f], m.a[f] - p) / dot(m.normal[f], n);
    if (!std::isfinite(t) || std::abs(t) > reach) continue;
    if (param && m.param_mesh && param_radius > 0 &&
        !near_in_parameter(m, f, p + t * n, *param, param_radius))
      continue;
    if (!found || std::abs(t) < std::abs(best)) best = t, found = true;
  }
  if (found) *t_out = best;
  return found;
}

}  // namespace srwave::remesh_detail
