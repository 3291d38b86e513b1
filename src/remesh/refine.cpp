// Normal-mesh refinement, level by level. Each new vertex starts at its Butterfly prediction
// (the transform's own stencils, so its coefficient is exactly the displacement) and moves along
// the normal of the predicted surface (the transform's local frame) to the nearest piercing of the
// input inside its region and, on levels 1-3, near its parameter point (its dyadic point in its
// base triangle, mapped to the input by the MAPS parameterisation): the coefficient is then
// purely normal. No valid piercing: the input point of its parameter point. Levels 1-3: faces
// pointing against the input or collapsing to slivers send their new vertices to their parameter
// points; older vertices relax in the parameter domain. Finer levels, as without the
// parameterisation: folds against the parent step back to the closest point, then the parent
// edge's midpoint; faces pointing against the input go through the closest point to the midpoint,
// rounds of tangential relaxation, the midpoint. Last, per level (the base first), the untangling
// pass (untangle.h); on levels 1-3 what it leaves goes to parent-edge midpoints.
// Based on: Guskov, Vidimce, Sweldens, Schroeder, "Normal meshes", SIGGRAPH 2000, section 4.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <unordered_set>

#include "remesh_internal.h"
#include "srwave/wavelet.h"
#include "untangle.h"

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
// Cosine to the input below which a face counts as marginal above the finest level.
constexpr double kMargin = 0.25;

// A child whose smallest angle drops below 1 degree where its parent's is above, or below
// half its parent's where that is below 1 degree (armadillo --levels 5: a 0.03-degree child of
// a 0.57-degree face). Midpoint children have their parent's angles, so the repair converges.
bool is_sliver(double child_angle, double parent_angle, double min_angle_rad) {
  return child_angle < std::min(min_angle_rad, 0.5 * parent_angle) ||
         (child_angle < min_angle_rad && parent_angle >= min_angle_rad);
}

