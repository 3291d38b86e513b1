// Stages of the remesher, shared between its translation units (not a public API).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/metrics.h"
#include "srwave/remesh.h"

namespace srwave::remesh_detail {

// Smallest angle of triangle (a, b, c) in radians (0 when degenerate).
double min_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c);
// Its cosine (1 when degenerate), cheaper.
double min_angle_cos(const Vec3d& a, const Vec3d& b, const Vec3d& c);

// The orientation check of the report: triangle (a, b, c) is flipped when its normal points
// against the normal of the input face closest to its centroid. Used by the refinement's repair
// and by the evaluation, so both count the same faces.
// `hint` (may be null): a previous nearby hit, updated (queries in mesh order are much faster).
struct HitHint {
  SurfaceIndex::Hit hit;
  bool valid = false;
};
bool flipped_against_input(const Vec3d& a, const Vec3d& b, const Vec3d& c, const TriMesh& input,
                           const SurfaceIndex& index, HitHint* hint = nullptr);

struct BaseComplex {
  TriMesh mesh;                        // its positions are input positions
  std::vector<uint32_t> input_vertex;  // the input vertex each base vertex is
  uint32_t flips = 0;
  // MAPS parameterisation: per input vertex, the base face it lies over (kNoIndex if lost) and
  // its barycentric coordinates there (corner order of that face).
  std::vector<uint32_t> param_face;
  std::vector<Vec3d> param_bary;
  // Base edges (a < b) along the input's creases (RemeshOptions::crease_angle_degrees).
  std::vector<std::array<uint32_t, 2>> crease_edges;
};

// Topology-preserving half-edge collapses down to each of `targets` (decreasing vertex counts) in
// turn, one base complex (after angle-raising flips) per target. A collapse that would leave an
// input vertex farther than `max_error` from the simplified surface is not made (infinity: no
// bound), so a target may not be reached. With a crease angle (radians; 0: none), input edges
// whose faces bend by more than it are creases: a crease vertex is removed only along its crease,
// crease corners and ends never, so each crease stays a chain of base edges (crease_edges).
Result<std::vector<BaseComplex>> build_base_complexes(const TriMesh& input,
                                                      const std::vector<uint32_t>& targets,
                                                      bool flip_edges, double max_error,
                                                      double crease_angle_rad = 0);

// The input surface cut into regions, one per base triangle: input face f belongs to the base
// triangle its centroid projects to. A new vertex may pierce the input only in the regions of the
// base triangles that share a vertex with the base triangles it descends from.
struct Regions {
  std::vector<uint32_t> face_region;  // per input face: a base face
  uint32_t words = 0;                 // 64-bit words per mask
  std::vector<uint64_t> masks;        // per base face: base faces sharing a vertex with it

  const uint64_t* mask(uint32_t base_face) const {
    return masks.data() + size_t{words} * base_face;
  }
};
// With `side` (per base face: the region between creases it lies in; empty: one), the masks hold
// only base faces of the same side: a new vertex never pierces the input across a crease.
Regions assign_regions(const TriMesh& input, const TriMesh& base, const SurfaceIndex& base_index,
                       const std::vector<uint32_t>& side = {});
// Per base face: its side, the edge-connected component of the base faces that crossing no
// crease edge reaches (numbered in face order).
std::vector<uint32_t> crease_sides(const TriMesh& base,
                                   const std::vector<std::array<uint32_t, 2>>& crease_edges);

// Line queries on the input surface, through the input's SurfaceIndex (read-only, thread-safe).
class PiercingIndex {
 public:
  // `param_mesh` (may be null): the input drawn on the base by the parameterisation.
  PiercingIndex(const TriMesh& input, const Regions& regions, const SurfaceIndex& input_index,
                const TriMesh* param_mesh = nullptr);
  ~PiercingIndex();
  // The piercing of the line p + t n nearest to p with |t| <= reach, on an input face that faces
  // along n and lies in the allowed regions of base faces base_a and base_b; with a parameter
  // mesh, also with its parameter point within param_radius of `param` (the vertex's own).
  bool pierce(const Vec3d& p, const Vec3d& n, double reach, uint32_t base_a, uint32_t base_b,
              double* t, const Vec3d* param = nullptr, double param_radius = 0) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct RefineInput {
  const SrHierarchy* hierarchy = nullptr;
  const TriMesh* base = nullptr;
  const PiercingIndex* piercing = nullptr;
  const SurfaceIndex* input_index = nullptr;
  const TriMesh* input = nullptr;
  const RemeshOptions* options = nullptr;
  // The input drawn on the base by the parameterisation (input triangles, each vertex at its
  // parameter point) and its index; null: closest input points instead of parameter points.
  const TriMesh* param_mesh = nullptr;
  const SurfaceIndex* param_index = nullptr;
  // Base edges along creases (BaseComplex::crease_edges): with the parameterisation, the new
  // vertices on them and on their halves go to their parameter points, which lie on the crease.
  const std::vector<std::array<uint32_t, 2>>* crease_edges = nullptr;
  std::function<void(double)> progress;  // fraction of the refinement done
};
struct Refined {
  std::vector<Vec3d> positions;
  std::vector<RemeshLevelReport> levels;
  size_t finest_flipped = 0;  // flipped_against_input on the finest level (the report's figure)
};
// Level by level: Butterfly prediction, piercing along the predicted normal, fold repair.
Refined refine(const RefineInput& in);

// Feature capture (capture.cpp), after the finest level's repairs: each input vertex farther
// from the SR surface than kCaptureEdges mean edge lengths of the nearest face (measured before
// any capture), farthest first, moves the nearest of the finest level's new vertices around
// that face (unmoved, at most kCaptureTries of them) onto itself and that vertex's unmoved new
// neighbours to their closest input points, unless a move before has come within that distance
// of it; a move is kept only if no face around them reverses, falls below min_angle_rad or
// points against the input (flipped_against_input). `faces`: the finest level's.
inline constexpr double kCaptureEdges = 0.5;
inline constexpr size_t kCaptureTries = 8;
struct Captured {
  uint32_t vertices = 0;                // moved onto input vertices
  std::vector<uint32_t> changed_faces;  // the faces around those and their moved neighbours
};
Captured capture_missed_features(const SrHierarchy& h, const TriMesh& input,
                                 const SurfaceIndex& input_index, const std::vector<Tri>& faces,
                                 std::vector<Vec3d>& x, double min_angle_rad);

}  // namespace srwave::remesh_detail
