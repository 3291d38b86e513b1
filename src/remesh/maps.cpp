// MAPS-like parameterisation maintained through half-edge collapses and edge flips (maps.h).
// Based on: Lee, Sweldens, Schroeder, Cowsar, Dobkin, "MAPS: Multiresolution Adaptive
// Parameterization of Surfaces", SIGGRAPH 1998 (conformal z^a flattening of the 1-ring, points
// carried to the retriangulated ring by their barycentric coordinates).
#include "maps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace srwave::remesh_detail {

CollapseMap::CollapseMap(const std::vector<Vec3d>& positions)
    : positions_(positions), param_(positions.size()) {}

CollapseMap::Key CollapseMap::key(uint32_t a, uint32_t b, uint32_t c) {
  // The rotation starting at the smallest id: one key per oriented triangle.
  if (b < a && b < c) return {{b, c, a}};
  if (c < a && c < b) return {{c, a, b}};
  return {{a, b, c}};
}

std::vector<uint32_t> CollapseMap::take(uint32_t a, uint32_t b, uint32_t c) {
  auto it = over_.find(key(a, b, c));
  if (it == over_.end()) return {};
  std::vector<uint32_t> out = std::move(it->second);
  over_.erase(it);
  return out;
}

void CollapseMap::points_over(uint32_t a, uint32_t b, uint32_t c,
                              std::vector<uint32_t>* out) const {
  auto it = over_.find(key(a, b, c));
  if (it != over_.end()) out->insert(out->end(), it->second.begin(), it->second.end());
}

namespace {

// Barycentric coordinates of (px, py) in the 2-D triangle (a, b, c); false when degenerate.
bool barycentric(const double a[2], const double b[2], const double c[2], double px, double py,
                 double out[3]) {
  const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  if (!(std::abs(area) > 0)) return false;
  out[1] = ((px - a[0]) * (c[1] - a[1]) - (py - a[1]) * (c[0] - a[0])) / area;
  out[2] = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) / area;
  out[0] = 1 - out[1] - out[2];
  return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

}  // namespace

void CollapseMap::relocate(const std::vector<uint32_t>& points, const std::vector<FlatVertex>& flat,
                           const std::vector<std::array<uint32_t, 3>>& new_triangles) {
  auto find = [&](uint32_t id) -> const FlatVertex* {
    for (const FlatVertex& f : flat)
      if (f.id == id) return &f;
    return nullptr;
  };
  for (uint32_t p : points) {
    Param& q = param_[p];
    double px = 0, py = 0;
    for (int k = 0; k < 3; ++k) {
      const FlatVertex* f = find(q.tri[k]);
      if (!f) continue;  // cannot happen: the old triangles' vertices are all flattened
      px += q.bary[k] * f->x;
      py += q.bary[k] * f->y;
    }
    // The triangle containing it, else the one it is least outside of (clamped to it): a fan
    // that is not star-shaped in the flattened ring leaves small gaps.
    int best = -1;
    double best_min = -std::numeric_limits<double>::infinity(), best_b[3] = {1, 0, 0};
    for (size_t t = 0; t < new_triangles.size(); ++t) {
      const FlatVertex *a = find(new_triangles[t][0]), *b = find(new_triangles[t][1]),
                       *c = find(new_triangles[t][2]);
      if (!a || !b || !c) continue;
      const double pa[2] = {a->x, a->y}, pb[2] = {b->x, b->y}, pc[2] = {c->x, c->y};
      double bc[3];
      if (!barycentric(pa, pb, pc, px, py, bc)) continue;
      const double m = std::min({bc[0], bc[1], bc[2]});
      if (m > best_min) {
        best_min = m, best = static_cast<int>(t);
        std::copy(bc, bc + 3, best_b);
      }
      if (m >= 0) break;
    }
    if (best < 0) best = 0;  // all degenerate: its first corner
    double sum = 0;
    for (double& b : best_b) sum += (b = std::max(b, 0.0));
    if (!(sum > 0)) best_b[0] = 1, best_b[1] = best_b[2] = 0, sum = 1;
    const auto& t = new_triangles[static_cast<size_t>(best)];
    q.tri = t;
    for (int k = 0; k < 3; ++k) q.bary[k] = best_b[k] / sum;
    q.tracked = true;
    over_[key(t[0], t[1], t[2])].push_back(p);
  }
}

