// Untangling of faces pointing against the input (untangle.h).
#include "untangle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace srwave::remesh_detail {

namespace {

// Chebyshev centre of the kernel of a vertex's star in its tangent plane: the point p maximising
// t = min over the incident triangles (p, a, b) of the signed distance from p to the line a -> b
// (positive on the left, so every triangle is counter-clockwise when t > 0), within the box
// |p|_inf <= box. A 2-D linear programme in (p, t); its optimum is a vertex where three
// constraints are active, found by enumerating the triples (stars have ~6 triangles).
// Based on: L. Freitag, P. Plassmann, "Local optimization-based simplicial mesh untangling and
// improvement", Int. J. Numer. Meth. Eng. 49, 2000 (maximise the smallest signed measure of the
// incident triangles; here areas divided by the opposite edge's length, which keeps the vertex away
// from every edge and so also avoids slivers).
struct Line2 {
  double nx, ny, c;  // signed distance n . p + c, |n| = 1
};

double det3(double a, double b, double c, double d, double e, double f, double g, double h,
            double i) {
  return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
}

bool kernel_centre(const std::vector<Line2>& lines, double* px, double* py, double* t_out) {
  const size_t k = lines.size();
  bool found = false;
  double best = 0, bx = 0, by = 0;
  for (size_t i = 0; i < k; ++i)
    for (size_t j = i + 1; j < k; ++j)
      for (size_t l = j + 1; l < k; ++l) {
        // n_m . p - t = -c_m for m in {i, j, l}, by Cramer's rule.
        const Line2 &a = lines[i], &b = lines[j], &c = lines[l];
        const double det = det3(a.nx, a.ny, -1, b.nx, b.ny, -1, c.nx, c.ny, -1);
        if (std::abs(det) < 1e-12) continue;
        const double x = det3(-a.c, a.ny, -1, -b.c, b.ny, -1, -c.c, c.ny, -1) / det;
        const double y = det3(a.nx, -a.c, -1, b.nx, -b.c, -1, c.nx, -c.c, -1) / det;
        const double t = det3(a.nx, a.ny, -a.c, b.nx, b.ny, -b.c, c.nx, c.ny, -c.c) / det;
        if (found && t <= best) continue;
        bool feasible = true;
        for (const Line2& m : lines)
          if (m.nx * x + m.ny * y + m.c < t - 1e-9 * (1 + std::abs(t))) {
            feasible = false;
            break;
          }
        if (feasible) best = t, bx = x, by = y, found = true;
      }
  *px = bx, *py = by, *t_out = best;
  return found;
}

}  // namespace

Untangler::Untangler(const TriMesh& input, const SurfaceIndex& index)
    : input_(input), index_(index) {
  normal_.resize(input.triangles.size());
  for (size_t f = 0; f < input.triangles.size(); ++f) {
    const Tri& t = input.triangles[f];
    const Vec3d& a = input.positions[t[0]];
    normal_[f] = normalized(cross(input.positions[t[1]] - a, input.positions[t[2]] - a));
  }
}

std::vector<uint32_t> Untangler::run(const std::vector<Tri>& faces, const VertexFaces& around,
                                     std::vector<Vec3d>& x, std::vector<uint8_t>& flip,
                                     uint32_t first_movable, int rounds, double min_angle_rad,
                                     bool own_normal) const {
  std::vector<uint32_t> moved;
  for (int round = 0; round < rounds; ++round) {
    std::vector<uint32_t> vs;
    for (uint32_t f = 0; f < faces.size(); ++f)
      if (flip[f])
        for (uint32_t v : faces[f])
          if ((v >= first_movable || round >= rounds / 2) && !pinned(v)) vs.push_back(v);
    if (vs.empty()) break;
    std::sort(vs.begin(), vs.end());
    vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    bool any = false;
    for (uint32_t v : vs)
      if (try_move(v, faces, around, x, flip, min_angle_rad, own_normal)) {
        moved.push_back(v);
        any = true;
      }
    if (!any && round >= rounds / 2) break;
  }
  std::sort(moved.begin(), moved.end());
  moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
  return moved;
}