bool is_bad(const Tri& t, const Tri& pt, const std::vector<Vec3d>& x, double min_angle_rad) {
  const Vec3d &a = x[t[0]], &b = x[t[1]], &c = x[t[2]];
  const Vec3d &ra = x[pt[0]], &rb = x[pt[1]], &rc = x[pt[2]];
  const Vec3d n = cross(b - a, c - a), m = cross(rb - ra, rc - ra);
  if (!(squared_norm(m) > 0)) return false;  // nothing to compare against
  return dot(n, m) <= 1e-3 * norm(n) * norm(m) ||
         is_sliver(min_angle(a, b, c), min_angle(ra, rb, rc), min_angle_rad);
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
  // Vertices on creases (on crease base edges and their halves): placed at their parameter points,
  // which the parameterisation keeps on the input's crease, and pinned there (the feature
  // capture's moves of them are undone at the end of the level).
  const bool creased = mapped && in.crease_edges && !in.crease_edges->empty();
  std::vector<uint8_t> on_crease(creased ? x.size() : 0, 0);
  std::unordered_set<uint64_t> base_creases;
  if (creased)
    for (const auto& e : *in.crease_edges) {
      base_creases.insert(undirected_edge_key(e[0], e[1]));
      on_crease[e[0]] = on_crease[e[1]] = 1;
    }
  // Vertices on creases never move in the repairs below (which move their neighbours instead):
  // the crease is where they belong.
  auto pinned = [&](uint32_t v) { return creased && on_crease[v]; };
  // Whether edge (a, b) of the current mesh lies on a crease: a base crease edge, or a half of
  // one (its newer end on a crease, the older one of that end's parents).
  auto crease_edge = [&](uint32_t a, uint32_t b) {
    const uint32_t newer = std::max(a, b), older = std::min(a, b);
    if (newer < h.base_vertex_count()) return base_creases.count(undirected_edge_key(a, b)) > 0;
    if (!on_crease[newer]) return false;
    const auto& [p, q] = h.parent(newer);
    return p == older || q == older;
  };
  double work_total = 0, work_done = 0;
  for (int j = 1; j <= h.levels(); ++j) work_total += h.odd_count(j);

  std::optional<Untangler> untangler;
  if (in.input) {
    untangler.emplace(*in.input, *in.input_index);
    if (creased) untangler->set_pinned(&on_crease);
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
    const std::vector<Vec3d> start(x.begin(), x.begin() + h.first_odd(j));  // older vertices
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
    std::vector<uint32_t> crease_vertices;
    if (creased)
      for (uint32_t v = s.first; v < s.first + s.count; ++v) {
        const auto& [a, b] = h.parent(v);
        if (crease_edge(a, b)) on_crease[v] = 1, crease_vertices.push_back(v);
      }
    std::vector<Vec3d> crease_point(crease_vertices.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, crease_vertices.size(), 256),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t k = r.begin(); k < r.end(); ++k)
                          crease_point[k] = input_point(in, param[crease_vertices[k]]);
                      });
    // Puts the crease vertices back on the crease; returns those that had moved.
    auto snap_creases = [&] {
      std::vector<uint32_t> moved;
      for (size_t k = 0; k < crease_vertices.size(); ++k)
        if (!(x[crease_vertices[k]] == crease_point[k]))
          x[crease_vertices[k]] = crease_point[k], moved.push_back(crease_vertices[k]);
      return moved;
    };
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
    snap_creases();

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
          if (v >= s.first && !pinned(v)) touched.push_back(v - s.first);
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
              if (v >= s.first && tries[v - s.first] < odd_tries && !pinned(v)) {
                touched.push_back(v - s.first);
                odd_left = odd_left || tries[v - s.first] + 1 < odd_tries;
              }
            // Its new vertices are out of tries (or it has none) and it is flipped: the parent
            // level is tangled there; relax its older vertices too (their coefficients and the
            // predictions around them stop being normal).
            if (!odd_left && flip[candidates[k]])
              for (uint32_t v : faces[candidates[k]])
                if (v < s.first && even_tries[v] < kRelaxRounds && !pinned(v)) even.push_back(v);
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
                            sliver[f] =
                                is_sliver(min_angle(x[t[0]], x[t[1]], x[t[2]]),
                                          min_angle(x[pt[0]], x[pt[1]], x[pt[2]]), min_angle_rad);
                          }
                        });
      bool any = false;
      for (uint32_t f = 0; f < faces.size(); ++f)
        if (sliver[f])
          for (uint32_t v : faces[f])
            if (v >= s.first && s.placement[v - s.first] != kMidpoint && !pinned(v)) {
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
      // On every level, what the untangling leaves goes to midpoints (below). Levels beyond
      // kMapLevels had no midpoint step (armadillo --levels 5 kept 9 flipped faces, children of
      // parents tangled by this level's moves of their vertices); there, a second pass follows
      // when faces are left, its first untangling round with every vertex movable.
      auto to_midpoints = [&] {
        for (int round = 0; round < 8; ++round) {
          std::vector<uint32_t> to_mid;
          for (uint32_t f = 0; f < faces.size(); ++f) {
            const Tri& t = faces[f];
            const Tri& pt = parents[f / 4];
            if (!flip[f] && !is_sliver(min_angle(x[t[0]], x[t[1]], x[t[2]]),
                                       min_angle(x[pt[0]], x[pt[1]], x[pt[2]]), min_angle_rad))
              continue;
            // A midpoint whose parent edge an untangling round moved since is one no longer.
            for (uint32_t v : t)
              if (v >= s.first && !pinned(v) &&
                  (s.placement[v - s.first] != kMidpoint ||
                   !(x[v] == 0.5 * (x[h.parent(v)[0]] + x[h.parent(v)[1]]))))
                to_mid.push_back(v);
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
      };
      for (int pass = 0; pass < (level_mapped ? 1 : 2); ++pass) {
        if (pass && std::find(flip.begin(), flip.end(), 1) == flip.end()) break;
        std::vector<uint32_t> untangled = untangler->run(faces, around, x, flip, pass ? 0 : s.first,
                                                         kUntangleRounds, min_angle_rad);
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
        to_midpoints();
      }
      // Last resort: a face still flipped with every new vertex at its midpoint, under a flipped
      // parent, has older vertices that this level's untangling moved. They go back to where the
      // previous level left them, midpoints on their edges follow, and the flipped faces around
      // them go through the midpoint step again (lion-head at a 600-vertex base: 8 -> 0).
      for (int round = 0; round < 16; ++round) {
        std::vector<uint32_t> restore;
        for (uint32_t f = 0; f < faces.size(); ++f) {
          if (!flip[f]) continue;
          bool all_mid = true;
          for (uint32_t v : faces[f])
            all_mid = all_mid && (v < s.first || s.placement[v - s.first] == kMidpoint);
          const Tri& pt = parents[f / 4];
          if (!all_mid ||
              !flipped_against_input(x[pt[0]], x[pt[1]], x[pt[2]], *in.input, *in.input_index))
            continue;
          for (uint32_t v : pt)
            if (!(x[v] == start[v])) restore.push_back(v);
        }
        if (restore.empty()) break;
        // Kept only if it leaves fewer flipped faces (it can tangle faces around the restored
        // vertices that this level had settled).
        const std::vector<Vec3d> x_before = x;
        const std::vector<uint8_t> flip_before = flip, placement_before = s.placement;
        const auto flipped_before = std::count(flip.begin(), flip.end(), 1);
        std::sort(restore.begin(), restore.end());
        restore.erase(std::unique(restore.begin(), restore.end()), restore.end());
        for (uint32_t v : restore) x[v] = start[v];
        // Midpoints on the restored vertices' edges follow them.
        std::vector<uint32_t> changed = restore;
        for (uint32_t v : restore)
          for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o)
            for (uint32_t u : faces[around.face[o]])
              if (u >= s.first && s.placement[u - s.first] == kMidpoint && !pinned(u)) {
                const auto& [a, b] = h.parent(u);
                x[u] = 0.5 * (x[a] + x[b]);
                changed.push_back(u);
              }
        for (uint32_t v : changed)
          for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
            const Tri& t = faces[around.face[o]];
            flip[around.face[o]] =
                flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
          }
        to_midpoints();
        if (std::count(flip.begin(), flip.end(), 1) >= flipped_before) {
          x = x_before;
          flip = flip_before;
          s.placement = placement_before;
          break;
        }
      }
      // What the midpoints leave (children of a parent across a sharp bend, tilted against the
      // input there): one more untangling, whose candidates include each vertex's own projection
      // onto the input.
      if (std::find(flip.begin(), flip.end(), 1) != flip.end())
        for (uint32_t v : untangler->run(faces, around, x, flip, 0, kUntangleRounds, min_angle_rad))
          if (v >= s.first) s.placement[v - s.first] = kRelaxed;
      // Faces nearly perpendicular to the input pass the check, but their children, tilted a
      // little more, may not (armadillo --levels 5 at a 619 base: cosines to the input 0.11 at
      // level 3, 0.03 at level 4, -0.11 at level 5). Above the finest level the untangling also
      // straightens faces within acos(kMargin) of perpendicular, never at the cost of a flip;
      // only with more than one level past kMapLevels, where the tilts add up: with fewer, it
      // costs features and gains nothing (lion-head at a 424 base: 0 -> 1 flipped face, fandisk
      // at 1618: quick PSNR 78.1 -> 77.5 dB).
      if (h.levels() > kMapLevels + 1 && j < h.levels()) {
        untangler->set_margin(kMargin);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, faces.size(), 4096),
                          [&](const tbb::blocked_range<size_t>& r) {
                            for (size_t f = r.begin(); f < r.end(); ++f) {
                              const Tri& t = faces[f];
                              flip[f] = untangler->classify(x[t[0]], x[t[1]], x[t[2]]);
                            }
                          });
        for (uint32_t v :
             untangler->run(faces, around, x, flip, s.first, kUntangleRounds, min_angle_rad))
          if (v >= s.first) s.placement[v - s.first] = kRelaxed;
        untangler->set_margin(0);
        for (uint8_t& fl : flip) fl = fl == 1;
      }
    }
    // Features the finest surface misses pull new vertices onto themselves; the faces around
    // what moved are checked again (the moves keep them facing the input).
    uint32_t captured = 0;
    if (in.input && opt.capture_features && j == h.levels()) {
      const Captured c =
          capture_missed_features(h, *in.input, *in.input_index, faces, x, min_angle_rad);

      captured = c.vertices;
      for (uint32_t f : c.changed_faces) {
        const Tri& t = faces[f];
        flip[f] = flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
      }
    }
    if (creased && in.input) {
      const VertexFaces around(faces, h.vertex_count[j]);
      for (uint32_t v : snap_creases())
        for (uint32_t o = around.offset[v]; o < around.offset[v + 1]; ++o) {
          const Tri& t = faces[around.face[o]];
          flip[around.face[o]] =
              flipped_against_input(x[t[0]], x[t[1]], x[t[2]], *in.input, *in.input_index);
        }
    }
    if (in.input && j == h.levels())
      out.finest_flipped = static_cast<size_t>(std::count(flip.begin(), flip.end(), 1));

    RemeshLevelReport report;
    report.level = j;
    report.odd = s.count;
    for (uint8_t pl : s.placement) {
      report.pierced += pl == kPierced;
      report.closest_point += pl == kClosest;
      report.edge_midpoint += pl == kMidpoint;
      report.relaxed += pl == kRelaxed;
    }
    report.captured = captured;
    out.levels.push_back(report);
    work_done += s.count;
    if (in.progress) in.progress(work_done / work_total);
  }
  return out;
}

}  // namespace srwave::remesh_detail
