#include "swarmtrack/features.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

constexpr double kTwoPi = 6.283185307179586;

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

void FeatureOptions::validate() const {
  require(std::isfinite(edge_threshold) && edge_threshold >= 0, "edge_threshold must be >= 0");
  require(blur_ksize >= 1 && blur_ksize % 2 == 1, "blur_ksize must be a positive odd number");
  require(std::isfinite(blur_sigma) && blur_sigma > 0, "blur_sigma must be > 0");
  require(mask_dilation_px >= 0, "mask_dilation_px must be >= 0");
  require(gmm_components >= 1 && gmm_components <= 8, "gmm_components must be in 1..8");
  require(gmm_iterations >= 0, "gmm_iterations must be >= 0");
  require(std::isfinite(min_std) && min_std > 0, "min_std must be > 0");
  require(std::isfinite(foreground_odds) && foreground_odds > 0, "foreground_odds must be > 0");
}

void rgb_to_grey(const ImageView& image, std::uint8_t* out) {
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  if (image.channels == 1) {
    std::copy(image.data, image.data + n, out);
    return;
  }
  // OpenCV's fixed-point RGB2GRAY: (4899 R + 9617 G + 1868 B + 2^13) >> 14.
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = image.data + 3 * i;
    out[i] = static_cast<std::uint8_t>((4899 * p[0] + 9617 * p[1] + 1868 * p[2] + 8192) >> 14);
  }
}

