// Normal-mesh refinement, level by level. Each new vertex starts at its Butterfly prediction
// (the transform's own stencils, so its coefficient is exactly the displacement) and moves along
// the normal of the predicted surface (the transform's local frame) to the nearest piercing of the
// input inside its region: the coefficient is then purely normal. No valid piercing: the closest
// input point. Triangles that fold against their parent triangle (or collapse to slivers it is
// not) step their new vertices back: pierced -> closest point -> the parent edge's midpoint.
// Then an orientation repair against the input (the report's check): new vertices of faces that
// point against the input go to the closest point to their parent edge's midpoint, then through
// rounds of tangential relaxation projected back to the input, then to the midpoint; faces still
// flipped with no new vertex left to move relax their older vertices as well. Last, per level
// (the base first), an untangling pass: vertices of faces still pointing against the input move
// to the kernel centre of their star in the input's tangent plane, pierced back onto the input
// along its normal (no jump to the other sheet of a thin part); clusters are relaxed together.
// Based on: Guskov, Vidimce, Sweldens, Schroeder, "Normal meshes", SIGGRAPH 2000, section 4.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "remesh_internal.h"
#include "srwave/wavelet.h"

namespace srwave::remesh_detail {

namespace {

enum Placement : uint8_t { kPierced = 0, kClosest = 1, kMidpoint = 2, kRelaxed = 3 };

struct LevelState {
  uint32_t first = 0, count = 0;
  std::vector<Vec3d> predicted;  // per odd vertex
  std::vector<Vec3d> closest;    // per odd vertex, computed on demand
  std::vector<uint8_t> has_closest;
  std::vector<uint8_t> placement;
};

// Faces of `level` that fold against their parent face (level - 1, final), or whose smallest
// angle drops below the threshold where the parent's does not. With every new vertex at its
// parent edge's midpoint a child is similar to its parent, so the repair below always converges.
constexpr int kRelaxRounds = 6;  // tries 1 .. kRelaxRounds - 1 relax; then the midpoint
constexpr int kOrientationRounds = kRelaxRounds + 4;
constexpr int kUntangleRounds = 16;
// Levels placed and repaired with the parameterisation's points (the finer ones as without it):
// armadillo --levels 5 left 131-326 faces flipped with it on levels 4-5, 9 without.
constexpr int kMapLevels = 3;

bool is_bad(const Tri& t, const Tri& pt, const std::vector<Vec3d>& x, double min_angle_rad) {
  const Vec3d &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
  const Vec3d &ra = x[pt[0]], &rb = x[pt[1]], &rc = x[pt[2]];
  const Vec3d n = cross(b - a, c - a), m = cross(rb - ra, rc - ra);
  if (!(squared_norm(m) > 0)) return false;  // nothing to compare against
  return dot(n, m) <= 1e-3 * norm(n) * norm(m) ||
         (min_angle(a, b, c) < min_angle_rad && min_angle(ra, rb, rc) >= min_angle_rad);
}

std::vector<uint32_t> bad_faces(const std::vector<Tri>& faces, const std::vector<Tri>& parents,
                                const std::vector<Vec3d>& x, double min_angle_rad) {
  std::vector<uint8_t> bad(faces.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, faces.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t f = r.begin(); f < r.end(); ++f)
                        bad[f] = is_bad(faces[f], parents[f / 4], x, min_angle_rad);
                    });
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < faces.size(); ++f)
    if (bad[f]) out.push_back(f);
  return out;
}

// Vertex -> incident faces of one level (compressed rows).
struct VertexFaces {
  std::vector<uint32_t> offset, face;
  VertexFaces(const std::vector<Tri>& faces, size_t vertices) : offset(vertices + 1, 0) {
    for (const Tri& t : faces)
      for (uint32_t v : t) ++offset[v + 1];
    for (size_t v = 0; v < vertices; ++v) offset[v + 1] += offset[v];
    face.resize(offset.back());
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (uint32_t f = 0; f < faces.size(); ++f)
      for (uint32_t v : faces[f]) face[fill[v]++] = f;
  }
};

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

