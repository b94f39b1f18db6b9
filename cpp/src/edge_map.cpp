// The edge map of features.hpp: grey conversion, the quantised Gaussian, the general (OpenCV) path and the
// fast row-by-row path with its portable, AVX-512 and AVX2 row kernels.
#include "swarmtrack/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "swarmtrack/image_kernels.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

constexpr std::int32_t kKernelOne = 1 << 14;  // fixed-point unit of the blur kernel

// OpenCV's fixed-point RGB2GRAY: a per-level kernel (cpp/kernels/image_kernels.cpp).
using image_kernels::rgb_to_grey_row;

}  // namespace

void rgb_to_grey(const ImageView& image, std::uint8_t* out) {
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  if (image.channels == 1) {
    std::copy(image.data, image.data + n, out);
    return;
  }
  rgb_to_grey_row(image.data, n, out);
}

std::vector<std::int32_t> quantised_gaussian(int ksize, double sigma) {
  // Weights of N(0, sigma) at -r..r, normalised, in units of 2^-14; the centre absorbs the rounding so
  // that they sum to exactly 2^14 (a flat region blurs to itself).
  std::vector<double> k(ksize);
  double sum = 0;
  for (int i = 0; i < ksize; ++i) {
    const double x = i - (ksize - 1) / 2.0;
    sum += k[i] = std::exp(-x * x / (2 * sigma * sigma));
  }
  std::vector<std::int32_t> q(ksize);
  std::int32_t total = 0;
  for (int i = 0; i < ksize; ++i) total += q[i] = static_cast<std::int32_t>(std::lround(k[i] / sum * kKernelOne));
  q[ksize / 2] += kKernelOne - total;
  return q;
}

