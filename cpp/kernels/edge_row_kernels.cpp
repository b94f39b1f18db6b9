// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt): the
// AVX-512 rows at x86-64-v4, the AVX2 rows at x86-64-v3, null entries at the other levels (the portable
// rows of edge_map.cpp run there).
#include "swarmtrack/edge_row_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

#if defined(__AVX512BW__) || defined(__AVX2__)
#include <immintrin.h>  // (simd.hpp includes it for GCC only)

#include <algorithm>
#include <cstring>

#include "../src/edge_map_internal.hpp"
#include "swarmtrack/simd.hpp"  // <immintrin.h> without GCC 12's AVX-512 header warnings
#endif

namespace swarmtrack::edge_row_kernels::SWARMTRACK_ISA {

#if defined(__AVX512BW__)
namespace {

using edge_internal::reflect_ends;

// The three row kernels of edge_map.cpp (edge_row, hblur_row, vblur_row) with AVX-512 intrinsics, 32 pixels (16-bit
// lanes) at a time. They read the scratch rows up to the next multiple of 32 pixels (within the padding to whole
// blocks); the caller's images (grey, keep, out) are only touched through masked loads and stores.
inline __mmask32 tail_mask(int n) { return n >= 32 ? ~__mmask32(0) : (__mmask32(1) << n) - 1; }

void edge_row_avx512(const std::uint8_t* g0, const std::uint8_t* g1, const std::uint8_t* g2, int w, std::int32_t limit,
                     const std::uint8_t* keep, std::int16_t* s, std::int16_t* d, std::uint16_t* e) {
  for (int x = 0; x < w; x += 32) {
    const __mmask32 m = tail_mask(w - x);
    const __m512i a = _mm512_cvtepu8_epi16(_mm256_maskz_loadu_epi8(m, g0 + x));
    const __m512i b = _mm512_cvtepu8_epi16(_mm256_maskz_loadu_epi8(m, g1 + x));
    const __m512i c = _mm512_cvtepu8_epi16(_mm256_maskz_loadu_epi8(m, g2 + x));
    _mm512_mask_storeu_epi16(s + x + 1, m, _mm512_add_epi16(_mm512_add_epi16(a, c), _mm512_slli_epi16(b, 1)));
    _mm512_mask_storeu_epi16(d + x + 1, m, _mm512_sub_epi16(c, a));
  }
  reflect_ends(s, d, w);
  const __m512i lim = _mm512_set1_epi32(limit);
  for (int x = 0; x < w; x += 32) {
    const __m512i gx = _mm512_sub_epi16(_mm512_loadu_si512(s + x + 2), _mm512_loadu_si512(s + x));
    const __m512i d1 = _mm512_loadu_si512(d + x + 1);
    const __m512i gy = _mm512_add_epi16(_mm512_add_epi16(_mm512_loadu_si512(d + x), _mm512_loadu_si512(d + x + 2)),
                                        _mm512_add_epi16(d1, d1));
    // gx^2 + gy^2 of interleaved (gx, gy) pairs; packing the two halves back restores the pixel order.
    const __m512i lo = _mm512_unpacklo_epi16(gx, gy), hi = _mm512_unpackhi_epi16(gx, gy);
    const __mmask16 elo = _mm512_cmpgt_epi32_mask(_mm512_madd_epi16(lo, lo), lim);
    const __mmask16 ehi = _mm512_cmpgt_epi32_mask(_mm512_madd_epi16(hi, hi), lim);
    __m512i edge = _mm512_packs_epi32(_mm512_movm_epi32(elo), _mm512_movm_epi32(ehi));
    const __mmask32 m = tail_mask(w - x);
    if (keep)
      edge = _mm512_maskz_mov_epi16(_mm256_test_epi8_mask(_mm256_maskz_loadu_epi8(m, keep + x), _mm256_set1_epi8(-1)),
                                    edge);
    _mm512_mask_storeu_epi16(e + x, m, edge);
  }
}

// As hblur_row, but stores h - 2^13 (in [-2^13, 2^13]) so that vblur_row_avx512 can add two rows in 16
// bits, and sets bit b of nonzero[] where block b (pixels 32b .. 32b + 31) of h is not all zero.
void hblur_row_avx512(const std::uint16_t* e, int w, const std::uint16_t* k, int ksize, std::uint16_t* h,
                      std::uint64_t* nonzero) {
  const __m512i bias = _mm512_set1_epi16(1 << 13);
  for (int x = 0, b = 0; x < w; x += 32, ++b) {
    __m512i acc = _mm512_and_si512(_mm512_set1_epi16(static_cast<short>(k[0])), _mm512_loadu_si512(e + x));
    for (int j = 1; j < ksize; ++j)
      acc = _mm512_add_epi16(
          acc, _mm512_and_si512(_mm512_set1_epi16(static_cast<short>(k[j])), _mm512_loadu_si512(e + x + j)));
    const __mmask32 m = tail_mask(w - x);
    if (b % 64 == 0) nonzero[b / 64] = 0;
    nonzero[b / 64] |= static_cast<std::uint64_t>(_mm512_mask_test_epi16_mask(m, acc, acc) != 0) << (b % 64);
    _mm512_mask_storeu_epi16(h + x, m, _mm512_sub_epi16(acc, bias));
  }
}

// m = floor((255 a + 2^13 kc) / 2^14) as in vblur_row (with 255 a = 2^14 (a >> 6) + 256 (a & 63) - a), then
// trunc((m + 0.5f) * fl(1 / kc)).
inline __m512i scaled_avx512(__m512i a, __m512i line, __m512i half, __m512 inv) {
  a = _mm512_min_epi32(a, line);
  const __m512i low = _mm512_sub_epi32(_mm512_slli_epi32(_mm512_and_si512(a, _mm512_set1_epi32(63)), 8), a);
  const __m512i m = _mm512_add_epi32(_mm512_srli_epi32(a, 6), _mm512_srai_epi32(_mm512_add_epi32(low, half), 14));
  return _mm512_cvttps_epi32(_mm512_mul_ps(_mm512_add_ps(_mm512_cvtepi32_ps(m), _mm512_set1_ps(0.5f)), inv));
}

// Rows i and 2r - i of the window added, or the centre row alone.
inline __m512i folded_rows_avx512(const std::uint16_t* const* rows, int i, int r, int x) {
  const __m512i c = _mm512_loadu_si512(rows[i] + x);
  return i < r ? _mm512_add_epi16(c, _mm512_loadu_si512(rows[2 * r - i] + x)) : c;
}

// Vertical sums of the biased rows of hblur_row_avx512. The Gaussian is symmetric, so rows j and 2r - j
// are added first (16 bits: the bias keeps the sum in [-2^14, 2^14]); the r + 1 sums are then multiplied
// and added two at a time with madd on pairs interleaved by unpack (16 x 16 -> 32 bits), and the bias
// comes back as sum_j k[j] 2^13 = 2^27. Blocks whose rows are all zero (nonzero: the OR of their flags)
// are zero. Then the scaling of vblur_row; packs restores the pixel order of the unpacked halves.
void vblur_row_avx512(const std::uint16_t* const* rows, const std::int32_t* k, int ksize, int w, std::int32_t kc,
                      const std::uint64_t* nonzero, std::uint8_t* out) {
  const int r = ksize / 2;
  const __m512i line = _mm512_set1_epi32(kc << 14), half = _mm512_set1_epi32(kc << 13);
  const __m512 inv = _mm512_set1_ps(1.0f / static_cast<float>(kc));
  for (int x = 0, b = 0; x < w; x += 32, ++b) {
    const __mmask32 m = tail_mask(w - x);
    if (!(nonzero[b / 64] >> (b % 64) & 1)) {
      _mm256_mask_storeu_epi8(out + x, m, _mm256_setzero_si256());
      continue;
    }
    __m512i alo = _mm512_set1_epi32(1 << 27), ahi = alo;
    for (int j = 0; j <= r; j += 2) {
      const __m512i a = folded_rows_avx512(rows, j, r, x);
      const __m512i b2 = j + 1 <= r ? folded_rows_avx512(rows, j + 1, r, x) : _mm512_setzero_si512();
      const __m512i kk = _mm512_set1_epi32((j + 1 <= r ? k[j + 1] << 16 : 0) | k[j]);
      alo = _mm512_add_epi32(alo, _mm512_madd_epi16(_mm512_unpacklo_epi16(a, b2), kk));
      ahi = _mm512_add_epi32(ahi, _mm512_madd_epi16(_mm512_unpackhi_epi16(a, b2), kk));
    }
    const __m512i q = _mm512_packs_epi32(scaled_avx512(alo, line, half, inv), scaled_avx512(ahi, line, half, inv));
    _mm256_mask_storeu_epi8(out + x, m, _mm512_cvtusepi16_epi8(q));
  }
}

}  // namespace

const Rows rows = {edge_row_avx512, hblur_row_avx512, vblur_row_avx512};
#elif defined(__AVX2__)
namespace {

using edge_internal::reflect_ends;

// The same three kernels with AVX2 intrinsics, for CPUs without AVX-512 (the x86-64-v3 level): 16 pixels (16-bit lanes)
// per vector, and the blocks of the non-zero flags are the same 32 pixels (two vectors), so the bookkeeping in
// edge_distance_map_fast is shared. AVX2 has no masked byte or word loads and stores: the scratch rows are read and
// written in whole vectors (within the padding to whole blocks), and the last partial vector of a caller's image (grey,
// keep, out) goes through a zero-padded copy on the stack.

// 16 bytes of a caller's row from p, n of them valid (zeros past them), widened to 16-bit lanes.
inline __m256i load_bytes_avx2(const std::uint8_t* p, int n) {
  if (n >= 16) return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  alignas(16) std::uint8_t t[16] = {};
  std::memcpy(t, p, static_cast<std::size_t>(n));
  return _mm256_cvtepu8_epi16(_mm_load_si128(reinterpret_cast<const __m128i*>(t)));
}

// The first n of the 32 bytes of v to a caller's row at p (nothing past them).
inline void store_bytes_avx2(std::uint8_t* p, __m256i v, int n) {
  if (n >= 32) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v);
    return;
  }
  alignas(32) std::uint8_t t[32];
  _mm256_store_si256(reinterpret_cast<__m256i*>(t), v);
  std::memcpy(p, t, static_cast<std::size_t>(n));
}

