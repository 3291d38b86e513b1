// The base complex: CGAL edge-collapse simplification restricted to half-edge collapses (the
// surviving vertex keeps an input position, so the base interpolates the input), followed by
// edge flips that raise the smallest angles where the surface is nearly flat.
// Based on: P. Lindstrom, G. Turk, "Fast and memory efficient polygonal simplification", 1998
// (cost); Guskov et al., "Normal meshes", 2000 (half-edge collapses for the base domain).
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/boost/graph/Euler_operations.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

#include "maps.h"
#include "remesh_internal.h"
#include "srwave/creases.h"

namespace srwave::remesh_detail {

namespace {

namespace SMS = CGAL::Surface_mesh_simplification;
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using VertexIndex = SurfaceMesh::Vertex_index;
using HalfedgeIndex = SurfaceMesh::Halfedge_index;

Vec3d to_vec(const Point& p) {
  return {p.x(), p.y(), p.z()};
}

using InputIds = SurfaceMesh::Property_map<VertexIndex, uint32_t>;

// The triangles around `v` as input vertex ids, in the mesh's orientation, into `star`.
void input_star(VertexIndex v, const SurfaceMesh& m, const InputIds& ids,
                std::vector<std::array<uint32_t, 3>>* star) {
  star->clear();
  for (HalfedgeIndex h : CGAL::halfedges_around_target(m.halfedge(v), m)) {
    if (m.is_border(h)) continue;
    std::array<uint32_t, 3> t{};
    int k = 0;
    for (VertexIndex u : CGAL::vertices_around_face(h, m)) t[k++] = ids[u];
    star->push_back(t);
  }
}

// The input's creases (edges whose faces bend by more than the crease angle) as the collapses
// change them: a crease vertex (two crease edges) may only be removed into one of its two crease
// neighbours, which then takes over the crease edge to the other, so the base keeps every crease
// as a chain of base edges; crease corners and ends (one, three or more crease edges) stay.
// Based on: Lee et al., MAPS, 1998, section 3.4 (feature vertices removed only along features).
class CreaseGraph {
 public:
  CreaseGraph() = default;
  CreaseGraph(const TriMesh& input, double crease_angle_rad) {
    if (!(crease_angle_rad > 0)) return;
    neighbours_.resize(input.positions.size());
    for (const auto& [a, b] : crease_edges(input, crease_angle_rad * 180 / std::numbers::pi)) {
      neighbours_[a].push_back(b);
      neighbours_[b].push_back(a);
    }
  }
  bool empty() const { return neighbours_.empty(); }
  size_t degree(uint32_t v) const { return empty() ? 0 : neighbours_[v].size(); }
  bool is_crease(uint32_t a, uint32_t b) const {
    return !empty() &&
           std::find(neighbours_[a].begin(), neighbours_[a].end(), b) != neighbours_[a].end();
  }
  // The crease neighbour of a degree-2 vertex other than `from`.
  uint32_t other(uint32_t v, uint32_t from) const {
    return neighbours_[v][0] == from ? neighbours_[v][1] : neighbours_[v][0];
  }
  // Whether removing `removed` into `kept` keeps the creases: `removed` is on none, or on one
  // that runs through it to `kept` (then `wings`, the vertices of the triangles that vanish,
  // must not hold its other end, whose crease edge to `kept` would merge with an edge there).
  bool allows(uint32_t removed, uint32_t kept, std::span<const uint32_t> wings) const {
    const size_t d = degree(removed);
    if (d == 0) return true;
    if (d != 2 || !is_crease(removed, kept)) return false;
    const uint32_t end = other(removed, kept);
    return std::find(wings.begin(), wings.end(), end) == wings.end();
  }
  // After the collapse: the crease kept -> removed -> end becomes kept -> end.
  void collapse(uint32_t removed, uint32_t kept) {
    if (degree(removed) != 2) return;
    const uint32_t end = other(removed, kept);
    std::replace(neighbours_[kept].begin(), neighbours_[kept].end(), removed, end);
    std::replace(neighbours_[end].begin(), neighbours_[end].end(), removed, kept);
    neighbours_[removed].clear();
  }

