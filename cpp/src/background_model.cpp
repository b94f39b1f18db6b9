// The background model of features.hpp: a per-pixel Gaussian mixture learned from background frames, and
// the silhouettes it classifies.
#include "swarmtrack/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "features_internal.hpp"
#include "swarmtrack/background_kernels.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

constexpr double kTwoPi = 6.283185307179586;

using feature_internal::require;

}  // namespace

BackgroundModel::BackgroundModel(const std::vector<ImageView>& frames, const FeatureOptions& o, ThreadPool& pool) {
  o.validate();
  require(!frames.empty(), "background model: no background frames");
  width_ = frames[0].width, height_ = frames[0].height, channels_ = frames[0].channels;
  for (const auto& f : frames)
    require(f.width == width_ && f.height == height_ && f.channels == channels_,
            "background model: frames differ in size or channel count");
  const int K = components_ = o.gmm_components, C = channels_;
  const std::size_t P = static_cast<std::size_t>(width_) * height_;
  const int k = static_cast<int>(frames.size());
  mean_.assign(K * C * P, 0.f);
  std_.assign(K * C * P, 0.f);
  weight_.assign(K * P, 0.f);
  const double var_floor = o.min_std * o.min_std;

  pool.run(P, [&](std::size_t begin, std::size_t end, int) {
    std::vector<double> x(k * C), lum(k), r(k * K), mu(K * C), var(K * C), w(K), logp(K), gmean(C), gvar(C);
    std::vector<double> logw(K), logvar(K * C);
    std::vector<int> order(k);
    for (std::size_t p = begin; p < end; ++p) {
      for (int i = 0; i < k; ++i) {
        lum[i] = 0;
        for (int c = 0; c < C; ++c) lum[i] += x[i * C + c] = frames[i].data[p * C + c];
      }
      // Global statistics: the initial variance and the reset value of an empty component.
      std::fill(gmean.begin(), gmean.end(), 0.0);
      std::fill(gvar.begin(), gvar.end(), 0.0);
      for (int c = 0; c < C; ++c) {
        for (int i = 0; i < k; ++i) gmean[c] += x[i * C + c] / k;
        for (int i = 0; i < k; ++i) gvar[c] += (x[i * C + c] - gmean[c]) * (x[i * C + c] - gmean[c]) / k;
        gvar[c] = std::max(gvar[c], var_floor);
      }
      // Initial means: samples at evenly spaced luminance quantiles (deterministic).
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return lum[a] < lum[b]; });
      for (int j = 0; j < K; ++j) {
        const int i = order[std::min(k - 1, static_cast<int>((j + 0.5) * k / K))];
        for (int c = 0; c < C; ++c) mu[j * C + c] = x[i * C + c], var[j * C + c] = gvar[c];
        w[j] = 1.0 / K;
      }
      for (int it = 0; it < o.gmm_iterations; ++it) {
        // The logs of the weights and variances once per iteration, not once per sample: the same
        // values, so the same bits, with k times fewer logs (4 cameras x 10 frames of 644x488: 8.0 s
        // CPU before, 5.0 s after).
        for (int j = 0; j < K; ++j) logw[j] = std::log(w[j]);
        for (int jc = 0; jc < K * C; ++jc) logvar[jc] = std::log(var[jc]);
        for (int i = 0; i < k; ++i) {  // E step, in logs
          double best = -1e300;
          for (int j = 0; j < K; ++j) {
            double l = logw[j];
            for (int c = 0; c < C; ++c) {
              const double d = x[i * C + c] - mu[j * C + c];
              l -= 0.5 * (d * d / var[j * C + c] + logvar[j * C + c]);
            }
            logp[j] = l;
            best = std::max(best, l);
          }
          double sum = 0;
          for (int j = 0; j < K; ++j) sum += r[i * K + j] = std::exp(logp[j] - best);
          for (int j = 0; j < K; ++j) r[i * K + j] /= sum;
        }
        for (int j = 0; j < K; ++j) {  // M step
          double n = 0;
          for (int i = 0; i < k; ++i) n += r[i * K + j];
          if (n < 1e-3) {  // an empty component restarts at the global statistics with little weight
            for (int c = 0; c < C; ++c) mu[j * C + c] = gmean[c], var[j * C + c] = gvar[c];
            w[j] = 1e-3;
            continue;
          }
          w[j] = n / k;
          for (int c = 0; c < C; ++c) {
            double m = 0, v = 0;
            for (int i = 0; i < k; ++i) m += r[i * K + j] * x[i * C + c];
            m /= n;
            for (int i = 0; i < k; ++i) v += r[i * K + j] * (x[i * C + c] - m) * (x[i * C + c] - m);
            mu[j * C + c] = m;
            var[j * C + c] = std::max(v / n, var_floor);
          }
        }
        double wsum = 0;
        for (int j = 0; j < K; ++j) wsum += w[j];
        for (int j = 0; j < K; ++j) w[j] /= wsum;
      }
      // Heaviest component first: classification stops at the first component that claims a pixel.
      std::vector<int> rank(K);
      std::iota(rank.begin(), rank.end(), 0);
      std::stable_sort(rank.begin(), rank.end(), [&](int a, int b) { return w[a] > w[b]; });
      for (int j = 0; j < K; ++j) {
        const int src = rank[j];
        weight_[j * P + p] = static_cast<float>(w[src]);
        for (int c = 0; c < C; ++c) {
          mean_[(j * C + c) * P + p] = static_cast<float>(mu[src * C + c]);
          std_[(j * C + c) * P + p] = static_cast<float>(std::sqrt(var[src * C + c]));
        }
      }
    }
  }, 256);

  // Component j claims pixel value x when w_j N_j(x) >= odds * 256^-C, i.e. when its squared
  // Mahalanobis distance is at most tau_j = 2 (ln w_j - C/2 ln 2 pi - sum_c ln std_jc - ln(odds 256^-C)).
  inv_var_.resize(K * C * P);
  tau_.resize(K * P);
  const double log_uniform = std::log(o.foreground_odds) - C * std::log(256.0);
  for (int j = 0; j < K; ++j)
    for (std::size_t p = 0; p < P; ++p) {
      double t = std::log(static_cast<double>(weight_[j * P + p])) - 0.5 * C * std::log(kTwoPi) - log_uniform;
      for (int c = 0; c < C; ++c) {
        const double s = std_[(j * C + c) * P + p];
        inv_var_[(j * C + c) * P + p] = static_cast<float>(1.0 / (s * s));
        t -= std::log(s);
      }
      tau_[j * P + p] = static_cast<float>(2 * t);
    }
  if (C == 1) grey_intervals(pool);
}

