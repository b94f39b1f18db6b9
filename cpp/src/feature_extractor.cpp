// The feature extractor of features.hpp: options validation, and per frame the silhouettes and edge maps
// of all cameras.
#include "swarmtrack/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "features_internal.hpp"
#include "swarmtrack/image_kernels.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

using feature_internal::require;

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

using image_kernels::mask_to_silhouette;  // a per-level kernel (cpp/kernels/image_kernels.cpp)

FeatureExtractor::FeatureExtractor(int cameras, const FeatureOptions& options, int threads)
    : options_(options), background_(static_cast<std::size_t>(std::max(cameras, 0))),
      pool_(ThreadPool::shared(threads)) {
  options.validate();
  require(cameras >= 1, "feature extractor: need at least one camera");
}

FeatureExtractor::~FeatureExtractor() = default;

void FeatureExtractor::learn_background(int camera, const std::vector<ImageView>& frames) {
  require(camera >= 0 && camera < cameras(), "learn_background: camera index out of range");
  background_[camera] = std::make_shared<const BackgroundModel>(frames, options_, *pool_);
}

FeatureExtractor::FeatureExtractor(const FeatureOptions& options,
                                   std::vector<std::shared_ptr<const BackgroundModel>> background,
                                   std::shared_ptr<ThreadPool> pool)
    : options_(options), background_(std::move(background)), pool_(std::move(pool)) {
  require(!background_.empty(), "feature extractor: need at least one camera");
}

FeatureExtractor FeatureExtractor::views(const std::vector<int>& cameras, int threads) const {
  std::vector<std::shared_ptr<const BackgroundModel>> models;
  for (int c : cameras) {
    require(c >= 0 && c < this->cameras(), "views: camera " + std::to_string(c) + " out of range");
    models.push_back(background_[c]);
  }
  return FeatureExtractor(options_, std::move(models), threads < 0 ? pool_ : ThreadPool::shared(threads));
}

const BackgroundModel& FeatureExtractor::background(int camera) const {
  require(camera >= 0 && camera < cameras() && background_[camera], "no background model for this camera");
  return *background_[camera];
}

Observation FeatureExtractor::extract(const std::vector<ImageView>& images,
                                      const std::vector<const std::uint8_t*>& masks) const {
  Observation obs;
  extract(images, masks, obs);
  return obs;
}

void FeatureExtractor::extract(const std::vector<ImageView>& images, const std::vector<const std::uint8_t*>& masks,
                               Observation& obs) const {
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
  obs.cameras.resize(images.size());
  obs.keypoints.clear();  // a recycled observation's keypoints were another frame's
  // One task per camera: the maps of different cameras are independent.
  pool_->run(images.size(), [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t c = begin; c < end; ++c) extract_camera(static_cast<int>(c), images[c], masks[c], obs.cameras[c]);
  }, 1);
}

void FeatureExtractor::extract_camera(int c, const ImageView& im, const std::uint8_t* mask, FeatureMaps& m) const {
  const std::size_t P = static_cast<std::size_t>(im.width) * im.height;
  m.width = im.width, m.height = im.height;
  m.silhouette.resize(P);
  m.edge.resize(P);
  if (!mask)
    background_[c]->classify(im, m.silhouette.data());
  else if (mask != m.silhouette.data())  // a mask already in the map is 0 / 255 (extract_files thresholds into it)
    mask_to_silhouette(mask, P, m.silhouette.data());
  thread_local std::vector<std::uint8_t> grey;  // per thread, kept; a grey image is used as it is
  if (im.channels == 3) {
    grey.resize(P);
    rgb_to_grey(im, grey.data());
  }
  edge_distance_map(im.channels == 3 ? grey.data() : im.data, im.width, im.height, options_, m.silhouette.data(),
                    m.edge.data());
}

int FeatureExtractor::extract_files(const std::vector<FrameFiles>& files, int mask_threshold, Observation& obs,
                                    BmpRead* why) const {
  require(static_cast<int>(files.size()) == cameras(), "extract_files: need one entry per camera");
  require(mask_threshold >= 0 && mask_threshold <= 255, "extract_files: mask_threshold must be in 0..255");
  for (int c = 0; c < cameras(); ++c) {
    const FrameFiles& f = files[c];
    require(f.width > 0 && f.height > 0, "extract_files: camera " + std::to_string(c) + ": no image size");
    if (f.mask.empty()) {
      require(background_[c] != nullptr, "extract_files: camera " + std::to_string(c) +
                                             ": no background model and no foreground mask");
      const BackgroundModel& bg = *background_[c];
      require(bg.width() == f.width && bg.height() == f.height && bg.channels() == 1,
              "extract_files: camera " + std::to_string(c) + ": image size or channels differ from its background frames");
    }
  }
  std::lock_guard<std::mutex> lock(files_mutex_);
  const std::size_t C = files.size();
  obs.cameras.resize(C);
  obs.keypoints.clear();
  file_images_.resize(C);
  for (std::size_t c = 0; c < C; ++c) {
    const std::size_t P = static_cast<std::size_t>(files[c].width) * files[c].height;
    file_images_[c].resize(P);
    obs.cameras[c].silhouette.resize(P);
  }
  // Files first, a task each: a camera's reads are a third of its work, so a thread that joins late (on
  // two cores the loop's Python holds one just after a step) still finds some before the edge maps,
  // which are the second batch, a task per camera.
  std::vector<BmpRead> result(C, BmpRead::taken), mask_result(C, BmpRead::taken);
  pool_->run(2 * C, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t c = i % C;
      const FrameFiles& f = files[c];
      if (i < C)
        result[c] = read_grey_bmp(f.image, f.width, f.height, -1, file_images_[c].data());
      else if (!f.mask.empty())
        mask_result[c] = read_grey_bmp(f.mask, f.width, f.height, mask_threshold, obs.cameras[c].silhouette.data());
    }
  }, 1);
  for (std::size_t c = 0; c < C; ++c)
    if (result[c] == BmpRead::taken) result[c] = mask_result[c];
  for (std::size_t c = 0; c < C; ++c)
    if (result[c] != BmpRead::taken) {
      if (why) *why = result[c];
      return static_cast<int>(c);
    }
  pool_->run(C, [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t c = begin; c < end; ++c) {
      const FrameFiles& f = files[c];
      extract_camera(static_cast<int>(c), ImageView{file_images_[c].data(), f.width, f.height, 1},
                     f.mask.empty() ? nullptr : obs.cameras[c].silhouette.data(), obs.cameras[c]);
    }
  }, 1);
  return -1;
}

}  // namespace swarmtrack
