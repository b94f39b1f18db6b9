// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt): the
// 8-lane self-intersection test and segment distance at x86-64-v4 (self_intersection_kernels.hpp), null
// entries at the other levels (self_intersection.cpp's scalar test runs there).
#include "swarmtrack/self_intersection_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

#if defined(__AVX512F__)
#include <immintrin.h>  // (simd.hpp includes it for GCC only)

#include "swarmtrack/simd.hpp"  // <immintrin.h> without GCC 12's AVX-512 header warnings
#endif

namespace swarmtrack::self_intersection_kernels::SWARMTRACK_ISA {

#if defined(__AVX512F__)
namespace {

// BodyModel::inner_radius(limb, t) in the lanes: the same operations.
[[gnu::always_inline]] inline __m512d inner_radius8(const Model& model, int limb, __m512d t) {
  return _mm512_mul_pd(_mm512_set1_pd(model.radius_scale[limb]),
                       _mm512_add_pd(_mm512_set1_pd(model.bottom_radius[limb]),
                                     _mm512_mul_pd(t, _mm512_set1_pd(model.radius_slope[limb]))));
}
[[gnu::always_inline]] inline __m512d dot8(const __m512d* a, const __m512d* b) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(a[0], b[0]), _mm512_mul_pd(a[1], b[1])), _mm512_mul_pd(a[2], b[2]));
}
// std::clamp(x, 0, 1): x itself unless below 0 or above 1 (NaN stays NaN, -0 stays -0).
[[gnu::always_inline]] inline __m512d clamp_unit8(__m512d x) {
  x = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(x, _mm512_setzero_pd(), _CMP_LT_OQ), x, _mm512_setzero_pd());
  return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(_mm512_set1_pd(1.0), x, _CMP_LT_OQ), x, _mm512_set1_pd(1.0));
}
// segment_distance_squared of eight segment pairs, one per lane (p0[k]: coordinate k of each lane's
// p0): every branch computed, each lane keeping its own branch's values, by the same operations in the
// same order (Eigen's dot and squaredNorm sum left to right), so the same bits.
inline __m512d segment_distance_squared8(const __m512d* p0, const __m512d* p1, const __m512d* q0, const __m512d* q1,
                                         __m512d& s, __m512d& t) {
  __m512d u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k)
    u[k] = _mm512_sub_pd(p1[k], p0[k]), v[k] = _mm512_sub_pd(q1[k], q0[k]), w[k] = _mm512_sub_pd(p0[k], q0[k]);
  const __m512d a = dot8(u, u), b = dot8(u, v), c = dot8(v, v), d = dot8(u, w), e = dot8(v, w);
  const __m512d denom = _mm512_sub_pd(_mm512_mul_pd(a, c), _mm512_mul_pd(b, b));
  const __m512d eps = _mm512_set1_pd(1e-12), zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  const __mmask8 a_small = _mm512_cmp_pd_mask(a, eps, _CMP_LE_OQ), c_small = _mm512_cmp_pd_mask(c, eps, _CMP_LE_OQ);
  const __m512d s_at_t0 = clamp_unit8(_mm512_div_pd(_mm512_sub_pd(zero, d), a));  // clamp(-d / a)
  // Both long: the lines' closest point (s = 0 when parallel), then t, then clamped in turn.
  const __mmask8 skew = _mm512_cmp_pd_mask(denom, _mm512_mul_pd(_mm512_mul_pd(eps, a), c), _CMP_GT_OQ);
  __m512d sl = _mm512_maskz_mov_pd(
      skew, clamp_unit8(_mm512_div_pd(_mm512_sub_pd(_mm512_mul_pd(b, e), _mm512_mul_pd(c, d)), denom)));
  __m512d tl = _mm512_div_pd(_mm512_add_pd(_mm512_mul_pd(b, sl), e), c);
  const __mmask8 below = _mm512_cmp_pd_mask(tl, zero, _CMP_LT_OQ);
  const __mmask8 above = static_cast<__mmask8>(~below & _mm512_cmp_pd_mask(tl, one, _CMP_GT_OQ));
  sl = _mm512_mask_blend_pd(below, sl, s_at_t0);
  sl = _mm512_mask_blend_pd(above, sl, clamp_unit8(_mm512_div_pd(_mm512_sub_pd(b, d), a)));
  tl = _mm512_mask_blend_pd(below, tl, zero);
  tl = _mm512_mask_blend_pd(above, tl, one);
  // a short: s = 0, t = clamp(e / c); c short: t = 0, s = clamp(-d / a); both: s = t = 0.
  const __mmask8 only_a = static_cast<__mmask8>(a_small & ~c_small), only_c = static_cast<__mmask8>(c_small & ~a_small);
  const __mmask8 both = static_cast<__mmask8>(a_small & c_small);
  s = _mm512_mask_blend_pd(static_cast<__mmask8>(a_small), sl, zero);
  s = _mm512_mask_blend_pd(only_c, s, s_at_t0);
  t = _mm512_mask_blend_pd(only_a, tl, clamp_unit8(_mm512_div_pd(e, c)));
  t = _mm512_mask_blend_pd(static_cast<__mmask8>(only_c | both), t, zero);
  __m512d r[3];
  for (int k = 0; k < 3; ++k) r[k] = _mm512_sub_pd(_mm512_add_pd(w[k], _mm512_mul_pd(s, u[k])), _mm512_mul_pd(t, v[k]));
  return dot8(r, r);
}

