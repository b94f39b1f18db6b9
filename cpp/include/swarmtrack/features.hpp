// Per-camera image features of the paper's section 2.2: the edge distance map and the silhouette
// (foreground) map, built with OpenCV. Maps are compact uint8 arrays: 255 is "on an edge" /
// "foreground", 0 is "no edge" / "background"; the likelihood reads p = value / 255.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "swarmtrack/bmp_file.hpp"

namespace swarmtrack {

class ThreadPool;

struct FeatureOptions {
  // Edges: Sobel gradient magnitude / 4 (about the height of a step edge in grey levels) above
  // edge_threshold is an edge; the binary edge map is blurred with a Gaussian (blur_ksize, blur_sigma;
  // weights in 14-bit fixed point, exact integer arithmetic) and scaled so that a one-pixel line has
  // value 1 (clipped to [0, 1]).
  double edge_threshold = 20.0;
  int blur_ksize = 7;
  double blur_sigma = 1.5;
  // Keep only edges within mask_dilation_px of the silhouette (against background clutter).
  bool mask_edges_with_silhouette = false;
  int mask_dilation_px = 5;
  // Silhouettes: a per-pixel Gaussian mixture learned from background frames, against a uniform
  // foreground density 1/256 per channel; foreground when foreground_odds * uniform exceeds the
  // most likely background component (the max-component form of the mixture).
  int gmm_components = 3;
  int gmm_iterations = 10;
  double min_std = 6.0;  // grey levels; floor of each component's standard deviation
  double foreground_odds = 1.0;

  void validate() const;  // throws std::invalid_argument naming the option
};

// A read-only view of one uint8 image, (height, width, channels) row-major, channels 1 or 3 (RGB).
struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0, height = 0, channels = 1;
};

struct FeatureMaps {
  int width = 0, height = 0;
  std::vector<std::uint8_t> edge;        // height * width
  std::vector<std::uint8_t> silhouette;  // height * width
};

// A body joint a 2D keypoint detector (e.g. BlazePose) found in one camera's image: the joint's index in
// body_model.hpp's joint order, its pixel, and the detector's confidence in (0, 1].
struct Keypoint {
  int joint = 0;
  double u = 0, v = 0, confidence = 1;
};

// One frame's features, all cameras. keypoints: per camera, or empty (no detector); the extractor's
// extract() leaves them empty, the caller adds them.
struct Observation {
  std::vector<FeatureMaps> cameras;
  std::vector<std::vector<Keypoint>> keypoints;
};

// One camera's files of a frame, for FeatureExtractor::extract_files: its image and its foreground mask
// (empty: classify with the background model), BMPs of width x height that read_grey_bmp reads.
struct FrameFiles {
  std::string image, mask;
  int width = 0, height = 0;
};

// Per-pixel Gaussian mixture of the background of one camera (learned once; classification is cheap).
class BackgroundModel {
 public:
  // frames: k images of identical size and channels.
  BackgroundModel(const std::vector<ImageView>& frames, const FeatureOptions& options, ThreadPool& pool);
  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  int components() const { return components_; }
  // out[i] = 255 where the image is foreground, else 0.
  void classify(const ImageView& image, std::uint8_t* out) const;
  // Per-pixel parameters, planar: mean[k][c][pixel], std[k][c][pixel], weight[k][pixel].
  const std::vector<float>& means() const { return mean_; }
  const std::vector<float>& stds() const { return std_; }
  const std::vector<float>& weights() const { return weight_; }

 private:
  void grey_intervals(ThreadPool& pool);

  int width_, height_, channels_, components_;
  std::vector<float> mean_, std_, weight_;
  std::vector<float> inv_var_, tau_;  // d^2 <= tau[k][pixel] means component k claims the pixel
  // Grey images: the values each pixel's components claim, as intervals_ merged intervals of bytes,
  // planar [interval][lo, hi][pixel] (intervals_ == 0: classify with the float test).
  int intervals_ = 0;
  std::vector<std::uint8_t> interval_;
};

class FeatureExtractor {
 public:
  FeatureExtractor(int cameras, const FeatureOptions& options, int threads = 0);
  ~FeatureExtractor();
  const FeatureOptions& options() const { return options_; }
  int cameras() const { return static_cast<int>(background_.size()); }

  void learn_background(int camera, const std::vector<ImageView>& frames);
  bool has_background(int camera) const { return background_.at(camera) != nullptr; }
  const BackgroundModel& background(int camera) const;
  // An extractor of the given cameras of this one, in that order, with the same options and learned
  // background models (shared: a model does not change once learned), so a subset of the views (a
  // held-out-view track) or another thread count does not learn them again; threads < 0: this one's.
  FeatureExtractor views(const std::vector<int>& cameras, int threads = -1) const;

  // All cameras of one frame. masks: per camera a ready-made foreground mask (non-zero = foreground)
  // or nullptr to classify with the learned background model.
  Observation extract(const std::vector<ImageView>& images,
                      const std::vector<const std::uint8_t*>& masks) const;
  // The same into an existing observation, reusing its maps' memory where the sizes match: a caller that
  // recycles observations (e.g. two, alternating) allocates nothing per frame. Fresh 300 KB maps per frame
  // cost page faults (glibc returns freed heap tops to the system), about as much as the extraction itself.
  void extract(const std::vector<ImageView>& images, const std::vector<const std::uint8_t*>& masks,
               Observation& out) const;
  // The same from BMP files, the mask thresholded at mask_threshold (255 where the grey value exceeds it)
  // as a ready-made mask, in two batches on the pool: one task per file (read_grey_bmp: an image into a
  // buffer of the extractor's, a mask straight into the silhouette map), then one per camera (its maps).
  // The maps are those of extract() on the decoded images and masks. Returns -1, or the first camera with a file read_grey_bmp
  // did not take (why: what it did with it); out is then unspecified, and the caller reads the frame the
  // general way.
  int extract_files(const std::vector<FrameFiles>& files, int mask_threshold, Observation& out,
                    BmpRead* why = nullptr) const;

 private:
  FeatureExtractor(const FeatureOptions& options, std::vector<std::shared_ptr<const BackgroundModel>> background,
                   std::shared_ptr<ThreadPool> pool);
  // One camera's maps from its decoded image and mask (nullptr: the background model), on this thread.
  void extract_camera(int camera, const ImageView& image, const std::uint8_t* mask, FeatureMaps& maps) const;

  FeatureOptions options_;
  std::vector<std::shared_ptr<const BackgroundModel>> background_;
  std::shared_ptr<ThreadPool> pool_;  // ThreadPool::shared
  // extract_files' images between its two batches (read, then edge maps), one per camera; the mutex makes
  // concurrent calls take turns with them.
  mutable std::mutex files_mutex_;
  mutable std::vector<std::vector<std::uint8_t>> file_images_;
};

// The edge distance map of one greyscale image (uint8, height * width); silhouette may be null. The row
// kernels for the CPU's x86-64 level, at most max_level (AVX-512 at 4, AVX2 at 3, else the portable
// ones), so tests can compare them: every level gives the same bytes.
void edge_distance_map(const std::uint8_t* grey, int width, int height, const FeatureOptions& options,
                       const std::uint8_t* silhouette, std::uint8_t* out, int max_level = 4);
// The blur kernel: Gaussian weights in units of 2^-14 summing to exactly 2^14.
std::vector<std::int32_t> quantised_gaussian(int ksize, double sigma);
// RGB to grey exactly as OpenCV's fixed-point conversion.
void rgb_to_grey(const ImageView& image, std::uint8_t* out);

}  // namespace swarmtrack
