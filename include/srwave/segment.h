// Wavelet-based roughness segmentation of an SR mesh into patches on a coarse level c.
//
// Based on: C. Roudet, "A region-based progressive coding of semi-regular 3D meshes for
// view-dependent transmission", 2010, sections 3.3 and 4 (roughness as the "fine averaging
// association" of 2^d-weighted wavelet norms, Gaussian normalisation, K-means, region growing,
// fine projection); region growing after G. Lavoue, F. Dupont, A. Baskurt, "A new CAD mesh
// segmentation method, based on curvature tensor analysis", Computer-Aided Design 37, 2005.
//
// Pipeline (docs/segmentation.md has the details and the reasons):
//   1. roughness of every edge e of level c = mean of 2^d |w| over the coefficient of e (d = 0,
//      the odd vertex of level c + 1 on e) and the coefficients of all its descendant halves in
//      the finer levels (d = 1, 2, ... down to the finest level);
//   2. roughness of a vertex of level c = mean over its incident edges;
//   3. Gaussian normalisation: clamp to mean +- 1.96 sigma (within the data range), scale to [0,
//   1];
//   4. 1-D K-means, centres initialised at the quantiles (i + 1/2) / k, cluster 0 = smoothest;
//   5. region growing over the faces of level c into edge-connected patches of one cluster,
//      seeded by faces whose three vertices share a cluster; mixed faces join the most similar
//      neighbouring patch; patches under min_patch_faces merge into the most similar neighbour.
// Every step is deterministic (no randomness, no dependence on thread count).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "srwave/creases.h"
#include "srwave/hierarchy.h"
#include "srwave/result.h"
#include "srwave/vec3.h"

namespace srwave {

inline constexpr int kMaxClusters = 32;

struct SegmentOptions {
  // Coarse level c to segment, in [0, J - 1]. -1: automatic, max(J - 3, 0), the level that
  // leaves three finer levels of coefficients, as in the paper's figures.
  int level = -1;
  int clusters = 2;  // K-means k, in [1, kMaxClusters]
  // Patches with fewer faces of level c than this merge into their most similar neighbour
  // (0 or 1: no merging). A patch with no neighbour (a whole small component) stays.
  size_t min_patch_faces = 16;
  // false (the paper's Fig. 9): an edge averages only its own descendant halves, so coefficients
  // strictly inside a face of level c are not used. true: those interior coefficients also count
  // for each of the three edges of their level-c face.
  bool include_face_interiors = false;
  double clamp_sigmas = 1.96;  // Gaussian normalisation: keep mean +- this many sigma (95 %)
  int max_kmeans_iterations = 100;
};

struct Segmentation {
  int level = 0;  // coarse level c that was segmented
  int clusters = 2;
  std::vector<uint32_t> face_patch;      // per face of level c: patch id (0..patch_count-1)
  std::vector<uint8_t> patch_cluster;    // per patch: cluster (0 = smoothest)
  std::vector<double> vertex_roughness;  // per vertex of level c, normalised to [0,1]
  std::vector<uint8_t> vertex_cluster;   // per vertex of level c

  // Extras for reports (not needed by the patch stage).
  std::vector<double> cluster_centres;   // per cluster, ascending, in normalised units
  std::vector<double> patch_roughness;   // per patch: mean over its faces of the face roughness
                                         // (mean of the face's three vertex_roughness values)
  double clamp_low = 0, clamp_high = 0;  // raw roughness mapped to 0 and 1