void edge_distance_map(const std::uint8_t* grey, int width, int height, const FeatureOptions& o,
                       const std::uint8_t* silhouette, std::uint8_t* out) {
  const cv::Mat g(height, width, CV_8UC1, const_cast<std::uint8_t*>(grey));
  cv::Mat gx, gy;
  cv::Sobel(g, gx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(g, gy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT_101);
  // |grad| / 4 > t  <=>  gx^2 + gy^2 > (4 t)^2
  const float t2 = static_cast<float>(16.0 * o.edge_threshold * o.edge_threshold);
  cv::Mat edges(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    const float* a = gx.ptr<float>(y);
    const float* b = gy.ptr<float>(y);
    float* e = edges.ptr<float>(y);
    for (int x = 0; x < width; ++x) e[x] = a[x] * a[x] + b[x] * b[x] > t2 ? 1.f : 0.f;
  }
  if (o.mask_edges_with_silhouette && silhouette) {
    const cv::Mat s(height, width, CV_8UC1, const_cast<std::uint8_t*>(silhouette));
    cv::Mat near;
    const int r = o.mask_dilation_px;
    cv::dilate(s, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    edges.setTo(0.f, near == 0);
  }
  const cv::Mat kernel = cv::getGaussianKernel(o.blur_ksize, o.blur_sigma, CV_64F);
  const float peak = static_cast<float>(kernel.at<double>(o.blur_ksize / 2));  // a 1-px line's value
  cv::Mat blurred;
  cv::sepFilter2D(edges, blurred, CV_32F, kernel, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
  for (int y = 0; y < height; ++y) {
    const float* b = blurred.ptr<float>(y);
    std::uint8_t* dst = out + static_cast<std::size_t>(y) * width;
    for (int x = 0; x < width; ++x) dst[x] = static_cast<std::uint8_t>(std::lround(255.f * std::min(1.f, b[x] / peak)));
  }
}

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
    std::vector<double> x(k * C), lum(k), r(k * K), mu(K * C), var(K * C), w(K), logp(K);
    std::vector<int> order(k);
    for (std::size_t p = begin; p < end; ++p) {
      for (int i = 0; i < k; ++i) {
        lum[i] = 0;
        for (int c = 0; c < C; ++c) lum[i] += x[i * C + c] = frames[i].data[p * C + c];
      }
      // Global statistics: the initial variance and the reset value of an empty component.
      std::vector<double> gmean(C, 0), gvar(C, 0);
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
        for (int i = 0; i < k; ++i) {  // E step, in logs
          double best = -1e300;
          for (int j = 0; j < K; ++j) {
            double l = std::log(w[j]);
            for (int c = 0; c < C; ++c) {
              const double d = x[i * C + c] - mu[j * C + c];
              l -= 0.5 * (d * d / var[j * C + c] + std::log(var[j * C + c]));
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
      for (int j = 0; j < K; ++j) {
        weight_[j * P + p] = static_cast<float>(w[j]);
        for (int c = 0; c < C; ++c) {
          mean_[(j * C + c) * P + p] = static_cast<float>(mu[j * C + c]);
          std_[(j * C + c) * P + p] = static_cast<float>(std::sqrt(var[j * C + c]));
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
}

void BackgroundModel::classify(const ImageView& image, std::uint8_t* out) const {
  require(image.width == width_ && image.height == height_ && image.channels == channels_,
          "background model: image size or channels differ from the background frames");
  const std::size_t P = static_cast<std::size_t>(width_) * height_;
  const int C = channels_;
  std::fill(out, out + P, std::uint8_t{255});
  for (int j = 0; j < components_; ++j) {
    const float* tau = tau_.data() + j * P;
    for (std::size_t p = 0; p < P; ++p) {
      float d2 = 0;
      for (int c = 0; c < C; ++c) {
        const float d = image.data[p * C + c] - mean_[(j * C + c) * P + p];
        d2 += d * d * inv_var_[(j * C + c) * P + p];
      }
      if (d2 <= tau[p]) out[p] = 0;
    }
  }
}

FeatureExtractor::FeatureExtractor(int cameras, const FeatureOptions& options, int threads)
    : options_(options), background_(static_cast<std::size_t>(std::max(cameras, 0))),
      pool_(std::make_unique<ThreadPool>(threads)) {
  options.validate();
  require(cameras >= 1, "feature extractor: need at least one camera");
}

FeatureExtractor::~FeatureExtractor() = default;

void FeatureExtractor::learn_background(int camera, const std::vector<ImageView>& frames) {
  require(camera >= 0 && camera < cameras(), "learn_background: camera index out of range");
  background_[camera] = std::make_unique<BackgroundModel>(frames, options_, *pool_);
}

const BackgroundModel& FeatureExtractor::background(int camera) const {
  require(camera >= 0 && camera < cameras() && background_[camera], "no background model for this camera");
  return *background_[camera];
}

Observation FeatureExtractor::extract(const std::vector<ImageView>& images,
                                      const std::vector<const std::uint8_t*>& masks) const {
  require(static_cast<int>(images.size()) == cameras(), "extract: need one image per camera");
  require(masks.size() == images.size(), "extract: need one mask entry per camera");
  for (int c = 0; c < cameras(); ++c) {
    const ImageView& im = images[c];
    require(im.data && im.width > 0 && im.height > 0 && (im.channels == 1 || im.channels == 3),
            "extract: camera " + std::to_string(c) + ": empty image or channels not 1 or 3");
    if (!masks[c]) {
      require(background_[c] != nullptr, "extract: camera " + std::to_string(c) +
                                             ": no background model and no foreground mask");
      const BackgroundModel& bg = *background_[c];
      require(bg.width() == im.width && bg.height() == im.height && bg.channels() == im.channels,
              "extract: camera " + std::to_string(c) + ": image size or channels differ from its background frames");
    }
  }
  Observation obs;
  obs.cameras.resize(images.size());
  // One task per camera: the maps of different cameras are independent.
  pool_->run(images.size(), [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t c = begin; c < end; ++c) {
      const ImageView& im = images[c];
      FeatureMaps& m = obs.cameras[c];
      const std::size_t P = static_cast<std::size_t>(im.width) * im.height;
      m.width = im.width, m.height = im.height;
      m.silhouette.resize(P);
      m.edge.resize(P);
      if (masks[c]) {
        for (std::size_t p = 0; p < P; ++p) m.silhouette[p] = masks[c][p] ? 255 : 0;
      } else {
        background_[c]->classify(im, m.silhouette.data());
      }
      std::vector<std::uint8_t> grey(P);
      rgb_to_grey(im, grey.data());
      edge_distance_map(grey.data(), im.width, im.height, options_, m.silhouette.data(), m.edge.data());
    }
  }, 1);
  return obs;
}

}  // namespace swarmtrack