bool flatten_ring(uint32_t removed, const std::vector<std::array<uint32_t, 2>>& link,
                  const std::function<Vec3d(uint32_t)>& position, std::vector<FlatVertex>* flat,
                  uint32_t crease_a, uint32_t crease_b) {
  if (link.empty()) return false;
  // The ring in order; on the boundary it starts at the u that is no triangle's w, across a
  // crease at crease_a.
  size_t start = 0;
  for (size_t i = 0; i < link.size(); ++i)
    if (std::none_of(link.begin(), link.end(), [&](const auto& l) { return l[1] == link[i][0]; }))
      start = i;
  const bool boundary =
      std::none_of(link.begin(), link.end(), [&](const auto& l) { return l[1] == link[start][0]; });
  const bool crease = !boundary && crease_a != kNoIndex && crease_b != kNoIndex;
  if (crease)
    for (size_t i = 0; i < link.size(); ++i)
      if (link[i][0] == crease_a) start = i;
  std::vector<uint32_t> ring{link[start][0]};
  for (size_t n = 0; n < link.size(); ++n) {
    auto it =
        std::find_if(link.begin(), link.end(), [&](const auto& l) { return l[0] == ring.back(); });
    if (it == link.end()) return false;
    if (n + 1 == link.size() && !boundary) break;  // closed: back at the start
    ring.push_back((*it)[1]);
  }
  // Conformal flattening: angles at the removed vertex scaled to 2 pi (pi on the boundary, pi on
  // each side of a crease), distances raised to the same power a (MAPS, section 3.2), relative
  // to their mean.
  const Vec3d o = position(removed);
  const size_t n = ring.size(), sectors = boundary ? n - 1 : n;
  size_t split = n;  // ring index of crease_b
  if (crease) {
    split = static_cast<size_t>(std::find(ring.begin(), ring.end(), crease_b) - ring.begin());
    if (split == 0 || split >= n) return false;
  }
  double total[2] = {0, 0}, mean = 0;
  std::vector<double> angle(sectors);
  for (size_t i = 0; i < sectors; ++i) {
    const Vec3d a = position(ring[i]) - o, b = position(ring[(i + 1) % n]) - o;
    angle[i] = std::atan2(norm(cross(a, b)), dot(a, b));
    total[i >= split] += angle[i];
  }
  for (uint32_t v : ring) mean += norm(position(v) - o) / static_cast<double>(n);
  if (!(mean > 0)) return false;
  double a[2];
  if (crease) {
    if (!(total[0] > 0) || !(total[1] > 0)) return false;
    a[0] = std::numbers::pi / total[0], a[1] = std::numbers::pi / total[1];
  } else {
    if (!(total[0] > 0)) return false;
    a[0] = a[1] = (boundary ? std::numbers::pi : 2 * std::numbers::pi) / total[0];
  }
  flat->assign(1, {removed, 0, 0});
  double phi = 0;
  for (size_t i = 0; i < n; ++i) {
    // The two crease vertices border both sectors: the mean power.
    const double power = crease && (i == 0 || i == split) ? 0.5 * (a[0] + a[1]) : a[i >= split];
    const double r = std::pow(norm(position(ring[i]) - o) / mean, power);
    if (crease && i == split)
      flat->push_back({ring[i], -r, 0});  // exactly on the axis
    else
      flat->push_back({ring[i], r * std::cos(phi), r * std::sin(phi)});
    if (i < sectors) phi += a[i >= split] * angle[i];
  }
  return true;
}

