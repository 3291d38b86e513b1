// build_patch_transform for callers that have just dropped a stencil table of the same
// hierarchy (the encoder's global analysis table), and the one-patch transform made from it.
#pragma once

#include "srwave/patch.h"

namespace srwave {

// The same transform as build_patch_transform(h, level, face_patch, rule), its stencil table
// written into the memory of `scratch` (contents discarded): a fresh table of that size costs
// its page faults again.
Result<PatchTransform> build_patch_transform(const SrHierarchy& h, int level,
                                             std::span<const uint32_t> face_patch, BorderRule rule,
                                             Stencils&& scratch);

// build_patch_transform in two steps, for callers that do something else meanwhile: the labels
// and every vertex's stream (cheap), then the stencil table, which writes `t.stencils` alone (so
// readers of the streams may run alongside), in the memory of `scratch`.
Result<PatchTransform> patch_transform_without_stencils(const SrHierarchy& h, int level,
                                                        std::span<const uint32_t> face_patch,
                                                        BorderRule rule);
void build_patch_stencils(const SrHierarchy& h, PatchTransform& t, Stencils&& scratch = {});

// The transform of one patch (every face of `level` in patch 0) made from `global`, the table
// build_stencils(h, Predictor::kButterfly) of the same hierarchy: one patch has no borders, so
// its rows are the whole mesh's (build_patch_transform's for one patch, equal member by member).
Result<PatchTransform> single_patch_transform(const SrHierarchy& h, int level, BorderRule rule,
                                              Stencils&& global);

}  // namespace srwave