 private:
  std::vector<std::vector<uint32_t>> neighbours_;  // per input vertex: its crease neighbours
};

// Half-edge collapse: try the end point nearer to Lindstrom-Turk's optimal point first, then the
// other; always a boundary end point over an interior one, so boundaries keep their input
// vertices. A candidate is refused when a remaining triangle of the star would turn by more than
// kMaxTurn or get a smallest angle below min(kGoodAngle, the star's smallest angle before): the
// collapses then never make the worst triangle around them worse than well-shaped. It is also
// refused when an input vertex over the removed vertex's star (its MAPS points, and the vertex
// itself) would end farther than `max_error` from the retriangulated star: a thin part (a tail,
// an ear) then keeps base vertices, which Lindstrom-Turk's volume cost alone gives away, and
// normal piercing cannot bring back what the base misses.
class EndpointPlacement {
 public:
  // `border`: per input vertex, whether it lies on the input's boundary. Collapses keep
  // boundaries, so a vertex stays on it or off it (cheaper than walking its star each time).
  EndpointPlacement(const CollapseMap* map, const std::vector<Vec3d>* input, InputIds ids,
                    const std::vector<uint8_t>* border, const CreaseGraph* creases,
                    double max_error)
      : map_(map),
        input_(input),
        ids_(ids),
        border_(*border),
        creases_(*creases),
        max_error_sq_(max_error * max_error) {}

  template <class Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile) const {
    const bool border0 = border_[ids_[profile.v0()]] != 0;
    const bool border1 = border_[ids_[profile.v1()]] != 0;
    const double before = star_min_angle_cos(profile);
    auto allowed = [&](bool keep0) {
      return keeps_creases(profile, keep0) && acceptable(profile, keep0, before);
    };
    bool keep0 = true;  // first candidate: keep v0 (at p0), remove v1
    if (border0 != border1) {
      keep0 = border0;
      if (allowed(keep0)) return keep0 ? profile.p0() : profile.p1();
      return boost::none;
    }
    const boost::optional<Point> best = optimal_(profile);
    if (best &&
        CGAL::squared_distance(*best, profile.p1()) < CGAL::squared_distance(*best, profile.p0()))
      keep0 = false;
    if (allowed(keep0)) return keep0 ? profile.p0() : profile.p1();
    if (allowed(!keep0)) return !keep0 ? profile.p0() : profile.p1();
    return boost::none;
  }

 private:
  static constexpr double kGoodAngleCos = 0.9848078;  // cos(10 degrees)
  static constexpr double kMaxTurnCos = 0.5;          // 60 degrees

  // The cosine of the smallest angle of the triangles around the edge, before the collapse (the
  // same for both candidates).
  template <class Profile>
  static double star_min_angle_cos(const Profile& profile) {
    const SurfaceMesh& m = profile.surface_mesh();
    double before = -1;
    for (const auto& t : profile.triangles())
      before = std::max(before, min_angle_cos(to_vec(m.point(t.v0)), to_vec(m.point(t.v1)),
                                              to_vec(m.point(t.v2))));
    return before;
  }

  // The crease graph's rule (CreaseGraph::allows); a boundary vertex on a crease stays.
  template <class Profile>
  bool keeps_creases(const Profile& profile, bool keep0) const {
    if (creases_.empty()) return true;
    const uint32_t removed = ids_[keep0 ? profile.v1() : profile.v0()];
    const uint32_t kept = ids_[keep0 ? profile.v0() : profile.v1()];
    if (creases_.degree(removed) > 0 && border_[removed]) return false;
    // Coincident end points: the visitor could not tell which one was kept.
    if ((creases_.degree(removed) > 0 || creases_.degree(kept) > 0) && profile.p0() == profile.p1())
      return false;
    uint32_t wings[2];
    size_t n = 0;
    if (profile.left_face_exists()) wings[n++] = ids_[profile.vL()];
    if (profile.right_face_exists()) wings[n++] = ids_[profile.vR()];
    return creases_.allows(removed, kept, std::span<const uint32_t>(wings, n));
  }

