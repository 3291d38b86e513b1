// build_patch_transform for callers that have just dropped a stencil table of the same
// hierarchy (the encoder's global analysis table).
#pragma once

#include "srwave/patch.h"

namespace srwave {

// The same transform as build_patch_transform(h, level, face_patch, rule), its stencil table
// written into the memory of `scratch` (contents discarded): a fresh table of that size costs
// its page faults again.
Result<PatchTransform> build_patch_transform(const SrHierarchy& h, int level,
                                             std::span<const uint32_t> face_patch, BorderRule rule,
                                             Stencils&& scratch);

}  // namespace srwave
