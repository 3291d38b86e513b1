// Closest-point and segment queries over a triangle soup: a flat bounding-volume hierarchy
// (metrics/bvh.h: binned SAH, two children per node, float boxes rounded outwards, double
// triangles in leaf order), built once and then only read, so any number of threads may query
// it at once.
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "metrics/bvh.h"
#include "srwave/metrics.h"

namespace srwave {

using namespace bvh_detail;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Closest point of segment uv to q, with the endpoints in a fixed (lexicographic) order, so that
// the two triangles of a shared edge give the same point, and so the same distance: an exact tie.
Vec3d on_segment(const Vec3d& q, const Vec3d& u, const Vec3d& v) {
  const bool swap = v.x < u.x || (v.x == u.x && (v.y < u.y || (v.y == u.y && v.z < u.z)));
  const Vec3d& p = swap ? v : u;
  const Vec3d& r = swap ? u : v;
  const Vec3d e = r - p;
  const double len2 = dot(e, e);
  const double t = len2 > 0 ? dot(q - p, e) / len2 : 0.0;
  // The endpoints themselves, not p + e (which may round off r): vertex ties stay exact.
  if (!(t > 0)) return p;
  if (t >= 1) return r;
  return p + t * e;
}

// Closest point of triangle abc to q by the Voronoi regions of its vertices, edges and face.
// Based on: C. Ericson, Real-Time Collision Detection (2005), section 5.1.5.
Vec3d closest_on_triangle(const Vec3d& q, const Triangle& t) {
  const Vec3d ab = t.b - t.a, ac = t.c - t.a;
  const Vec3d aq = q - t.a;
  const double ab_aq = dot(ab, aq), ac_aq = dot(ac, aq);
  if (ab_aq <= 0 && ac_aq <= 0) return t.a;
  const Vec3d bq = q - t.b;
  const double ab_bq = dot(ab, bq), ac_bq = dot(ac, bq);
  if (ab_bq >= 0 && ac_bq <= ab_bq) return t.b;
  // Signed (scaled) barycentric weights of c, b, a from the dot products above.
  const double wc = ab_aq * ac_bq - ab_bq * ac_aq;
  if (wc <= 0 && ab_aq >= 0 && ab_bq <= 0) return on_segment(q, t.a, t.b);
  const Vec3d cq = q - t.c;
  const double ab_cq = dot(ab, cq), ac_cq = dot(ac, cq);
  if (ac_cq >= 0 && ab_cq <= ac_cq) return t.c;
  const double wb = ab_cq * ac_aq - ab_aq * ac_cq;
  if (wb <= 0 && ac_aq >= 0 && ac_cq <= 0) return on_segment(q, t.a, t.c);
  const double wa = ab_bq * ac_cq - ab_cq * ac_bq;
  if (wa <= 0 && ac_bq - ab_bq >= 0 && ab_cq - ac_cq >= 0) return on_segment(q, t.b, t.c);
  const double sum = wa + wb + wc;
  return t.a + (wb / sum) * ab + (wc / sum) * ac;
}

// The same for a flat sliver (all angles' sines small), where the region tests above lose their
// sign to rounding: the projection on the plane when the edges' orientations put it inside (the
// normal from the two short edges is accurate), else the nearest edge point.
Vec3d closest_on_sliver(const Vec3d& q, const Triangle& t) {
  const Vec3d n = cross(t.b - t.a, t.c - t.a);
  const Vec3d p = q - (dot(q - t.a, n) / dot(n, n)) * n;
  if (dot(cross(t.b - t.a, p - t.a), n) >= 0 && dot(cross(t.c - t.b, p - t.b), n) >= 0 &&
      dot(cross(t.a - t.c, p - t.c), n) >= 0)
    return p;
  const Vec3d e[3] = {on_segment(q, t.a, t.b), on_segment(q, t.b, t.c), on_segment(q, t.a, t.c)};
  int k = squared_norm(q - e[1]) < squared_norm(q - e[0]) ? 1 : 0;
  if (squared_norm(q - e[2]) < squared_norm(q - e[k])) k = 2;
  return e[k];
}

// Squared distances from q to both children's boxes, and from q to their centres (the order of a
// tie), each axis over the pair at once (SSE2 where there is one: a third of the traversal).
#if defined(__SSE2__)
__m128d pair(const float* p) {
  return _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}
void child_distances2(const Node& n, const Vec3d& q, double d2[2]) {
  const double x[3] = {q.x, q.y, q.z};
  __m128d acc = _mm_setzero_pd();
  for (int k = 0; k < 3; ++k) {
    const __m128d xk = _mm_set1_pd(x[k]);
    const __m128d e = _mm_max_pd(
        _mm_max_pd(_mm_sub_pd(pair(n.lo[k]), xk), _mm_sub_pd(xk, pair(n.hi[k]))), _mm_setzero_pd());
    acc = _mm_add_pd(acc, _mm_mul_pd(e, e));
  }
  _mm_storeu_pd(d2, acc);
}
#else
void child_distances2(const Node& n, const Vec3d& q, double d2[2]) {
  const double x[3] = {q.x, q.y, q.z};
  double acc[2] = {0, 0};
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 2; ++c) {
      const double lo = n.lo[k][c], hi = n.hi[k][c];
      const double e = std::max(std::max(lo - x[k], x[k] - hi), 0.0);
      acc[c] += e * e;
    }
  d2[0] = acc[0], d2[1] = acc[1];
}
#endif
#if defined(__SSE2__)
void center_distances2(const Node& n, const Vec3d& q, double d2[2]) {
  const double x[3] = {q.x, q.y, q.z};
  __m128d acc = _mm_setzero_pd();
  for (int k = 0; k < 3; ++k) {
    const __m128d e = _mm_sub_pd(_mm_set1_pd(2 * x[k]), _mm_add_pd(pair(n.lo[k]), pair(n.hi[k])));
    acc = _mm_add_pd(acc, _mm_mul_pd(e, e));
  }
  _mm_storeu_pd(d2, acc);
}
#else
void center_distances2(const Node& n, const Vec3d& q, double d2[2]) {
  const double x[3] = {q.x, q.y, q.z};
  double acc[2] = {0, 0};
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 2; ++c) {
      const double e = 2 * x[k] - (static_cast<double>(n.lo[k][c]) + n.hi[k][c]);
      acc[c] += e * e;
    }
  d2[0] = acc[0], d2[1] = acc[1];
}
#endif

