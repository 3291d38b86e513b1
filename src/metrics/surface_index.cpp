// Closest-point and segment queries over a triangle soup: a flat bounding-volume hierarchy
// (binned SAH, two children per node), built once and then only read, so any number of threads
// may query it at once. Node boxes are floats rounded outwards (half the memory traffic of
// doubles, still conservative); triangles are doubles in leaf order, so a leaf is one run of
// memory.
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <limits>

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

// Both children's boxes in the parent: one cache line decides which children to visit.
struct alignas(64) Node {
  Box box[2];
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
float half_area(const Box& b) {
  const float x = b.hi[0] - b.lo[0], y = b.hi[1] - b.lo[1], z = b.hi[2] - b.lo[2];
  return x * y + y * z + z * x;
}

// ---- Build ----

struct Ref {
  Box box;        // of the triangle
  uint32_t face;  // its mesh face
  float centroid(int axis) const { return 0.5f * (box.lo[axis] + box.hi[axis]); }
};

struct Split {
  uint32_t mid;
  Box left, right;
};

class Builder {
 public:
  Builder(std::vector<Ref>& refs, Node* nodes) : refs_(refs), nodes_(nodes) {}

  // The root (index 0) over all refs.
  void build_root() {
    const uint32_t n = static_cast<uint32_t>(refs_.size());
    if (n <= kLeafSize) {
      Node root{};
      root.box[0] = bounds(0, n), root.box[1] = empty_box();
      root.child[0] = kLeaf, root.child[1] = kLeaf | n;
      root.count[0] = n, root.count[1] = 0;
      nodes_[0] = root;
      count_ = 1;
      return;
    }
    build(0, n, 0);
  }
  uint32_t node_count() const { return count_; }

 private:
  Box bounds(uint32_t b, uint32_t e) const {
    Box box = empty_box();
    for (uint32_t i = b; i < e; ++i) grow(box, refs_[i].box);
    return box;
  }

  // Partitions refs [b, e) (more than kLeafSize) in two: the binned SAH plane along the widest
  // axis of the centroids, or the median when the depth is large or the centroids coincide.
  Split split(uint32_t b, uint32_t e, int depth) {
    float lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = FLT_MAX, hi[k] = -FLT_MAX;
    for (uint32_t i = b; i < e; ++i)
      for (int k = 0; k < 3; ++k) {
        const float c = refs_[i].centroid(k);
        lo[k] = std::min(lo[k], c), hi[k] = std::max(hi[k], c);
      }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    const float extent = hi[axis] - lo[axis];
    if (!(extent > 0) || depth >= kMaxSahDepth) {
      const uint32_t mid = b + (e - b) / 2;
      if (extent > 0)
        std::nth_element(
            refs_.begin() + b, refs_.begin() + mid, refs_.begin() + e,
            [axis](const Ref& x, const Ref& y) { return x.centroid(axis) < y.centroid(axis); });
      return {mid, bounds(b, mid), bounds(mid, e)};
    }
    const float scale = kBins / extent;
    const float origin = lo[axis];
    auto bin_of = [&](const Ref& r) {
      const int k = static_cast<int>((r.centroid(axis) - origin) * scale);
      return std::clamp(k, 0, kBins - 1);
    };
    Box box[kBins];
    uint32_t count[kBins] = {};
    for (int k = 0; k < kBins; ++k) box[k] = empty_box();
    for (uint32_t i = b; i < e; ++i) {
      const int k = bin_of(refs_[i]);
      ++count[k];
      grow(box[k], refs_[i].box);
    }
    // Right-side sweeps, then the cheapest plane between bins with triangles on both sides.
    Box right[kBins];
    uint32_t right_count[kBins];
    right[kBins - 1] = box[kBins - 1], right_count[kBins - 1] = count[kBins - 1];
    for (int k = kBins - 2; k >= 0; --k) {
      right[k] = right[k + 1], grow(right[k], box[k]);
      right_count[k] = right_count[k + 1] + count[k];
    }
    Box left = empty_box(), best_left{};
    uint32_t left_count = 0;
    float best_cost = std::numeric_limits<float>::infinity();
    int best = -1;
    for (int k = 0; k + 1 < kBins; ++k) {
      grow(left, box[k]);
      left_count += count[k];
      if (left_count == 0 || right_count[k + 1] == 0) continue;
      const float cost = static_cast<float>(left_count) * half_area(left) +
                         static_cast<float>(right_count[k + 1]) * half_area(right[k + 1]);
      if (cost < best_cost) best_cost = cost, best = k, best_left = left;
    }
    // The extreme centroids fall in the first and last bins, so some plane separates.
    const auto it = std::partition(refs_.begin() + b, refs_.begin() + e,
                                   [&](const Ref& r) { return bin_of(r) <= best; });
    return {static_cast<uint32_t>(it - refs_.begin()), best_left, right[best + 1]};
  }

