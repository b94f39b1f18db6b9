// The fast feature maps (row-streamed SIMD edge map, byte-interval grey silhouettes) against plain
// reference implementations of their definitions, byte for byte, over random images and options
// (tiny and odd sizes, colour and grey, masks given or learned, edge masking, blur kernels).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "swarmtrack/features.hpp"
#include "swarmtrack/thread_pool.hpp"

using namespace swarmtrack;

namespace {

int reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// The definition: integer Sobel (reflect-101), |grad| / 4 > t, optional masking by the dilated
// silhouette, 2-D blur with the quantised Gaussian in int64, min(255, floor((255 a + line/2) / line)).
std::vector<std::uint8_t> reference_edges(const std::vector<std::uint8_t>& g, int w, int h, const FeatureOptions& o,
                                          const std::uint8_t* silhouette) {
  auto at = [&](int x, int y) { return static_cast<std::int64_t>(g[reflect(y, h) * w + reflect(x, w)]); };
  const double t2 = 16.0 * o.edge_threshold * o.edge_threshold;
  const std::int64_t limit = t2 >= 2147483647.0 ? 2147483647 : static_cast<std::int64_t>(std::floor(t2));
  cv::Mat near;
  if (o.mask_edges_with_silhouette && silhouette) {
    const int r = o.mask_dilation_px;
    cv::dilate(cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(silhouette)), near,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  }
  std::vector<std::int64_t> e(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::int64_t gx = (at(x + 1, y - 1) + 2 * at(x + 1, y) + at(x + 1, y + 1)) -
                              (at(x - 1, y - 1) + 2 * at(x - 1, y) + at(x - 1, y + 1));
      const std::int64_t gy = (at(x - 1, y + 1) + 2 * at(x, y + 1) + at(x + 1, y + 1)) -
                              (at(x - 1, y - 1) + 2 * at(x, y - 1) + at(x + 1, y - 1));
      e[y * w + x] = gx * gx + gy * gy > limit && (near.empty() || near.at<std::uint8_t>(y, x) != 0);
    }
  const std::vector<std::int32_t> k = quantised_gaussian(o.blur_ksize, o.blur_sigma);
  const int r = o.blur_ksize / 2;
  const std::int64_t line = (std::int64_t{1} << 14) * k[r];
  std::vector<std::uint8_t> out(e.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::int64_t a = 0;
      for (int j = 0; j < o.blur_ksize; ++j)
        for (int i = 0; i < o.blur_ksize; ++i)
          a += std::int64_t{k[j]} * k[i] * e[reflect(y - r + j, h) * w + reflect(x - r + i, w)];
      out[y * w + x] = static_cast<std::uint8_t>(std::min<std::int64_t>(255, (255 * a + line / 2) / line));
    }
  return out;
}

// The definition: foreground unless some component has d^2 = sum_c (x_c - mean)^2 / var <= tau (float,
// in this order), with tau and 1 / var from the stored float parameters as the model derives them.
std::vector<std::uint8_t> reference_silhouette(const BackgroundModel& m, const std::vector<std::uint8_t>& image,
                                               const FeatureOptions& o) {
  const int K = m.components(), C = m.channels();
  const std::size_t P = static_cast<std::size_t>(m.width()) * m.height();
  const double log_uniform = std::log(o.foreground_odds) - C * std::log(256.0);
  std::vector<std::uint8_t> out(P);
  for (std::size_t p = 0; p < P; ++p) {
    bool background = false;
    for (int j = 0; j < K && !background; ++j) {
      double t = std::log(static_cast<double>(m.weights()[j * P + p])) - 0.5 * C * std::log(6.283185307179586) -
                 log_uniform;
      float d2 = 0;
      for (int c = 0; c < C; ++c) {
        const double s = m.stds()[(j * C + c) * P + p];
        t -= std::log(s);
        const float d = image[p * C + c] - m.means()[(j * C + c) * P + p];
        d2 += d * d * static_cast<float>(1.0 / (s * s));
      }
      background = d2 <= static_cast<float>(2 * t);
    }
    out[p] = background ? 0 : 255;
  }
  return out;
}

// style 0: noise; 1: stripes with noise; 2: a flat image with a few rectangles (mostly empty edge maps,
// so that the SIMD paths skip most blocks of the vertical blur).
std::vector<std::uint8_t> random_image(std::mt19937& rng, int w, int h, int channels, int style) {
  std::vector<std::uint8_t> im(static_cast<std::size_t>(w) * h * channels);
  std::normal_distribution<double> noise(0, 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        double v = style == 0 ? rng() % 256 : style == 1 ? ((x / 5 + y / 3 + c) % 3) * 90 + 20 + noise(rng) : 60;
        im[(static_cast<std::size_t>(y) * w + x) * channels + c] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
      }
  for (int n = style == 2 ? 3 : 0; n > 0; --n) {
    const int x0 = rng() % w, y0 = rng() % h, x1 = x0 + 1 + rng() % w / 3, y1 = y0 + 1 + rng() % h / 3;
    const std::uint8_t v = static_cast<std::uint8_t>(rng() % 256);
    for (int y = y0; y < std::min(h, y1); ++y)
      for (int x = x0; x < std::min(w, x1); ++x)
        for (int c = 0; c < channels; ++c) im[(static_cast<std::size_t>(y) * w + x) * channels + c] = v;
  }
  return im;
}

// The CPU levels whose edge map kernels differ: AVX-512 (4), AVX2 (3), portable (2); a level above this
// CPU's (or SWARMTRACK_CPU_LEVEL's) runs the best kernels it has.
constexpr int kLevels[] = {4, 3, 2};

}  // namespace

