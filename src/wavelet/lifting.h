// The lifting loops: one pass over a level's rows, flat arrays only. Rows are independent (an
// odd vertex is predicted from even ones only), so a level runs in parallel and the result does
// not depend on the thread count. The regular Butterfly row, nearly every row of a real SR mesh,
// has its own branch with constant weights.
//
// A caller gets each row's prediction p and does what it wants with it: analysis subtracts it,
// synthesis adds it, the codec's reconstruction sets the row to its detail plus p, block by
// block (the same sum as synthesising afterwards, without a second pass over the level).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>

#include "srwave/wavelet.h"

namespace srwave::detail {

// Calls row(i, p) with the prediction p of odd row i (vertex first_odd + i) of `level`, for i
// in [begin, end), from the even entries of x.
template <class Row>
void predict_rows(const SrHierarchy& h, const Stencils& s, int level, const Vec3d* x,
                  uint32_t begin, uint32_t end, Row& row) {
  const LevelStencils& l = s.levels[level - 1];
  const std::array<uint32_t, 2>* parent = h.parent_edge.data() + (l.first_odd - h.vertex_count[0]);
  if (s.predictor == Predictor::kLazy) {
    for (uint32_t i = begin; i < end; ++i) row(i, 0.5 * (x[parent[i][0]] + x[parent[i][1]]));
    return;
  }
  const uint32_t* row_start = l.row_start.data();
  const uint16_t* row_shape = l.row_shape.data();
  const uint32_t* ids = l.extra_ids.data();
  for (uint32_t i = begin; i < end; ++i) {
    const uint32_t* e = ids + row_start[i];
    const Vec3d& xa = x[parent[i][0]];
    const Vec3d& xb = x[parent[i][1]];
    Vec3d p;
    if (row_shape[i] == 0) {
      p = 0.5 * (xa + xb) + 0.125 * (x[e[0]] + x[e[1]]) -
          0.0625 * ((x[e[2]] + x[e[3]]) + (x[e[4]] + x[e[5]]));
    } else {
      const StencilShape& shape = s.shapes[row_shape[i]];
      const double* w = s.weights.data() + shape.first_weight;
      p = shape.wa * xa + shape.wb * xb;
      for (uint32_t k = 0; k < shape.count; ++k) p += w[k] * x[e[k]];
    }
    row(i, p);
  }
}

// Calls block(begin, end) on consecutive ranges of at most kRowBlock of the n rows of a level,
// in parallel unless options.threads is 1.
inline constexpr uint32_t kRowBlock = 256;
template <class Block>
void for_each_row_block(uint32_t n, const LiftingOptions& options, Block&& block) {
  auto rows = [&](uint32_t begin, uint32_t end) {
    for (uint32_t b = begin; b < end; b += kRowBlock) block(b, std::min(end, b + kRowBlock));
  };
  constexpr uint32_t kGrain = 16384;
  if (options.threads == 1 || n < 2 * kGrain) {
    rows(0, n);
    return;
  }
  auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, kGrain),
                      [&](const tbb::blocked_range<uint32_t>& r) { rows(r.begin(), r.end()); });
  };
  if (options.threads > 1) {
    tbb::task_arena arena(options.threads);
    arena.execute(run);
  } else {
    run();
  }
}

}  // namespace srwave::detail