  template <class Profile>
  bool acceptable(const Profile& profile, bool keep0, double before) const {
    const Vec3d q = to_vec(keep0 ? profile.p0() : profile.p1());
    const auto& triangles = profile.triangles();
    auto t = triangles.begin();  // the triangles that vanish come first
    if (profile.left_face_exists()) ++t;
    if (profile.right_face_exists()) ++t;
    const SurfaceMesh& m = profile.surface_mesh();
    double after = -1;  // cosine of the smallest angle: larger is worse
    for (; t != triangles.end(); ++t) {
      const Vec3d a = to_vec(m.point(t->v0)), b = to_vec(m.point(t->v1)),
                  c = to_vec(m.point(t->v2));
      const Vec3d n0 = cross(b - a, c - a), n1 = cross(q - a, c - a);
      // The turn's cosine below kMaxTurnCos, without normalising either normal.
      const double d = dot(n0, n1);
      if (!(d > 0) || d * d < kMaxTurnCos * kMaxTurnCos * squared_norm(n0) * squared_norm(n1))
        return false;
      after = std::max(after, min_angle_cos(a, q, c));
    }
    if (after > std::max(kGoodAngleCos, before)) return false;
    return within_error(m, keep0 ? profile.v1() : profile.v0(), keep0 ? profile.v0() : profile.v1(),
                        keep0 ? profile.p0() : profile.p1());
  }

  bool within_error(const SurfaceMesh& m, VertexIndex removed, VertexIndex kept,
                    const Point& q) const {
    if (!std::isfinite(max_error_sq_)) return true;
    const uint32_t removed_id = ids_[removed], kept_id = ids_[kept];
    // Scratch buffers kept across calls: this runs for every candidate collapse.
    std::vector<uint32_t>& points = points_;
    std::vector<Kernel::Triangle_3>& fan = fan_;
    points.assign(1, removed_id);
    fan.clear();
    input_star(removed, m, ids_, &star_);
    for (const auto& t : star_) {
      map_->points_over(t[0], t[1], t[2], &points);
      if (t[0] == kept_id || t[1] == kept_id || t[2] == kept_id) continue;  // vanishes
      Point corner[3];
      for (int k = 0; k < 3; ++k) {
        const Vec3d& p = (*input_)[t[k]];
        corner[k] = t[k] == removed_id ? q : Point(p.x, p.y, p.z);
      }
      fan.emplace_back(corner[0], corner[1], corner[2]);
    }
    if (fan.empty()) return true;
    for (uint32_t v : points) {
      const Vec3d& p = (*input_)[v];
      const Point point(p.x, p.y, p.z);
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& f : fan) {
        nearest = std::min(nearest, CGAL::to_double(CGAL::squared_distance(point, f)));
        if (nearest <= max_error_sq_) break;
      }
      if (nearest > max_error_sq_) return false;
    }
    return true;
  }

  SMS::LindstromTurk_placement<SurfaceMesh> optimal_;
  const CollapseMap* map_;
  const std::vector<Vec3d>* input_;
  InputIds ids_;
  const std::vector<uint8_t>& border_;
  const CreaseGraph& creases_;
  double max_error_sq_;
  mutable std::vector<uint32_t> points_;
  mutable std::vector<Kernel::Triangle_3> fan_;
  mutable std::vector<std::array<uint32_t, 3>> star_;
};

// Keeps the input id of the surviving vertex, the vertex count for the stop predicate and the
// MAPS parameterisation (the removed vertex's star, before the collapse).
struct CollapseVisitor : SMS::Edge_collapse_visitor_base<SurfaceMesh> {
  InputIds* input_id = nullptr;
  size_t* vertices = nullptr;
  CollapseMap* map = nullptr;
  CreaseGraph* creases = nullptr;
  std::vector<std::array<uint32_t, 3>> star;  // scratch

