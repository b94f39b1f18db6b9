// swarmtrack_bench: times the C++ core on 1 and 2 threads and prints JSON (medians over repeats).
//
//   swarmtrack_bench [--repeats R] [--poses N] [--trackers-only]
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
#include "swarmtrack/features.hpp"
#include "swarmtrack/likelihood.hpp"
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/rng.hpp"
#include "swarmtrack/search/annealed_particle_filter.hpp"
#include "swarmtrack/search/annealed_pso.hpp"
#include "swarmtrack/search/particle_filter.hpp"
#include "swarmtrack/search/sequential_pso.hpp"
#include "swarmtrack/thread_pool.hpp"
#include "bench_scene.hpp"

using namespace swarmtrack;

namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double median_seconds(int repeats, const std::function<void()>& fn) {
  fn();  // warm up caches and the pool
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return median(std::move(t));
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
  bool trackers_only = false;  // skip the FK, projection, feature and likelihood benches
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--poses") && i + 1 < argc) n = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--trackers-only")) trackers_only = true;
    else {
      std::fprintf(stderr, "usage: swarmtrack_bench [--repeats R] [--poses N] [--trackers-only]\n");
      return 2;
    }
  }
  if (repeats < 1 || n < 1) {
    std::fprintf(stderr, "swarmtrack_bench: --repeats and --poses must be positive\n");
    return 2;
  }
  const BodyModel model = BodyModel::default_model();
  std::printf("{\n  \"machine\": {\"hardware_threads\": %d, \"kernels\": \"%s\"},\n  \"settings\": {\"poses\": %d, \"repeats\": %d},\n",
              ThreadPool::hardware_threads(), outline::kernel_level(), n, repeats);
  const int thread_counts[] = {1, 2};
  const bench::Scene scene = bench::make_scene(model);
  const std::vector<ImageView> images = bench::views(scene);
  if (!trackers_only) {
  const RowMatrixXd poses = random_valid_poses(model, n, 1);
  std::vector<double> markers(static_cast<std::size_t>(n) * kMarkers * 3);
  const Camera cam = bench_camera();
  RowMatrixXd points = Eigen::Map<RowMatrixXd>(markers.data(), n * kMarkers, 3);
  std::vector<double> uv(points.rows() * 2);
  std::vector<char> front(points.rows());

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
  // APSOPF's velocity draws: 93 normals per particle and iteration, as whole blocks the way the search
  // draws them (one thread; per draw).
  {
    const CounterRng rng(7);
    constexpr int kDraws = 100000, kBlocks = CounterRng::blocks_for(3 * kDof);
    double r[4 * kBlocks];
    static volatile double sink;  // keeps the draws from being optimised away
    const double s = median_seconds(repeats, [&] {
      for (int i = 0; i < kDraws; ++i) {
        rng.normal_blocks(1, static_cast<std::uint32_t>(i), 2, Stream::kVelocity, 0, r, kBlocks);
        sink = r[i % (3 * kDof)];
      }
    });
    std::printf("  \"random_normals\": {\"ns_per_draw_of_93\": %.1f},\n", 1e9 * s / kDraws);
  }
  std::printf("  \"projection\": {\"threads_1_points_per_s\": %.0f, \"threads_2_points_per_s\": %.0f, "
              "\"speedup_2_over_1\": %.3f},\n", proj[0], proj[1], proj[1] / proj[0]);

  // Features and likelihood on the default setting: 4 cameras, 644x488, default options, 1000 poses.
  double features_ms[2];
  std::shared_ptr<const Observation> obs;
  for (int k = 0; k < 2; ++k) {
    const auto fx = bench::extractor(scene, thread_counts[k]);
    const std::vector<const std::uint8_t*> no_masks(4, nullptr);
    // Into two recycled observations, alternating, as a tracking loop does (no fresh maps per frame).
    const std::shared_ptr<Observation> recycled[2] = {std::make_shared<Observation>(), std::make_shared<Observation>()};
    int frame = 0;
    features_ms[k] = 1e3 * median_seconds(repeats, [&] { fx->extract(images, no_masks, *recycled[++frame % 2]); });
    obs = recycled[frame % 2];
  }
  const int n_lik = 1000;
  RowMatrixXd lik_poses(n_lik, kDof);
  {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < n_lik; ++i)
      for (int d = 0; d < kDof; ++d)
        lik_poses(i, d) = std::clamp(scene.pose[d] + 2 * model.pose_parameters().motion_std[d] * normal(rng),
                                     model.pose_parameters().lower[d], model.pose_parameters().upper[d]);
  }
  double evals[2], samples = 0;
  std::vector<double> out(n_lik);
  for (int k = 0; k < 2; ++k) {
    LikelihoodOptions lo;
    lo.threads = thread_counts[k];
    Likelihood lik(model, scene.cameras, lo);
    lik.set_observation(obs);
    evals[k] = n_lik / median_seconds(repeats, [&] { lik.evaluate(lik_poses, out.data()); });
    std::vector<double> terms(Likelihood::kTermColumns * 4);
    lik.terms(scene.pose.data(), terms.data());
    samples = 0;
    for (int c = 0; c < 4; ++c) samples += terms[Likelihood::kTermColumns * c + 2] + terms[Likelihood::kTermColumns * c + 3];
  }
  std::printf("  \"features_ms_per_frame\": %.3f,\n  \"features_ms_per_frame_threads_2\": %.3f,\n",
              features_ms[0], features_ms[1]);
  std::printf("  \"likelihood\": {\"cpp_threads_1_evals_per_s\": %.0f, \"cpp_threads_2_evals_per_s\": %.0f, "
              "\"speedup_2_over_1\": %.3f, \"us_per_evaluation_per_core\": %.3f, \"samples_per_evaluation\": %.0f, "
              "\"poses\": %d, \"cameras\": 4, \"image\": \"644x488\"},\n",
              evals[0], evals[1], evals[1] / evals[0], 1e6 / evals[0], samples, n_lik);
  }  // !trackers_only

  // Trackers: frames per second at 1000 evaluations per frame, feature extraction of the frame included.
  MotionPrior prior;
  prior.max_abs_diff = 2 * model.pose_parameters().motion_std;
  prior.std = model.pose_parameters().motion_std;
  const char* names[4] = {"pf", "apf", "psopf", "apsopf"};
  const int frames = std::max(10, 2 * repeats);
  std::printf("  \"trackers\": {");
  for (int k = 0; k < 4; ++k) {
    double fps[2], overhead[2];
    for (int th = 0; th < 2; ++th) {
      LikelihoodOptions lo;
      lo.threads = thread_counts[th];
      auto lik = std::make_shared<Likelihood>(model, scene.cameras, lo);
      const auto fx = bench::extractor(scene, thread_counts[th]);
      std::unique_ptr<Tracker> t;
      if (k == 0) t = std::make_unique<ParticleFilter>(lik, prior, PfOptions());
      if (k == 1) t = std::make_unique<AnnealedParticleFilter>(lik, prior, ApfOptions());
      if (k == 2) t = std::make_unique<SequentialPSO>(lik, prior, PsoOptions());
      if (k == 3) t = std::make_unique<AnnealedPSO>(lik, prior, ApsoOptions());
      RowMatrixXd start(1, kDof);
      start.row(0) = scene.pose.transpose();
      t->initialise(start);
      const std::vector<const std::uint8_t*> no_masks(4, nullptr);
      std::vector<double> frame_s, outside;
      const std::shared_ptr<Observation> recycled[2] = {std::make_shared<Observation>(), std::make_shared<Observation>()};
      for (int f = 0; f < frames; ++f) {
        const auto t0 = std::chrono::steady_clock::now();
        // Two observations, alternating (the tracker holds the last one): no allocation per frame.
        auto o = recycled[f % 2];
        fx->extract(images, no_masks, *o);
        const Estimate e = t->step(o);
        const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        frame_s.push_back(dt);
        outside.push_back((e.seconds - e.likelihood_seconds) / dt);
      }
      // Medians over the frames, as for the other figures: a thread descheduled in one frame of a
      // short run would move a ratio of totals by a point or more.
      fps[th] = 1.0 / median(frame_s);
      overhead[th] = median(outside);
    }
    std::printf("%s\n    \"%s\": {\"fps_threads_1\": %.1f, \"fps_threads_2\": %.1f, \"search_overhead_threads_1\": %.3f, "
                "\"search_overhead_threads_2\": %.3f}", k ? "," : "", names[k], fps[0], fps[1], overhead[0], overhead[1]);
  }
  std::printf("\n  }\n}\n");
  return 0;
}