std::vector<uint32_t> Untangler::relax_clusters(const std::vector<Tri>& faces,
                                                const VertexFaces& around, std::vector<Vec3d>& x,
                                                std::vector<uint8_t>& flip, int rings,
                                                int iterations, double min_angle_rad,
                                                bool own_normal) const {
  const size_t nv = around.offset.size() - 1;
  std::vector<uint8_t> in(nv, 0);
  for (uint32_t f = 0; f < faces.size(); ++f)
    if (flip[f])
      for (uint32_t v : faces[f]) in[v] = 1;
  for (int r = 0; r < rings; ++r) {
    std::vector<uint8_t> grown = in;
    for (uint32_t v = 0; v < nv; ++v)
      if (in[v])
        for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
          for (uint32_t u : faces[around.face[o]]) grown[u] = 1;
    in.swap(grown);
  }
  std::vector<uint32_t> vs;
  for (uint32_t v = 0; v < nv; ++v)
    if (in[v] && interior(v, faces, around) && !pinned(v)) vs.push_back(v);
  if (vs.empty()) return {};
  // Clusters: connected components of the relaxed vertices (union-find over their edges).
  std::vector<uint32_t> parent(nv);
  for (uint32_t v : vs) parent[v] = v;
  auto find = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<uint8_t> movable(nv, 0);
  for (uint32_t v : vs) movable[v] = 1;
  for (uint32_t v : vs)
    for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
      for (uint32_t u : faces[around.face[o]])
        if (movable[u]) {
          const uint32_t a = find(u), b = find(v);
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
  const std::vector<Vec3d> start = x;  // only the relaxed entries are read back
  std::vector<Vec3d> next(vs.size());
  for (int it = 0; it < iterations; ++it) {
    for (size_t k = 0; k < vs.size(); ++k) {
      const uint32_t v = vs[k];
      Vec3d sum{};
      double weight = 0;
      for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
        const Tri& t = faces[around.face[o]];
        const int i = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
        sum += x[t[(i + 1) % 3]];  // each neighbour once: the link's start points
        weight += 1;
      }
      const Vec3d mean = (1.0 / weight) * sum;
      Vec3d p;
      if (own_normal) {
        // A cluster lying reversed on one sheet of a thin part belongs on the other one: pierce
        // along the star's own normal onto a sheet facing that way, within the star's size.
        Vec3d n{};
        double reach = 0;
        for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
          const Tri& t = faces[around.face[o]];
          n += cross(x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
          for (uint32_t u : t) reach = std::max(reach, norm(x[u] - mean));
        }
        n = normalized(n);
        next[k] = squared_norm(n) > 0 && pierce(mean, n, 2 * reach, &p) ? p : x[v];
      } else {
        const Vec3d n = normal_[index_.closest(x[v]).face];
        next[k] = pierce(mean, n, 2 * norm(mean - x[v]) + 1e-3 * norm(mean), &p) ? p : mean;
      }
    }
    for (size_t k = 0; k < vs.size(); ++k) x[vs[k]] = next[k];
  }
  // Per cluster: faces touching it, before (from `start`) and after.
  std::vector<int> flipped_before(nv, 0), flipped_after(nv, 0);
  std::vector<double> worst_before(nv, std::numbers::pi), worst_after(nv, std::numbers::pi);
  std::vector<uint8_t> after(faces.size(), 0);
  std::vector<uint32_t> touched;
  for (uint32_t v : vs)
    for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
      touched.push_back(around.face[o]);
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  for (uint32_t f : touched) {
    const Tri& t = faces[f];
    uint32_t c = kNoIndex;
    for (uint32_t v : t)
      if (movable[v]) c = find(v);
    after[f] = classify(x[t[0]], x[t[1]], x[t[2]]);
    flipped_before[c] += score(flip[f]);
    flipped_after[c] += score(after[f]);
    const Vec3d &a = start[t[0]], &b = start[t[1]], &cc = start[t[2]];
    worst_before[c] = std::min(worst_before[c], min_angle(a, b, cc));
    worst_after[c] = std::min(worst_after[c], min_angle(x[t[0]], x[t[1]], x[t[2]]));
  }
  std::vector<uint8_t> keep(nv, 0);
  for (uint32_t v : vs)
    if (find(v) == v)
      keep[v] = flipped_after[v] < flipped_before[v] &&
                worst_after[v] >= std::min(worst_before[v], min_angle_rad);
  std::vector<uint32_t> moved;
  for (uint32_t v : vs) {
    if (keep[find(v)])
      moved.push_back(v);
    else
      x[v] = start[v];
  }
  for (uint32_t f : touched) {
    uint32_t c = kNoIndex;
    for (uint32_t v : faces[f])
      if (movable[v]) c = find(v);
    if (keep[c]) flip[f] = after[f];
  }
  return moved;
}

