// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
// Box-Muller normals for many Philox blocks at once, in single precision. The C library's log, cos and
// sin are scalar calls (they cost most of a PSO velocity update) and their last bits may change with the
// libm version. Here they are fdlibm's logf and Cephes' sinf/cosf polynomials (errors below 2 ulp of a
// float, tested), written without branches so that the compiler vectorises them, from IEEE operations
// only: each level's variant and the NumPy reference (reference/trackers.py) give the same bits. Single
// precision puts twice the lanes in a vector and divides and takes square roots faster (the log and the
// radius are divider-bound); the normals' relative error, about 1e-7, is far below anything a search
// can notice.
#include "swarmtrack/normal_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "swarmtrack/normals.hpp"
#include "swarmtrack/simd.hpp"  // the intrinsics, without GCC 12's warnings about its own headers

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::normal_kernels::SWARMTRACK_ISA {
namespace {

#ifndef __AVX512F__  // the x86-64-v4 build has the AVX-512 version below
// Philox4x32-10 (as philox4x32_10 in rng.hpp) of all blocks side by side: words x0..x3 of block b.
void philox_blocks(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks, std::uint32_t* x0,
                   std::uint32_t* x1, std::uint32_t* x2, std::uint32_t* x3) {
  for (int b = 0; b < blocks; ++b)
    x0[b] = c[0], x1[b] = c[1], x2[b] = c[2], x3[b] = c[3] | static_cast<std::uint32_t>(b);
  for (int round = 0; round < 10; ++round) {
    for (int b = 0; b < blocks; ++b) {
      const std::uint64_t p0 = std::uint64_t{0xD2511F53u} * x0[b], p1 = std::uint64_t{0xCD9E8D57u} * x2[b];
      x0[b] = static_cast<std::uint32_t>(p1 >> 32) ^ x1[b] ^ k0;
      x1[b] = static_cast<std::uint32_t>(p1);
      x2[b] = static_cast<std::uint32_t>(p0 >> 32) ^ x3[b] ^ k1;
      x3[b] = static_cast<std::uint32_t>(p0);
    }
    k0 += 0x9E3779B9u, k1 += 0xBB67AE85u;
  }
}
#endif

#ifdef __AVX512F__  // the x86-64-v4 build: AVX-512 intrinsics, without target attributes
// Philox4x32-10 of G groups of eight blocks from block `first` on, with the 32 x 32 -> 64-bit multiply of
// AVX-512 (GCC's vectoriser picks the slow full 64-bit one): x[w][i] holds word w of group i's eight
// blocks, each in the low half of a 64-bit lane (the high halves may hold anything: only the low ones
// are read by the multiply and used afterwards). The groups go in lockstep: one after the other, their
// chains of dependent multiplies hardly overlap.
#define SWARMTRACK_EACH _Pragma("GCC unroll 4") for (int i = 0; i < G; ++i)
template <int G>
inline void philox_groups(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int first, __m512i (&x)[4][G]) {
  const __m512i m0 = _mm512_set1_epi64(0xD2511F53), m1 = _mm512_set1_epi64(0xCD9E8D57);
  SWARMTRACK_EACH {
    const int g = first + 8 * i;
    x[0][i] = _mm512_set1_epi64(c[0]), x[1][i] = _mm512_set1_epi64(c[1]), x[2][i] = _mm512_set1_epi64(c[2]);
    x[3][i] =
        _mm512_or_si512(_mm512_set1_epi64(c[3]), _mm512_setr_epi64(g, g + 1, g + 2, g + 3, g + 4, g + 5, g + 6, g + 7));
  }
  for (int round = 0; round < 10; ++round) {
    const __m512i key0 = _mm512_set1_epi64(k0), key1 = _mm512_set1_epi64(k1);
    SWARMTRACK_EACH {
      const __m512i p0 = _mm512_mul_epu32(x[0][i], m0), p1 = _mm512_mul_epu32(x[2][i], m1);
      x[0][i] = _mm512_xor_si512(_mm512_xor_si512(_mm512_srli_epi64(p1, 32), x[1][i]), key0);
      x[1][i] = p1;
      x[2][i] = _mm512_xor_si512(_mm512_xor_si512(_mm512_srli_epi64(p0, 32), x[3][i]), key1);
      x[3][i] = p0;
    }
    k0 += 0x9E3779B9u, k1 += 0xBB67AE85u;
  }
}

// philox_blocks with AVX-512. Writes whole groups of eight blocks.
void philox_blocks_avx512(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks, std::uint32_t* x0,
                          std::uint32_t* x1, std::uint32_t* x2, std::uint32_t* x3) {
  std::uint32_t* words[4] = {x0, x1, x2, x3};
  for (int g = 0; g < blocks; g += 8) {
    __m512i x[4][1];
    philox_groups<1>(k0, k1, c, g, x);
    for (int w = 0; w < 4; ++w)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(words[w] + g), _mm512_cvtepi64_epi32(x[w][0]));
  }
}

// philox_normals with AVX-512, in registers from the counters to the doubles: per group of eight blocks,
// one vector of 16 pairs, the same IEEE float operations in the same order as log_unit, cos_sin_turn
// and the uniforms above (so the same bits; tested), then a 4 x 8 transpose into the normals' order;
// the groups in lockstep, as in philox_groups. (The compiler's vectorisation of the scalar loops spent
// most of its time shuffling their arrays.)
template <int G>
void philox_normal_groups(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks, double* out) {
  __m512i x[4][G];
  philox_groups<G>(k0, k1, c, 0, x);
  // Lane j < 8: pair (x0, x1) of block 8 i + j; lane 8 + j: pair (x2, x3). The low halves of two vectors of
  // 64-bit lanes: lanes 0-7 from the first, 8-15 from the second.
  const __m512i low_halves = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  __m512 radius[G], cosine[G], sine[G];
  SWARMTRACK_EACH {
    const __m512i rw = _mm512_permutex2var_epi32(x[0][i], low_halves, x[2][i]);
    const __m512 u = _mm512_mul_ps(_mm512_add_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32(rw, 9)), _mm512_set1_ps(0.5f)),
                                   _mm512_set1_ps(0x1p-23f));
    // log_unit(u)
    const __m512i bits = _mm512_castps_si512(u);
    __m512 m = _mm512_castsi512_ps(
        _mm512_or_si512(_mm512_and_si512(bits, _mm512_set1_epi32(0x007FFFFF)), _mm512_set1_epi32(0x3F800000)));
    const __m512 exponent = _mm512_cvtepi32_ps(_mm512_sub_epi32(_mm512_srli_epi32(bits, 23), _mm512_set1_epi32(127)));
    const __mmask16 high = _mm512_cmp_ps_mask(m, _mm512_set1_ps(kSqrt2), _CMP_GT_OQ);
    m = _mm512_mask_mul_ps(m, high, _mm512_set1_ps(0.5f), m);
    const __m512 k = _mm512_mask_add_ps(exponent, high, exponent, _mm512_set1_ps(1.0f));
    const __m512 fm = _mm512_sub_ps(m, _mm512_set1_ps(1.0f));
    const __m512 sq = _mm512_div_ps(fm, _mm512_add_ps(_mm512_set1_ps(2.0f), fm));
    const __m512 z = _mm512_mul_ps(sq, sq), w = _mm512_mul_ps(z, z);
    const __m512 r =
        _mm512_add_ps(_mm512_mul_ps(z, _mm512_add_ps(_mm512_set1_ps(kLg1), _mm512_mul_ps(w, _mm512_set1_ps(kLg3)))),
                      _mm512_mul_ps(w, _mm512_add_ps(_mm512_set1_ps(kLg2), _mm512_mul_ps(w, _mm512_set1_ps(kLg4)))));
    const __m512 hfsq = _mm512_mul_ps(_mm512_mul_ps(_mm512_set1_ps(0.5f), fm), fm);
    const __m512 inner =
        _mm512_add_ps(_mm512_mul_ps(sq, _mm512_add_ps(hfsq, r)), _mm512_mul_ps(k, _mm512_set1_ps(kLn2Lo)));
    const __m512 log_u =
        _mm512_sub_ps(_mm512_mul_ps(k, _mm512_set1_ps(kLn2Hi)), _mm512_sub_ps(_mm512_sub_ps(hfsq, inner), fm));
    radius[i] = _mm512_sqrt_ps(_mm512_mul_ps(_mm512_set1_ps(-2.0f), log_u));
  }
  SWARMTRACK_EACH {
    const __m512i tw = _mm512_permutex2var_epi32(x[1][i], low_halves, x[3][i]);
    const __m512 t = _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32(tw, 8)), _mm512_set1_ps(0x1p-24f));
    // cos_sin_turn(t)
    constexpr int kFloor = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
    const __m512 q =
        _mm512_roundscale_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(4.0f), t), _mm512_set1_ps(0.5f)), kFloor);
    const __m512 x = _mm512_mul_ps(_mm512_sub_ps(t, _mm512_mul_ps(_mm512_set1_ps(0.25f), q)), _mm512_set1_ps(kTwoPi));
    const __m512 x2 = _mm512_mul_ps(x, x);
    const __m512 sin_x = _mm512_add_ps(
        _mm512_mul_ps(
            _mm512_mul_ps(
                _mm512_add_ps(
                    _mm512_mul_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(kS3), x2), _mm512_set1_ps(kS2)), x2),
                    _mm512_set1_ps(kS1)),
                x2),
            x),
        x);
    const __m512 cos_x = _mm512_add_ps(
        _mm512_sub_ps(
            _mm512_mul_ps(
                _mm512_mul_ps(
                    _mm512_add_ps(
                        _mm512_mul_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(kC3), x2), _mm512_set1_ps(kC2)), x2),
                        _mm512_set1_ps(kC1)),
                    x2),
                x2),
            _mm512_mul_ps(_mm512_set1_ps(0.5f), x2)),
        _mm512_set1_ps(1.0f));
    const __m512 quadrant = _mm512_sub_ps(
        q, _mm512_mul_ps(_mm512_set1_ps(4.0f), _mm512_roundscale_ps(_mm512_mul_ps(_mm512_set1_ps(0.25f), q), kFloor)));
    const __mmask16 q1 = _mm512_cmp_ps_mask(quadrant, _mm512_set1_ps(1.0f), _CMP_EQ_OQ);
    const __mmask16 q2 = _mm512_cmp_ps_mask(quadrant, _mm512_set1_ps(2.0f), _CMP_EQ_OQ);
    const __mmask16 q3 = _mm512_cmp_ps_mask(quadrant, _mm512_set1_ps(3.0f), _CMP_EQ_OQ);
    const __mmask16 odd = static_cast<__mmask16>(q1 | q3);
    cosine[i] = _mm512_mul_ps(
        _mm512_mask_blend_ps(static_cast<__mmask16>(q1 | q2), _mm512_set1_ps(1.0f), _mm512_set1_ps(-1.0f)),
        _mm512_mask_blend_ps(odd, cos_x, sin_x));
    sine[i] = _mm512_mul_ps(
        _mm512_mask_blend_ps(static_cast<__mmask16>(q2 | q3), _mm512_set1_ps(1.0f), _mm512_set1_ps(-1.0f)),
        _mm512_mask_blend_ps(odd, sin_x, cos_x));
  }
  SWARMTRACK_EACH {
    // Normals 4j .. 4j + 3 of block 8 i + j: C0, S0 (lane j), C1, S1 (lane 8 + j); exact double products.
#define SWARMTRACK_LOW(v) _mm512_cvtps_pd(_mm512_castps512_ps256(v))
#define SWARMTRACK_HIGH(v) _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)))
    const __m512d c0 = _mm512_mul_pd(SWARMTRACK_LOW(radius[i]), SWARMTRACK_LOW(cosine[i]));
    const __m512d s0 = _mm512_mul_pd(SWARMTRACK_LOW(radius[i]), SWARMTRACK_LOW(sine[i]));
    const __m512d c1 = _mm512_mul_pd(SWARMTRACK_HIGH(radius[i]), SWARMTRACK_HIGH(cosine[i]));
    const __m512d s1 = _mm512_mul_pd(SWARMTRACK_HIGH(radius[i]), SWARMTRACK_HIGH(sine[i]));
#undef SWARMTRACK_LOW
#undef SWARMTRACK_HIGH
    // 128-bit lane l of A: block 2l's (C0, S0), of B: block 2l + 1's; of C and D the same for (C1, S1).
    const __m512d A = _mm512_unpacklo_pd(c0, s0), B = _mm512_unpackhi_pd(c0, s0);
    const __m512d C = _mm512_unpacklo_pd(c1, s1), D = _mm512_unpackhi_pd(c1, s1);
    const __m512d P01 = _mm512_shuffle_f64x2(A, C, _MM_SHUFFLE(1, 0, 1, 0)),
                  Q01 = _mm512_shuffle_f64x2(B, D, _MM_SHUFFLE(1, 0, 1, 0));
    const __m512d P23 = _mm512_shuffle_f64x2(A, C, _MM_SHUFFLE(3, 2, 3, 2)),
                  Q23 = _mm512_shuffle_f64x2(B, D, _MM_SHUFFLE(3, 2, 3, 2));
    const __m512d rows[4] = {_mm512_shuffle_f64x2(P01, Q01, _MM_SHUFFLE(2, 0, 2, 0)),
                             _mm512_shuffle_f64x2(P01, Q01, _MM_SHUFFLE(3, 1, 3, 1)),
                             _mm512_shuffle_f64x2(P23, Q23, _MM_SHUFFLE(2, 0, 2, 0)),
                             _mm512_shuffle_f64x2(P23, Q23, _MM_SHUFFLE(3, 1, 3, 1))};
    const int left = 4 * std::min(8, blocks - 8 * i);  // normals of this group
    for (int row = 0; row < 4 && 8 * row < left; ++row)
      _mm512_mask_storeu_pd(out + 32 * i + 8 * row, static_cast<__mmask8>((1u << std::min(8, left - 8 * row)) - 1),
                            rows[row]);
  }
}
#undef SWARMTRACK_EACH