TEST(FeaturesExact, EdgeMapMatchesDefinition) {
  std::mt19937 rng(5);
  const int sizes[][2] = {{1, 1}, {2, 3}, {3, 2}, {1, 17}, {23, 1}, {5, 5}, {31, 9}, {33, 7}, {64, 4}, {65, 12}, {97, 41}};
  const int ksizes[] = {1, 3, 5, 7, 9, 15, 31};
  int case_id = 0;
  for (const auto& sz : sizes)
    for (int ks : ksizes) {
      const int w = sz[0], h = sz[1];
      FeatureOptions o;
      o.blur_ksize = ks;
      o.blur_sigma = 0.3 + (case_id % 7) * 1.3;
      o.edge_threshold = case_id % 5 == 0 ? 0.0 : (case_id % 11 == 0 ? 1e12 : 3.0 + case_id % 40);
      o.mask_edges_with_silhouette = case_id % 3 == 0;
      o.mask_dilation_px = case_id % 4;
      const std::vector<std::uint8_t> g = random_image(rng, w, h, 1, case_id % 2);
      std::vector<std::uint8_t> sil(g.size());
      for (auto& v : sil) v = rng() % 4 == 0 ? 255 : 0;
      const std::vector<std::uint8_t> expected = reference_edges(g, w, h, o, sil.data());
      for (int level : kLevels) {
        std::vector<std::uint8_t> out(g.size());
        edge_distance_map(g.data(), w, h, o, sil.data(), out.data(), level);
        ASSERT_EQ(out, expected) << w << "x" << h << " ksize " << ks << " level " << level;
      }
      ++case_id;
    }
}

// The AVX-512 and AVX2 row kernels against the portable ones, byte for byte: widths around and between
// their vector sizes (16 and 32 pixels) and blocks (32-pixel flags, 64-pixel scratch padding), up to the
// cameras' 644, with and without the silhouette mask, on images with mostly empty edge maps (skipped
// blocks) and busy ones. The reference is slow for large sizes: the portable path is checked against it
// up to 100 pixels and stands in for it beyond.
TEST(FeaturesExact, EdgeMapSameOnEveryPath) {
  std::mt19937 rng(17);
  const int widths[] = {1, 2, 3, 15, 16, 17, 31, 32, 33, 47, 63, 64, 65, 96, 100, 127, 129, 644};
  int case_id = 0;
  for (int w : widths)
    for (int style : {0, 1, 2})
      for (bool masked : {false, true}) {
        const int h = w == 644 ? 488 : 1 + case_id % 23;
        FeatureOptions o;
        o.blur_ksize = case_id % 4 == 0 ? 7 : 1 + 2 * (case_id % 9);
        o.blur_sigma = 0.5 + (case_id % 5) * 0.9;
        o.edge_threshold = style == 0 ? 40.0 + case_id % 30 : 2.0 + case_id % 20;
        o.mask_edges_with_silhouette = masked;
        o.mask_dilation_px = case_id % 3;
        const std::vector<std::uint8_t> g = random_image(rng, w, h, 1, style);
        // A silhouette of a few rectangles: the mask is zero over most of a row, not all of it.
        const std::vector<std::uint8_t> sil = random_image(rng, w, h, 1, 2);
        std::vector<std::uint8_t> fg(sil.size());
        for (std::size_t i = 0; i < sil.size(); ++i) fg[i] = sil[i] == 60 ? 0 : 255;
        std::vector<std::uint8_t> portable(g.size());
        edge_distance_map(g.data(), w, h, o, fg.data(), portable.data(), 2);
        if (w <= 100) ASSERT_EQ(portable, reference_edges(g, w, h, o, fg.data())) << w << "x" << h;
        for (int level : {4, 3}) {
          // The map in the middle of a larger buffer: nothing may be written outside it.
          std::vector<std::uint8_t> buffer(g.size() + 128, 0xA5);
          edge_distance_map(g.data(), w, h, o, fg.data(), buffer.data() + 64, level);
          ASSERT_EQ(std::vector<std::uint8_t>(buffer.begin() + 64, buffer.end() - 64), portable)
              << w << "x" << h << " style " << style << " masked " << masked << " ksize " << o.blur_ksize
              << " level " << level;
          ASSERT_TRUE(std::all_of(buffer.begin(), buffer.begin() + 64, [](std::uint8_t v) { return v == 0xA5; }));
          ASSERT_TRUE(std::all_of(buffer.end() - 64, buffer.end(), [](std::uint8_t v) { return v == 0xA5; }));
        }
        ++case_id;
      }
}

