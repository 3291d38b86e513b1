// Closest-point and segment queries over a triangle soup: a flat bounding-volume hierarchy
// (binned SAH, two children per node), built once and then only read, so any number of threads
// may query it at once. Node boxes are floats rounded outwards (half the memory traffic of
// doubles, still conservative); triangles are doubles in leaf order, so a leaf is one run of
// memory.
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <limits>
#include <new>

#include "srwave/metrics.h"

namespace srwave {

namespace {

constexpr uint32_t kLeafSize = 4;           // at most this many triangles in a leaf
constexpr int kBins = 16;                   // SAH candidate planes per split
constexpr uint32_t kSerialGrain = 1 << 15;  // smaller subtrees are built by one task
constexpr int kMaxSahDepth = 40;            // below it, median splits (bounds the depth)
constexpr int kStackSize = 128;             // > kMaxSahDepth + log2(2^32) levels
constexpr uint32_t kLeaf = 1u << 31;        // child reference flag: a leaf (first triangle)
constexpr uint32_t kNone = ~0u;
constexpr uint32_t kSliver = 1u << 31;  // face flag: all angles' sines below kSliverSine
constexpr double kSliverSine = 0.01;    // the region tests' rounding grows as 1 / sine^2
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Box {
  float lo[3], hi[3];
};

// Both children's boxes in the parent: one cache line decides which children to visit. Bounds
// are stored pairwise per axis (lo[axis][child]) so that both children are measured at once.
struct alignas(64) Node {
  float lo[3][2], hi[3][2];
  uint32_t child[2];  // inner: node index; leaf: kLeaf | first triangle
  uint32_t count[2];  // leaf: number of triangles (0 for the empty second child of a tiny tree)
};
static_assert(sizeof(Node) == 64);

struct Triangle {
  Vec3d a, b, c;
};

// A double rounded to the float at or below (above) it, one more step out for slack against the
// rounding of the queries' own arithmetic.
float round_down(double x) {
  if (x <= -FLT_MAX) return -std::numeric_limits<float>::infinity();
  if (x >= FLT_MAX) return FLT_MAX;
  return std::nextafter(static_cast<float>(x), -std::numeric_limits<float>::infinity());
}
float round_up(double x) {
  if (x >= FLT_MAX) return std::numeric_limits<float>::infinity();
  if (x <= -FLT_MAX) return -FLT_MAX;
  return std::nextafter(static_cast<float>(x), std::numeric_limits<float>::infinity());
}

Box empty_box() {
  constexpr float inf = std::numeric_limits<float>::infinity();
  return {{inf, inf, inf}, {-inf, -inf, -inf}};
}
void grow(Box& b, const Box& o) {
  for (int k = 0; k < 3; ++k)
    b.lo[k] = std::min(b.lo[k], o.lo[k]), b.hi[k] = std::max(b.hi[k], o.hi[k]);
}
void set_box(Node& n, int c, const Box& b) {
  for (int k = 0; k < 3; ++k) n.lo[k][c] = b.lo[k], n.hi[k][c] = b.hi[k];
}
Box box_of(const Node& n, int c) {
  return {{n.lo[0][c], n.lo[1][c], n.lo[2][c]}, {n.hi[0][c], n.hi[1][c], n.hi[2][c]}};
}
float half_area(const Box& b) {
  const float x = b.hi[0] - b.lo[0], y = b.hi[1] - b.lo[1], z = b.hi[2] - b.lo[2];
  return x * y + y * z + z * x;
}

// ---- Build ----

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

struct Ref {
  Box box;        // of the triangle
  uint32_t face;  // its mesh face
  float centroid(int axis) const { return 0.5f * (box.lo[axis] + box.hi[axis]); }
};

// A range of refs with the bounds of their boxes and of their centroids.
struct Range {
  uint32_t begin, end;
  Box box, centroids;
};

class Builder {
 public:
  Builder(std::vector<Ref>& refs, Node* nodes) : refs_(refs), nodes_(nodes) {}

  // The root (index 0) over all refs.
  void build_root() {
    const Range all = range(0, static_cast<uint32_t>(refs_.size()));
    if (all.end <= kLeafSize) {
      Node root{};
      set_box(root, 0, all.box), set_box(root, 1, empty_box());
      root.child[0] = kLeaf, root.child[1] = kLeaf | all.end;
      root.count[0] = all.end, root.count[1] = 0;
      nodes_[0] = root;
      count_ = 1;
      return;
    }
    build(all, 0);
  }
  uint32_t node_count() const { return count_; }

 private:
  Range range(uint32_t b, uint32_t e) const {
    Range r{b, e, empty_box(), empty_box()};
    for (uint32_t i = b; i < e; ++i) {
      grow(r.box, refs_[i].box);
      for (int k = 0; k < 3; ++k) {
        const float c = refs_[i].centroid(k);
        r.centroids.lo[k] = std::min(r.centroids.lo[k], c);
        r.centroids.hi[k] = std::max(r.centroids.hi[k], c);
      }
    }
    return r;
  }

