// Local frames as the codec uses them, and the level-by-level reconstruction shared by the
// encoder (closed loop at full rate) and the decoder.
//
// Frames come from the reconstruction of the coarser levels, never from the original, so the
// decoder recomputes them exactly (Khodakovsky et al. 2000 do the same). One exception keeps
// patches independent: a border vertex of level j > c + 1 lies on a border edge whose two faces
// belong to two patches, so its normal would depend on the neighbouring patch. Its normal is
// instead that of its anchor, the odd vertex of level c + 1 on the level-c edge it descends from
// (whose frame uses level-c faces: global data); the tangent is still its own parent edge.
//
// The frames are those of local_frames (wavelet.h), computed with the same operations in the
// same order, so the results are identical to the last bit; but no frame array is built: the
// normals are summed into the level's own (not yet synthesised) entries of the data array and
// each frame is made where it is used.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "hierarchy/fresh_array.h"
#include "srwave/hierarchy.h"
#include "srwave/patch.h"
#include "srwave/wavelet.h"
#include "wavelet/lifting.h"

namespace srwave::codec {

namespace detail {
template <class Visit>
void visit_children(const SrHierarchy& h, int j, int level, uint32_t f, const Tri& t,
                    Visit& visit) {
  if (j == level) {
    visit(f, t);
    return;
  }
  const uint32_t* m = h.edge_vertex[j].data() + 3 * size_t{f};
  const uint32_t c = 4 * f;  // fits: faces of any level number at most kMaxFaces = 2^31
  const Tri children[4] = {
      {t[0], m[0], m[2]}, {m[0], t[1], m[1]}, {m[2], m[1], t[2]}, {m[0], m[1], m[2]}};
  for (uint32_t i = 0; i < 4; ++i) {
    if (j + 1 == level)  // the last step without a call per face
      visit(c + i, children[i]);
    else
      visit_children(h, j + 1, level, c + i, children[i], visit);
  }
}
}  // namespace detail

// Calls visit(f, corners) for every face f of `level` in id order, walking the canonical
// children (hierarchy.h) down from each base face: the faces of level_triangles without the array.
template <class Visit>
void for_each_face(const SrHierarchy& h, int level, Visit&& visit) {
  for (uint32_t f = 0; f < h.base_triangles.size(); ++f)
    detail::visit_children(h, 0, level, f, h.base_triangles[f], visit);
}

// The frame of an odd vertex from its normal n and its parent edge b - a (local_frames' rule).
inline LocalFrame frame_from(const Vec3d& n, const Vec3d& edge) {
  Vec3d t = normalized(edge - dot(edge, n) * n);
  if (squared_norm(t) == 0)
    t = normalized(cross(n, std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}));
  return {n, t, cross(n, t)};
}

class CodecFrames {
 public:
  CodecFrames(const SrHierarchy& h, const PatchTransform& transform);

  // The frames of the odd vertices of `level`, in two steps. sum_normals sets data[v] of every
  // odd vertex v of the level to the sum of the area-weighted normals of the faces of level - 1
  // on its parent edge (from the entries of levels < level); frame(level, v, data) then makes
  // v's frame from it. Call for levels 1..J in order (level c + 1 records the anchors' normals);
  // frame() may run in parallel over the vertices of a level.
  // `zeroed`: the level's entries are zero already (no pass of zeros first).
  void sum_normals(int level, std::span<Vec3d> data, bool zeroed = false) const;
  // The level whose frames record the anchors' normals: all of its frames are needed.
  int anchor_level() const { return c_ + 1; }
  LocalFrame frame(int level, uint32_t v, std::span<const Vec3d> data) {
    const auto& [a, b] = h_.parent(v);
    const Vec3d edge = data[b] - data[a];
    if (level >= c_ + 2 && anchor_.size()) {
      const uint32_t anchor = anchor_[v - h_.first_odd(c_ + 2)];
      if (anchor) return frame_from(anchor_normal_[anchor - 1 - anchor_first_], edge);
    }
    const Vec3d n = normalized(data[v]);
    if (level == c_ + 1) anchor_normal_[v - anchor_first_] = n;
    return frame_from(n, edge);
  }
  // frame() of v and v + 1 into f[0], f[1]. With SSE2 in two lanes where neither vertex takes
  // an anchor's normal or records one and neither tangent is degenerate: each lane does the
  // scalar operations in the same order, so the same bits, with half the square roots and
  // divisions (whose latency bounds the scalar frame).
  void frame_pair(int level, uint32_t v, std::span<const Vec3d> data, LocalFrame f[2]) {
#if defined(__SSE2__)
    if (level != c_ + 1 &&
        (level < c_ + 2 || !anchor_.size() ||
         (!anchor_[v - h_.first_odd(c_ + 2)] && !anchor_[v + 1 - h_.first_odd(c_ + 2)])) &&
        frame_pair_sse2(v, data, f))
      return;
#endif
    f[0] = frame(level, v, data);
    f[1] = frame(level, v + 1, data);
  }