namespace {

// The original general path, for kernels the fast path cannot take (see edge_distance_map).
// limit: squared-gradient threshold; k: the quantised kernel; near: the dilated silhouette or empty.
void edge_distance_map_general(const std::uint8_t* grey, int width, int height, std::int32_t limit,
                               const std::vector<std::int32_t>& k, const cv::Mat& near, std::uint8_t* out) {
  const cv::Mat g(height, width, CV_8UC1, const_cast<std::uint8_t*>(grey));
  cv::Mat gx, gy;
  cv::Sobel(g, gx, CV_16S, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(g, gy, CV_16S, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  // Separable blur of the binary edge map with the quantised Gaussian, in integers, reflect-101 borders.
  const int ksize = static_cast<int>(k.size()), r = ksize / 2;
  auto reflect = [](int i, int n) {
    if (n == 1) return 0;
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
    return i;
  };
  std::vector<std::uint8_t> edge(static_cast<std::size_t>(width + 2 * r));
  std::vector<std::int32_t> rows(static_cast<std::size_t>(width) * height);  // horizontal pass
  for (int y = 0; y < height; ++y) {
    const std::int16_t* a = gx.ptr<std::int16_t>(y);
    const std::int16_t* b = gy.ptr<std::int16_t>(y);
    const std::uint8_t* keep = near.empty() ? nullptr : near.ptr<std::uint8_t>(y);
    std::uint8_t* e = edge.data() + r;
    if (keep)
      for (int x = 0; x < width; ++x) e[x] = (a[x] * a[x] + b[x] * b[x] > limit) & (keep[x] != 0);
    else
      for (int x = 0; x < width; ++x) e[x] = a[x] * a[x] + b[x] * b[x] > limit;
    for (int x = 1; x <= r; ++x) e[-x] = e[reflect(-x, width)], e[width - 1 + x] = e[reflect(width - 1 + x, width)];
    std::int32_t* h = rows.data() + static_cast<std::size_t>(y) * width;
    std::fill(h, h + width, 0);
    for (int j = 0; j < ksize; ++j) {  // tap-major: each pass is a contiguous, vectorisable loop
      const std::int32_t w = k[j];
      const std::uint8_t* src = e - r + j;
      for (int x = 0; x < width; ++x) h[x] += w * src[x];
    }
  }
  // Vertical pass; a one-pixel line sums to 2^14 * k[centre]: out = min(255, round(255 * sum / that)).
  const std::int64_t line = static_cast<std::int64_t>(kKernelOne) * k[r];
  std::vector<std::int32_t> acc(width);  // at most 2^14 * 2^14
  for (int y = 0; y < height; ++y) {
    std::fill(acc.begin(), acc.end(), 0);
    for (int j = 0; j < ksize; ++j) {
      const std::int32_t* h = rows.data() + static_cast<std::size_t>(reflect(y - r + j, height)) * width;
      const std::int32_t w = k[j];
      for (int x = 0; x < width; ++x) acc[x] += w * h[x];
    }
    std::uint8_t* dst = out + static_cast<std::size_t>(y) * width;
    // floor((255 a + line / 2) / line) with a clipped to line: numerator and divisor are integers below
    // 2^37, and a non-integer quotient is at least 1 / line > 2^-29 from the next integer, so the
    // correctly rounded double division floors to the exact integer quotient (and vectorises).
    const double divisor = static_cast<double>(line), half = static_cast<double>(line / 2);
    for (int x = 0; x < width; ++x) {
      const double a = static_cast<double>(acc[x] < line ? acc[x] : line);
      dst[x] = static_cast<std::uint8_t>((255.0 * a + half) / divisor);
    }
  }
}

}  // namespace

namespace {

int reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// Row kernels of the fast edge map. The map is built row by row: Sobel of grey rows y-1..y+1 -> binary
// edges -> horizontal blur into a ring of 2r+1 rows -> vertical blur of the ring -> scaled output row, so
// everything stays in L1/L2. The portable kernels work on blocks of kBlock pixels with constant trip
// counts, which GCC vectorises for each clone even at -O2; the scratch rows are padded to whole blocks
// (kernels may compute, and write, garbage lanes past the width in them), the caller's images are only
// accessed below the width.
constexpr int kBlock = 64;

int whole_blocks(int w) { return (w + kBlock - 1) / kBlock * kBlock; }

// The Sobel rows' entries left and right of the image (x = -1 and w, at [0] and [w + 1]), by BORDER_REFLECT_101.
inline void reflect_ends(std::int16_t* s, std::int16_t* d, int w) {
  const int left = reflect101(-1, w) + 1, right = reflect101(w, w) + 1;
  s[0] = s[left], d[0] = d[left], s[w + 1] = s[right], d[w + 1] = d[right];
}

inline std::uint16_t edge_at(const std::int16_t* s, const std::int16_t* d, int x, std::int32_t limit) {
  const std::int32_t gx = s[x + 2] - s[x], gy = d[x] + 2 * d[x + 1] + d[x + 2];  // |gx|, |gy| <= 1020
  return gx * gx + gy * gy > limit ? 0xFFFF : 0;
}

// Binary edges of one row as 16-bit masks (0 or 0xFFFF), so that a blur tap is an AND. Exact integer
// Sobel (the same numbers as OpenCV's CV_16S 3x3 with BORDER_REFLECT_101): s and d (x at [x + 1]) are the
// vertical [1 2 1] smoothing and [-1 0 1] difference of the three rows.
void edge_row(const std::uint8_t* __restrict g0, const std::uint8_t* __restrict g1, const std::uint8_t* __restrict g2,
              int w, std::int32_t limit, const std::uint8_t* __restrict keep, std::int16_t* __restrict s,
              std::int16_t* __restrict d, std::uint16_t* __restrict e) {
  int x = 0;
  for (; x + kBlock <= w; x += kBlock)
    for (int i = x; i < x + kBlock; ++i) {
      s[i + 1] = static_cast<std::int16_t>(g0[i] + 2 * g1[i] + g2[i]);
      d[i + 1] = static_cast<std::int16_t>(g2[i] - g0[i]);
    }
  for (; x < w; ++x) {
    s[x + 1] = static_cast<std::int16_t>(g0[x] + 2 * g1[x] + g2[x]);
    d[x + 1] = static_cast<std::int16_t>(g2[x] - g0[x]);
  }
  reflect_ends(s, d, w);
  if (keep) {
    for (x = 0; x + kBlock <= w; x += kBlock)
      for (int i = x; i < x + kBlock; ++i) e[i] = edge_at(s, d, i, limit) & (keep[i] ? 0xFFFF : 0);
    for (; x < w; ++x) e[x] = edge_at(s, d, x, limit) & (keep[x] ? 0xFFFF : 0);
  } else {
    for (x = 0; x < w; x += kBlock)
      for (int i = x; i < x + kBlock; ++i) e[i] = edge_at(s, d, i, limit);
  }
}

// h[x] = sum_j k[j] e[x + j] (e padded by r on each side): at most the kernel's sum 2^14, so 16 bits.
void hblur_row(const std::uint16_t* __restrict e, int w, const std::uint16_t* __restrict k, int ksize,
               std::uint16_t* __restrict h) {
  for (int x = 0; x < w; x += kBlock) {
    for (int i = x; i < x + kBlock; ++i) h[i] = k[0] & e[i];
    for (int j = 1; j < ksize; ++j)
      for (int i = x; i < x + kBlock; ++i) h[i] = static_cast<std::uint16_t>(h[i] + (k[j] & e[i + j]));
  }
}

// out[x] = min(255, floor((255 a + line / 2) / line)) with a = sum_j k[j] rows[j][x] (< 2^28) and
// line = 2^14 kc. The kernel is symmetric, so rows j and 2r - j are added before multiplying. With a
// clipped to line, nested floor division floor(n / (2^14 kc)) = floor(floor(n / 2^14) / kc), the inner
// quotient m (< 2^22) computed without overflowing 32 bits by splitting a at bit 14; then floor(m / kc) =
// trunc((m + 0.5f) * fl(1 / kc)) in float, exactly: (m + 0.5) / kc is at least 0.5 / kc from an integer
// while the float error is below that (checked exhaustively for every kc in [1, 2^14] and m in
// [0, 255.5 kc], 3.4e10 cases).
// a[i] += kj (p[i] + q[i]) over a block; restrict tells the vectoriser that a is not one of the rows.
inline void add_taps(std::int32_t* __restrict a, const std::uint16_t* __restrict p, const std::uint16_t* __restrict q,
                     std::int32_t kj) {
  for (int i = 0; i < kBlock; ++i) a[i] += kj * (p[i] + q[i]);
}

void vblur_row(const std::uint16_t* const* rows, const std::int32_t* k, int ksize, int w, std::int32_t kc,
               std::uint8_t* __restrict out) {
  const int r = ksize / 2;
  const std::int32_t line = kc << 14, half = kc << 13;
  const float inv = 1.0f / static_cast<float>(kc);
  for (int x = 0; x < w; x += kBlock) {
    std::int32_t a[kBlock];
    std::uint8_t q[kBlock];
    const std::uint16_t* centre = rows[r] + x;
    for (int i = 0; i < kBlock; ++i) a[i] = kc * centre[i];
    for (int j = 0; j < r; ++j) add_taps(a, rows[j] + x, rows[ksize - 1 - j] + x, k[j]);
    for (int i = 0; i < kBlock; ++i) {
      const std::int32_t c = a[i] < line ? a[i] : line;
      const std::int32_t m = 255 * (c >> 14) + ((255 * (c & 0x3FFF) + half) >> 14);
      q[i] = static_cast<std::uint8_t>(static_cast<std::int32_t>((static_cast<float>(m) + 0.5f) * inv));
    }
    std::memcpy(out + x, q, static_cast<std::size_t>(std::min(kBlock, w - x)));
  }
}

#if SWARMTRACK_X86_DISPATCH
// The same three kernels with AVX-512 intrinsics, 32 pixels (16-bit lanes) at a time. They read the
// scratch rows up to the next multiple of 32 pixels (within the padding to whole blocks); the caller's
// images (grey, keep, out) are only touched through masked loads and stores.
inline __mmask32 tail_mask(int n) { return n >= 32 ? ~__mmask32(0) : (__mmask32(1) << n) - 1; }

SWARMTRACK_AVX512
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
    if (keep) edge = _mm512_maskz_mov_epi16(_mm256_test_epi8_mask(_mm256_maskz_loadu_epi8(m, keep + x),
                                                                    _mm256_set1_epi8(-1)), edge);
    _mm512_mask_storeu_epi16(e + x, m, edge);
  }
}

// As hblur_row, but stores h - 2^13 (in [-2^13, 2^13]) so that vblur_row_avx512 can add two rows in 16
// bits, and sets bit b of nonzero[] where block b (pixels 32b .. 32b + 31) of h is not all zero.
SWARMTRACK_AVX512
void hblur_row_avx512(const std::uint16_t* e, int w, const std::uint16_t* k, int ksize, std::uint16_t* h,
                      std::uint64_t* nonzero) {
  const __m512i bias = _mm512_set1_epi16(1 << 13);
  for (int x = 0, b = 0; x < w; x += 32, ++b) {
    __m512i acc = _mm512_and_si512(_mm512_set1_epi16(static_cast<short>(k[0])), _mm512_loadu_si512(e + x));
    for (int j = 1; j < ksize; ++j)
      acc = _mm512_add_epi16(acc, _mm512_and_si512(_mm512_set1_epi16(static_cast<short>(k[j])), _mm512_loadu_si512(e + x + j)));
    const __mmask32 m = tail_mask(w - x);
    if (b % 64 == 0) nonzero[b / 64] = 0;
    nonzero[b / 64] |= static_cast<std::uint64_t>(_mm512_mask_test_epi16_mask(m, acc, acc) != 0) << (b % 64);
    _mm512_mask_storeu_epi16(h + x, m, _mm512_sub_epi16(acc, bias));
  }
}

// m = floor((255 a + 2^13 kc) / 2^14) as in vblur_row (with 255 a = 2^14 (a >> 6) + 256 (a & 63) - a), then
// trunc((m + 0.5f) * fl(1 / kc)).
SWARMTRACK_AVX512 inline __m512i scaled_avx512(__m512i a, __m512i line, __m512i half, __m512 inv) {
  a = _mm512_min_epi32(a, line);
  const __m512i low = _mm512_sub_epi32(_mm512_slli_epi32(_mm512_and_si512(a, _mm512_set1_epi32(63)), 8), a);
  const __m512i m = _mm512_add_epi32(_mm512_srli_epi32(a, 6), _mm512_srai_epi32(_mm512_add_epi32(low, half), 14));
  return _mm512_cvttps_epi32(_mm512_mul_ps(_mm512_add_ps(_mm512_cvtepi32_ps(m), _mm512_set1_ps(0.5f)), inv));
}

// Rows i and 2r - i of the window added, or the centre row alone.
SWARMTRACK_AVX512 inline __m512i folded_rows_avx512(const std::uint16_t* const* rows, int i, int r, int x) {
  const __m512i c = _mm512_loadu_si512(rows[i] + x);
  return i < r ? _mm512_add_epi16(c, _mm512_loadu_si512(rows[2 * r - i] + x)) : c;
}

// Vertical sums of the biased rows of hblur_row_avx512. The Gaussian is symmetric, so rows j and 2r - j
// are added first (16 bits: the bias keeps the sum in [-2^14, 2^14]); the r + 1 sums are then multiplied
// and added two at a time with madd on pairs interleaved by unpack (16 x 16 -> 32 bits), and the bias
// comes back as sum_j k[j] 2^13 = 2^27. Blocks whose rows are all zero (nonzero: the OR of their flags)
// are zero. Then the scaling of vblur_row; packs restores the pixel order of the unpacked halves.
SWARMTRACK_AVX512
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

// The same three kernels with AVX2 intrinsics, for CPUs without AVX-512: 16 pixels (16-bit lanes) per
// vector, and the blocks of the non-zero flags are the same 32 pixels (two vectors), so the bookkeeping
// in edge_distance_map_fast is shared. AVX2 has no masked byte or word loads and stores: the scratch
// rows are read and written in whole vectors (within the padding to whole blocks), and the last partial
// vector of a caller's image (grey, keep, out) goes through a zero-padded copy on the stack.

// 16 bytes of a caller's row from p, n of them valid (zeros past them), widened to 16-bit lanes.
SWARMTRACK_AVX2 inline __m256i load_bytes_avx2(const std::uint8_t* p, int n) {
  if (n >= 16) return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  alignas(16) std::uint8_t t[16] = {};
  std::memcpy(t, p, static_cast<std::size_t>(n));
  return _mm256_cvtepu8_epi16(_mm_load_si128(reinterpret_cast<const __m128i*>(t)));
}

// The first n of the 32 bytes of v to a caller's row at p (nothing past them).
SWARMTRACK_AVX2 inline void store_bytes_avx2(std::uint8_t* p, __m256i v, int n) {
  if (n >= 32) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v);
    return;
  }
  alignas(32) std::uint8_t t[32];
  _mm256_store_si256(reinterpret_cast<__m256i*>(t), v);
  std::memcpy(p, t, static_cast<std::size_t>(n));
}