  // Splits a range (more than kLeafSize refs) in two: the binned SAH plane along the widest axis
  // of the centroids, or the median when the depth is large or the centroids coincide. The bins
  // carry the children's bounds, so each level reads the refs twice (bin, partition).
  std::pair<Range, Range> split(const Range& r, int depth) {
    const Box& cb = r.centroids;
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (cb.hi[k] - cb.lo[k] > cb.hi[axis] - cb.lo[axis]) axis = k;
    const float extent = cb.hi[axis] - cb.lo[axis];
    if (!(extent > 0) || depth >= kMaxSahDepth) {
      const uint32_t mid = r.begin + (r.end - r.begin) / 2;
      if (extent > 0)
        std::nth_element(
            refs_.begin() + r.begin, refs_.begin() + mid, refs_.begin() + r.end,
            [axis](const Ref& x, const Ref& y) { return x.centroid(axis) < y.centroid(axis); });
      return {range(r.begin, mid), range(mid, r.end)};
    }
    const float scale = kBins / extent, origin = cb.lo[axis];
    auto bin_of = [&](const Ref& x) {
      return std::clamp(static_cast<int>((x.centroid(axis) - origin) * scale), 0, kBins - 1);
    };
    struct Bin {
      Box box = empty_box(), centroids = empty_box();
      uint32_t count = 0;
    };
    Bin bins[kBins];
    for (uint32_t i = r.begin; i < r.end; ++i) {
      const Ref& x = refs_[i];
      Bin& bin = bins[bin_of(x)];
      ++bin.count;
      grow(bin.box, x.box);
      for (int k = 0; k < 3; ++k) {
        const float c = x.centroid(k);
        bin.centroids.lo[k] = std::min(bin.centroids.lo[k], c);
        bin.centroids.hi[k] = std::max(bin.centroids.hi[k], c);
      }
    }
    // Right-side sweep, then the cheapest plane between bins with refs on both sides.
    Bin right[kBins];
    right[kBins - 1] = bins[kBins - 1];
    for (int k = kBins - 2; k >= 0; --k) {
      right[k] = right[k + 1];
      grow(right[k].box, bins[k].box), grow(right[k].centroids, bins[k].centroids);
      right[k].count += bins[k].count;
    }
    Bin left, best_left;
    float best_cost = std::numeric_limits<float>::infinity();
    int best = -1;
    for (int k = 0; k + 1 < kBins; ++k) {
      grow(left.box, bins[k].box), grow(left.centroids, bins[k].centroids);
      left.count += bins[k].count;
      if (left.count == 0 || right[k + 1].count == 0) continue;
      const float cost = static_cast<float>(left.count) * half_area(left.box) +
                         static_cast<float>(right[k + 1].count) * half_area(right[k + 1].box);
      if (cost < best_cost) best_cost = cost, best = k, best_left = left;
    }
    // The extreme centroids fall in the first and last bins, so some plane separates.
    std::partition(refs_.begin() + r.begin, refs_.begin() + r.end,
                   [&](const Ref& x) { return bin_of(x) <= best; });
    const uint32_t mid = r.begin + best_left.count;
    return {Range{r.begin, mid, best_left.box, best_left.centroids},
            Range{mid, r.end, right[best + 1].box, right[best + 1].centroids}};
  }

  // Inner node over a range, the large subtrees two tasks at a time; returns its index. A subtree
  // of at most kSerialGrain refs is built into a local array and copied in as one block, so that
  // its nodes stay together in memory.
  uint32_t build(const Range& r, int depth) {
    if (r.end - r.begin <= kSerialGrain) {
      std::vector<Node> local;
      local.reserve((r.end - r.begin) / 2);
      build_serial(local, r, depth);
      const uint32_t base = count_.fetch_add(static_cast<uint32_t>(local.size()));
      for (size_t i = 0; i < local.size(); ++i) {
        Node node = local[i];
        for (int c = 0; c < 2; ++c)
          if (!(node.child[c] & kLeaf)) node.child[c] += base;
        nodes_[base + i] = node;
      }
      return base;
    }
    const uint32_t index = count_.fetch_add(1);
    const auto [left, right] = split(r, depth);
    Node node{};
    tbb::parallel_invoke([&] { set_child(node, 0, left, depth, nullptr); },
                         [&] { set_child(node, 1, right, depth, nullptr); });
    nodes_[index] = node;
    return index;
  }
  uint32_t build_serial(std::vector<Node>& out, const Range& r, int depth) {
    const uint32_t index = static_cast<uint32_t>(out.size());
    out.emplace_back();
    const auto [left, right] = split(r, depth);
    Node node{};
    set_child(node, 0, left, depth, &out);
    set_child(node, 1, right, depth, &out);
    out[index] = node;
    return index;
  }
  // Child c of a node: a leaf, or a subtree built in parallel (out == nullptr) or into `out`.
  void set_child(Node& node, int c, const Range& r, int depth, std::vector<Node>* out) {
    set_box(node, c, r.box);
    if (r.end - r.begin <= kLeafSize) {
      node.child[c] = kLeaf | r.begin, node.count[c] = r.end - r.begin;
    } else {
      node.child[c] = out ? build_serial(*out, r, depth + 1) : build(r, depth + 1);
      node.count[c] = 0;
    }
  }