// Moves vertices of faces that point against the input (the report's check) to the kernel centre
// of their star in the input's tangent plane, then back onto the input by a piercing along the
// input normal (nearest hit on a face facing the same way: never the other sheet of a thin part,
// which a closest-point projection can jump to). A move is kept when it lowers the star's flipped
// count, or keeps it and raises the star's margin t, and creates no sliver; Gauss-Seidel in vertex
// order, so the result is deterministic. `flip` (per face, valid on entry) is kept up to date.
class Untangler {
 public:
  Untangler(const TriMesh& input, const SurfaceIndex& index) : input_(input), index_(index) {
    normal_.resize(input.triangles.size());
    for (size_t f = 0; f < input.triangles.size(); ++f) {
      const Tri& t = input.triangles[f];
      const Vec3d& a = input.positions[t[0]];
      normal_[f] = normalized(cross(input.positions[t[1]] - a, input.positions[t[2]] - a));
    }
  }

  // Returns the vertices moved (sorted, unique). Vertices below `first_movable` stay unless
  // `all` is set.
  std::vector<uint32_t> run(const std::vector<Tri>& faces, const VertexFaces& around,
                            std::vector<Vec3d>& x, std::vector<uint8_t>& flip,
                            uint32_t first_movable, int rounds, double min_angle_rad,
                            bool own_normal = false) const {
    std::vector<uint32_t> moved;
    for (int round = 0; round < rounds; ++round) {
      std::vector<uint32_t> vs;
      for (uint32_t f = 0; f < faces.size(); ++f)
        if (flip[f])
          for (uint32_t v : faces[f])
            if (v >= first_movable || round >= rounds / 2) vs.push_back(v);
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

  // Clusters of faces pointing against the input (a fold of the map onto the surface, often
  // inherited from the parent level) cannot be undone one vertex at a time. Their vertices and
  // `rings` rings around them are relaxed together (Jacobi rounds of the uniform Laplacian,
  // each point pierced back onto the input along the normal at its vertex), the rest fixed: on a
  // disk with a fixed boundary this converges to a fold-free (Tutte) embedding. Kept per cluster
  // (connected set of relaxed vertices) when its flipped count drops and no sliver appears.
  std::vector<uint32_t> relax_clusters(const std::vector<Tri>& faces, const VertexFaces& around,
                                       std::vector<Vec3d>& x, std::vector<uint8_t>& flip, int rings,
                                       int iterations, double min_angle_rad,
                                       bool own_normal = false) const {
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
      if (in[v] && interior(v, faces, around)) vs.push_back(v);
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
      after[f] = flipped_against_input(x[t[0]], x[t[1]], x[t[2]], input_, index_);
      flipped_before[c] += flip[f];
      flipped_after[c] += after[f];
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

 private:
  static bool interior(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around) {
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

  bool try_move(uint32_t v, const std::vector<Tri>& faces, const VertexFaces& around,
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
    double px, py, t;
    if (!kernel_centre(lines, &px, &py, &t)) return false;
    if (!(t > t_now)) return false;
    // Candidates: the kernel centre pierced back onto the input, else itself (off the surface,
    // where the base misses a feature the piercing cannot reach), else its closest input point.
    const Vec3d centre = o3 + px * e1 + py * e2;
    Vec3d candidates[3];
    int count = 0;
    if (Vec3d on_surface; pierce(centre, n, radius, &on_surface)) candidates[count++] = on_surface;
    candidates[count++] = centre;
    candidates[count++] = index_.closest(centre).point;

    // Keep the best candidate only if the star does not get worse.
    auto star = [&](int* flipped, double* worst) {
      *flipped = 0;
      *worst = std::numbers::pi;
      for (uint32_t o = begin; o < end; ++o) {
        const Tri& f = faces[around.face[o]];
        *flipped += flipped_against_input(x[f[0]], x[f[1]], x[f[2]], input_, index_);
        *worst = std::min(*worst, min_angle(x[f[0]], x[f[1]], x[f[2]]));
      }
    };
    int flipped_before = 0;
    for (uint32_t o = begin; o < end; ++o) flipped_before += flip[around.face[o]];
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
      flip[around.face[o]] = flipped_against_input(x[f[0]], x[f[1]], x[f[2]], input_, index_);
    }
    return true;
  }

  // The piercing of the line p + s n (|s| <= reach) nearest to p on an input face facing along n.
  bool pierce(const Vec3d& p, const Vec3d& n, double reach, Vec3d* out) const {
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

  const TriMesh& input_;
  const SurfaceIndex& index_;
  std::vector<Vec3d> normal_;
};

}  // namespace

bool flipped_against_input(const Vec3d& a, const Vec3d& b, const Vec3d& c, const TriMesh& input,
                           const SurfaceIndex& index, HitHint* hint) {
  const Vec3d n = cross(b - a, c - a);
  const Vec3d q = (1.0 / 3) * (a + b + c);
  SurfaceIndex::Hit hit;
  if (hint) {
    hit = hint->valid ? index.closest(q, hint->hit) : index.closest(q);
    hint->hit = hit;
    hint->valid = true;
  } else {
    hit = index.closest(q);
  }
  const Tri& s = input.triangles[hit.face];
  const Vec3d& p = input.positions[s[0]];
  const Vec3d m = cross(input.positions[s[1]] - p, input.positions[s[2]] - p);
  return dot(n, m) < 0;
}

namespace {

// The input point whose parameter point is q (a point of the base surface): the triangle of the
// parameter mesh nearest to q, and the same barycentric coordinates on the input triangle.
Vec3d input_point(const RefineInput& in, const Vec3d& q) {
  const SurfaceIndex::Hit hit = in.param_index->closest(q);
  const Tri& t = in.param_mesh->triangles[hit.face];
  const Vec3d &a = in.param_mesh->positions[t[0]], &b = in.param_mesh->positions[t[1]],
              &c = in.param_mesh->positions[t[2]];
  const Vec3d n = cross(b - a, c - a);
  const double area = squared_norm(n);
  if (!(area > 0)) return in.input->positions[t[0]];
  const double wb = dot(cross(hit.point - a, c - a), n) / area;
  const double wc = dot(cross(b - a, hit.point - a), n) / area;
  const double wa = 1 - wb - wc;
  const std::vector<Vec3d>& p = in.input->positions;
  return wa * p[t[0]] + wb * p[t[1]] + wc * p[t[2]];
}

}  // namespace

Refined refine(const RefineInput& in) {
  const SrHierarchy& h = *in.hierarchy;
  const RemeshOptions& opt = *in.options;
  const Stencils stencils = build_stencils(h, Predictor::kButterfly);
  Refined out;
  std::vector<Vec3d>& x = out.positions;
  x.assign(h.total_vertex_count(), Vec3d{});
  std::copy(in.base->positions.begin(), in.base->positions.end(), x.begin());
  const double min_angle_rad = opt.min_angle_degrees * std::numbers::pi / 180;
  // Parameter points: the base vertices' positions, then parent-edge midpoints (dyadic points of
  // the base triangles); the fallback of a vertex with no valid piercing is its input point.
  const bool mapped = in.param_mesh && in.param_index && in.input;
  std::vector<Vec3d> param(mapped ? x.size() : 0);
  if (mapped) std::copy(in.base->positions.begin(), in.base->positions.end(), param.begin());
  // With the parameterisation, the orientation repair's only step for new vertices is their
  // parameter point (relaxation and midpoints lose features: lion-head 90.6 -> 80 dB); faces left
  // flipped relax their older vertices in the parameter domain, then the untangling, then
  // midpoints (docs/remesh.md).
  // The parameter point of a point on the input (its closest input point's).
  auto param_of = [&](const Vec3d& p) {
    const SurfaceIndex::Hit hit = in.input_index->closest(p);
    const Tri& t = in.input->triangles[hit.face];
    const std::vector<Vec3d>& a = in.input->positions;
    const Vec3d n = cross(a[t[1]] - a[t[0]], a[t[2]] - a[t[0]]);
    const double area = squared_norm(n);
    if (!(area > 0)) return in.param_mesh->positions[t[0]];
    const double wb = dot(cross(hit.point - a[t[0]], a[t[2]] - a[t[0]]), n) / area;
    const double wc = dot(cross(a[t[1]] - a[t[0]], hit.point - a[t[0]]), n) / area;
    const std::vector<Vec3d>& q = in.param_mesh->positions;
    return (1 - wb - wc) * q[t[0]] + wb * q[t[1]] + wc * q[t[2]];
  };
  bool level_mapped = mapped;
  auto fallback = [&](uint32_t v, const Vec3d& p) {
    return level_mapped ? input_point(in, param[v]) : in.input_index->closest(p).point;
  };
  double work_total = 0, work_done = 0;
  for (int j = 1; j <= h.levels(); ++j) work_total += h.odd_count(j);

  std::optional<Untangler> untangler;
  if (in.input) {
    untangler.emplace(*in.input, *in.input_index);
    // The base first: a base triangle pointing against the input passes that to its descendants.
    const std::vector<Tri> faces = level_triangles(h, 0);
    const VertexFaces around(faces, h.vertex_count[0]);
    std::vector<uint8_t> flip(faces.size());
    for (uint32_t f = 0; f < faces.size(); ++f) {
      const Tri& t = faces[f];
      flip[f] = flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
    }
    untangler->run(faces, around, x, flip, 0, kUntangleRounds, min_angle_rad);
  }

  for (int j = 1; j <= h.levels(); ++j) {
    LevelState s;
    std::vector<uint8_t> flip, stale;  // per face of this level: flipped; moved since checked
    s.first = h.first_odd(j);
    s.count = h.odd_count(j);
    synthesize_level(h, stencils, j, x);  // odd entries are zero: pure prediction
    s.predicted.assign(x.begin() + s.first, x.begin() + s.first + s.count);
    s.closest.resize(s.count);
    s.has_closest.assign(s.count, 0);
    s.placement.assign(s.count, kPierced);
    // Levels beyond kMapLevels (their parent edges are shorter than the parameterisation's own
    // distortion, --levels 5) repair as without it: closest points, relaxation, midpoints.
    level_mapped = mapped && j <= kMapLevels;
    const int odd_tries = level_mapped ? 1 : kRelaxRounds + 1;
    if (mapped)
      for (uint32_t v = s.first; v < s.first + s.count; ++v) {
        const auto& [a, b] = h.parent(v);
        param[v] = 0.5 * (param[a] + param[b]);
      }
    const std::vector<LocalFrame> frames = local_frames(h, j, x);

    // The (one or two) faces of level j - 1 on each parent edge, as base faces: the children of
    // face f are faces 4 f .. 4 f + 3, so level-(j - 1) face f descends from base face f >> 2(j-1).
    std::vector<std::array<uint32_t, 2>> side(s.count, {kNoIndex, kNoIndex});
    const std::vector<uint32_t>& edge_vertex = h.edge_vertex[j - 1];
    const int shift = 2 * (j - 1);
    for (uint32_t he = 0; he < edge_vertex.size(); ++he) {
      auto& sd = side[edge_vertex[he] - s.first];
      (sd[0] == kNoIndex ? sd[0] : sd[1]) = (he / 3) >> shift;
    }

    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, s.count, 1024), [&](const tbb::blocked_range<uint32_t>& r) {
          for (uint32_t i = r.begin(); i < r.end(); ++i) {
            const Vec3d& p = s.predicted[i];
            const Vec3d& n = frames[i].normal;
            const auto& [a, b] = h.parent(s.first + i);
            const double reach = opt.max_normal_distance * norm(x[b] - x[a]);
            const uint32_t ba = side[i][0];
            const uint32_t bb = side[i][1] == kNoIndex ? ba : side[i][1];
            double t = 0;
            const Vec3d* q = level_mapped ? &param[s.first + i] : nullptr;
            const double q_radius = mapped ? opt.param_radius * norm(param[b] - param[a]) : 0;
            if (squared_norm(n) > 0 && in.piercing->pierce(p, n, reach, ba, bb, &t, q, q_radius)) {
              x[s.first + i] = p + t * n;
            } else {
              s.placement[i] = kClosest;
              s.closest[i] = fallback(s.first + i, p);
              s.has_closest[i] = 1;
              x[s.first + i] = s.closest[i];
            }
          }
        });

    // Fold repair: every round steps the new vertices of the bad faces one placement back; after
    // a few rounds straight to the midpoint, where a face cannot be bad (it is its parent, halved).
    const std::vector<Tri> faces = level_triangles(h, j), parents = level_triangles(h, j - 1);
    for (int round = 0; round < 16; ++round) {
      std::vector<uint32_t> bad = bad_faces(faces, parents, x, min_angle_rad);
      if (level_mapped) {
        // A child turning by more than 90 degrees from its parent is what a feature the
        // parent cuts through needs: only faces pointing against the input, or slivers, are bad.
        std::vector<uint8_t> keep(bad.size(), 1);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, bad.size(), 256),
                          [&](const tbb::blocked_range<size_t>& r) {
                            for (size_t k = r.begin(); k < r.end(); ++k) {
                              const Tri& t = faces[bad[k]];
                              const Vec3d &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
                              keep[k] = min_angle(a, b, c) < min_angle_rad ||
                                        flipped_against_input(a, b, c, *in.input, *in.input_index);
                            }
                          });
        size_t n = 0;
        for (size_t k = 0; k < bad.size(); ++k)
          if (keep[k]) bad[n++] = bad[k];
        bad.resize(n);
      }
      if (bad.empty()) break;
      std::vector<uint32_t> touched;
      for (uint32_t f : bad)
        for (uint32_t v : faces[f])
          if (v >= s.first) touched.push_back(v - s.first);
      std::sort(touched.begin(), touched.end());
      touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
      for (uint32_t i : touched) {
        uint8_t& pl = s.placement[i];
        if (pl == kMidpoint) continue;
        pl = round >= 2 ? uint8_t{kMidpoint} : static_cast<uint8_t>(pl + 1);
        if (pl == kClosest) {
          if (!s.has_closest[i]) s.closest[i] = fallback(s.first + i, s.predicted[i]);
          s.has_closest[i] = 1;
          x[s.first + i] = s.closest[i];
        } else {
          const auto& [a, b] = h.parent(s.first + i);
          x[s.first + i] = 0.5 * (x[a] + x[b]);
        }
      }
    }