// 0xFFFF in the 16-bit lanes below n (any n: none when n <= 0, all when n >= 16).
SWARMTRACK_AVX2 inline __m256i lanes_below_avx2(int n) {
  const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<short>(std::clamp(n, 0, 16))), lane);
}

// Unaligned vector loads and stores of scratch rows from any pointer (as _mm512_loadu_si512 takes).
SWARMTRACK_AVX2 inline __m256i loadu_avx2(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
SWARMTRACK_AVX2 inline void storeu_avx2(void* p, __m256i v) { _mm256_storeu_si256(static_cast<__m256i*>(p), v); }

SWARMTRACK_AVX2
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
    const __m256i gy = _mm256_add_epi16(_mm256_add_epi16(loadu_avx2(d + x), loadu_avx2(d + x + 2)),
                                        _mm256_add_epi16(d1, d1));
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
SWARMTRACK_AVX2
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
SWARMTRACK_AVX2 inline __m256i scaled_avx2(__m256i a, __m256i line, __m256i half, __m256 inv) {
  a = _mm256_min_epi32(a, line);
  const __m256i low = _mm256_sub_epi32(_mm256_slli_epi32(_mm256_and_si256(a, _mm256_set1_epi32(63)), 8), a);
  const __m256i m = _mm256_add_epi32(_mm256_srli_epi32(a, 6), _mm256_srai_epi32(_mm256_add_epi32(low, half), 14));
  return _mm256_cvttps_epi32(_mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(m), _mm256_set1_ps(0.5f)), inv));
}