  template <class Profile>
  void OnCollapsing(const Profile& profile, const boost::optional<Point>& placement) {
    if (!placement) return;
    const SurfaceMesh& m = profile.surface_mesh();
    const bool keep0 = *placement == profile.p0();
    const VertexIndex removed = keep0 ? profile.v1() : profile.v0();
    const VertexIndex kept = keep0 ? profile.v0() : profile.v1();
    input_star(removed, m, *input_id, &star);
    const uint32_t r = (*input_id)[removed], k = (*input_id)[kept];
    const uint32_t crease_end = creases->degree(r) == 2 ? creases->other(r, k) : kNoIndex;
    map->collapse(r, k, star, crease_end);
    creases->collapse(r, k);
  }

  template <class Profile>
  void OnCollapsed(const Profile& profile, VertexIndex survivor) {
    const uint32_t id0 = (*input_id)[profile.v0()], id1 = (*input_id)[profile.v1()];
    (*input_id)[survivor] = profile.surface_mesh().point(survivor) == profile.p0() ? id0 : id1;
    --*vertices;
  }
};

struct VertexCountStop {
  const size_t* vertices = nullptr;
  size_t target = 0;
  template <class F, class Profile>
  bool operator()(const F&, const Profile&, std::size_t, std::size_t) const {
    return *vertices <= target;
  }
};

Vec3d face_normal(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return normalized(cross(b - a, c - a));
}

// Flips edges whose flip raises the smaller of the two triangles' smallest angles, where the
// two triangles are nearly coplanar (the flip then barely changes the surface) and the new
// triangles face the same way. Valences stay >= 3.
uint32_t improve_by_flips(SurfaceMesh& sm, CollapseMap* map, const CreaseGraph& creases) {
  auto ids = sm.property_map<VertexIndex, uint32_t>("v:input").first;
  constexpr double kMaxDihedralCos = 0.94;  // about 20 degrees between the two face normals
  constexpr double kMinGain = 1e-3;         // radians; avoids flipping back and forth
  uint32_t flips = 0;
  for (int pass = 0; pass < 20; ++pass) {
    uint32_t pass_flips = 0;
    for (auto e : sm.edges()) {
      HalfedgeIndex h = sm.halfedge(e);
      if (sm.is_border(e)) continue;
      const HalfedgeIndex o = sm.opposite(h);
      const VertexIndex a = sm.source(h), b = sm.target(h);
      if (creases.is_crease(ids[a], ids[b])) continue;
      const VertexIndex c = sm.target(sm.next(h)), d = sm.target(sm.next(o));
      if (c == d || sm.degree(a) <= 3 || sm.degree(b) <= 3) continue;
      if (sm.halfedge(c, d).is_valid() || sm.halfedge(d, c).is_valid()) continue;
      const Vec3d pa = to_vec(sm.point(a)), pb = to_vec(sm.point(b));
      const Vec3d pc = to_vec(sm.point(c)), pd = to_vec(sm.point(d));
      const Vec3d n1 = face_normal(pa, pb, pc), n2 = face_normal(pb, pa, pd);
      if (dot(n1, n2) < kMaxDihedralCos) continue;
      const Vec3d m1 = face_normal(pa, pd, pc), m2 = face_normal(pd, pb, pc);
      const Vec3d n = normalized(n1 + n2);
      if (dot(m1, n) < kMaxDihedralCos || dot(m2, n) < kMaxDihedralCos) continue;
      const double before = std::min(min_angle(pa, pb, pc), min_angle(pb, pa, pd));
      const double after = std::min(min_angle(pa, pd, pc), min_angle(pd, pb, pc));
      if (after <= before + kMinGain) continue;
      map->flip(ids[a], ids[b], ids[c], ids[d]);
      CGAL::Euler::flip_edge(h, sm);
      ++pass_flips;
    }
    flips += pass_flips;
    if (pass_flips == 0) break;
  }
  return flips;
}

}  // namespace