  uint32_t patch_count() const { return static_cast<uint32_t>(patch_cluster.size()); }
  // Cluster of face f of level c.
  uint8_t face_cluster(uint32_t f) const { return patch_cluster[face_patch[f]]; }
};

// Segments the coarse level of `h`. `coefficients` is the output of a full analysis
// ([base positions | coefficients], indexed by hierarchy vertex id); only the coefficients of
// levels > c are read. Errors: kInvalidArgument for a bad option or level out of range,
// kNotSemiRegular for a hierarchy without levels, kInvalidMesh for a wrong-sized or non-finite
// coefficient array.
Result<Segmentation> segment(const SrHierarchy& h, std::span<const Vec3d> coefficients,
                             const SegmentOptions& options = {});

// Fine projection: labels of the faces of level `to` (>= from) from labels of the faces of level
// `from` (children inherit: face f of level `to` descends from face f / 4^(to - from)).
// Precondition: 0 <= from <= to <= J and labels.size() == face_count[from]; else returns {}.
std::vector<uint32_t> project_face_labels(const SrHierarchy& h, int from,
                                          std::span<const uint32_t> labels, int to);

// Patches between creases (src/segment/creases.cpp), the alternative to the roughness
// segmentation for piecewise smooth (CAD) surfaces: a base edge is a crease when at least half of
// the finest-level edges along it bend (the angle between their two faces' normals) by more than
// `crease_angle_degrees`, and the patches are the base faces connected across edges that are no
// crease (level 0, one cluster; a surface with no crease is one patch). Errors: kNotSemiRegular
// without levels, kInvalidMesh for a wrong-sized or non-finite position array,
// kInvalidArgument for an angle outside (0, 180).
Result<Segmentation> segment_by_creases(const SrHierarchy& h, std::span<const Vec3d> positions,
                                        double crease_angle_degrees);
// The automatic crease angle of an SR mesh (EncodeOptions::crease_angle_degrees < 0):
// kAutoCreaseAngle when its crease base edges at that angle are at least kMinAutoCreaseEdges,
// with at most kMaxAutoCreaseBaseEnds crease ends per crease base edge (the crease chains that a
// remeshing with creases leaves along a CAD part's creases end rarely; the few sharp base edges
// of an organic SR mesh lie apart), else 0 (the roughness segmentation). Corners do not count
// here: a base edge spans several input edges, so a box's creases are single base edges between
// corners. Measured at 45 degrees (ends / crease base edges: `srwave encode MESH -o x.srw --bpv 16
// --sr-output sr.ply`, then `srwave segment sr.ply -o seg.ply --creases 45 --json`,
// "crease_ends" / "crease_base_edges"), the samples remeshed by default:
// the CGAL CAD parts 0-0.21 (fandisk 2 / 92, blade 4 / 19, couplingdown 50 / 353, cheese 1 /
// 1383, anchor, pinion, joint, cube-meshed 0), the organic ones 0.86 and more (camel as it is
// 65 / 76, lion-head 16 / 14, elephant 33 / 20, camel remeshed 10 / 5) or none (armadillo,
// bunny00).
inline constexpr double kMaxAutoCreaseBaseEnds = 0.3;
double automatic_crease_angle(const SrHierarchy& h, std::span<const Vec3d> positions);
// The base edges (each once, in the order of its first halfedge; a < b) into `edges` and, per
// edge, whether it is a crease as above (boundary edges never; all 0 for a non-positive angle).
// Errors as segment_by_creases, but for the angle.
Result<std::vector<uint8_t>> crease_base_edges(const SrHierarchy& h,
                                               std::span<const Vec3d> positions,
                                               double crease_angle_degrees,
                                               std::vector<std::array<uint32_t, 2>>* edges);

// ---- The steps, exposed for tests and experiments. ----

// Raw (unnormalised) roughness of every vertex of level c (step 1 and 2). Preconditions as segment.
std::vector<double> raw_vertex_roughness(const SrHierarchy& h, std::span<const Vec3d> coefficients,
                                         int level, bool include_face_interiors = false);

// Step 3: clamps to [max(min, mean - z sigma), min(max, mean + z sigma)] and maps that to [0, 1]
// (all zeros when the range is empty). Writes the bounds when asked.
std::vector<double> gaussian_normalize(std::span<const double> values, double z = 1.96,
                                       double* low = nullptr, double* high = nullptr);

// Step 4: Lloyd's 1-D K-means. Centres start at the (i + 1/2) / k quantiles of the sorted values;
// a value joins the nearest centre (ties: the lower one); an emptied cluster keeps its centre.
// Labels are renumbered so centres ascend (0 = smallest).
struct KMeansResult {
  std::vector<uint8_t> label;
  std::vector<double> centres;
  int iterations = 0;
};
KMeansResult kmeans_1d(std::span<const double> values, int k, int max_iterations = 100);

}  // namespace srwave
