// A synthetic 4-camera scene for the benchmark binary: the default subject painted as thick limb
// strokes over a textured, cluttered background, with noisy background frames.
#pragma once

#include <Eigen/Geometry>  // cross()
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/camera.hpp"
#include "swarmtrack/features.hpp"

namespace swarmtrack::bench {

struct Scene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> images;                    // one uint8 grey frame per camera
  std::vector<std::vector<cv::Mat>> backgrounds;  // per camera
  PoseVector pose;
};

inline Camera ring_camera(double angle, int width, int height) {
  CameraParameters p;
  p.fx = p.fy = 800.0 * width / 644;
  p.cx = width / 2.0 + 3, p.cy = height / 2.0 - 2, p.alpha = 0.0005;
  p.dist = {-0.22, 0.08, 0.0008, -0.0006, 0.0};
  const Eigen::Vector3d centre(4000 * std::cos(angle), 4000 * std::sin(angle), 1500);
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, 950) - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1)).normalized();
  const Eigen::Vector3d y = z.cross(x);
  p.R.row(0) = x.transpose(), p.R.row(1) = y.transpose(), p.R.row(2) = z.transpose();
  p.T = -p.R * centre;
  p.width = width, p.height = height;
  return Camera(p);
}

inline Scene make_scene(const BodyModel& model, int width = 644, int height = 488, int n_background = 5,
                        unsigned seed = 7) {
  Scene s;
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 3.f);
  s.pose = BodyModel::default_pose();
  s.pose[2] = 0.4, s.pose[16] = s.pose[22] = 0.3, s.pose[7] = 0.3, s.pose[11] = -0.2, s.pose[9] = -0.3;
  Workspace ws;
  forward_kinematics(model, s.pose.data(), ws);
  for (int c = 0; c < 4; ++c) {
    const Camera cam = ring_camera(0.3 + c * 1.5708, width, height);
    s.cameras.push_back(cam);
    cv::Mat small(height / 16 + 1, width / 16 + 1, CV_32F);
    cv::randu(small, 60, 190);
    cv::Mat bg;
    cv::resize(small, bg, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
    for (int k = 0; k < 8; ++k)  // clutter with sharp edges
      cv::rectangle(bg, cv::Rect(rng() % (width - 60), rng() % (height - 60), 10 + rng() % 50, 10 + rng() % 50),
                    cv::Scalar(30 + rng() % 190), cv::FILLED);
    cv::Mat img = bg.clone();
    for (int l = 0; l < kLimbs; ++l) {
      const RigidFrame& f = ws.limb[l];
      double u0, v0, u1, v1;
      const Eigen::Vector3d a = f.t, b = f.t + model.cone_length(l) * f.R.col(2);
      if (!cam.project(a, u0, v0) || !cam.project(b, u1, v1)) continue;
      const double r = 0.5 * (model.shape().limbs[l].bottom_radius + model.shape().limbs[l].top_radius);
      const int thickness = std::max(1, static_cast<int>(2 * r * cam.params().fx / cam.p_in_cam(a).z()));
      cv::line(img, cv::Point(int(u0), int(v0)), cv::Point(int(u1), int(v1)), cv::Scalar(235), thickness);
    }
    auto noisy = [&](const cv::Mat& m) {
      cv::Mat n(m.size(), CV_32F), out;
      for (int y = 0; y < n.rows; ++y)
        for (int x = 0; x < n.cols; ++x) n.at<float>(y, x) = m.at<float>(y, x) + noise(rng);
      n.convertTo(out, CV_8U);
      return out;
    };
    s.images.push_back(noisy(img));
    s.backgrounds.emplace_back();
    for (int k = 0; k < n_background; ++k) s.backgrounds.back().push_back(noisy(bg));
  }
  return s;
}

inline ImageView view(const cv::Mat& m) { return {m.data, m.cols, m.rows, m.channels()}; }

// A feature extractor that has learned the scene's backgrounds.
inline std::unique_ptr<FeatureExtractor> extractor(const Scene& s, int threads = 1) {
  auto fx = std::make_unique<FeatureExtractor>(static_cast<int>(s.cameras.size()), FeatureOptions(), threads);
  for (std::size_t c = 0; c < s.cameras.size(); ++c) {
    std::vector<ImageView> bg;
    for (const auto& m : s.backgrounds[c]) bg.push_back(view(m));
    fx->learn_background(static_cast<int>(c), bg);
  }
  return fx;
}

// The scene's images as views, one per camera.
inline std::vector<ImageView> views(const Scene& s) {
  std::vector<ImageView> images;
  for (const auto& m : s.images) images.push_back(view(m));
  return images;
}

// The features of the scene's frame.
inline std::shared_ptr<Observation> observe(const Scene& s) {
  return std::make_shared<Observation>(
      extractor(s)->extract(views(s), std::vector<const std::uint8_t*>(s.cameras.size(), nullptr)));
}

}  // namespace swarmtrack::bench