void segment_distance_avx512(const double* const* p0, const double* const* p1, const double* const* q0,
                             const double* const* q1, double* d2, double* s, double* t) {
  __m512d P0[3], P1[3], Q0[3], Q1[3], S, T;
  for (int k = 0; k < 3; ++k)
    P0[k] = _mm512_loadu_pd(p0[k]), P1[k] = _mm512_loadu_pd(p1[k]), Q0[k] = _mm512_loadu_pd(q0[k]),
    Q1[k] = _mm512_loadu_pd(q1[k]);
  _mm512_storeu_pd(d2, segment_distance_squared8(P0, P1, Q0, Q1, S, T));
  _mm512_storeu_pd(s, S), _mm512_storeu_pd(t, T);
}

// self_intersecting for eight workspaces at once: the boxes of every pose in the lanes of a vector (the
// scalar test's operations: the same boxes to the bit), then for each pair whose boxes overlap in some
// lane, limbs_touch in the lanes (the same operations again).
void self_intersecting_avx512(const Model& model, const double* ws, int count, bool* out) {
  const __mmask8 poses = static_cast<__mmask8>((1u << count) - 1);
  constexpr long kStride = kWorkspaceDoubles;
  const __m512i stride =
      _mm512_setr_epi64(0, kStride, 2 * kStride, 3 * kStride, 4 * kStride, 5 * kStride, 6 * kStride, 7 * kStride);
  __m512d origin[kLimbs][3], end[kLimbs][3], lo[kLimbs][3], hi[kLimbs][3];
  for (int l = 0; l < kLimbs; ++l) {
    // The limb's z axis and origin (its doubles 6 to 11: R column-major, then t), a pose per lane.
    __m512d axis[6];
    const double* first = ws + l * 12 + 6;
    for (int k = 0; k < 6; ++k) axis[k] = _mm512_mask_i64gather_pd(_mm512_setzero_pd(), poses, stride, first + k, 8);
    const __m512d length = _mm512_set1_pd(model.cone_length[l]), grow = _mm512_set1_pd(model.box_growth[l]);
    for (int r = 0; r < 3; ++r) {
      const __m512d t = origin[l][r] = axis[3 + r],
                    e = end[l][r] = _mm512_add_pd(t, _mm512_mul_pd(length, axis[r]));  // along_z
      // min_pd(e, t) is std::min(t, e), as Eigen's cwiseMin, also for NaN and signed zeros; so for max.
      lo[l][r] = _mm512_sub_pd(_mm512_min_pd(e, t), grow), hi[l][r] = _mm512_add_pd(_mm512_max_pd(e, t), grow);
    }
  }
  __mmask8 found = 0;
  for (int k = 0; k < model.pairs; ++k) {
    const int i = model.pair_a[k], j = model.pair_b[k];
    __mmask8 overlap = static_cast<__mmask8>(poses & ~found);
    for (int r : {2, 0, 1})  // not (lo > hi), as the scalar test skips a pair
      overlap = _mm512_mask_cmp_pd_mask(overlap, lo[i][r], hi[j][r], _CMP_NGT_UQ) &
                _mm512_mask_cmp_pd_mask(overlap, lo[j][r], hi[i][r], _CMP_NGT_UQ);
    if (!overlap) continue;
    __m512d s, t;
    const __m512d d2 = segment_distance_squared8(origin[i], end[i], origin[j], end[j], s, t);
    // BodyModel::reach in the lanes: the same operations (max(x, 0) is x for the positive sums).
    const __m512d reach =
        _mm512_max_pd(_mm512_sub_pd(_mm512_add_pd(inner_radius8(model, i, s), inner_radius8(model, j, t)),
                                    _mm512_set1_pd(model.tolerance)),
                      _mm512_setzero_pd());
    found |= _mm512_mask_cmp_pd_mask(overlap, d2, _mm512_mul_pd(reach, reach), _CMP_LT_OQ);
  }
  for (int p = 0; p < count; ++p) out[p] = found >> p & 1;
}

}  // namespace

const Lanes lanes = {self_intersecting_avx512, segment_distance_avx512};
#else
const Lanes lanes = {nullptr, nullptr};
#endif

}  // namespace swarmtrack::self_intersection_kernels::SWARMTRACK_ISA
