// The segmentation pipeline (segment.h) and the fine projection of face labels.
// Based on: C. Roudet 2010, sections 3.3 and 4 (fine projection: "the four children facets
// associated to each coarse triangle are assigned the same cluster and region number").
#include <fmt/format.h>

#include <algorithm>

#include "segment_internal.h"

namespace srwave {

Status segment_detail::check_vertex_values(const SrHierarchy& h, std::span<const Vec3d> values,
                                           uint32_t first, const char* stage, const char* what) {
  if (values.size() != h.total_vertex_count())
    return make_error(ErrorCode::kInvalidMesh,
                      fmt::format("{}: {} {}s for a hierarchy of {} vertices", stage, values.size(),
                                  what, h.total_vertex_count()));
  for (size_t v = first; v < values.size(); ++v)
    if (!is_finite(values[v]))
      return make_error(ErrorCode::kInvalidMesh,
                        fmt::format("{}: {} of vertex {} is not finite", stage, what, v));
  return Ok{};
}

Result<Segmentation> segment(const SrHierarchy& h, std::span<const Vec3d> coefficients,
                             const SegmentOptions& options) {
  const int finest = h.levels();
  if (finest < 1)
    return make_error(ErrorCode::kNotSemiRegular,
                      "segmentation needs at least one level of subdivision above the base mesh");
  const int level = options.level < 0 ? std::max(finest - 3, 0) : options.level;
  if (level > finest - 1)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("segmentation level {} out of range: the mesh has {} level(s) "
                                  "above its base, so the level must be in [0, {}]",
                                  level, finest, finest - 1));
  if (options.clusters < 1 || options.clusters > kMaxClusters)
    return make_error(
        ErrorCode::kInvalidArgument,
        fmt::format("clusters must be in [1, {}], got {}", kMaxClusters, options.clusters));
  if (!(options.clamp_sigmas > 0) || options.max_kmeans_iterations < 1)
    return make_error(ErrorCode::kInvalidArgument,
                      "clamp_sigmas must be positive and max_kmeans_iterations at least 1");
  SRWAVE_TRY(segment_detail::check_vertex_values(h, coefficients, h.vertex_count[level],
                                                 "segmentation", "coefficient"));
  const uint32_t vertices = h.vertex_count[level];
  if (static_cast<uint32_t>(options.clusters) > vertices)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("{} clusters for the {} vertices of level {}", options.clusters,
                                  vertices, level));

  Segmentation s;
  s.level = level;
  s.clusters = options.clusters;
  const std::vector<double> raw =
      raw_vertex_roughness(h, coefficients, level, options.include_face_interiors);
  s.vertex_roughness = gaussian_normalize(raw, options.clamp_sigmas, &s.clamp_low, &s.clamp_high);
  KMeansResult km = kmeans_1d(s.vertex_roughness, options.clusters, options.max_kmeans_iterations);
  s.vertex_cluster = std::move(km.label);
  s.cluster_centres = std::move(km.centres);

  Connectivity coarse;
  for_each_level(h, level, [&](int j, const Connectivity& c) {
    if (j == level) coarse = c;
  });
  segment_detail::Regions regions = segment_detail::grow_regions(
      coarse, s.vertex_roughness, s.vertex_cluster, s.cluster_centres, options.min_patch_faces);
  s.face_patch = std::move(regions.face_patch);
  s.patch_cluster = std::move(regions.patch_cluster);
  s.patch_roughness = std::move(regions.patch_roughness);
  return s;
}

std::vector<uint32_t> project_face_labels(const SrHierarchy& h, int from,
                                          std::span<const uint32_t> labels, int to) {
  if (from < 0 || from > to || to > h.levels() || labels.size() != h.face_count[from]) return {};
  // Children of face f of level j are 4f..4f+3 of level j + 1, so the ancestor is a shift.
  const int shift = 2 * (to - from);
  std::vector<uint32_t> out(h.face_count[to]);
  for (size_t f = 0; f < out.size(); ++f) out[f] = labels[f >> shift];
  return out;
}

}  // namespace srwave
