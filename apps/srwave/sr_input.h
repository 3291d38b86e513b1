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

// Reads `path`; if it has subdivision connectivity it is used as it is, else it is remeshed
// with `options` (a progress bar on a terminal).
Result<SrInput> load_sr_input(const std::string& path, RemeshOptions options);

}  // namespace srwave::cli