// The per-level kernels (cpp/kernels/background_kernels.cpp).
using background_kernels::claimed_values;
using background_kernels::classify_float;
using background_kernels::classify_grey;

void BackgroundModel::grey_intervals(ThreadPool& pool) {
  // For one channel, fl(fl(x - mean)^2 * inv_var) is monotone in |x - mean| (rounding is monotone), so
  // each component claims an interval of grey values and a pixel's background values are a union of at
  // most K intervals. Merged and stored as bytes, classifying is a few byte compares per pixel instead of
  // K float tests on 12 bytes each. The claim sets are evaluated exactly, so this is bit-identical; a set
  // that is not an interval (impossible, but checked) keeps the float test.
  const int K = components_;
  const std::size_t P = static_cast<std::size_t>(width_) * height_;
  std::vector<std::uint8_t> lo(K * P), hi(K * P), count(P);
  std::vector<char> ok(P, 1);
  pool.run(P, [&](std::size_t begin, std::size_t end, int) {
    std::uint8_t claim[256];
    std::vector<std::pair<int, int>> iv;
    for (std::size_t p = begin; p < end; ++p) {
      iv.clear();
      for (int j = 0; j < K; ++j) {
        claimed_values(mean_[j * P + p], inv_var_[j * P + p], tau_[j * P + p], claim);
        int first = 0, last = 255;
        while (first < 256 && !claim[first]) ++first;
        if (first == 256) continue;
        while (!claim[last]) --last;
        for (int x = first; x <= last; ++x) ok[p] &= claim[x];
        iv.emplace_back(first, last);
      }
      std::sort(iv.begin(), iv.end());
      int n = 0;  // merge overlapping and adjacent intervals in place
      for (const auto& v : iv) {
        if (n > 0 && v.first <= iv[n - 1].second + 1) iv[n - 1].second = std::max(iv[n - 1].second, v.second);
        else iv[n++] = v;
      }
      count[p] = static_cast<std::uint8_t>(n);
      for (int i = 0; i < n; ++i) lo[i * P + p] = static_cast<std::uint8_t>(iv[i].first), hi[i * P + p] = static_cast<std::uint8_t>(iv[i].second);
    }
  }, 256);
  if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return;
  const int n = std::max(1, static_cast<int>(*std::max_element(count.begin(), count.end())));
  // Planar [interval][lo, hi][pixel]; a pixel with fewer intervals gets empty ones, [255, 0].
  interval_.resize(2 * n * P);
  for (int i = 0; i < n; ++i)
    for (std::size_t p = 0; p < P; ++p) {
      const bool has = i < count[p];
      interval_[(2 * i) * P + p] = has ? lo[i * P + p] : 255;
      interval_[(2 * i + 1) * P + p] = has ? hi[i * P + p] : 0;
    }
  intervals_ = n;
}


void BackgroundModel::classify(const ImageView& image, std::uint8_t* out) const {
  require(image.width == width_ && image.height == height_ && image.channels == channels_,
          "background model: image size or channels differ from the background frames");
  const std::size_t P = static_cast<std::size_t>(width_) * height_;
  if (intervals_ > 0)
    classify_grey(image.data, interval_.data(), intervals_, P, out);
  else
    classify_float(image.data, channels_, components_, P, mean_.data(), inv_var_.data(), tau_.data(), out);
}

}  // namespace swarmtrack
