// Bouguet / OpenCV plumb-bob camera (docs/design.md#cameras): x_cam = R x_world + T (mm), then
// the 5-coefficient distortion (k1 k2 p1 p2 k3), skew alpha_c and the pixel mapping.
#pragma once

#include <Eigen/Core>
#include <array>

#include "swarmtrack/types.hpp"

namespace swarmtrack {

class ThreadPool;

struct CameraParameters {
  double fx = 0, fy = 0, cx = 0, cy = 0, alpha = 0;  // alpha: skew, K[0,1] = fx * alpha
  std::array<double, 5> dist{};                      // k1 k2 p1 p2 k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();   // cam_from_world rotation
  Eigen::Vector3d T = Eigen::Vector3d::Zero();       // cam_from_world translation, mm
  int width = 0, height = 0;                         // image size in pixels; 0 when unknown
};

class Camera {
 public:
  // Points nearer than this (mm, along the optical axis) count as behind the camera.
  static constexpr double kMinDepth = 1.0;
  // Pixel value written for points behind the camera: far outside any image, never NaN.
  static constexpr double kBehind = -1e6;

  // Throws std::invalid_argument: non-finite values, fx or fy <= 0, R not a rotation (tolerance 1e-4).
  explicit Camera(const CameraParameters& params);

  const CameraParameters& params() const { return p_; }
  Eigen::Vector3d p_in_cam(const Eigen::Vector3d& world) const { return p_.R * world + p_.T; }
  Eigen::Vector3d centre_in_world() const { return -p_.R.transpose() * p_.T; }

  // Pixel of a world point; returns false (and writes kBehind) when it is behind the camera.
  bool project(const Eigen::Vector3d& world, double& u, double& v) const {
    const Eigen::Vector3d c = p_in_cam(world);
    if (!(c.z() >= kMinDepth)) {
      u = v = kBehind;
      return false;
    }
    distort_and_map(c.x() / c.z(), c.y() / c.z(), u, v);
    return true;
  }
  // Normalised image coordinates (x, y) = (X/Z, Y/Z) to pixels.
  void distort_and_map(double x, double y, double& u, double& v) const {
    const double r2 = x * x + y * y;
    const auto& k = p_.dist;
    const double radial = 1 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    const double xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
    const double yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
    u = p_.fx * (xd + p_.alpha * yd) + p_.cx;
    v = p_.fy * yd + p_.cy;
  }

  // (n, 3) world points -> (n, 2) pixels and (n,) in-front flags.
  void project_batch(const Eigen::Ref<const RowMatrixXd>& points, double* uv, bool* in_front,
                     ThreadPool& pool) const;

 private:
  CameraParameters p_;
};

}  // namespace swarmtrack