// 0xFFFF in the 16-bit lanes below n (any n: none when n <= 0, all when n >= 16).
inline __m256i lanes_below_avx2(int n) {
  const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<short>(std::clamp(n, 0, 16))), lane);
}

// Unaligned vector loads and stores of scratch rows from any pointer (as _mm512_loadu_si512 takes).
inline __m256i loadu_avx2(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
inline void storeu_avx2(void* p, __m256i v) { _mm256_storeu_si256(static_cast<__m256i*>(p), v); }

void edge_row_avx2(const std::uint8_t* g0, const std::uint8_t* g1, const std::uint8_t* g2, int w, std::int32_t limit,
                   const std::uint8_t* keep, std::int16_t* s, std::int16_t* d, std::uint16_t* e) {
  for (int x = 0; x < w; x += 16) {
    const __m256i a = load_bytes_avx2(g0 + x, w - x), b = load_bytes_avx2(g1 + x, w - x);
    const __m256i c = load_bytes_avx2(g2 + x, w - x);
    storeu_avx2(s + x + 1, _mm256_add_epi16(_mm256_add_epi16(a, c), _mm256_slli_epi16(b, 1)));
    storeu_avx2(d + x + 1, _mm256_sub_epi16(c, a));
  }
  reflect_ends(s, d, w);
  const __m256i lim = _mm256_set1_epi32(limit);
  for (int x = 0; x < w; x += 16) {
    const __m256i gx = _mm256_sub_epi16(loadu_avx2(s + x + 2), loadu_avx2(s + x));
    const __m256i d1 = loadu_avx2(d + x + 1);
    const __m256i gy =
        _mm256_add_epi16(_mm256_add_epi16(loadu_avx2(d + x), loadu_avx2(d + x + 2)), _mm256_add_epi16(d1, d1));
    // gx^2 + gy^2 of interleaved (gx, gy) pairs; packing the two halves back restores the pixel order.
    const __m256i lo = _mm256_unpacklo_epi16(gx, gy), hi = _mm256_unpackhi_epi16(gx, gy);
    const __m256i elo = _mm256_cmpgt_epi32(_mm256_madd_epi16(lo, lo), lim);
    const __m256i ehi = _mm256_cmpgt_epi32(_mm256_madd_epi16(hi, hi), lim);
    __m256i edge = _mm256_packs_epi32(elo, ehi);
    if (keep)
      edge = _mm256_andnot_si256(_mm256_cmpeq_epi16(load_bytes_avx2(keep + x, w - x), _mm256_setzero_si256()), edge);
    storeu_avx2(e + x, edge);
  }
}

// As hblur_row_avx512 (h - 2^13 stored, bit b of nonzero[] set where block b of h is not all zero), a
// block being two vectors; lanes past the width do not count.
void hblur_row_avx2(const std::uint16_t* e, int w, const std::uint16_t* k, int ksize, std::uint16_t* h,
                    std::uint64_t* nonzero) {
  const __m256i bias = _mm256_set1_epi16(1 << 13);
  for (int x = 0, b = 0; x < w; x += 32, ++b) {
    const __m256i k0 = _mm256_set1_epi16(static_cast<short>(k[0]));
    __m256i lo = _mm256_and_si256(k0, loadu_avx2(e + x)), hi = _mm256_and_si256(k0, loadu_avx2(e + x + 16));
    for (int j = 1; j < ksize; ++j) {
      const __m256i kj = _mm256_set1_epi16(static_cast<short>(k[j]));
      lo = _mm256_add_epi16(lo, _mm256_and_si256(kj, loadu_avx2(e + x + j)));
      hi = _mm256_add_epi16(hi, _mm256_and_si256(kj, loadu_avx2(e + x + 16 + j)));
    }
    const __m256i any = _mm256_or_si256(_mm256_and_si256(lo, lanes_below_avx2(w - x)),
                                        _mm256_and_si256(hi, lanes_below_avx2(w - x - 16)));
    if (b % 64 == 0) nonzero[b / 64] = 0;
    nonzero[b / 64] |= static_cast<std::uint64_t>(!_mm256_testz_si256(any, any)) << (b % 64);
    storeu_avx2(h + x, _mm256_sub_epi16(lo, bias));
    storeu_avx2(h + x + 16, _mm256_sub_epi16(hi, bias));
  }
}

// scaled_avx512 on 8 lanes.
inline __m256i scaled_avx2(__m256i a, __m256i line, __m256i half, __m256 inv) {
  a = _mm256_min_epi32(a, line);
  const __m256i low = _mm256_sub_epi32(_mm256_slli_epi32(_mm256_and_si256(a, _mm256_set1_epi32(63)), 8), a);
  const __m256i m = _mm256_add_epi32(_mm256_srli_epi32(a, 6), _mm256_srai_epi32(_mm256_add_epi32(low, half), 14));
  return _mm256_cvttps_epi32(_mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(m), _mm256_set1_ps(0.5f)), inv));
}

