// Loading what the codec commands take: an SR mesh as it is, or any manifold mesh remeshed.
#pragma once

#include <string>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/remesh.h"

namespace srwave::cli {

struct SrInput {
  TriMesh original;  // the file as read
  SrHierarchy hierarchy;
  std::vector<Vec3d> positions;  // hierarchy order
  bool remeshed = false;
  double seconds_read = 0, seconds_detect = 0, seconds_remesh = 0;
};

// The base size the codec asks the remesher for when the user gives none: every base vertex
// costs about 5 bytes in the file (Draco, 12 bits), so a small base with more levels codes far
// better than the remesher's own default (chosen for the remeshing error alone): V / 64 within
// [64, 512] (fandisk: 101 vertices, 5 levels, 80.8 dB, against 1200 vertices, 3 levels, 78.4 dB).
uint32_t codec_base_vertices(size_t input_vertices);

// Reads `path`; if it has subdivision connectivity it is used as it is, else it is remeshed
// with `options` (base size codec_base_vertices when 0; a progress bar on a terminal).
Result<SrInput> load_sr_input(const std::string& path, RemeshOptions options);

}  // namespace srwave::cli
