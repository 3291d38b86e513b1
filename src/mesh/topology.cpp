#include "srwave/topology.h"

#include <fmt/format.h>
#include <algorithm>
#include <numeric>
#include <unordered_set>

namespace srwave {
namespace {

inline uint32_t src(std::span<const Tri> t, uint32_t h) {
  return t[h / 3][h % 3];
}
inline uint32_t dst(std::span<const Tri> t, uint32_t h) {
  return t[h / 3][h % 3 == 2 ? 0 : h % 3 + 1];
}

// Pairs up the halfedges of every undirected edge in linear time, without hashing: halfedges are
// grouped by their smaller end point (counting sort) with their other end point beside them, and
// each group is sorted by that other end point, so the halves of an edge end up adjacent.
struct EdgeMatching {
  std::vector<uint32_t> twin;  // set for edges with exactly two opposite halfedges
  std::vector<uint32_t> boundary_halfedges;
  size_t edges = 0, non_manifold_edges = 0, misoriented_edges = 0;
  // The first problem found, for error messages.
  enum class Problem { kNone, kNonManifold, kMisoriented } problem = Problem::kNone;
  uint32_t problem_a = 0, problem_b = 0, problem_h = 0, problem_g = 0;
};

EdgeMatching match_edges(std::span<const Tri> triangles, uint32_t vertex_count) {
  struct Entry {
    uint32_t other, h;
  };
  const size_t nh = triangles.size() * 3;
  std::vector<uint32_t> start(size_t{vertex_count} + 1, 0);
  for (const Tri& t : triangles)
    for (int k = 0; k < 3; ++k) ++start[std::min(t[k], t[(k + 1) % 3]) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<Entry> entries(nh);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < triangles.size(); ++f)
      for (uint32_t k = 0; k < 3; ++k) {
        const uint32_t a = triangles[f][k], b = triangles[f][(k + 1) % 3];
        entries[fill[std::min(a, b)]++] = {std::max(a, b), 3 * f + k};
      }
  }
  EdgeMatching m;
  m.twin.assign(nh, kNoIndex);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    Entry* first = entries.data() + start[v];
    Entry* last = entries.data() + start[v + 1];
    std::sort(first, last, [](const Entry& x, const Entry& y) {
      return x.other != y.other ? x.other < y.other : x.h < y.h;
    });
    for (Entry* e = first; e != last;) {
      Entry* group_end = e + 1;
      while (group_end != last && group_end->other == e->other) ++group_end;
      const size_t count = static_cast<size_t>(group_end - e);
      ++m.edges;
      auto note = [&](EdgeMatching::Problem p, uint32_t h, uint32_t g) {
        if (m.problem != EdgeMatching::Problem::kNone) return;
        m.problem = p;
        m.problem_a = v, m.problem_b = e->other, m.problem_h = h, m.problem_g = g;
      };
      if (count == 1) {
        m.boundary_halfedges.push_back(e->h);
      } else if (count > 2) {
        ++m.non_manifold_edges;
        note(EdgeMatching::Problem::kNonManifold, e[0].h, e[1].h);
      } else if (src(triangles, e[0].h) == src(triangles, e[1].h)) {
        ++m.misoriented_edges;
        note(EdgeMatching::Problem::kMisoriented, e[0].h, e[1].h);
      } else {
        m.twin[e[0].h] = e[1].h;
        m.twin[e[1].h] = e[0].h;
      }
      e = group_end;
    }
  }
  return m;
}

}  // namespace

uint32_t Connectivity::valence(uint32_t v) const {
  const uint32_t start = vertex_halfedge[v];
  if (start == kNoIndex) return 0;
  uint32_t count = 0;
  uint32_t h = start;
  do {
    ++count;
    h = rotate(h);
  } while (h != kNoIndex && h != start);
  return h == kNoIndex ? count + 1 : count;  // a boundary fan of n faces has n + 1 neighbours
}

