// Inverse 1:4 subdivision: recovers the base mesh and levels of a flat mesh with subdivision
// connectivity, whatever the order of its vertices and faces.
//
// Based on: G. Taubin, "Detecting and reconstructing subdivision connectivity", The Visual
// Computer 18, 2002. In a 1:4 refinement every fine face is either a centre face (three odd
// vertices) or a corner face (one even vertex). Fixing the role of one face fixes the roles of
// all faces of its component: across a centre's edges lie corners whose even vertex faces the
// edge; across a corner's odd-odd edge lies the centre; across its two even-odd edges lie corners
// sharing its even vertex. We try the possible roles of a seed face (one when the component has a
// vertex of irregular valence, which must be even), check the labels for consistency, group each
// centre with its three corners into a coarse face, and recurse on the coarse mesh.
#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <optional>

#include "srwave/hierarchy.h"

namespace srwave {
namespace {

constexpr uint8_t kUnknown = 255;
constexpr uint8_t kCentre = 3;
constexpr uint8_t kEven = 1, kOdd = 2;

struct Coarsening {
  std::vector<Tri> triangles;            // coarse-local vertex ids
  std::vector<uint32_t> coarse_to_fine;  // fine-local id of each coarse vertex
  std::vector<uint32_t> odd;             // per coarse halfedge 3 f + k: the fine-local odd vertex
};

bool is_regular(const Connectivity& c, uint32_t v) {
  return c.valence(v) == (c.is_boundary_vertex(v) ? 4u : 6u);
}

// Assigns roles to the component containing `seed`, starting from `seed_role`. Returns false on
// the first inconsistency; `visited` lists the faces touched so the caller can roll back.
bool propagate(const Connectivity& c, uint32_t seed, uint8_t seed_role, std::vector<uint8_t>& role,
               std::vector<uint8_t>& label, std::vector<uint32_t>& visited) {
  std::vector<uint32_t>& queue = visited;
  const size_t queue_start = queue.size();
  role[seed] = seed_role;
  queue.push_back(seed);
  auto set_label = [&](uint32_t v, uint8_t l) {
    if (label[v] == kUnknown) label[v] = l;
    return label[v] == l;
  };
  auto assign = [&](uint32_t face, uint8_t r) {
    if (role[face] == kUnknown) {
      role[face] = r;
      queue.push_back(face);
      return true;
    }
    return role[face] == r;
  };
  for (size_t qi = queue_start; qi < queue.size(); ++qi) {
    const uint32_t f = queue[qi];
    const uint8_t r = role[f];
    const Tri& t = c.triangles[f];
    if (r == kCentre) {
      for (uint32_t k = 0; k < 3; ++k) {
        if (!set_label(t[k], kOdd)) return false;
        const uint32_t g = c.twin[3 * f + k];
        if (g == kNoIndex) return false;  // a centre face never touches the boundary
        if (!assign(g / 3, static_cast<uint8_t>((g % 3 + 2) % 3))) return false;
      }
    } else {
      const uint32_t k = r;
      if (!set_label(t[k], kEven) || !set_label(t[(k + 1) % 3], kOdd) ||
          !set_label(t[(k + 2) % 3], kOdd))
        return false;
      const uint32_t g0 = c.twin[3 * f + k], g1 = c.twin[3 * f + (k + 1) % 3],
                     g2 = c.twin[3 * f + (k + 2) % 3];
      if (g1 == kNoIndex || !assign(g1 / 3, kCentre)) return false;
      if (g0 != kNoIndex && !assign(g0 / 3, static_cast<uint8_t>((g0 % 3 + 1) % 3))) return false;
      if (g2 != kNoIndex && !assign(g2 / 3, static_cast<uint8_t>(g2 % 3))) return false;
    }
  }
  return true;
}

// One inverse refinement step. Returns false when `c` is not a 1:4 refinement.
bool coarsen_once(const Connectivity& c, Coarsening& out) {
  const uint32_t nf = static_cast<uint32_t>(c.triangles.size());
  if (nf == 0 || nf % 4 != 0) return false;
  std::vector<uint8_t> role(nf, kUnknown), label(c.vertex_count, kUnknown);
  // A vertex of irregular valence must be even: a face around it has a known role, so its
  // component is labelled in one pass. Only components without any (all valence 6, such as a
  // regular torus) need to try the four roles of a seed face.
  std::vector<uint32_t> visited;
  for (uint32_t v = 0; v < c.vertex_count; ++v) {
    if (label[v] != kUnknown || is_regular(c, v)) continue;
    const uint32_t h = c.vertex_halfedge[v];
    visited.clear();
    if (!propagate(c, h / 3, static_cast<uint8_t>(h % 3), role, label, visited)) return false;
  }
  for (uint32_t seed = 0; seed < nf; ++seed) {
    if (role[seed] != kUnknown) continue;
    bool found = false;
    for (uint8_t hypothesis : {kCentre, uint8_t{0}, uint8_t{1}, uint8_t{2}}) {
      visited.clear();
      if (propagate(c, seed, hypothesis, role, label, visited)) {
        found = true;
        break;
      }
      for (uint32_t f : visited) {
        role[f] = kUnknown;
        for (uint32_t x : c.triangles[f]) label[x] = kUnknown;
      }
    }
    if (!found) return false;
  }
  // Group: each centre with the corners across its edges; coarse face (E2, E0, E1).
  std::vector<uint32_t> fine_to_coarse(c.vertex_count, kNoIndex);
  out.coarse_to_fine.clear();
  for (uint32_t v = 0; v < c.vertex_count; ++v) {
    if (label[v] == kUnknown) return false;  // isolated vertex
    if (label[v] == kEven) {
      fine_to_coarse[v] = static_cast<uint32_t>(out.coarse_to_fine.size());
      out.coarse_to_fine.push_back(v);
    }
  }
  std::vector<uint8_t> claimed(nf, 0);
  out.triangles.clear();
  out.triangles.reserve(nf / 4);
  out.odd.clear();
  out.odd.reserve(3 * size_t{nf / 4});
  // Each odd vertex must lie on one coarse edge only; the caller checks that both halfedges of a
  // coarse edge name the same odd vertex, which makes edges and odd vertices correspond one to one.
  std::vector<uint64_t> odd_edge(c.vertex_count, UINT64_MAX);
  for (uint32_t f = 0; f < nf; ++f) {
    if (role[f] != kCentre) continue;
    uint32_t even[3];
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t corner = c.twin[3 * f + k] / 3;
      if (claimed[corner]++) return false;
      even[k] = fine_to_coarse[c.triangles[corner][role[corner]]];
    }
    const Tri coarse = {even[2], even[0], even[1]};
    if (coarse[0] == coarse[1] || coarse[1] == coarse[2] || coarse[2] == coarse[0]) return false;
    out.triangles.push_back(coarse);
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t a = coarse[k], b = coarse[(k + 1) % 3], x = c.triangles[f][k];
      const uint64_t key = (uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      if (odd_edge[x] != UINT64_MAX && odd_edge[x] != key) return false;
      odd_edge[x] = key;
      out.odd.push_back(x);
    }
  }
  return out.triangles.size() * 4 == nf;
}

// One level of the detection: the coarser mesh's connectivity, and per coarse vertex and coarse
// halfedge the fine vertex. Nullopt when `c` is no 1:4 refinement or the grouping is not a
// manifold coarse mesh whose two halfedges of an edge name the same odd vertex.
struct Step {
  Connectivity coarse;
  std::vector<uint32_t> coarse_to_fine, odd;
};
std::optional<Step> coarsen_step(const Connectivity& c, Coarsening& scratch,
                                 const std::string& name) {
  if (!coarsen_once(c, scratch)) return std::nullopt;
  auto coarse = build_connectivity(scratch.triangles,
                                   static_cast<uint32_t>(scratch.coarse_to_fine.size()), name);
  if (!coarse) return std::nullopt;
  for (uint32_t h = 0; h < coarse->halfedge_count(); ++h)
    if (coarse->twin[h] != kNoIndex && scratch.odd[h] != scratch.odd[coarse->twin[h]])
      return std::nullopt;
  return Step{std::move(coarse.value()), std::move(scratch.coarse_to_fine), std::move(scratch.odd)};
}

// The meshes srwave writes (finest_mesh) list their vertices in hierarchy order and the finest
// faces in canonical order, face 4 f + i being child i of face f (hierarchy.h). Such a mesh
// coarsens by reading its faces four by four and is confirmed by rebuilding it from the base
// found: no halfedge matching, no role search, the identity map. Nullopt (the general search
// decides) when the mesh is not in that order, or when the general search would go on below the
// base found (the base is a 1:4 refinement itself).
std::optional<DetectedHierarchy> detect_in_hierarchy_order(const TriMesh& mesh,
                                                           const DetectOptions& options,
                                                           const std::string& name) {
  std::vector<Tri> faces;
  std::span<const Tri> current = mesh.triangles;
  int levels = 0;
  // Each group of four read as children: the parents, or empty at the first group that is not.
  auto parents = [](std::span<const Tri> fine) {
    std::vector<Tri> coarse(fine.size() / 4);
    for (size_t f = 0; f < coarse.size(); ++f) {
      const Tri* c = fine.data() + 4 * f;  // {t0 m0 m2} {m0 t1 m1} {m2 m1 t2} {m0 m1 m2}
      const uint32_t m0 = c[3][0], m1 = c[3][1], m2 = c[3][2];
      if (c[0][1] != m0 || c[0][2] != m2 || c[1][0] != m0 || c[1][2] != m1 || c[2][0] != m2 ||
          c[2][1] != m1)
        return std::vector<Tri>{};
      coarse[f] = {c[0][0], c[1][1], c[2][2]};
    }
    return coarse;
  };
  while (levels < options.max_levels && !current.empty() && current.size() % 4 == 0) {
    std::vector<Tri> coarse = parents(current);
    if (coarse.empty()) break;
    faces = std::move(coarse);
    current = faces;
    ++levels;
  }
  if (levels < std::max(1, options.min_levels)) return std::nullopt;
  // Ids past the input's vertices (untrusted input): the general search reports them.
  uint64_t base_vertices = 0;
  for (const Tri& t : faces)
    for (uint32_t v : t) base_vertices = std::max(base_vertices, uint64_t{v} + 1);
  if (base_vertices > mesh.positions.size()) return std::nullopt;
  // A base id no face uses (the rebuild would keep it as an isolated vertex): the general search
  // rejects the mesh, and so must this.
  std::vector<bool> used(base_vertices, false);
  for (const Tri& t : faces)
    for (uint32_t v : t) used[v] = true;
  if (std::find(used.begin(), used.end(), false) != used.end()) return std::nullopt;
  // The base first (a quarter of the faces or fewer): when it is a refinement, the general search
  // runs without the rebuild below.
  if (levels < options.max_levels) {
    auto base = build_connectivity(faces, static_cast<uint32_t>(base_vertices), name);
    Coarsening scratch;
    if (!base || coarsen_step(*base, scratch, name)) return std::nullopt;
  }
  auto h = build_hierarchy(faces, static_cast<uint32_t>(base_vertices), levels, name);
  if (!h || h->total_vertex_count() != mesh.positions.size() ||
      level_triangles(*h, levels) != mesh.triangles)
    return std::nullopt;
  DetectedHierarchy out;
  out.hierarchy = std::move(h.value());
  out.input_vertex.resize(mesh.positions.size());
  std::iota(out.input_vertex.begin(), out.input_vertex.end(), 0u);
  return out;
}

// The halfedge of `c` from a to b, or kNoIndex.
uint32_t find_halfedge(const Connectivity& c, uint32_t a, uint32_t b) {
  const uint32_t start = c.vertex_halfedge[a];
  uint32_t h = start;
  do {
    if (c.target(h) == b) return h;
    h = c.rotate(h);
  } while (h != kNoIndex && h != start);
  return kNoIndex;
}

}  // namespace