    // Orientation repair against the input (the report's check, so the finest level reports
    // what is left here): the new vertices of a face that points against the input at its
    // centroid's closest point step through the closest point to their parent edge's midpoint,
    // a few rounds of tangential relaxation (the mean of their neighbours on this level, projected
    // to the closest input point), then the midpoint itself. Folds against the parent face are
    // checked alongside, so the repair cannot undo the fold repair above.
    if (in.input) {
      const VertexFaces around(faces, h.vertex_count[j]);
      std::vector<uint8_t> tries(s.count, 0);
      flip.assign(faces.size(), 0);
      stale.assign(faces.size(), 0);
      std::vector<uint32_t> candidates(faces.size()), candidates_next;
      std::vector<uint8_t> even_tries(s.first, 0);
      for (uint32_t f = 0; f < faces.size(); ++f) candidates[f] = f;
      for (int round = 0; round < kOrientationRounds && !candidates.empty(); ++round) {
        std::vector<uint8_t> bad(candidates.size(), 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, candidates.size(), 2048),
                          [&](const tbb::blocked_range<size_t>& r) {
                            HitHint hint;
                            for (size_t k = r.begin(); k < r.end(); ++k) {
                              const uint32_t f = candidates[k];
                              const Tri& t = faces[f];
                              const Vec3d &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
                              stale[f] = 0;
                              flip[f] =
                                  flipped_against_input(a, b, c, *in.input, *in.input_index, &hint);
                              if (flip[f]) {
                                bad[k] = 1;
                              } else if (is_bad(t, parents[f / 4], x, min_angle_rad)) {
                                // Folding against a parent that itself points against the input is
                                // what this repair wants; only slivers still count then.
                                const Tri& pt = parents[f / 4];
                                bad[k] = !flipped_against_input(x[pt[0]], x[pt[1]], x[pt[2]],
                                                                *in.input, *in.input_index) ||
                                         min_angle(a, b, c) < min_angle_rad;
                              }
                            }
                          });
        std::vector<uint32_t> touched, even;
        for (size_t k = 0; k < candidates.size(); ++k)
          if (bad[k]) {
            bool odd_left = false;
            for (uint32_t v : faces[candidates[k]])
              if (v >= s.first && tries[v - s.first] < odd_tries) {
                touched.push_back(v - s.first);
                odd_left = odd_left || tries[v - s.first] + 1 < odd_tries;
              }
            // Its new vertices are out of tries (or it has none) and it is flipped: the parent
            // level is tangled there; relax its older vertices too (their coefficients and the
            // predictions around them stop being normal).
            if (!odd_left && flip[candidates[k]])
              for (uint32_t v : faces[candidates[k]])
                if (v < s.first && even_tries[v] < kRelaxRounds) even.push_back(v);
          }
        std::sort(touched.begin(), touched.end());
        touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
        std::sort(even.begin(), even.end());
        even.erase(std::unique(even.begin(), even.end()), even.end());
        if (touched.empty() && even.empty()) break;
        {
          std::vector<Vec3d> moved_to(even.size());
          tbb::parallel_for(
              tbb::blocked_range<size_t>(0, even.size(), 256),
              [&](const tbb::blocked_range<size_t>& r) {
                for (size_t k = r.begin(); k < r.end(); ++k) {
                  const uint32_t v = even[k];
                  Vec3d sum{};
                  double weight = 0;
                  for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
                    for (uint32_t u : faces[around.face[o]])
                      if (u != v) sum = sum + (level_mapped ? param_of(x[u]) : x[u]), weight += 1;
                  const Vec3d mean = (1.0 / weight) * sum;
                  if (level_mapped) {  // relaxed in the parameter domain: stays on its sheet
                    moved_to[k] = input_point(in, mean);
                    continue;
                  }
                  const Vec3d q = in.input_index->closest(mean).point;
                  // A projection that jumps (to another sheet of a thin part)
                  // is refused: the vertex stays.
                  moved_to[k] =
                      norm(q - mean) <= 0.25 * norm(mean - x[v]) + 1e-12 * norm(x[v]) ? q : x[v];
                }
              });
          for (size_t k = 0; k < even.size(); ++k) {
            const uint32_t v = even[k];
            ++even_tries[v];
            if (moved_to[k] == x[v]) continue;
            x[v] = moved_to[k];
            for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
              candidates_next.push_back(around.face[o]);
              stale[around.face[o]] = 1;
            }
          }
        }
        std::vector<Vec3d> next(touched.size());
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, touched.size(), 256),
            [&](const tbb::blocked_range<size_t>& r) {
              for (size_t k = r.begin(); k < r.end(); ++k) {
                const uint32_t i = touched[k], v = s.first + i;
                const auto& [a, b] = h.parent(v);
                const Vec3d mid = 0.5 * (x[a] + x[b]);
                if (tries[i] == 0) {
                  next[k] =
                      level_mapped ? input_point(in, param[v]) : in.input_index->closest(mid).point;
                } else if (tries[i] < kRelaxRounds) {
                  Vec3d sum{};
                  double weight = 0;
                  for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
                    for (uint32_t u : faces[around.face[o]])
                      if (u != v) sum = sum + (level_mapped ? param_of(x[u]) : x[u]), weight += 1;
                  next[k] = level_mapped ? input_point(in, (1.0 / weight) * sum)
                                         : in.input_index->closest((1.0 / weight) * sum).point;
                } else {
                  next[k] = mid;
                }
              }
            });
        candidates.swap(candidates_next);
        candidates_next.clear();
        for (size_t k = 0; k < touched.size(); ++k) {
          const uint32_t i = touched[k], v = s.first + i;
          x[v] = next[k];
          s.placement[i] = tries[i] == 0             ? uint8_t{kClosest}
                           : tries[i] < kRelaxRounds ? uint8_t{kRelaxed}
                                                     : uint8_t{kMidpoint};
          ++tries[i];
          for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
            candidates.push_back(around.face[o]);
            stale[around.face[o]] = 1;
          }
        }
        std::sort(candidates.begin(), candidates.end());
        candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      }
    }

    // Safety net: slivers left when the rounds ran out go to their parent edge's midpoints
    // (similar to the parent, so no sliver where the parent is none).
    std::vector<uint32_t> moved;
    for (int round = 0; round < 8; ++round) {
      std::vector<uint8_t> sliver(faces.size(), 0);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, faces.size(), 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t f = r.begin(); f < r.end(); ++f) {
                            const Tri& t = faces[f];
                            const Tri& pt = parents[f / 4];
                            sliver[f] = min_angle(x[t[0]], x[t[1]], x[t[2]]) < min_angle_rad &&
                                        min_angle(x[pt[0]], x[pt[1]], x[pt[2]]) >= min_angle_rad;
                          }
                        });
      bool any = false;
      for (uint32_t f = 0; f < faces.size(); ++f)
        if (sliver[f])
          for (uint32_t v : faces[f])
            if (v >= s.first && s.placement[v - s.first] != kMidpoint) {
              const auto& [a, b] = h.parent(v);
              x[v] = 0.5 * (x[a] + x[b]);
              s.placement[v - s.first] = kMidpoint;
              any = true;
              moved.push_back(v);
            }
      if (!any) break;
    }

    // Untangling of what the repair above left pointing against the input (flip is valid except
    // on stale faces and around the sliver moves); the finest level's count is the report's.
    if (in.input) {
      const VertexFaces around(faces, h.vertex_count[j]);
      for (uint32_t v : moved)
        for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
          stale[around.face[o]] = 1;
      for (uint32_t f = 0; f < faces.size(); ++f)
        if (stale[f]) {
          const Tri& t = faces[f];
          flip[f] = flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
        }
      std::vector<uint32_t> untangled =
          untangler->run(faces, around, x, flip, s.first, kUntangleRounds, min_angle_rad);
      for (int attempt = 0; attempt < 6; ++attempt) {
        if (std::find(flip.begin(), flip.end(), 1) == flip.end()) break;
        const std::vector<uint32_t> relaxed = untangler->relax_clusters(
            faces, around, x, flip, 1 + attempt % 3, 30, min_angle_rad, attempt >= 3);
        const std::vector<uint32_t> more = untangler->run(
            faces, around, x, flip, s.first, kUntangleRounds, min_angle_rad, attempt >= 3);
        untangled.insert(untangled.end(), relaxed.begin(), relaxed.end());
        untangled.insert(untangled.end(), more.begin(), more.end());
      }
      for (uint32_t v : untangled)
        if (v >= s.first) s.placement[v - s.first] = kRelaxed;
      // What the untangling left: the new vertices of faces still pointing against the input
      // (or slivers) go to their parent edges' midpoints, where a child of a face that agrees
      // with the input agrees too (the repair above uses parameter points only, which keeps
      // features; this last step touches a handful of vertices).
      for (int round = 0; round < (level_mapped ? 8 : 0); ++round) {
        std::vector<uint32_t> to_mid;
        for (uint32_t f = 0; f < faces.size(); ++f) {
          const Tri& t = faces[f];
          const Tri& pt = parents[f / 4];
          if (!flip[f] && !(min_angle(x[t[0]], x[t[1]], x[t[2]]) < min_angle_rad &&
                            min_angle(x[pt[0]], x[pt[1]], x[pt[2]]) >= min_angle_rad))
            continue;
          for (uint32_t v : t)
            if (v >= s.first && s.placement[v - s.first] != kMidpoint) to_mid.push_back(v);
        }
        if (to_mid.empty()) break;
        std::sort(to_mid.begin(), to_mid.end());
        to_mid.erase(std::unique(to_mid.begin(), to_mid.end()), to_mid.end());
        for (uint32_t v : to_mid) {
          const auto& [a, b] = h.parent(v);
          x[v] = 0.5 * (x[a] + x[b]);
          s.placement[v - s.first] = kMidpoint;
        }
        for (uint32_t v : to_mid)
          for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
            const Tri& t = faces[around.face[o]];
            flip[around.face[o]] =
                flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
          }
      }
      if (j == h.levels())
        out.finest_flipped = static_cast<size_t>(std::count(flip.begin(), flip.end(), 1));
    }

    RemeshLevelReport report;
    report.level = j;
    report.odd = s.count;
    for (uint8_t pl : s.placement) {
      report.pierced += pl == kPierced;
      report.closest_point += pl == kClosest;
      report.edge_midpoint += pl == kMidpoint;
      report.relaxed += pl == kRelaxed;
    }
    out.levels.push_back(report);
    work_done += s.count;
    if (in.progress) in.progress(work_done / work_total);
  }
  return out;
}

}  // namespace srwave::remesh_detail