void CollapseMap::collapse(uint32_t removed, uint32_t kept,
                           const std::vector<std::array<uint32_t, 3>>& star, uint32_t crease_end) {
  // Each star triangle as (removed, u, w), counter-clockwise: the ring is the chain u -> w.
  std::vector<std::array<uint32_t, 2>> link;
  for (const auto& t : star) {
    const int k = t[0] == removed ? 0 : (t[1] == removed ? 1 : 2);
    link.push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
  }
  std::vector<FlatVertex> flat;
  if (!flatten_ring(
          removed, link, [&](uint32_t v) { return positions_[v]; }, &flat,
          crease_end == kNoIndex ? kNoIndex : kept, crease_end))
    return;
  // The points over the star, and the removed vertex itself (at the origin).
  std::vector<uint32_t> points;
  for (const auto& t : star) {
    std::vector<uint32_t> over = take(t[0], t[1], t[2]);
    points.insert(points.end(), over.begin(), over.end());
  }
  param_[removed].tri = {removed, link[0][0], link[0][1]};
  param_[removed].bary = {1, 0, 0};
  points.push_back(removed);
  std::vector<std::array<uint32_t, 3>> fan;
  for (const auto& l : link)
    if (l[0] != kept && l[1] != kept) fan.push_back({kept, l[0], l[1]});
  if (fan.empty()) return;
  relocate(points, flat, fan);
}

void CollapseMap::flip(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  std::vector<uint32_t> points = take(a, b, c);
  std::vector<uint32_t> more = take(b, a, d);
  points.insert(points.end(), more.begin(), more.end());
  if (points.empty()) return;
  // The quad unfolded about the edge a b: c above, d below.
  const Vec3d& pa = positions_[a];
  const Vec3d e = positions_[b] - pa;
  const double len = norm(e);
  if (!(len > 0)) return;
  const Vec3d u = (1.0 / len) * e;
  auto unfold = [&](uint32_t v, double side) -> FlatVertex {
    const Vec3d q = positions_[v] - pa;
    const double x = dot(q, u);
    return {v, x, side * norm(q - x * u)};
  };
  const std::vector<FlatVertex> flat{{a, 0, 0}, {b, len, 0}, unfold(c, 1), unfold(d, -1)};
  relocate(points, flat, {{{a, d, c}}, {{d, b, c}}});
}

void CollapseMap::extract(const std::vector<uint32_t>& base_input_vertex,
                          const std::vector<Tri>& base_faces, std::vector<uint32_t>* face,
                          std::vector<Vec3d>* bary) const {
  std::unordered_map<Key, uint32_t, KeyHash> face_of;
  std::vector<uint32_t> vertex_face(param_.size(), kNoIndex);
  std::vector<int> vertex_corner(param_.size(), 0);
  for (uint32_t f = 0; f < base_faces.size(); ++f) {
    const Tri& t = base_faces[f];
    const uint32_t a = base_input_vertex[t[0]], b = base_input_vertex[t[1]],
                   c = base_input_vertex[t[2]];
    face_of.emplace(key(a, b, c), f);
    for (int k = 0; k < 3; ++k)
      if (vertex_face[base_input_vertex[t[k]]] == kNoIndex)
        vertex_face[base_input_vertex[t[k]]] = f, vertex_corner[base_input_vertex[t[k]]] = k;
  }
  face->assign(param_.size(), kNoIndex);
  bary->assign(param_.size(), Vec3d{});
  for (size_t v = 0; v < param_.size(); ++v) {
    if (vertex_face[v] != kNoIndex) {  // a base vertex
      (*face)[v] = vertex_face[v];
      double w[3] = {0, 0, 0};
      w[vertex_corner[v]] = 1;
      (*bary)[v] = {w[0], w[1], w[2]};
      continue;
    }
    const Param& p = param_[v];
    if (!p.tracked) continue;
    auto it = face_of.find(key(p.tri[0], p.tri[1], p.tri[2]));
    if (it == face_of.end()) continue;
    const Tri& t = base_faces[it->second];
    double w[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int m = 0; m < 3; ++m)
        if (base_input_vertex[t[m]] == p.tri[k]) w[m] = p.bary[k];
    (*face)[v] = it->second;
    (*bary)[v] = {w[0], w[1], w[2]};
  }
}

}  // namespace srwave::remesh_detail