Result<DetectedHierarchy> detect_hierarchy(const TriMesh& mesh, const DetectOptions& options,
                                           const std::string& name) {
  if (options.try_hierarchy_order)
    if (auto ordered = detect_in_hierarchy_order(mesh, options, name)) return std::move(*ordered);
  const uint32_t n = static_cast<uint32_t>(mesh.positions.size());
  auto fine = build_connectivity(mesh.triangles, n, name);
  if (!fine) return fine.error();
  for (uint32_t v = 0; v < n; ++v)
    if (fine->vertex_halfedge[v] == kNoIndex)
      return make_error(ErrorCode::kNotSemiRegular,
                        fmt::format("{}: vertex {} belongs to no face, so the mesh has no "
                                    "subdivision connectivity",
                                    name, v));
  // Coarsen while possible, keeping every coarse level's connectivity and odd vertices.
  std::vector<Step> steps;  // finest step first
  const Connectivity* current = &fine.value();
  Coarsening scratch;
  while (static_cast<int>(steps.size()) < options.max_levels) {
    auto step = coarsen_step(*current, scratch, name);
    if (!step) break;
    steps.push_back(std::move(*step));
    current = &steps.back().coarse;
  }
  const int levels = static_cast<int>(steps.size());
  if (levels < std::max(1, options.min_levels)) {
    if (levels == 0)
      return make_error(ErrorCode::kNotSemiRegular,
                        fmt::format("{}: no subdivision connectivity (not a 1:4 refinement of a "
                                    "coarser mesh)",
                                    name));
    return make_error(
        ErrorCode::kNotSemiRegular,
        fmt::format("{}: only {} subdivision levels, {} needed", name, levels, options.min_levels));
  }
  // Rebuild canonically from the base, then follow each canonical vertex down the detected
  // levels: an even vertex keeps its id mapping, an odd one is the odd vertex of its parent edge.
  const Connectivity& base = steps.back().coarse;
  auto hierarchy = build_hierarchy(base.triangles, base.vertex_count, levels, name);
  if (!hierarchy) return hierarchy.error();
  DetectedHierarchy result;
  result.hierarchy = std::move(hierarchy.value());
  const SrHierarchy& h = result.hierarchy;
  std::vector<uint32_t>& local = result.input_vertex;  // ids in the detected level j
  local.resize(h.total_vertex_count());
  for (uint32_t v = 0; v < h.base_vertex_count(); ++v) local[v] = v;
  for (int j = 0; j < levels; ++j) {
    const Step& s = steps[levels - 1 - j];  // detected level j (s.coarse) -> level j + 1
    for (uint32_t v = h.first_odd(j + 1); v < h.vertex_count[j + 1]; ++v) {
      const auto [a, b] = h.parent(v);
      uint32_t he = find_halfedge(s.coarse, local[a], local[b]);
      if (he == kNoIndex) he = find_halfedge(s.coarse, local[b], local[a]);
      if (he == kNoIndex)
        return make_error(
            ErrorCode::kNotSemiRegular,
            fmt::format("{}: inconsistent subdivision structure at level {}", name, j + 1));
      local[v] = s.odd[he];
    }
    for (uint32_t v = 0; v < h.vertex_count[j]; ++v) local[v] = s.coarse_to_fine[local[v]];
  }
  return result;
}

}  // namespace srwave