TEST(FeaturesExact, ExtractMatchesDefinition) {
  std::mt19937 rng(9);
  const int sizes[][2] = {{1, 1}, {2, 3}, {7, 1}, {1, 6}, {13, 11}, {40, 21}, {67, 30}};
  ThreadPool pool(2);
  int case_id = 0;
  for (const auto& sz : sizes)
    for (int channels : {1, 3}) {
      const int w = sz[0], h = sz[1];
      FeatureOptions o;
      o.gmm_components = 1 + case_id % 8;
      o.gmm_iterations = case_id % 3 == 0 ? 1 : 10;
      o.min_std = 1.0 + case_id % 9;
      o.foreground_odds = std::exp(case_id % 5 - 2.0);
      o.mask_edges_with_silhouette = case_id % 2 == 1;
      o.mask_dilation_px = case_id % 3;
      FeatureExtractor fx(2, o, 1 + case_id % 2);
      const std::vector<std::uint8_t> base = random_image(rng, w, h, channels, 1);
      std::vector<std::vector<std::uint8_t>> frames;
      std::vector<ImageView> views;
      for (int f = 0; f < 4; ++f) {
        frames.push_back(base);
        for (auto& v : frames.back()) v = static_cast<std::uint8_t>(std::clamp(v + static_cast<int>(rng() % 9) - 4, 0, 255));
      }
      for (const auto& f : frames) views.push_back({f.data(), w, h, channels});
      fx.learn_background(0, views);
      std::vector<std::uint8_t> image = frames[0], mask(static_cast<std::size_t>(w) * h);
      for (std::size_t i = 0; i < image.size(); ++i)
        if (rng() % 5 == 0) image[i] = static_cast<std::uint8_t>(rng() % 256);
      for (auto& v : mask) v = rng() % 3 == 0 ? static_cast<std::uint8_t>(1 + rng() % 255) : 0;
      const std::vector<ImageView> images = {{image.data(), w, h, channels}, {image.data(), w, h, channels}};
      const Observation obs = fx.extract(images, {nullptr, mask.data()});

      const std::vector<std::uint8_t> sil = reference_silhouette(fx.background(0), image, o);
      EXPECT_EQ(obs.cameras[0].silhouette, sil) << w << "x" << h << "x" << channels;
      std::vector<std::uint8_t> mask_sil(mask.size());
      for (std::size_t i = 0; i < mask.size(); ++i) mask_sil[i] = mask[i] ? 255 : 0;
      EXPECT_EQ(obs.cameras[1].silhouette, mask_sil);
      std::vector<std::uint8_t> grey(mask.size());
      rgb_to_grey(images[0], grey.data());
      if (channels == 3) {
        for (std::size_t i = 0; i < grey.size(); ++i)
          ASSERT_EQ(grey[i], (4899 * image[3 * i] + 9617 * image[3 * i + 1] + 1868 * image[3 * i + 2] + 8192) >> 14);
      }
      EXPECT_EQ(obs.cameras[0].edge, reference_edges(grey, w, h, o, sil.data()));
      EXPECT_EQ(obs.cameras[1].edge, reference_edges(grey, w, h, o, mask_sil.data()));
      ++case_id;
    }
}

TEST(FeaturesExact, ExtractIntoReusedObservation) {
  std::mt19937 rng(3);
  FeatureExtractor fx(2, FeatureOptions(), 2);
  Observation reused;
  for (int call = 0; call < 4; ++call) {  // sizes change between calls: the maps must follow
    const int w = 5 + 17 * (call % 3), h = 3 + 11 * ((call + 1) % 3);
    const std::vector<std::uint8_t> a = random_image(rng, w, h, 1, 0), b = random_image(rng, w, h, 3, 1);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h);
    for (auto& v : mask) v = rng() % 2 ? 0 : 7;
    const std::vector<ImageView> images = {{a.data(), w, h, 1}, {b.data(), w, h, 3}};
    const std::vector<const std::uint8_t*> masks = {mask.data(), mask.data()};
    fx.extract(images, masks, reused);
    const Observation fresh = fx.extract(images, masks);
    ASSERT_EQ(reused.cameras.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(reused.cameras[c].width, w);
      EXPECT_EQ(reused.cameras[c].height, h);
      EXPECT_EQ(reused.cameras[c].edge, fresh.cameras[c].edge);
      EXPECT_EQ(reused.cameras[c].silhouette, fresh.cameras[c].silhouette);
    }
  }
}