bool Untangler::interior(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around) {
  std::vector<uint32_t> as, bs;
  for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
    const Tri& t = faces[around.face[o]];
    const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
    as.push_back(t[(k + 1) % 3]);
    bs.push_back(t[(k + 2) % 3]);
  }
  std::sort(as.begin(), as.end());
  std::sort(bs.begin(), bs.end());
  return !as.empty() && as == bs;
}

bool Untangler::try_move(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around,
                         std::vector<Vec3d>& x, std::vector<uint8_t>& flip, double min_angle_rad,
                         bool own_normal) const {
  const uint32_t begin = around.offset[v], end = around.offset[v + 1];
  if (end - begin < 3 || end - begin > 24) return false;
  // The star's links a -> b (v, a, b counter-clockwise); interior iff every neighbour is once
  // an a and once a b. Boundary vertices stay (they keep the boundary).
  std::vector<uint32_t> as, bs;
  for (uint32_t o = begin; o < end; ++o) {
    const Tri& t = faces[around.face[o]];
    const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
    as.push_back(t[(k + 1) % 3]);
    bs.push_back(t[(k + 2) % 3]);
  }
  std::vector<uint32_t> sa = as, sb = bs;
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  if (sa != sb) return false;

  const Vec3d o3 = x[v];
  // The plane: the input's at the closest point, or (own_normal, for a star lying reversed on
  // one sheet of a thin part) the star's own, whose piercing finds the sheet facing its way.
  Vec3d n = normal_[index_.closest(o3).face];
  if (own_normal) {
    n = Vec3d{};
    for (uint32_t o = begin; o < end; ++o) {
      const Tri& t = faces[around.face[o]];
      n += cross(x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
    }
    n = normalized(n);
  }
  if (!(squared_norm(n) > 0)) return false;
  const Vec3d e1 =
      normalized(std::abs(n.x) < 0.6 ? cross(n, Vec3d{1, 0, 0}) : cross(n, Vec3d{0, 1, 0}));
  const Vec3d e2 = cross(n, e1);
  double radius = 0;
  std::vector<Line2> lines;
  for (size_t k = 0; k < as.size(); ++k) {
    const Vec3d a3 = x[as[k]] - o3, b3 = x[bs[k]] - o3;
    const double ax = dot(a3, e1), ay = dot(a3, e2), bx = dot(b3, e1), by = dot(b3, e2);
    radius = std::max({radius, norm(a3), norm(b3)});
    // Left of a -> b: cross(b - a, p - a) > 0.
    const double ux = bx - ax, uy = by - ay, len = std::hypot(ux, uy);
    if (!(len > 0)) continue;
    lines.push_back({-uy / len, ux / len, (uy * ax - ux * ay) / len});
  }
  if (!(radius > 0)) return false;
  double t_now = std::numeric_limits<double>::infinity();
  for (const Line2& l : lines) t_now = std::min(t_now, l.c);
  for (double sx : {-1.0, 1.0}) {
    lines.push_back({sx, 0, radius});
    lines.push_back({0, sx, radius});
  }
  // Candidates: the kernel centre pierced back onto the input, else itself (off the surface,
  // where the base misses a feature the piercing cannot reach), else its closest input point.
  // Then the vertex itself pierced onto the input and its closest input point: a parent-edge
  // midpoint off a sharp bend (armadillo's claws at level 5) has children tilted against the
  // input that the kernel centre, in a plane across the bend, does not untilt.
  Vec3d candidates[5];
  int count = 0;
  if (double px, py, t; kernel_centre(lines, &px, &py, &t) && t > t_now) {
    const Vec3d centre = o3 + px * e1 + py * e2;
    if (Vec3d on_surface; pierce(centre, n, radius, &on_surface)) candidates[count++] = on_surface;
    candidates[count++] = centre;
    candidates[count++] = index_.closest(centre).point;
  }
  if (Vec3d on_surface; pierce(o3, n, radius, &on_surface) && !(on_surface == o3))
    candidates[count++] = on_surface;
  if (const Vec3d q = index_.closest(o3).point; !(q == o3)) candidates[count++] = q;

  // Keep the best candidate only if the star does not get worse.
  auto star = [&](int* flipped, double* worst) {
    *flipped = 0;
    *worst = std::numbers::pi;
    for (uint32_t o = begin; o < end; ++o) {
      const Tri& f = faces[around.face[o]];
      *flipped += score(classify(x[f[0]], x[f[1]], x[f[2]]));
      *worst = std::min(*worst, min_angle(x[f[0]], x[f[1]], x[f[2]]));
    }
  };
  int flipped_before = 0;
  for (uint32_t o = begin; o < end; ++o) flipped_before += score(flip[around.face[o]]);
  double worst_before = std::numbers::pi;
  for (uint32_t o = begin; o < end; ++o) {
    const Tri& f = faces[around.face[o]];
    worst_before = std::min(worst_before, min_angle(x[f[0]], x[f[1]], x[f[2]]));
  }
  int best = -1, best_flipped = flipped_before + 1;
  for (int c = 0; c < count; ++c) {
    x[v] = candidates[c];
    int flipped;
    double worst;
    star(&flipped, &worst);
    if (flipped < best_flipped && worst >= std::min(worst_before, min_angle_rad))
      best = c, best_flipped = flipped;
    if (best_flipped == 0) break;
  }
  if (best < 0) {
    x[v] = o3;
    return false;
  }
  x[v] = candidates[best];
  for (uint32_t o = begin; o < end; ++o) {
    const Tri& f = faces[around.face[o]];
    flip[around.face[o]] = classify(x[f[0]], x[f[1]], x[f[2]]);
  }
  return true;
}

uint8_t Untangler::classify(const Vec3d& a, const Vec3d& b, const Vec3d& c) const {
  const Vec3d n = cross(b - a, c - a);
  const double d = dot(n, normal_[index_.closest((1.0 / 3) * (a + b + c)).face]);
  if (d < 0) return 1;
  return margin_ > 0 && d < margin_ * norm(n) ? 2 : 0;
}

bool Untangler::pierce(const Vec3d& p, const Vec3d& n, double reach, Vec3d* out) const {
  uint32_t hits[64];
  const size_t count = index_.crossed_faces(p - reach * n, p + reach * n, hits, 64);
  bool found = false;
  double best = 0;
  for (size_t i = 0; i < count; ++i) {
    const Vec3d& m = normal_[hits[i]];
    const double dn = dot(m, n);
    if (dn <= 0) continue;
    const double s = dot(m, input_.positions[input_.triangles[hits[i]][0]] - p) / dn;
    if (!std::isfinite(s) || std::abs(s) > reach) continue;
    if (!found || std::abs(s) < std::abs(best)) best = s, found = true;
  }
  if (found) *out = p + best * n;
  return found;
}

}  // namespace srwave::remesh_detail