double min_angle_cos(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  // The smallest angle faces the shortest side (law of cosines; no trigonometry, since this runs
  // for every candidate collapse).
  double l[3] = {squared_norm(b - c), squared_norm(c - a), squared_norm(a - b)};
  const int s = l[0] <= l[1] ? (l[0] <= l[2] ? 0 : 2) : (l[1] <= l[2] ? 1 : 2);
  const double shortest = l[s], u = l[(s + 1) % 3], w = l[(s + 2) % 3];
  if (!(shortest > 0)) return 1;
  return std::clamp((u + w - shortest) / (2 * std::sqrt(u * w)), -1.0, 1.0);
}

double min_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return std::acos(min_angle_cos(a, b, c));
}

namespace {

// The current simplified mesh as a base complex (flips on a copy: the simplification goes on).
BaseComplex snapshot(const SurfaceMesh& simplified, const CollapseMap& collapsed,
                     const CreaseGraph& creases, const TriMesh& input, bool flip_edges) {
  SurfaceMesh sm = simplified;
  CollapseMap map = collapsed;
  BaseComplex base;
  if (flip_edges) base.flips = improve_by_flips(sm, &map, creases);
  sm.collect_garbage();
  auto ids = sm.property_map<VertexIndex, uint32_t>("v:input").first;
  base.mesh.positions.reserve(sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    base.input_vertex.push_back(ids[v]);
    base.mesh.positions.push_back(input.positions[ids[v]]);
  }
  for (auto f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (VertexIndex v : CGAL::vertices_around_face(sm.halfedge(f), sm)) t[k++] = uint32_t(v);
    base.mesh.triangles.push_back(t);
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = t[e], b = t[(e + 1) % 3];
      if (a < b && creases.is_crease(base.input_vertex[a], base.input_vertex[b]))
        base.crease_edges.push_back({a, b});
    }
  }
  map.extract(base.input_vertex, base.mesh.triangles, &base.param_face, &base.param_bary);
  return base;
}

}  // namespace

Result<std::vector<BaseComplex>> build_base_complexes(const TriMesh& input,
                                                      const std::vector<uint32_t>& targets,
                                                      bool flip_edges, double max_error,
                                                      double crease_angle_rad) {
  SurfaceMesh sm;
  auto [input_id, created] = sm.add_property_map<VertexIndex, uint32_t>("v:input", 0);
  (void)created;
  for (uint32_t v = 0; v < input.positions.size(); ++v) {
    const Vec3d& p = input.positions[v];
    input_id[sm.add_vertex(Point(p.x, p.y, p.z))] = v;
  }
  for (const Tri& t : input.triangles) {
    const auto f = sm.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2]));
    if (f == SurfaceMesh::null_face())
      return make_error(ErrorCode::kNonManifold, "input: not an oriented 2-manifold");
  }
  size_t vertices = sm.number_of_vertices();
  CollapseVisitor visitor;
  visitor.input_id = &input_id;
  visitor.vertices = &vertices;
  CollapseMap map(input.positions);
  visitor.map = &map;
  CreaseGraph creases(input, crease_angle_rad);
  visitor.creases = &creases;
  std::vector<uint8_t> border(input.positions.size(), 0);
  for (VertexIndex v : sm.vertices()) border[input_id[v]] = CGAL::is_border(v, sm) ? 1 : 0;
  const EndpointPlacement placement(&map, &input.positions, input_id, &border, &creases, max_error);
  std::vector<BaseComplex> bases;
  for (uint32_t target : targets) {
    const VertexCountStop stop{&vertices, target};
    SMS::edge_collapse(sm, stop,
                       CGAL::parameters::get_cost(SMS::LindstromTurk_cost<SurfaceMesh>())
                           .get_placement(placement)
                           .visitor(visitor));
    // The error bound may stop the simplification above several targets: one snapshot.
    if (!bases.empty() && bases.back().mesh.positions.size() == vertices)
      bases.push_back(bases.back());
    else
      bases.push_back(snapshot(sm, map, creases, input, flip_edges));
  }
  return bases;
}

}  // namespace srwave::remesh_detail