 private:
#if defined(__SSE2__)
  // Lanes: v, v + 1. False (nothing written) if a tangent is degenerate.
  bool frame_pair_sse2(uint32_t v, std::span<const Vec3d> data, LocalFrame f[2]) const {
    const Vec3d &m0 = data[v], &m1 = data[v + 1];
    const auto& [a0, b0] = h_.parent(v);
    const auto& [a1, b1] = h_.parent(v + 1);
    auto lanes = [](double lo, double hi) { return _mm_set_pd(hi, lo); };
    auto dot = [](__m128d x0, __m128d y0, __m128d z0, __m128d x1, __m128d y1, __m128d z1) {
      return _mm_add_pd(_mm_add_pd(_mm_mul_pd(x0, x1), _mm_mul_pd(y0, y1)), _mm_mul_pd(z0, z1));
    };
    // normalized(): a * (1 / |a|) where |a| > 0, else zero.
    auto normalize = [&](__m128d& x, __m128d& y, __m128d& z) {
      const __m128d len = _mm_sqrt_pd(dot(x, y, z, x, y, z));
      const __m128d inv = _mm_div_pd(_mm_set1_pd(1.0), len);
      const __m128d keep = _mm_cmpgt_pd(len, _mm_setzero_pd());
      x = _mm_and_pd(_mm_mul_pd(x, inv), keep);
      y = _mm_and_pd(_mm_mul_pd(y, inv), keep);
      z = _mm_and_pd(_mm_mul_pd(z, inv), keep);
    };
    __m128d nx = lanes(m0.x, m1.x), ny = lanes(m0.y, m1.y), nz = lanes(m0.z, m1.z);
    normalize(nx, ny, nz);
    const Vec3d &pa0 = data[a0], &pb0 = data[b0], &pa1 = data[a1], &pb1 = data[b1];
    const __m128d ex = _mm_sub_pd(lanes(pb0.x, pb1.x), lanes(pa0.x, pa1.x));
    const __m128d ey = _mm_sub_pd(lanes(pb0.y, pb1.y), lanes(pa0.y, pa1.y));
    const __m128d ez = _mm_sub_pd(lanes(pb0.z, pb1.z), lanes(pa0.z, pa1.z));
    // frame_from: t = normalized(edge - dot(edge, n) n), bitangent n x t.
    const __m128d d = dot(ex, ey, ez, nx, ny, nz);
    __m128d tx = _mm_sub_pd(ex, _mm_mul_pd(nx, d));
    __m128d ty = _mm_sub_pd(ey, _mm_mul_pd(ny, d));
    __m128d tz = _mm_sub_pd(ez, _mm_mul_pd(nz, d));
    normalize(tx, ty, tz);
    if (_mm_movemask_pd(_mm_cmpeq_pd(dot(tx, ty, tz, tx, ty, tz), _mm_setzero_pd()))) return false;
    const __m128d bx = _mm_sub_pd(_mm_mul_pd(ny, tz), _mm_mul_pd(nz, ty));
    const __m128d by = _mm_sub_pd(_mm_mul_pd(nz, tx), _mm_mul_pd(nx, tz));
    const __m128d bz = _mm_sub_pd(_mm_mul_pd(nx, ty), _mm_mul_pd(ny, tx));
    auto store = [](Vec3d& lo, Vec3d& hi, __m128d x, __m128d y, __m128d z) {
      _mm_storel_pd(&lo.x, x), _mm_storel_pd(&lo.y, y), _mm_storel_pd(&lo.z, z);
      _mm_storeh_pd(&hi.x, x), _mm_storeh_pd(&hi.y, y), _mm_storeh_pd(&hi.z, z);
    };
    store(f[0].normal, f[1].normal, nx, ny, nz);
    store(f[0].tangent, f[1].tangent, tx, ty, tz);
    store(f[0].bitangent, f[1].bitangent, bx, by, bz);
    return true;
  }
#endif

