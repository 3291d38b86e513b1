// Semi-regular remeshing: an irregular triangle mesh -> a normal-mesh-like SR mesh.
//
// Based on: I. Guskov, K. Vidimce, W. Sweldens, P. Schroeder, "Normal meshes", SIGGRAPH 2000
// (base complex by edge collapses, Butterfly prediction, then piercing the original surface along
// the normal of the predicted surface, parametric fallback where no valid piercing exists);
// P. Lindstrom, G. Turk, "Fast and memory efficient polygonal simplification", IEEE Vis 1998 (the
// collapse costs); A. Lee, W. Sweldens, P. Schroeder, L. Cowsar, D. Dobkin, "MAPS: Multiresolution
// Adaptive Parameterization of Surfaces", SIGGRAPH 1998 (the parameterisation built during the
// collapses). Stages, choices and measured results: docs/remesh.md.
//
// The base complex is a topology-preserving simplification whose vertices are input vertices
// (half-edge collapses), improved by angle-raising edge flips. During the collapses every input
// vertex gets a parameter point on the base (MAPS: conformal flattening of each removed vertex's
// 1-ring); the input faces over each base triangle are its region. A new vertex may only pierce
// the input inside the regions of the base triangles around its parent edge, within a distance
// bound, on a face facing the same way and (levels 1-3) near its own parameter point, its dyadic
// point in its base triangle. Otherwise it goes to the input point of that parameter point
// (non-normal coefficient). Faces pointing against the input (normal opposite to the input face
// closest to the centroid, the report's check) or collapsing to slivers are repaired by moving
// their new vertices to their parameter points (levels 1-3; finer levels: closest points,
// tangential relaxation, parent-edge midpoints), and what is left by untangling: each vertex of
// such a face moves to the point of its star's kernel farthest from the star's edges, in the
// input's tangent plane, pierced back onto the input along the input normal (per level, the base
// first).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/mesh.h"
#include "srwave/metrics.h"
#include "srwave/result.h"