// The segment p + s d, s in [0, 1], against a box (slab test).
struct Segment {
  Vec3d p, d, inv;
  bool flat[3];  // d has no (usable) component along the axis
};

bool crosses_box(const Box& b, const Segment& s) {
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    if (s.flat[k]) {
      if (s.p[k] < b.lo[k] || s.p[k] > b.hi[k]) return false;
      continue;
    }
    double ta = (b.lo[k] - s.p[k]) * s.inv[k], tb = (b.hi[k] - s.p[k]) * s.inv[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Whether the segment crosses the closed triangle, by signed volumes: the line passes inside the
// three edges (the volumes with the edges share a sign; a shared edge gives both triangles the
// same volume up to sign, so no line slips between them) and the endpoints are not on one side
// of the plane. A segment in the triangle's plane does not cross it.
bool crosses_triangle(const Segment& s, const Triangle& t) {
  const Vec3d u = t.a - s.p, v = t.b - s.p, w = t.c - s.p;
  const double vab = dot(s.d, cross(u, v)), vbc = dot(s.d, cross(v, w)),
               vca = dot(s.d, cross(w, u));
  if ((vab < 0 || vbc < 0 || vca < 0) && (vab > 0 || vbc > 0 || vca > 0)) return false;
  const Vec3d n = cross(t.b - t.a, t.c - t.a);
  const double along = dot(n, s.d);  // the plane crossing is at s = dot(n, u) / along
  const double at = dot(n, u);
  if (along > 0) return at >= 0 && at <= along;
  if (along < 0) return at <= 0 && at >= along;
  return false;
}

}  // namespace

struct SurfaceIndex::Impl : Bvh {
  Vec3d point_on(uint32_t s, const Vec3d& q) const {
    return face[s] & kSliver ? closest_on_sliver(q, triangles[s])
                             : closest_on_triangle(q, triangles[s]);
  }

  // The closest point, starting from the bound of triangle `start` (kNone: none). Subtrees
  // whose box is farther than the best distance are skipped; ties are kept for the id rule.
  Hit closest(const Vec3d& q, uint32_t start) const {
    double best = kInf;
    uint32_t best_slot = kNone, best_face = kNone;
    auto consider = [&](uint32_t s) {
      const double d = squared_norm(q - point_on(s, q));
      const uint32_t f = face[s] & ~kSliver;
      // (The first triangle is taken whatever its distance: a query so far away that the squares
      // overflow, or a NaN one, still gets a hit.)
      if (d < best || (d == best && f < best_face) || best_slot == kNone)
        best = d, best_slot = s, best_face = f;
    };
    if (start != kNone) consider(start);
    struct Entry {
      uint32_t child, count;
      double d2;
    };
    Entry stack[kStackSize];
    int top = 0;
    Entry cur{0, 0, 0};
    for (;;) {
      if (cur.child & kLeaf) {
        const uint32_t first = cur.child & ~kLeaf;
        for (uint32_t s = first; s < first + cur.count; ++s) consider(s);
      } else {
        const Node& node = nodes[cur.child];
        double d[2];
        child_distances2(node, q, d);
        const double d0 = d[0], d1 = d[1];
        // Both boxes usually contain a query near the surface: then the one whose centre is
        // nearer, which more often holds the answer (an early tight bound prunes the rest).
        int near = d1 < d0;
        if (d1 == d0) {
          double c[2];
          center_distances2(node, q, c);
          near = c[1] < c[0];
        }
        const double dn = near ? d1 : d0, df = near ? d0 : d1;
        if (dn <= best) {
          if (df <= best) stack[top++] = {node.child[1 - near], node.count[1 - near], df};
          cur = {node.child[near], node.count[near], dn};
          continue;
        }
      }
      do {
        if (top == 0) return {point_on(best_slot, q), best_face, std::sqrt(best)};
        cur = stack[--top];
      } while (cur.d2 > best);
    }
  }
};

Vec3d closest_point_on_triangle(const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Triangle t = ordered_triangle(a, b, c);
  return is_sliver(t) ? closest_on_sliver(q, t) : closest_on_triangle(q, t);
}

SurfaceIndex::SurfaceIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SurfaceIndex::SurfaceIndex(SurfaceIndex&&) noexcept = default;
SurfaceIndex& SurfaceIndex::operator=(SurfaceIndex&&) noexcept = default;
SurfaceIndex::~SurfaceIndex() = default;

Result<SurfaceIndex> SurfaceIndex::build(const TriMesh& mesh, const char* name) {
  SRWAVE_TRY(check_measurable_mesh(mesh, name));
  if (mesh.triangles.size() >= kSliver)
    return make_error(ErrorCode::kInvalidMesh, fmt::format("{}: more than 2^31 triangles", name));
  auto impl = std::make_unique<Impl>();
  static_cast<Bvh&>(*impl) = build_bvh(mesh);
  return SurfaceIndex(std::move(impl));
}

SurfaceIndex::Hit SurfaceIndex::closest(const Vec3d& query) const {
  return impl_->closest(query, kNone);
}

SurfaceIndex::Hit SurfaceIndex::closest(const Vec3d& query, const Hit& hint) const {
  const uint32_t start = hint.face < impl_->slot.size() ? impl_->slot[hint.face] : kNone;
  return impl_->closest(query, start);
}

size_t SurfaceIndex::crossed_faces(const Vec3d& from, const Vec3d& to, uint32_t* faces,
                                   size_t capacity) const {
  const Impl& m = *impl_;
  Segment s{from, to - from, {}, {}};
  for (int k = 0; k < 3; ++k) {
    s.inv[k] = 1.0 / s.d[k];
    s.flat[k] = !std::isfinite(s.inv[k]);
  }
  size_t count = 0;
  uint32_t stack[kStackSize][2];
  int top = 0;
  uint32_t child = 0, leaf_count = 0;
  for (;;) {
    if (child & kLeaf) {
      const uint32_t first = child & ~kLeaf;
      for (uint32_t i = first; i < first + leaf_count; ++i) {
        if (count == capacity) return count;
        if (crosses_triangle(s, m.triangles[i])) faces[count++] = m.face[i] & ~kSliver;
      }
    } else {
      const Node& node = m.nodes[child];
      const bool hit0 = crosses_box(box_of(node, 0), s), hit1 = crosses_box(box_of(node, 1), s);
      if (hit0 || hit1) {
        const int c = hit0 ? 0 : 1;
        if (hit0 && hit1) stack[top][0] = node.child[1], stack[top++][1] = node.count[1];
        child = node.child[c], leaf_count = node.count[c];
        continue;
      }
    }
    if (top == 0) return count;
    --top;
    child = stack[top][0], leaf_count = stack[top][1];
  }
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
