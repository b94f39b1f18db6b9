// swarmtrack_bench: times the C++ core on 1 and 2 threads and prints JSON (medians over repeats).
//
//   swarmtrack_bench [--repeats R] [--poses N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/camera.hpp"
#include "swarmtrack/thread_pool.hpp"

using namespace swarmtrack;

namespace {

double median_seconds(int repeats, const std::function<void()>& fn) {
  fn();  // warm up caches and the pool
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

RowMatrixXd random_valid_poses(const BodyModel& model, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const PoseVector base = BodyModel::default_pose();
  RowMatrixXd poses(n, kDof);
  Workspace ws;
  for (int i = 0; i < n;) {
    PoseVector q;
    for (int d = 0; d < kDof; ++d) q[d] = base[d] + 3 * model.pose_parameters().motion_std[d] * normal(rng);
    q = q.cwiseMax(model.pose_parameters().lower).cwiseMin(model.pose_parameters().upper);
    forward_kinematics(model, q.data(), ws);
    if (self_intersecting(model, ws)) continue;
    poses.row(i++) = q.transpose();
  }
  return poses;
}

Camera bench_camera() {
  CameraParameters p;
  p.fx = p.fy = 800, p.cx = 322, p.cy = 244, p.alpha = 0.001;
  p.dist = {-0.2, 0.05, 0.001, -0.001, 0.0};
  // 4 m in front of the subject, looking along world +y at 1.2 m height.
  p.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  p.T = -p.R * Eigen::Vector3d(0, -4000, 1200);
  p.width = 644, p.height = 488;
  return Camera(p);
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 15, n = 20000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--poses") && i + 1 < argc) n = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: swarmtrack_bench [--repeats R] [--poses N]\n");
      return 2;
    }
  }
  if (repeats < 1 || n < 1) {
    std::fprintf(stderr, "swarmtrack_bench: --repeats and --poses must be positive\n");
    return 2;
  }
  const BodyModel model = BodyModel::default_model();
  const RowMatrixXd poses = random_valid_poses(model, n, 1);
  std::vector<double> markers(static_cast<std::size_t>(n) * kMarkers * 3);
  const Camera cam = bench_camera();
  RowMatrixXd points = Eigen::Map<RowMatrixXd>(markers.data(), n * kMarkers, 3);
  std::vector<double> uv(points.rows() * 2);
  std::vector<char> front(points.rows());

  std::printf("{\n  \"machine\": {\"hardware_threads\": %d},\n  \"settings\": {\"poses\": %d, \"repeats\": %d},\n",
              ThreadPool::hardware_threads(), n, repeats);
  const int thread_counts[] = {1, 2};
  double fk[2], proj[2];
  for (int k = 0; k < 2; ++k) {
    ThreadPool pool(thread_counts[k]);
    fk[k] = n / median_seconds(repeats, [&] { batch_markers(model, poses, markers.data(), pool); });
    points = Eigen::Map<RowMatrixXd>(markers.data(), n * kMarkers, 3);
    proj[k] = points.rows() / median_seconds(repeats, [&] {
      cam.project_batch(points, uv.data(), reinterpret_cast<bool*>(front.data()), pool);
    });
  }
  std::printf("  \"forward_kinematics\": {\"threads_1_poses_per_s\": %.0f, \"threads_2_poses_per_s\": %.0f, "
              "\"speedup_2_over_1\": %.3f},\n", fk[0], fk[1], fk[1] / fk[0]);
  std::printf("  \"projection\": {\"threads_1_points_per_s\": %.0f, \"threads_2_points_per_s\": %.0f, "
              "\"speedup_2_over_1\": %.3f}\n}\n", proj[0], proj[1], proj[1] / proj[0]);
  return 0;
}
