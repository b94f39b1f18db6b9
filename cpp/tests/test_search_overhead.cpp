// The search's fast paths give exactly the answers of the plain ones: the culled self-intersection
// test, the fused passes of the trackers (same particles, weights and estimates for any thread count),
// the thread pool's chunking, and the evaluation accounting.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <random>
#include <vector>

#include "bench_scene.hpp"
#include "swarmtrack/body_model.hpp"
#include "swarmtrack/search/annealed_particle_filter.hpp"
#include "swarmtrack/search/annealed_pso.hpp"
#include "swarmtrack/search/particle_filter.hpp"
#include "swarmtrack/search/sequential_pso.hpp"
#include "swarmtrack/thread_pool.hpp"

using namespace swarmtrack;

namespace {

// The self-intersection test as it was before the bounding-box culling: every tested pair, exactly.
bool self_intersecting_every_pair(const BodyModel& model, const Workspace& ws) {
  for (const auto& [i, j] : model.tested_pairs()) {
    const RigidFrame &fi = ws.limb[i], &fj = ws.limb[j];
    double s, t;
    const double d2 = segment_distance_squared(fi.t, fi.t + model.cone_length(i) * fi.R.col(2), fj.t,
                                               fj.t + model.cone_length(j) * fj.R.col(2), s, t);
    const double reach = model.inner_radius(i, s) + model.inner_radius(j, t);
    if (d2 < reach * reach) return true;
  }
  return false;
}

}  // namespace

TEST(SelfIntersection, CullingGivesTheAnswerOfEveryPair) {
  const BodyModel model = BodyModel::default_model();
  const PoseParameters& p = model.pose_parameters();
  std::mt19937_64 rng(5);
  Workspace ws;
  int intersecting = 0, total = 0;
  // Uniform over the joint ranges (many limbs cross) and near the rest pose (few do).
  for (int mode = 0; mode < 2; ++mode)
    for (int k = 0; k < 20000; ++k) {
      PoseVector q = BodyModel::default_pose();
      for (int d = 6; d < kDof; ++d) {
        if (mode == 0) {
          q[d] = std::uniform_real_distribution<double>(p.lower[d], p.upper[d])(rng);
        } else {
          q[d] += std::normal_distribution<double>(0.0, 4 * p.motion_std[d])(rng);
        }
      }
      for (int d = 0; d < 3; ++d) q[d] = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
      forward_kinematics(model, q.data(), ws);
      const bool expect = self_intersecting_every_pair(model, ws);
      ASSERT_EQ(self_intersecting(model, ws), expect) << "pose " << k << " mode " << mode;
      intersecting += expect;
      ++total;
    }
  // Both answers occur often, so the comparison means something.
  EXPECT_GT(intersecting, total / 20);
  EXPECT_LT(intersecting, total - total / 20);
}

TEST(SelfIntersection, TouchingLimbsAtTheBoundary) {
  // Two parallel legs moved towards each other in 0.1 mm steps: the culled test flips exactly where
  // the full one does.
  const BodyModel model = BodyModel::default_model();
  Workspace ws;
  PoseVector q = BodyModel::default_pose();
  int flips = 0;
  bool last = false;
  for (int k = 0; k < 4000; ++k) {
    q[6] = -0.4 + 1e-4 * k;   // left hip adduction -> abduction
    q[10] = 0.4 - 1e-4 * k;   // right hip likewise
    forward_kinematics(model, q.data(), ws);
    const bool expect = self_intersecting_every_pair(model, ws);
    ASSERT_EQ(self_intersecting(model, ws), expect) << k;
    flips += k > 0 && expect != last;
    last = expect;
  }
  EXPECT_GE(flips, 1);
}