// Rows i and 2r - i of the window added, or the centre row alone.
SWARMTRACK_AVX2 inline __m256i folded_rows_avx2(const std::uint16_t* const* rows, int i, int r, int x) {
  const __m256i c = loadu_avx2(rows[i] + x);
  return i < r ? _mm256_add_epi16(c, loadu_avx2(rows[2 * r - i] + x)) : c;
}

// The scaled vertical sums of 16 pixels from x, as 16-bit lanes: the arithmetic of vblur_row_avx512.
SWARMTRACK_AVX2 inline __m256i vblur16_avx2(const std::uint16_t* const* rows, const std::int32_t* k, int r, int x,
                                            __m256i line, __m256i half, __m256 inv) {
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
SWARMTRACK_AVX2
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
#endif

struct EdgeScratch {
  std::vector<std::uint16_t> k16, e, ring;
  std::vector<std::int16_t> s, d;
  std::vector<const std::uint16_t*> rows;
  std::vector<int> slot, pad;
  std::vector<std::uint64_t> nonzero, window;
};

void edge_distance_map_fast(const std::uint8_t* grey, int width, int height, std::int32_t limit,
                            const std::vector<std::int32_t>& k, const std::uint8_t* keep, std::uint8_t* out,
                            int max_level) {
  const int ksize = static_cast<int>(k.size()), r = ksize / 2, w = width, h = height;
  const int slots = std::min(ksize, h);  // every source row a window [y - r, y + r] (reflected) needs
  const int stride = whole_blocks(w);
  // Scratch rows, kept per thread: nothing is allocated per frame (fresh large blocks cost page faults).
  // Every element a kernel reads is written first, except padding lanes whose results are never used.
  thread_local EdgeScratch scratch;
  auto& k16 = scratch.k16;
  auto& e = scratch.e;
  auto& ring = scratch.ring;
  auto& s = scratch.s;
  auto& d = scratch.d;
  auto& rows = scratch.rows;
  auto& slot = scratch.slot;
  auto& pad = scratch.pad;  // reflect-101 sources of the r entries left and right of a row
  k16.assign(k.begin(), k.end());
  e.resize(static_cast<std::size_t>(stride) + 2 * r);
  ring.resize(static_cast<std::size_t>(slots) * stride);
  s.resize(stride + 2), d.resize(stride + 2);
  rows.resize(ksize), slot.resize(ksize), pad.resize(2 * r);
  for (int i = 0; i < r; ++i) pad[i] = reflect101(-1 - i, w), pad[r + i] = reflect101(w + i, w);
  // The explicit-SIMD row kernels, AVX-512 or else AVX2 (the same signatures), up to max_level; without
  // them the portable ones.
#if SWARMTRACK_X86_DISPATCH
  const bool avx512 = max_level >= 4 && cpu_has_avx512();
  const bool simd = avx512 || (max_level >= 3 && cpu_has_avx2());
  const auto edge_simd = avx512 ? edge_row_avx512 : edge_row_avx2;
  const auto hblur_simd = avx512 ? hblur_row_avx512 : hblur_row_avx2;
  const auto vblur_simd = avx512 ? vblur_row_avx512 : vblur_row_avx2;
#else
  const bool simd = false;
#endif
  // SIMD: per ring row one bit per 32-pixel block that is not all zero, and their OR over a window.
  const int words = ((w + 31) / 32 + 63) / 64;
  auto& nonzero = scratch.nonzero;
  auto& window = scratch.window;
  nonzero.resize(simd ? static_cast<std::size_t>(slots) * words : 0), window.resize(words);
  auto source_row = [&](int y) {
    const std::uint8_t* g0 = grey + static_cast<std::size_t>(reflect101(y - 1, h)) * w;
    const std::uint8_t* g1 = grey + static_cast<std::size_t>(y) * w;
    const std::uint8_t* g2 = grey + static_cast<std::size_t>(reflect101(y + 1, h)) * w;
    const std::uint8_t* keep_row = keep ? keep + static_cast<std::size_t>(y) * w : nullptr;
    std::uint16_t* dst = ring.data() + static_cast<std::size_t>(y % slots) * stride;
#if SWARMTRACK_X86_DISPATCH
    if (simd) {
      edge_simd(g0, g1, g2, w, limit, keep_row, s.data(), d.data(), e.data() + r);
      for (int i = 0; i < r; ++i) e[r - 1 - i] = e[r + pad[i]], e[r + w + i] = e[r + pad[r + i]];
      hblur_simd(e.data(), w, k16.data(), ksize, dst, nonzero.data() + static_cast<std::size_t>(y % slots) * words);
      return;
    }
#endif
    edge_row(g0, g1, g2, w, limit, keep_row, s.data(), d.data(), e.data() + r);
    for (int i = 0; i < r; ++i) e[r - 1 - i] = e[r + pad[i]], e[r + w + i] = e[r + pad[r + i]];
    hblur_row(e.data(), w, k16.data(), ksize, dst);
  };
  int next = 0;  // the ring holds source rows [next - slots, next)
  for (int y = 0; y < h; ++y) {
    for (; next <= std::min(h - 1, y + r); ++next) source_row(next);
    for (int j = 0; j < ksize; ++j) slot[j] = reflect101(y - r + j, h) % slots;
    for (int j = 0; j < ksize; ++j) rows[j] = ring.data() + static_cast<std::size_t>(slot[j]) * stride;
    std::uint8_t* dst = out + static_cast<std::size_t>(y) * w;
#if SWARMTRACK_X86_DISPATCH
    if (simd) {
      std::fill(window.begin(), window.end(), 0);
      for (int j = 0; j < ksize; ++j)
        for (int i = 0; i < words; ++i) window[i] |= nonzero[static_cast<std::size_t>(slot[j]) * words + i];
      vblur_simd(rows.data(), k.data(), ksize, w, k[r], window.data(), dst);
      continue;
    }
#endif
    vblur_row(rows.data(), k.data(), ksize, w, k[r], dst);
  }
}

}  // namespace

