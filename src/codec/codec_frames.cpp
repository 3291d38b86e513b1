// Codec frames: local_frames with border vertices anchored to global data (codec_frames.h).
#include "codec/codec_frames.h"

#include <algorithm>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "hierarchy/fresh_array.h"

namespace srwave::codec {

CodecFrames::CodecFrames(const SrHierarchy& h, const PatchTransform& t) : h_(h), c_(t.level) {
#if defined(__x86_64__)
  has_avx_ = __builtin_cpu_supports("avx");
#endif
  if (c_ + 1 > h.levels()) return;
  anchor_first_ = h.first_odd(c_ + 1);
  anchor_normal_ = srwave::detail::FreshArray<Vec3d>(h.odd_count(c_ + 1));
  if (c_ + 2 > h.levels()) return;
  const uint32_t first = h.first_odd(c_ + 2), end = h.total_vertex_count();
  anchor_ = srwave::detail::FreshArray<uint32_t>(end - first);
  for (uint32_t v = first; v < end; ++v) {
    if (t.vertex_stream[v] != kBorderStream) continue;
    // A border edge is half of a coarser border edge: its finer end is the odd one.
    const auto& [a, b] = h.parent(v);
    const uint32_t odd_end = std::max(a, b);
    if (odd_end < first)
      anchor_[v - first] = odd_end >= anchor_first_ ? odd_end + 1 : 0;
    else
      anchor_[v - first] = anchor_[odd_end - first];
  }
}

void CodecFrames::sum_normals(int level, std::span<Vec3d> data, bool zeroed) const {
  const uint32_t first = h_.first_odd(level);
  if (!zeroed) std::fill(data.begin() + first, data.begin() + h_.vertex_count[level], Vec3d{});
  // Faces in id order, as local_frames adds them: the same sums to the last bit.
  const uint32_t* edge_vertex = h_.edge_vertex[level - 1].data();
  for_each_face(h_, level - 1, [&](uint32_t f, const Tri& t) {
    const Vec3d n = cross(data[t[1]] - data[t[0]], data[t[2]] - data[t[0]]);
    const uint32_t* m = edge_vertex + 3 * size_t{f};
    data[m[0]] += n;
    data[m[1]] += n;
    data[m[2]] += n;
  });
}

#if defined(__x86_64__)
// frame_pair_sse2's operations, four lanes wide, in functions compiled for AVX (GCC and Clang
// both take the attribute; a lambda would not inherit it, so the helpers are functions).
#define SRWAVE_AVX __attribute__((target("avx")))
namespace {
// Component c of x[id(0)] .. x[id(3)] in lanes 0 .. 3.
template <class Id>
SRWAVE_AVX __m256d gather_component(const Vec3d* x, Id id, int c) {
  return _mm256_set_pd(x[id(3)][c], x[id(2)][c], x[id(1)][c], x[id(0)][c]);
}
SRWAVE_AVX __m256d dot4(__m256d x0, __m256d y0, __m256d z0, __m256d x1, __m256d y1, __m256d z1) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x0, x1), _mm256_mul_pd(y0, y1)),
                       _mm256_mul_pd(z0, z1));
}
// normalized(): a * (1 / |a|) where |a| > 0, else zero.
SRWAVE_AVX void normalize4(__m256d& a, __m256d& b, __m256d& c) {
  const __m256d len = _mm256_sqrt_pd(dot4(a, b, c, a, b, c));
  const __m256d inv = _mm256_div_pd(_mm256_set1_pd(1.0), len);
  const __m256d keep = _mm256_cmp_pd(len, _mm256_setzero_pd(), _CMP_GT_OQ);
  a = _mm256_and_pd(_mm256_mul_pd(a, inv), keep);
  b = _mm256_and_pd(_mm256_mul_pd(b, inv), keep);
  c = _mm256_and_pd(_mm256_mul_pd(c, inv), keep);
}
}  // namespace

SRWAVE_AVX bool CodecFrames::frame_quad_avx(uint32_t v, std::span<const Vec3d> data,
                                            LocalFrame f[4]) const {
  const Vec3d* const x = data.data();
  const std::array<uint32_t, 2>* const parent = &h_.parent(v);
  auto self = [v](int k) { return v + k; };
  auto end_a = [parent](int k) { return parent[k][0]; };
  auto end_b = [parent](int k) { return parent[k][1]; };
  __m256d nx = gather_component(x, self, 0), ny = gather_component(x, self, 1),
          nz = gather_component(x, self, 2);
  normalize4(nx, ny, nz);
  const __m256d ex = _mm256_sub_pd(gather_component(x, end_b, 0), gather_component(x, end_a, 0));
  const __m256d ey = _mm256_sub_pd(gather_component(x, end_b, 1), gather_component(x, end_a, 1));
  const __m256d ez = _mm256_sub_pd(gather_component(x, end_b, 2), gather_component(x, end_a, 2));
  // frame_from: t = normalized(edge - dot(edge, n) n), bitangent n x t.
  const __m256d d = dot4(ex, ey, ez, nx, ny, nz);
  __m256d tx = _mm256_sub_pd(ex, _mm256_mul_pd(nx, d));
  __m256d ty = _mm256_sub_pd(ey, _mm256_mul_pd(ny, d));
  __m256d tz = _mm256_sub_pd(ez, _mm256_mul_pd(nz, d));
  normalize4(tx, ty, tz);
  const __m256d t2 = dot4(tx, ty, tz, tx, ty, tz);
  if (_mm256_movemask_pd(_mm256_cmp_pd(t2, _mm256_setzero_pd(), _CMP_EQ_OQ))) return false;
  const __m256d bx = _mm256_sub_pd(_mm256_mul_pd(ny, tz), _mm256_mul_pd(nz, ty));
  const __m256d by = _mm256_sub_pd(_mm256_mul_pd(nz, tx), _mm256_mul_pd(nx, tz));
  const __m256d bz = _mm256_sub_pd(_mm256_mul_pd(nx, ty), _mm256_mul_pd(ny, tx));
  alignas(32) double lanes[9][4];
  const __m256d rows[9] = {nx, ny, nz, tx, ty, tz, bx, by, bz};
  for (int r = 0; r < 9; ++r) _mm256_store_pd(lanes[r], rows[r]);
  for (int k = 0; k < 4; ++k) {
    f[k].normal = {lanes[0][k], lanes[1][k], lanes[2][k]};
    f[k].tangent = {lanes[3][k], lanes[4][k], lanes[5][k]};
    f[k].bitangent = {lanes[6][k], lanes[7][k], lanes[8][k]};
  }
  return true;
}
#undef SRWAVE_AVX
#endif

}  // namespace srwave::codec
