// Quality metrics between two triangle meshes of any connectivity: the symmetric surface
// distance (RMS, mean, max, Hausdorff, PSNR) of Metro / MESH, and the MSDM2 perceptual
// distortion of Lavoue (2011). Formulas, defaults and measured accuracy: docs/metrics.md.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "srwave/mesh.h"
#include "srwave/result.h"

namespace srwave {

// Checks that a mesh can be measured: at least one triangle of positive area, indices in range,
// finite coordinates. `name` prefixes the message ("REF: ...").
Status check_measurable_mesh(const TriMesh& mesh, const char* name);

// Closest-point and segment queries on a triangle soup (a bounding-volume hierarchy). Build once,
// query from any number of threads at the same time. Zero-area triangles are left out (they add no
// surface).
class SurfaceIndex {
 public:
  struct Hit {
    Vec3d point;          // closest point on the surface
    uint32_t face = 0;    // its triangle (index into the mesh's triangles)
    double distance = 0;  // |query - point|
  };

  static Result<SurfaceIndex> build(const TriMesh& mesh, const char* name = "mesh");
  SurfaceIndex(SurfaceIndex&&) noexcept;
  SurfaceIndex& operator=(SurfaceIndex&&) noexcept;
  ~SurfaceIndex();

  // The closest point of the surface. Ties: among triangles at the same (computed) distance, the
  // one with the smallest face id, whatever the tree's layout; a point on an edge or at a vertex
  // is computed the same way for every triangle sharing it, so such ties are exact.
  Hit closest(const Vec3d& query) const;
  // Same, with the distance to the hint's face as the starting bound (faster for nearby
  // queries, such as the previous hit on this surface); the answer is the same as without.
  Hit closest(const Vec3d& query, const Hit& hint) const;
  // The mesh faces that the segment from `from` to `to` crosses (closed triangles; a segment in a
  // triangle's plane does not cross it), at most `capacity` of them (any `capacity` of them when
  // more cross); returns how many were written to `faces`.
  size_t crossed_faces(const Vec3d& from, const Vec3d& to, uint32_t* faces, size_t capacity) const;

 private:
  struct Impl;
  explicit SurfaceIndex(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The closest point of triangle (a, b, c) to q, computed as SurfaceIndex computes it.
Vec3d closest_point_on_triangle(const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c);

// Default number of area samples per direction: kDefaultSamplesPerFace per triangle of the
// sampled mesh, at least kMinDefaultSamples. Measured to keep the RMS within 1 % of its converged
// value (docs/metrics.md, "Sampling density").
inline constexpr size_t kDefaultSamplesPerFace = 10;
inline constexpr size_t kMinDefaultSamples = 200'000;

struct DistanceOptions {
  size_t samples = 0;                // area samples per direction; 0: the default density above
  uint64_t seed = 1;                 // the result is a function of (meshes, samples, seed) only
  int threads = 0;                   // 0: all cores; the result does not depend on it
  bool sample_vertices = true;       // add every vertex as a sample for the max (Hausdorff)
  bool per_vertex_distance = false;  // fill DistanceReport::test_vertex_distance
};

// One direction, from the sampled surface X to the other surface Y.
struct DirectedDistance {
  double rms = 0;   // sqrt(1/area(X) * integral over X of d(x, Y)^2): the area samples
  double mean = 0;  // 1/area(X) * integral over X of d(x, Y): the area samples
  double max = 0;   // over area samples and (when sampled) the vertices of X
  size_t area_samples = 0;
  size_t vertex_samples = 0;
  double area = 0;  // area of X
};

struct DistanceReport {
  DirectedDistance ref_to_test;              // samples on REF, distances to TEST
  DirectedDistance test_to_ref;              // samples on TEST, distances to REF
  double rms = 0;                            // max of the two RMS
  double hausdorff = 0;                      // max of the two maxima
  double bbox_diagonal = 0;                  // of REF
  double psnr_db = 0;                        // 20 log10(bbox_diagonal / rms); +inf when rms == 0
  double rms_relative = 0;                   // rms / bbox_diagonal
  double hausdorff_relative = 0;             // hausdorff / bbox_diagonal
  std::vector<double> test_vertex_distance;  // per TEST vertex: distance to REF (on request)
};

// Vertex PSNR of TEST against REF, the same vertices in the same order (equal sizes): 20
// log10(diagonal / RMS of the vertex distances), +inf when they coincide (or are empty); the
// peak is `diagonal`, or REF's bounding box's. What the codec's --psnr target and "PSNR against
// the SR mesh" measure.
double vertex_psnr_db(std::span<const Vec3d> ref, std::span<const Vec3d> test, double diagonal);
double vertex_psnr_db(std::span<const Vec3d> ref, std::span<const Vec3d> test);

// Symmetric surface distance between REF and TEST (Aspert et al. 2002; Cignoni et al. 1998).
Result<DistanceReport> surface_distance(const TriMesh& ref, const TriMesh& test,
                                        const DistanceOptions& options = {});
// The same with the two meshes' indexes already built (by SurfaceIndex::build on them).
Result<DistanceReport> surface_distance(const TriMesh& ref, const SurfaceIndex& ref_index,
                                        const TriMesh& test, const SurfaceIndex& test_index,
                                        const DistanceOptions& options = {});
// The same with REF's index built (one reference against several meshes).
Result<DistanceReport> surface_distance(const TriMesh& ref, const SurfaceIndex& ref_index,
                                        const TriMesh& test, const DistanceOptions& options = {});

// The samples surface_distance draws on a mesh: `count` area-uniform points, stratified by
// triangle (triangle f gets round(count * cumulative area) steps), each triangle with its own
// random stream from (seed, f). Exposed for tests and for other callers that need the same points.
struct SurfaceSamples {
  std::vector<Vec3d> points;
  std::vector<uint32_t> face;  // triangle of each point
};
SurfaceSamples sample_surface(const TriMesh& mesh, size_t count, uint64_t seed);

// Per-vertex colour ramp used by the error maps: blue (0) - cyan - green - yellow - red (>= 1).
Rgb8 error_color(double t);

// MSDM2 (Lavoue 2011): multiscale curvature-statistics distortion, 0 for identical meshes and
// towards 1 for strong visible distortion. Lengths are fractions of the REF bounding-box diagonal.
struct MsdmOptions {
  std::vector<double> scales = {0.01, 0.015, 0.02};  // radii h of the statistics windows
  double curvature_radius = 0.005;  // ball of the curvature tensor (at least the 1-ring)
  double alpha = 0.4, beta = 0.4, gamma = 0.2;  // weights of curvature, contrast, structure
  double stabilizer = 1.0;  // K, on curvatures made dimensionless by the bbox diagonal
  int threads = 0;          // 0: all cores
  bool per_vertex = false;  // fill MsdmReport::test_vertex_distortion
};

struct MsdmReport {
  double msdm2 = 0;        // symmetric: mean of the two directions
  double ref_to_test = 0;  // statistics on TEST's vertices, REF curvature at their projection
  double test_to_ref = 0;  // the reverse
  std::vector<double> test_vertex_distortion;  // per TEST vertex, in [0, 1] (on request)
};

Result<MsdmReport> msdm2(const TriMesh& ref, const TriMesh& test, const MsdmOptions& options = {});

}  // namespace srwave