namespace srwave {

inline constexpr uint32_t kDefaultBaseVertices = 300;
inline constexpr double kMaxDensity = 64;
// With automatic levels, a base that fails the acceptance test only on the quick PSNR is refined
// once more with one level more, if its SR mesh then stays within this many times the input
// vertex count: creases and other sharp features lose half their error per level.
inline constexpr double kMaxExtraLevelDensity = 32;
inline constexpr double kDefaultBaseMaxError = 0.005;  // RemeshOptions::base_max_error
// Area samples per direction for the remeshing error when the metrics default (10 per face of
// the sampled mesh) would be larger: keeps large outputs' evaluation within seconds
// (docs/remesh.md, "Evaluation accuracy").
inline constexpr size_t kLargeOutputSamples = 2'000'000;

struct RemeshOptions {
  int levels = 0;              // 0: automatic, see density and min_levels
  uint32_t base_vertices = 0;  // 0: automatic, see accept_*
  // Automatic levels: the fewest (at least min_levels) that make the SR mesh at least `density`
  // times as dense as the input (vertex counts): the remeshing error floor falls with density.
  double density = 4;
  int min_levels = 3;
  // Automatic base size: bases of K, 1.41K, 2K, 2.83K, ... vertices (K = kDefaultBaseVertices; up
  // to a quarter of the input, which is the last candidate) are refined from the smallest up until
  // one passes: no flipped face, at least accept_normal_share normal coefficients and a quick PSNR
  // (RemeshReport::check_psnr_db) of at least accept_check_psnr_db; else the best one tried.
  // With explicit levels, bases whose SR mesh would exceed kMaxDensity times the input vertex
  // count are skipped; with automatic levels, one more level may be tried on a base
  // (kMaxExtraLevelDensity).
  double accept_normal_share = 0.9;
  double accept_check_psnr_db = 78;
  // No collapse of the base complex may leave an input vertex farther than this fraction of the
  // bbox diagonal from the simplified surface (0: no bound; < 0: kDefaultBaseMaxError with the
  // automatic size, no bound with an explicit base_vertices, which is then met exactly), so a
  // base may stay above its target size where thin parts (a tail, an ear) need vertices: normal
  // piercing cannot bring back a feature the base misses.
  double base_max_error = -1;
  // Piercing search along the normal: at most this many parent-edge lengths either side.
  double max_normal_distance = 1.0;
  // A piercing is valid only where its parameter point (MAPS parameterisation of the input over
  // the base) is within this many parent-edge lengths (in the parameter domain) of the new
  // vertex's own: the hit belongs to the part of the input over the vertex, not to another sheet
  // or a neighbour's feature. <= 0: no such check.
  double param_radius = 2.0;
  // A triangle whose smallest angle falls below this (where the prediction's does not) is
  // repaired like a folded one.
  double min_angle_degrees = 1.0;
  // Creases: input edges whose two faces' normals differ by more than this many degrees (0: no
  // creases; negative, the default: automatic_crease_angle of the input, include/srwave/
  // creases.h: kAutoCreaseAngle on piecewise smooth (CAD) meshes, none on scans and organic
  // shapes). The base complex then keeps each crease as a chain of base edges (a crease vertex
  // is removed only along its crease, its corners and ends never), the parameterisation keeps the
  // crease on those edges, and the new vertices on them go to the crease itself (their parameter
  // points) and stay there; the others pierce only the input on their side of closed creases.
  // Not for meshes with many short sharp edges (scans): it pins the base there. With the
  // codec's crease patches (EncodeOptions::crease_angle_degrees) the transform then predicts
  // along the creases and never across them (docs/remesh.md, "Creases").
  double crease_angle_degrees = -1;
  bool flip_base_edges = true;  // raise the base triangles' angles by edge flips
  // Finest-level vertices move onto input vertices the SR surface misses by more than half an
  // edge (thin fins and spikes: camel's mouth), where the faces around them keep facing the input.
  bool capture_features = true;
  bool evaluate = true;  // measure the distance to the input and the coefficient shares
  // Area samples per direction for the distance; 0: the metrics default, at most
  // kLargeOutputSamples.
  size_t error_samples = 0;
  int threads = 0;  // 0: all cores
  // Called with a stage name and the fraction done (0..1) of the whole run; may be empty.
  std::function<void(const char* stage, double fraction)> progress;
};

struct AngleStatistics {
  double min_degrees = 0, mean_degrees = 0;
  double share_below_10 = 0;  // share of triangles with smallest angle < 10 degrees
  double share_below_1 = 0;
};

struct RemeshStageTimes {  // wall-clock seconds
  double validate = 0, base = 0, regions = 0, refine = 0, check = 0, evaluate = 0, total = 0;
  // regions, refine and check: summed over the base sizes tried
};

struct RemeshLevelReport {
  int level = 0;
  uint32_t odd = 0;
  uint32_t pierced = 0;        // placed along the predicted normal on the input surface
  uint32_t closest_point = 0;  // fallback: the closest input point (non-normal)
  uint32_t edge_midpoint = 0;  // fold repair: the parent edge's midpoint (non-normal)
  uint32_t relaxed = 0;  // orientation repair: relaxed tangentially, then projected (non-normal)
  // feature capture: moved onto an input vertex the level's surface missed (non-normal; also
  // counted above by their first placement)
  uint32_t captured = 0;
};

// One base size the automatic choice refined (RemeshOptions::accept_*).
struct RemeshTrial {
  uint32_t base_vertices = 0;
  int levels = 0;
  size_t flipped_faces = 0;
  double normal_share = 0;
  double check_psnr_db = 0;  // NaN where not measured (flipped faces or too few normal ones)
};

struct RemeshReport {
  uint32_t input_vertices = 0, input_faces = 0;
  uint32_t base_vertices = 0, base_faces = 0;
  uint32_t base_flips = 0;
  double base_error = 0;            // max distance of an input vertex to the base, / bbox diagonal
  double crease_angle_degrees = 0;  // the creases kept (after the automatic choice; 0: none)
  int levels = 0;
  uint32_t sr_vertices = 0, sr_faces = 0;
  std::vector<RemeshLevelReport> level_reports;
  // Under the unlifted Butterfly analysis of the output: share of odd vertices whose coefficient
  // has no tangential part (|tangential| <= 1e-9 bbox diagonal), and the normal energy share.
  double normal_share = 0, normal_energy_share = 0;
  // Quick two-sided error for the automatic base size: 200k area samples of the input against
  // the SR mesh, at most 200k SR vertices against the input; the larger RMS distance as a PSNR
  // (bbox diagonal peak). Cheaper than `distance`, and computed without the evaluation too;
  // NaN where not needed (explicit base size, or the trial fails on flips or normal share).
  double check_psnr_db = 0;
  std::vector<RemeshTrial> trials;  // automatic base size: each size refined, smallest first
  DistanceReport distance;          // input = REF, SR mesh = TEST (when evaluated)
  AngleStatistics base_angles, sr_angles;
  size_t flipped_faces = 0;     // normal opposite to the input's at the closest point
  size_t degenerate_faces = 0;  // zero area or smallest angle < 0.01 degree
  RemeshStageTimes seconds;
};

struct RemeshResult {
  SrHierarchy hierarchy;
  std::vector<Vec3d> positions;  // hierarchy order, coarse to fine
  TriMesh base;                  // the base complex
  RemeshReport report;
};

// Remeshes a manifold, oriented triangle mesh (boundaries, any genus and several components
// allowed). Fails with a one-line error on non-manifold or degenerate input (kNonManifold,
// kInvalidMesh) and on bad options (kInvalidArgument).
Result<RemeshResult> remesh(const TriMesh& input, const RemeshOptions& options = {},
                            const std::string& name = "input");

// Smallest-angle statistics of a triangle mesh.
AngleStatistics angle_statistics(const TriMesh& mesh);

}  // namespace srwave