// Rows i and 2r - i of the window added, or the centre row alone.
inline __m256i folded_rows_avx2(const std::uint16_t* const* rows, int i, int r, int x) {
  const __m256i c = loadu_avx2(rows[i] + x);
  return i < r ? _mm256_add_epi16(c, loadu_avx2(rows[2 * r - i] + x)) : c;
}

// The scaled vertical sums of 16 pixels from x, as 16-bit lanes: the arithmetic of vblur_row_avx512.
inline __m256i vblur16_avx2(const std::uint16_t* const* rows, const std::int32_t* k, int r, int x, __m256i line,
                            __m256i half, __m256 inv) {
  __m256i alo = _mm256_set1_epi32(1 << 27), ahi = alo;
  for (int j = 0; j <= r; j += 2) {
    const __m256i a = folded_rows_avx2(rows, j, r, x);
    const __m256i b = j + 1 <= r ? folded_rows_avx2(rows, j + 1, r, x) : _mm256_setzero_si256();
    const __m256i kk = _mm256_set1_epi32((j + 1 <= r ? k[j + 1] << 16 : 0) | k[j]);
    alo = _mm256_add_epi32(alo, _mm256_madd_epi16(_mm256_unpacklo_epi16(a, b), kk));
    ahi = _mm256_add_epi32(ahi, _mm256_madd_epi16(_mm256_unpackhi_epi16(a, b), kk));
  }
  return _mm256_packs_epi32(scaled_avx2(alo, line, half, inv), scaled_avx2(ahi, line, half, inv));
}