  // Inner node over refs [b, e), the large subtrees two tasks at a time; returns its index.
  // A subtree of at most kSerialGrain refs is built into a local array and copied in as one
  // block, so that its nodes stay together in memory.
  uint32_t build(uint32_t b, uint32_t e, int depth) {
    if (e - b <= kSerialGrain) {
      std::vector<Node> local;
      local.reserve((e - b) / 2);
      build_serial(local, b, e, depth);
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
    const Split s = split(b, e, depth);
    Node node{};
    node.box[0] = s.left, node.box[1] = s.right;
    tbb::parallel_invoke([&] { set_child(node, 0, b, s.mid, depth); },
                         [&] { set_child(node, 1, s.mid, e, depth); });
    nodes_[index] = node;
    return index;
  }
  void set_child(Node& node, int c, uint32_t b, uint32_t e, int depth) {
    if (e - b <= kLeafSize) {
      node.child[c] = kLeaf | b, node.count[c] = e - b;
    } else {
      node.child[c] = build(b, e, depth + 1), node.count[c] = 0;
    }
  }

  uint32_t build_serial(std::vector<Node>& out, uint32_t b, uint32_t e, int depth) {
    const uint32_t index = static_cast<uint32_t>(out.size());
    out.emplace_back();
    const Split s = split(b, e, depth);
    Node node{};
    node.box[0] = s.left, node.box[1] = s.right;
    const uint32_t range[3] = {b, s.mid, e};
    for (int c = 0; c < 2; ++c) {
      if (range[c + 1] - range[c] <= kLeafSize) {
        node.child[c] = kLeaf | range[c], node.count[c] = range[c + 1] - range[c];
      } else {
        node.child[c] = build_serial(out, range[c], range[c + 1], depth + 1), node.count[c] = 0;
      }
    }
    out[index] = node;
    return index;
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

double box_distance2(const Box& b, const Vec3d& q) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double x = q[k];
    const double e = std::max(std::max(static_cast<double>(b.lo[k]) - x, x - b.hi[k]), 0.0);
    d2 += e * e;
  }
  return d2;
}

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
  std::vector<Node> nodes;          // root at 0
  std::vector<Triangle> triangles;  // positive-area triangles in leaf order
  std::vector<uint32_t> face;       // their mesh face, | kSliver for flat slivers
  std::vector<uint32_t> slot;       // per mesh face: its position in `triangles`, or kNone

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
        const double d0 = box_distance2(node.box[0], q), d1 = box_distance2(node.box[1], q);
        const int near = d1 < d0 ? 1 : 0;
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
  // array is not value-initialised, so only the nodes written touch memory.
  std::unique_ptr<Node[]> nodes(new Node[std::max<size_t>(n, 2)]);
  Builder builder(refs, nodes.get());
  builder.build_root();
  impl->nodes.assign(nodes.get(), nodes.get() + builder.node_count());
  nodes.reset();
  impl->triangles.resize(n);
  impl->face.resize(n);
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
      const bool hit0 = crosses_box(node.box[0], s), hit1 = crosses_box(node.box[1], s);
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
