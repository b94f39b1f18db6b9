#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "swarmtrack/camera.hpp"
#include "swarmtrack/thread_pool.hpp"

using namespace swarmtrack;

namespace {
CameraParameters simple() {
  CameraParameters p;
  p.fx = 800, p.fy = 780, p.cx = 320, p.cy = 240;
  p.T = Eigen::Vector3d(0, 0, 4000);
  return p;
}
}  // namespace

TEST(Camera, PinholeWithoutDistortion) {
  const Camera cam(simple());
  double u, v;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0, 0, 0), u, v));
  EXPECT_DOUBLE_EQ(u, 320);
  EXPECT_DOUBLE_EQ(v, 240);
  ASSERT_TRUE(cam.project(Eigen::Vector3d(400, -200, 0), u, v));
  EXPECT_DOUBLE_EQ(u, 320 + 800 * 0.1);
  EXPECT_DOUBLE_EQ(v, 240 - 780 * 0.05);
}

TEST(Camera, DistortionAndSkewFollowBouguet) {
  CameraParameters p = simple();
  p.alpha = 0.01;
  p.dist = {-0.3, 0.1, 0.002, -0.003, 0.05};
  const Camera cam(p);
  const double x = 0.2, y = -0.1, r2 = x * x + y * y;
  const double radial = 1 - 0.3 * r2 + 0.1 * r2 * r2 + 0.05 * r2 * r2 * r2;
  const double xd = x * radial + 2 * 0.002 * x * y - 0.003 * (r2 + 2 * x * x);
  const double yd = y * radial + 0.002 * (r2 + 2 * y * y) + 2 * -0.003 * x * y;
  double u, v;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(x * 4000, y * 4000, 0), u, v));
  EXPECT_NEAR(u, 800 * (xd + 0.01 * yd) + 320, 1e-9);
  EXPECT_NEAR(v, 780 * yd + 240, 1e-9);
}

TEST(Camera, BehindTheCameraIsFlaggedNotNaN) {
  const Camera cam(simple());
  double u, v;
  EXPECT_FALSE(cam.project(Eigen::Vector3d(10, 10, -4000), u, v));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(10, 10, -5000), u, v));
  EXPECT_EQ(u, Camera::kBehind);
  EXPECT_EQ(v, Camera::kBehind);
  RowMatrixXd pts(2, 3);
  pts << 0, 0, 0, 0, 0, -4000;
  double uv[4];
  bool front[2];
  ThreadPool pool(1);
  cam.project_batch(pts, uv, front, pool);
  EXPECT_TRUE(front[0]);
  EXPECT_FALSE(front[1]);
  for (double x : uv) EXPECT_TRUE(std::isfinite(x));
}

TEST(Camera, RejectsBadParameters) {
  CameraParameters p = simple();
  p.R(0, 1) = 0.2;  // not orthonormal
  EXPECT_THROW(Camera{p}, std::invalid_argument);
  p = simple();
  p.R = -Eigen::Matrix3d::Identity();  // a reflection
  EXPECT_THROW(Camera{p}, std::invalid_argument);
  p = simple();
  p.fx = 0;
  EXPECT_THROW(Camera{p}, std::invalid_argument);
  p = simple();
  p.dist[1] = std::nan("");
  EXPECT_THROW(Camera{p}, std::invalid_argument);
}
