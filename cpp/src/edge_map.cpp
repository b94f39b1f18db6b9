// The edge map of features.hpp: grey conversion, the quantised Gaussian, the general (OpenCV) path and the
// fast row-by-row path with its portable row kernels (the AVX-512 and AVX2 ones: cpp/kernels/edge_row_kernels.cpp).
#include "swarmtrack/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "edge_map_internal.hpp"
#include "swarmtrack/image_kernels.hpp"
#include "swarmtrack/kernel_dispatch.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

constexpr std::int32_t kKernelOne = 1 << 14;  // fixed-point unit of the blur kernel

// OpenCV's fixed-point RGB2GRAY: a per-level kernel (cpp/kernels/image_kernels.cpp).
using image_kernels::rgb_to_grey_row;
using edge_internal::reflect101;
using edge_internal::reflect_ends;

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


// Row kernels of the fast edge map. The map is built row by row: Sobel of grey rows y-1..y+1 -> binary
// edges -> horizontal blur into a ring of 2r+1 rows -> vertical blur of the ring -> scaled output row, so
// everything stays in L1/L2. The portable kernels work on blocks of kBlock pixels with constant trip
// counts, which GCC vectorises for each clone even at -O2; the scratch rows are padded to whole blocks
// (kernels may compute, and write, garbage lanes past the width in them), the caller's images are only
// accessed below the width.
constexpr int kBlock = 64;

int whole_blocks(int w) { return (w + kBlock - 1) / kBlock * kBlock; }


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
  // The explicit-SIMD row kernels of the dispatched level (AVX-512 at 4, AVX2 at 3: cpp/kernels/
  // edge_row_kernels.cpp), or of max_level if that is lower; without them (null) the portable ones.
  const edge_row_kernels::Rows simd_rows =
      max_level >= cpu_x86_level() ? kernels::chosen().edge_rows : kernels::for_level(max_level).edge_rows;
  const bool simd = simd_rows.edge != nullptr;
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
    if (simd) {
      simd_rows.edge(g0, g1, g2, w, limit, keep_row, s.data(), d.data(), e.data() + r);
      for (int i = 0; i < r; ++i) e[r - 1 - i] = e[r + pad[i]], e[r + w + i] = e[r + pad[r + i]];
      simd_rows.hblur(e.data(), w, k16.data(), ksize, dst, nonzero.data() + static_cast<std::size_t>(y % slots) * words);
      return;
    }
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
    if (simd) {
      std::fill(window.begin(), window.end(), 0);
      for (int j = 0; j < ksize; ++j)
        for (int i = 0; i < words; ++i) window[i] |= nonzero[static_cast<std::size_t>(slot[j]) * words + i];
      simd_rows.vblur(rows.data(), k.data(), ksize, w, k[r], window.data(), dst);
      continue;
    }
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