  const SrHierarchy& h_;
  int c_;
  uint32_t anchor_first_ = 0;  // first_odd(c + 1)
  // Fresh memory, built once per file. Per odd vertex id - first_odd(c + 2): its anchor + 1,
  // or 0 (the fresh memory's zeros, written for border vertices only).
  srwave::detail::FreshArray<uint32_t> anchor_;
  srwave::detail::FreshArray<Vec3d> anchor_normal_;  // per odd vertex of level c + 1
};

// Which details may be nonzero: every one (the encoder's closed loop).
struct AllDetails {
  bool level(int) const { return true; }
  bool vertex(uint32_t) const { return true; }
};

// data = [base positions | anything]; level by level, frames are computed and the entries of
// the level's odd vertices set to detail(level, v, frame) (a displacement in the global frame)
// plus their prediction: the level's synthesis in the same pass. Afterwards data holds the
// positions of every level.
// `zeroed`: the entries past the base are zero on entry (a fresh array).
// `nonzero`: level(j) false when every detail of level j is zero, vertex(v) false when v's is;
// their frames are then not made (a frame only turns a detail around) and the normal sums of
// a level without details are skipped, except at the anchor level, whose frames are kept. The
// decoder of a low-rate file, where most fine details are zero, synthesises mostly predictions.
// Such a detail is +0: a position can differ from the full computation only in the sign of a
// zero. With lifting.update (the lifted Butterfly) each level's details are set first, then the
// level is synthesised (update undone, prediction added).
template <class Detail, class Nonzero = AllDetails>
void reconstruct_levels(const SrHierarchy& h, const Stencils& stencils, CodecFrames& frames,
                        std::span<Vec3d> data, Detail&& detail, const LiftingOptions& lifting,
                        bool zeroed = false, const Nonzero& nonzero = {}) {
  for (int j = 1; j <= h.levels(); ++j) {
    const bool all_frames = j == frames.anchor_level();
    const bool any = all_frames || nonzero.level(j);
    if (any) frames.sum_normals(j, data, zeroed);
    const uint32_t first = h.first_odd(j);
    Vec3d* const x = data.data();
    using srwave::detail::kRowBlock;
    srwave::detail::for_each_row_block(h.odd_count(j), lifting, [&](uint32_t begin, uint32_t end) {
      double d[3 * kRowBlock];  // a block's details (not Vec3d: its members would be zeroed)
      auto keep = [&](uint32_t i, const LocalFrame& f) {
        const Vec3d v = detail(j, first + i, f);
        double* out = d + 3 * (i - begin);
        out[0] = v.x, out[1] = v.y, out[2] = v.z;
      };
      auto keep_zero = [&](uint32_t i) {
        double* out = d + 3 * (i - begin);
        out[0] = out[1] = out[2] = 0;
      };
      // Whether row i needs its frame.
      auto framed = [&](uint32_t i) { return all_frames || (any && nonzero.vertex(first + i)); };
      uint32_t i = begin;
      for (LocalFrame f[2]; i + 2 <= end; i += 2) {
        if (!framed(i) && !framed(i + 1)) {
          keep_zero(i);
          keep_zero(i + 1);
          continue;
        }
        frames.frame_pair(j, first + i, data, f);
        keep(i, f[0]);
        keep(i + 1, f[1]);
      }
      if (i < end) {
        if (framed(i))
          keep(i, frames.frame(j, first + i, data));
        else
          keep_zero(i);
      }
      if (lifting.update) {  // the level's details first: they update its even vertices
        for (uint32_t r = begin; r < end; ++r) {
          const double* v = d + 3 * (r - begin);
          x[first + r] = Vec3d{v[0], v[1], v[2]};
        }
        return;
      }
      auto row = [&](uint32_t r, const Vec3d& p) {
        const double* v = d + 3 * (r - begin);
        x[first + r] = Vec3d{v[0], v[1], v[2]} + p;
      };
      srwave::detail::predict_rows(h, stencils, j, x, begin, end, row);
    });
    // The frames above came from the updated coarser level, as the analysis left it; the
    // synthesis now undoes the update and predicts (the details are in place).
    if (lifting.update) synthesize_level(h, stencils, j, data, lifting);
  }
}

}  // namespace srwave::codec