  std::vector<Ref>& refs_;
  Node* nodes_;
  std::atomic<uint32_t> count_{0};
};

// ---- Queries ----

// Closest point of triangle abc to q by the Voronoi regions of its vertices, edges and face.
// Based on: C. Ericson, Real-Time Collision Detection (2005), section 5.1.5. Edge points are
// computed with the edge's endpoints in a fixed (lexicographic) order, so that the two triangles
// of a shared edge give the same point, and so the same distance: an exact tie.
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

struct SurfaceIndex::Impl {
  Array<Node> nodes;           // root at 0
  Array<Triangle> triangles;   // positive-area triangles in leaf order
  Array<uint32_t> face;        // their mesh face, | kSliver for flat slivers
  std::vector<uint32_t> slot;  // per mesh face: its position in `triangles`, or kNone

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
      if (d < best || (d == best && f < best_face)) best = d, best_slot = s, best_face = f;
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

SurfaceIndex::SurfaceIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SurfaceIndex::SurfaceIndex(SurfaceIndex&&) noexcept = default;
SurfaceIndex& SurfaceIndex::operator=(SurfaceIndex&&) noexcept = default;
SurfaceIndex::~SurfaceIndex() = default;

Result<SurfaceIndex> SurfaceIndex::build(const TriMesh& mesh, const char* name) {
  SRWAVE_TRY(check_measurable_mesh(mesh, name));
  const size_t faces = mesh.triangles.size();
  if (faces >= kSliver)
    return make_error(ErrorCode::kInvalidMesh, fmt::format("{}: more than 2^31 triangles", name));
  auto impl = std::make_unique<Impl>();
  // Slivers of zero area add no surface that their neighbours do not already cover.
  std::vector<Ref> refs;
  refs.reserve(faces);
  for (size_t f = 0; f < faces; ++f) {
    const Tri& t = mesh.triangles[f];
    const Vec3d& a = mesh.positions[t[0]];
    const Vec3d& b = mesh.positions[t[1]];
    const Vec3d& c = mesh.positions[t[2]];
    if (!(squared_norm(cross(b - a, c - a)) > 0)) continue;
    Ref r;
    for (int k = 0; k < 3; ++k) {
      r.box.lo[k] = round_down(std::min({a[k], b[k], c[k]}));
      r.box.hi[k] = round_up(std::max({a[k], b[k], c[k]}));
    }
    r.face = static_cast<uint32_t>(f);
    refs.push_back(r);
  }
  const size_t n = refs.size();
  // A binary tree over n leaves of at least one triangle has at most n - 1 inner nodes; the
  // array is not initialised, so only the nodes written touch memory.
  impl->nodes = uninitialized<Node>(std::max<size_t>(n, 2));
  Builder builder(refs, impl->nodes.get());
  builder.build_root();
  impl->triangles = uninitialized<Triangle>(n);
  impl->face = uninitialized<uint32_t>(n);
  impl->slot.assign(faces, kNone);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const auto& range) {
    for (size_t i = range.begin(); i < range.end(); ++i) {
      const uint32_t f = refs[i].face;
      const Tri& t = mesh.triangles[f];
      // Vertex a opposite the longest edge: the angle of largest sine, where the region tests
      // and the normal are computed best.
      Vec3d p[3] = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
      double len2[3];
      for (int k = 0; k < 3; ++k) len2[k] = squared_norm(p[(k + 2) % 3] - p[(k + 1) % 3]);
      const int a = len2[1] > len2[0] ? (len2[2] > len2[1] ? 2 : 1) : (len2[2] > len2[0] ? 2 : 0);
      const Triangle tri{p[a], p[(a + 1) % 3], p[(a + 2) % 3]};
      const double sine2 = squared_norm(cross(tri.b - tri.a, tri.c - tri.a)) /
                           (squared_norm(tri.b - tri.a) * squared_norm(tri.c - tri.a));
      impl->triangles[i] = tri;
      impl->face[i] = f | (sine2 < kSliverSine * kSliverSine ? kSliver : 0);
      impl->slot[f] = static_cast<uint32_t>(i);
    }
  });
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