void philox_normals_avx512(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks, double* out) {
  static_assert(kMaxNormalBlocks == 32, "four groups of eight blocks at most");
  if (blocks <= 8)
    philox_normal_groups<1>(k0, k1, c, blocks, out);
  else if (blocks <= 16)
    philox_normal_groups<2>(k0, k1, c, blocks, out);
  else if (blocks <= 24)
    philox_normal_groups<3>(k0, k1, c, blocks, out);
  else
    philox_normal_groups<4>(k0, k1, c, blocks, out);
}
#endif

// The four output words of blocks 0 .. blocks - 1, on this level's fastest path.
struct Words {
  std::uint32_t x0[kMaxNormalBlocks], x1[kMaxNormalBlocks], x2[kMaxNormalBlocks], x3[kMaxNormalBlocks];

  Words(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, std::uint32_t c3,
        int blocks) {
    static_assert(kMaxNormalBlocks % 8 == 0, "whole groups of eight blocks");
    const std::uint32_t c[4] = {c0, c1, c2, c3};
#ifdef __AVX512F__
    philox_blocks_avx512(k0, k1, c, blocks, x0, x1, x2, x3);
#else
    philox_blocks(k0, k1, c, blocks, x0, x1, x2, x3);
#endif
  }
};

}  // namespace