Result<Connectivity> build_connectivity(std::span<const Tri> triangles, uint32_t vertex_count,
                                        const std::string& name) {
  Connectivity c;
  c.vertex_count = vertex_count;
  c.triangles.assign(triangles.begin(), triangles.end());
  const uint32_t nh = static_cast<uint32_t>(triangles.size() * 3);
  for (uint32_t f = 0; f < triangles.size(); ++f) {
    const Tri& t = triangles[f];
    if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count)
      return make_error(ErrorCode::kInvalidMesh,
                        fmt::format("{}: face {} has a vertex index out of range", name, f));
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
      return make_error(ErrorCode::kInvalidMesh,
                        fmt::format("{}: face {} is degenerate (repeated vertex {})", name, f,
                                    t[0] == t[1] || t[0] == t[2] ? t[0] : t[1]));
  }
  if (triangles.size() >= (size_t{1} << 31) / 3)
    return make_error(ErrorCode::kLimit,
                      fmt::format("{}: {} faces exceed the limit", name, triangles.size()));
  EdgeMatching matching = match_edges(triangles, vertex_count);
  if (matching.problem == EdgeMatching::Problem::kNonManifold)
    return make_error(ErrorCode::kNonManifold,
                      fmt::format("{}: non-manifold edge ({}, {}): more than two faces", name,
                                  matching.problem_a, matching.problem_b));
  if (matching.problem == EdgeMatching::Problem::kMisoriented)
    return make_error(
        ErrorCode::kNonManifold,
        fmt::format("{}: edge ({}, {}) is used twice in the same direction (faces {} and {}): "
                    "non-manifold or inconsistently oriented",
                    name, matching.problem_a, matching.problem_b, matching.problem_h / 3,
                    matching.problem_g / 3));
  c.twin = std::move(matching.twin);
  // One outgoing halfedge per vertex; prefer a boundary one so rotation sweeps the whole fan.
  c.vertex_halfedge.assign(vertex_count, kNoIndex);
  std::vector<uint32_t> incident(vertex_count, 0);
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t v = src(triangles, h);
    ++incident[v];
    if (c.vertex_halfedge[v] == kNoIndex || c.twin[h] == kNoIndex) {
      if (c.vertex_halfedge[v] != kNoIndex && c.twin[c.vertex_halfedge[v]] == kNoIndex)
        return make_error(
            ErrorCode::kNonManifold,
            fmt::format("{}: non-manifold vertex {} (several boundary fans)", name, v));
      c.vertex_halfedge[v] = h;
    }
  }
  for (uint32_t v = 0; v < vertex_count; ++v) {
    if (c.vertex_halfedge[v] == kNoIndex) continue;
    uint32_t fan = 0;
    uint32_t h = c.vertex_halfedge[v];
    do {
      ++fan;
      h = c.rotate(h);
    } while (h != kNoIndex && h != c.vertex_halfedge[v] && fan <= incident[v]);
    if (fan != incident[v])
      return make_error(
          ErrorCode::kNonManifold,
          fmt::format("{}: non-manifold vertex {} (its faces form several fans)", name, v));
  }
  return c;
}

std::vector<uint32_t> face_regions(const Connectivity& c,
                                   std::span<const std::array<uint32_t, 2>> cuts, size_t* count) {
  std::unordered_set<uint64_t> cut;
  for (const auto& [a, b] : cuts) cut.insert(undirected_edge_key(a, b));
  const uint32_t faces = static_cast<uint32_t>(c.triangles.size());
  std::vector<uint32_t> region(faces, kNoIndex), stack;
  uint32_t regions = 0;
  for (uint32_t seed = 0; seed < faces; ++seed) {
    if (region[seed] != kNoIndex) continue;
    region[seed] = regions;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      for (uint32_t h = 3 * f; h < 3 * f + 3; ++h) {
        const uint32_t twin = c.twin[h];
        if (twin == kNoIndex || region[twin / 3] != kNoIndex ||
            cut.count(undirected_edge_key(c.source(h), c.target(h))))
          continue;
        region[twin / 3] = regions;
        stack.push_back(twin / 3);
      }
    }
    ++regions;
  }
  if (count) *count = regions;
  return region;
}

