// Steps of the segmentation shared between the files of src/segment (not public).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "srwave/result.h"
#include "srwave/segment.h"
#include "srwave/topology.h"
#include "srwave/vec3.h"

namespace srwave::segment_detail {

// The entry checks of a per-vertex input of h (`what`, in messages prefixed by `stage`): one
// value per vertex, finite from vertex `first` on.
Status check_vertex_values(const SrHierarchy& h, std::span<const Vec3d> values, uint32_t first,
                           const char* stage, const char* what);

// Undirected edges of a level: edge id of every halfedge, and the edge count.
struct EdgeIndex {
  std::vector<uint32_t> halfedge_edge;
  uint32_t edge_count = 0;
};
EdgeIndex index_edges(const Connectivity& c);

// Faces of level c grouped into edge-connected patches (steps 5 of segment.h).
struct Regions {
  std::vector<uint32_t> face_patch;
  std::vector<uint8_t> patch_cluster;
  std::vector<double> patch_roughness;
};
Regions grow_regions(const Connectivity& c, std::span<const double> vertex_roughness,
                     std::span<const uint8_t> vertex_cluster, std::span<const double> centres,
                     size_t min_patch_faces);

}  // namespace srwave::segment_detail