void edge_distance_map(const std::uint8_t* grey, int width, int height, const FeatureOptions& o,
                       const std::uint8_t* silhouette, std::uint8_t* out, int max_level) {
  const std::vector<std::int32_t> k = quantised_gaussian(o.blur_ksize, o.blur_sigma);
  // |grad| / 4 > t  <=>  gx^2 + gy^2 > (4 t)^2, in exact integers.
  const double t2 = 16.0 * o.edge_threshold * o.edge_threshold;
  const std::int32_t limit = t2 >= 2147483647.0 ? 2147483647 : static_cast<std::int32_t>(std::floor(t2));
  cv::Mat near;
  if (o.mask_edges_with_silhouette && silhouette) {
    const cv::Mat s(height, width, CV_8UC1, const_cast<std::uint8_t*>(silhouette));
    const int r = o.mask_dilation_px;
    cv::dilate(s, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  }
  // The fast path's 16/32-bit bounds need non-negative weights (then each is at most 2^14) and a positive
  // centre; only absurd ksize / sigma combinations (thousands of taps) break that. (The weights are always
  // symmetric, which the fast path also uses.)
  if (k[k.size() / 2] <= 0 || *std::min_element(k.begin(), k.end()) < 0 || !std::equal(k.begin(), k.end(), k.rbegin()))
    edge_distance_map_general(grey, width, height, limit, k, near, out);
  else
    edge_distance_map_fast(grey, width, height, limit, k, near.empty() ? nullptr : near.ptr<std::uint8_t>(0), out,
                           max_level);
}

}  // namespace swarmtrack