std::vector<uint32_t> face_components(std::span<const Tri> triangles, uint32_t vertex_count,
                                      size_t* component_count) {
  // Union-find over vertices, then label faces by their root in order of first appearance.
  std::vector<uint32_t> parent(vertex_count);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Tri& t : triangles)
    for (int k = 1; k < 3; ++k) {
      if (t[0] >= vertex_count || t[k] >= vertex_count) continue;
      const uint32_t a = find(t[0]), b = find(t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<uint32_t> label(vertex_count, kNoIndex), result(triangles.size(), kNoIndex);
  uint32_t next = 0;
  for (size_t f = 0; f < triangles.size(); ++f) {
    if (triangles[f][0] >= vertex_count) continue;
    const uint32_t root = find(triangles[f][0]);
    if (label[root] == kNoIndex) label[root] = next++;
    result[f] = label[root];
  }
  if (component_count) *component_count = next;
  return result;
}

TopologyReport analyze_topology(std::span<const Tri> all_triangles, uint32_t vertex_count) {
  TopologyReport r;
  // Faces with out-of-range or repeated indices take no part in the topology.
  std::vector<Tri> triangles;
  triangles.reserve(all_triangles.size());
  for (const Tri& t : all_triangles)
    if (t[0] < vertex_count && t[1] < vertex_count && t[2] < vertex_count && t[0] != t[1] &&
        t[1] != t[2] && t[2] != t[0])
      triangles.push_back(t);
  r.vertices = vertex_count;
  r.faces = all_triangles.size();
  std::vector<uint32_t> face_of_vertex_count(vertex_count, 0);
  for (const Tri& t : triangles)
    for (uint32_t v : t) ++face_of_vertex_count[v];
  for (uint32_t v = 0; v < vertex_count; ++v) r.isolated_vertices += face_of_vertex_count[v] == 0;

  const std::span<const Tri> tris(triangles);
  EdgeMatching matching = match_edges(tris, vertex_count);
  r.edges = matching.edges;
  r.boundary_edges = matching.boundary_halfedges.size();
  r.non_manifold_edges = matching.non_manifold_edges;
  r.misoriented_edges = matching.misoriented_edges;
  const std::vector<uint32_t>& twin = matching.twin;
  const std::vector<uint32_t>& boundary_halfedges = matching.boundary_halfedges;
  // Fans per vertex: walk the faces around v through manifold, consistently oriented edges.
  // A vertex is manifold when one walk visits all its faces.
  if (r.non_manifold_edges == 0 && r.misoriented_edges == 0) {
    std::vector<uint32_t> start(vertex_count, kNoIndex);
    for (uint32_t h = 0; h < tris.size() * 3; ++h) {
      const uint32_t v = src(tris, h);
      if (start[v] == kNoIndex || twin[h] == kNoIndex) start[v] = h;
    }
    for (uint32_t v = 0; v < vertex_count; ++v) {
      if (start[v] == kNoIndex) continue;
      uint32_t fan = 0, h = start[v];
      do {
        ++fan;
        h = twin[prev_halfedge(h)];
      } while (h != kNoIndex && h != start[v] && fan <= face_of_vertex_count[v]);
      if (fan != face_of_vertex_count[v]) ++r.non_manifold_vertices;
    }
  }
  r.manifold =
      r.non_manifold_edges == 0 && r.non_manifold_vertices == 0 && r.misoriented_edges == 0;
  r.oriented = r.misoriented_edges == 0 && r.non_manifold_edges == 0;

  // Boundary loops: follow boundary halfedges head to tail (on a manifold mesh each boundary
  // vertex starts exactly one). Otherwise count connected sets of boundary edges.
  {
    std::vector<uint32_t> out(vertex_count, kNoIndex);
    bool unique = r.manifold;
    for (uint32_t h : boundary_halfedges) {
      if (out[src(tris, h)] != kNoIndex) unique = false;
      out[src(tris, h)] = h;
    }
    std::vector<char> seen(tris.size() * 3, 0);
    if (unique) {
      for (uint32_t h : boundary_halfedges) {
        if (seen[h]) continue;
        ++r.boundary_loops;
        uint32_t g = h;
        while (g != kNoIndex && !seen[g]) {
          seen[g] = 1;
          g = out[dst(tris, g)];
        }
      }
    } else {
      std::vector<uint32_t> parent(vertex_count);
      std::iota(parent.begin(), parent.end(), 0u);
      auto find = [&](uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
      };
      for (uint32_t h : boundary_halfedges) parent[find(src(tris, h))] = find(dst(tris, h));
      std::vector<char> root_seen(vertex_count, 0);
      for (uint32_t h : boundary_halfedges) {
        const uint32_t root = find(src(tris, h));
        if (!root_seen[root]) root_seen[root] = 1, ++r.boundary_loops;
      }
    }
  }

  // Genus from the Euler characteristic: chi = V - E + F = sum over components of 2 - 2g - b.
  size_t components = 0;
  face_components(tris, vertex_count, &components);
  r.components = components;
  r.euler_characteristic = static_cast<long long>(r.vertices - r.isolated_vertices) -
                           static_cast<long long>(r.edges) + static_cast<long long>(tris.size());
  if (r.manifold && r.oriented) {
    // Per component loops: chi_c = 2 - 2 g_c - b_c summed gives sum g = (2C - chi - b) / 2.
    r.genus = (2 * static_cast<long long>(components) - r.euler_characteristic -
               static_cast<long long>(r.boundary_loops)) /
              2;
  }
  return r;
}

}  // namespace srwave