void philox_normals(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                    std::uint32_t c3, int blocks, double* out) {
#ifdef __AVX512F__
  const std::uint32_t c[4] = {c0, c1, c2, c3};
  philox_normals_avx512(k0, k1, c, blocks, out);
#else
  const Words w(k0, k1, c0, c1, c2, c3, blocks);
  // Pair p = 2b + h is (x_{2h}, x_{2h+1}) of block b: laid out contiguously, the transcendental loop
  // runs on full vectors without shuffles.
  float first[2 * kMaxNormalBlocks], second[2 * kMaxNormalBlocks];
  for (int b = 0; b < blocks; ++b) {
    first[2 * b] = radius_uniform(w.x0[b]), second[2 * b] = angle_uniform(w.x1[b]);
    first[2 * b + 1] = radius_uniform(w.x2[b]), second[2 * b + 1] = angle_uniform(w.x3[b]);
  }
  float radius[2 * kMaxNormalBlocks], cosine[2 * kMaxNormalBlocks], sine[2 * kMaxNormalBlocks];
  for (int p = 0; p < 2 * blocks; ++p) {
    radius[p] = std::sqrt(-2.0f * log_unit(first[p]));
    cos_sin_turn(second[p], cosine[p], sine[p]);
  }
  // The products in double are exact (24 + 24 significant bits).
  for (int p = 0; p < 2 * blocks; ++p) {
    const double r = radius[p];
    out[2 * p] = r * cosine[p], out[2 * p + 1] = r * sine[p];
  }
#endif
}

void philox_uniforms(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                     std::uint32_t c3, int blocks, double* out) {
  const Words w(k0, k1, c0, c1, c2, c3, blocks);
  for (int b = 0; b < blocks; ++b) {
    out[4 * b] = unit_uniform(w.x0[b]), out[4 * b + 1] = unit_uniform(w.x1[b]);
    out[4 * b + 2] = unit_uniform(w.x2[b]), out[4 * b + 3] = unit_uniform(w.x3[b]);
  }
}

}  // namespace swarmtrack::normal_kernels::SWARMTRACK_ISA