// vblur_row_avx512 a block (two vectors) at a time. packus narrows the two vectors' results within
// 128-bit halves (pixels 0-7, 16-23, 8-15, 24-31 in 64-bit quarters); the permute puts them in order.
void vblur_row_avx2(const std::uint16_t* const* rows, const std::int32_t* k, int ksize, int w, std::int32_t kc,
                    const std::uint64_t* nonzero, std::uint8_t* out) {
  const int r = ksize / 2;
  const __m256i line = _mm256_set1_epi32(kc << 14), half = _mm256_set1_epi32(kc << 13);
  const __m256 inv = _mm256_set1_ps(1.0f / static_cast<float>(kc));
  for (int x = 0, b = 0; x < w; x += 32, ++b) {
    if (!(nonzero[b / 64] >> (b % 64) & 1)) {
      store_bytes_avx2(out + x, _mm256_setzero_si256(), w - x);
      continue;
    }
    const __m256i q = _mm256_packus_epi16(vblur16_avx2(rows, k, r, x, line, half, inv),
                                          vblur16_avx2(rows, k, r, x + 16, line, half, inv));
    store_bytes_avx2(out + x, _mm256_permute4x64_epi64(q, _MM_SHUFFLE(3, 1, 2, 0)), w - x);
  }
}

}  // namespace

const Rows rows = {edge_row_avx2, hblur_row_avx2, vblur_row_avx2};
#else
const Rows rows = {nullptr, nullptr, nullptr};
#endif

}  // namespace swarmtrack::edge_row_kernels::SWARMTRACK_ISA
