// The flat BVH's build: binned SAH over the triangles' boxes, two tasks at a time down to
// kSerialGrain triangles, then the triangles copied into leaf order.
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <limits>
#include <utility>

#include "metrics/bvh.h"

namespace srwave::bvh_detail {

namespace {

constexpr int kBins = 16;                   // SAH candidate planes per split
constexpr uint32_t kSerialGrain = 1 << 15;  // smaller subtrees are built by one task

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
float half_area(const Box& b) {
  const float x = b.hi[0] - b.lo[0], y = b.hi[1] - b.lo[1], z = b.hi[2] - b.lo[2];
  return x * y + y * z + z * x;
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
    // Not a structured binding: lambdas may capture those only from C++20 compilers on (clang 16).
    const auto halves = split(r, depth);
    Node node{};
    tbb::parallel_invoke([&] { set_child(node, 0, halves.first, depth, nullptr); },
                         [&] { set_child(node, 1, halves.second, depth, nullptr); });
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

}  // namespace

Bvh build_bvh(const TriMesh& mesh) {
  Bvh bvh;
  const size_t faces = mesh.triangles.size();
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
  bvh.nodes = uninitialized<Node>(std::max<size_t>(n, 2));
  Builder builder(refs, bvh.nodes.get());
  builder.build_root();
  bvh.triangles = uninitialized<Triangle>(n);
  bvh.face = uninitialized<uint32_t>(n);
  bvh.slot.assign(faces, kNone);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const auto& range) {
    for (size_t i = range.begin(); i < range.end(); ++i) {
      const uint32_t f = refs[i].face;
      const Tri& t = mesh.triangles[f];
      // Vertex a opposite the longest edge (see Triangle).
      const Triangle tri =
          ordered_triangle(mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]);
      bvh.triangles[i] = tri;
      bvh.face[i] = f | (is_sliver(tri) ? kSliver : 0);
      bvh.slot[f] = static_cast<uint32_t>(i);
    }
  });
  return bvh;
}

}  // namespace srwave::bvh_detail
