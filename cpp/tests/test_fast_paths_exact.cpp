// The search's fast paths give exactly the answers of the plain ones: the culled self-intersection
// test, the fused passes of the trackers (same particles, weights and estimates for any thread count),
// the thread pool's chunking, and the evaluation accounting.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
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

// Under ThreadSanitizer (make test-tsan) a smaller budget: the same shares, claims and barriers, with
// fewer of its ~10x slower evaluations (every assertion below also holds at it: checked in Release).
#ifdef __SANITIZE_THREAD__
constexpr int kBudget = 100;
#else
constexpr int kBudget = 300;
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr int kCullingPoses = 2000;
#else
constexpr int kCullingPoses = 20000;
#endif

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
  // Uniform over the joint ranges (many limbs cross) and near the rest pose (few do); fewer poses under
  // the sanitizers, which check the memory and arithmetic of the same code paths.
  for (int mode = 0; mode < 2; ++mode)
    for (int k = 0; k < kCullingPoses; ++k) {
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

namespace {

struct TrackRun {
  std::vector<Estimate> estimates;
  std::shared_ptr<Likelihood> likelihood;
  int particles = 0;
};

// A few frames of one strategy on the small bench scene; `wild` widens the motion prior so that many
// moves break the hard prior (redraws, replacements by copies, all-invalid fallbacks).
TrackRun track(const std::string& which, int threads, double wild) {
  const BodyModel model = BodyModel::default_model();
  static const bench::Scene scene = bench::make_scene(BodyModel::default_model(), 240, 180, 3);
  // Learned once: the background model is most of a run's time (above all under the sanitizers).
  static const std::shared_ptr<const Observation> obs = bench::observe(scene);
  LikelihoodOptions lo;
  lo.threads = threads;
  TrackRun run;
  run.likelihood = std::make_shared<Likelihood>(model, scene.cameras, lo);
  MotionPrior prior;
  prior.max_abs_diff = 2 * wild * model.pose_parameters().motion_std;
  prior.std = wild * model.pose_parameters().motion_std;
  CommonOptions common;
  common.seed = 21;
  common.budget = kBudget;
  std::unique_ptr<Tracker> t;
  if (which == "pf") {
    PfOptions o; o.common = common; t = std::make_unique<ParticleFilter>(run.likelihood, prior, o);
  } else if (which == "apf" || which == "apf-crossover") {
    ApfOptions o; o.common = common; o.crossover = which != "apf";
    t = std::make_unique<AnnealedParticleFilter>(run.likelihood, prior, o);
  } else if (which == "psopf") {
    PsoOptions o; o.swarm.common = common; o.swarm.particles = 30; t = std::make_unique<SequentialPSO>(run.likelihood, prior, o);
  } else {
    ApsoOptions o; o.swarm.common = common; o.swarm.particles = 30; t = std::make_unique<AnnealedPSO>(run.likelihood, prior, o);
  }
  run.particles = t->particle_count();
  RowMatrixXd start(1, kDof);
  start.row(0) = scene.pose.transpose();
  t->initialise(start);
  for (int f = 0; f < 3; ++f) run.estimates.push_back(t->step(obs));
  return run;
}

}  // namespace

TEST(FusedSearch, ScoresAreTheLikelihoodOfTheParticlesAndCountsAreTheBudget) {
  const BodyModel model = BodyModel::default_model();
  for (const std::string which : {"pf", "apf", "apf-crossover", "psopf", "apsopf"})
    for (double wild : {4.0, 40.0}) {
      const TrackRun one = track(which, 1, wild), two = track(which, 2, wild);
      long copies = 0;
      for (std::size_t f = 0; f < one.estimates.size(); ++f) {
        const Estimate &e = one.estimates[f], &e2 = two.estimates[f];
        SCOPED_TRACE(which + " wild " + std::to_string(wild) + " frame " + std::to_string(f));
        // The same results on one and two threads.
        EXPECT_EQ(e.particles, e2.particles);
        EXPECT_EQ(e.weights, e2.weights);
        EXPECT_EQ(e.log_likelihoods, e2.log_likelihoods);
        EXPECT_EQ(e.evaluations, e2.evaluations);
        EXPECT_EQ(e.computed_evaluations, e2.computed_evaluations);
        // Every reported score is the likelihood of its particle, bit for bit, copied or computed.
        Eigen::VectorXd check(e.particles.rows());
        one.likelihood->evaluate(e.particles, check.data());
        EXPECT_EQ(check, e.log_likelihoods);
        std::vector<char> ok(e.particles.rows());
        batch_is_valid(model, e.particles, reinterpret_cast<bool*>(ok.data()), one.likelihood->pool());
        for (char v : ok) EXPECT_TRUE(v);
        // The budget counts one value per particle and iteration; copies are not computed again.
        const long expect = which.rfind("apf", 0) == 0 ? 5L * one.particles
                            : which == "pf"            ? one.particles
                                                       : static_cast<long>(one.particles) * e.iterations;
        EXPECT_EQ(e.evaluations, expect);
        EXPECT_LE(e.computed_evaluations, e.evaluations);
        EXPECT_GT(e.computed_evaluations, 0);
        if (which == "pf" || which.rfind("apf", 0) == 0) EXPECT_EQ(e.computed_evaluations, e.evaluations);
        copies += e.evaluations - e.computed_evaluations;
        EXPECT_GT(e.likelihood_seconds, 0);
        EXPECT_LE(e.likelihood_seconds, e.seconds);
      }
      // With a wide prior the PSO variants replace invalid particles by copies and do not rescore them
      // (PSOPF at the widest restarts every particle from its valid personal best and then stays put).
      if ((wild < 10 && which == "psopf") || which == "apsopf") EXPECT_GT(copies, 0) << which << " wild " << wild;
    }
}

TEST(ThreadPoolChunks, GuidedChunksCoverEveryIndexOnceAndRespectMinChunk) {
  for (int threads : {2, 3, 4}) {
    ThreadPool pool(threads);
    for (std::size_t n : {2u, 3u, 50u, 51u, 1000u, 4099u})
      for (std::size_t min_chunk : {1u, 4u, 64u}) {
        std::vector<std::atomic<int>> hits(n);
        std::atomic<int> small{0};
        pool.run(n, [&](std::size_t b, std::size_t e, int) {
          if (e - b < min_chunk && e != n) small++;  // only the last chunk may be short
          for (std::size_t i = b; i < e; ++i) hits[i]++;
        }, min_chunk);
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << threads << " " << n << " " << min_chunk;
        EXPECT_EQ(small.load(), 0);
      }
  }
}

TEST(ThreadPoolChunks, SleepingWorkersWakeForTheNextBatch) {
  // Pauses longer than the spin send the workers to sleep; each batch must still use them and finish.
  ThreadPool pool(3);
  for (int r = 0; r < 20; ++r) {
    if (r % 4 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::atomic<long> sum{0};
    std::atomic<int> workers_seen{0};
    pool.run(300, [&](std::size_t b, std::size_t e, int w) {
      if (w != 0) workers_seen++;
      for (std::size_t i = b; i < e; ++i) sum += static_cast<long>(i);
      std::this_thread::sleep_for(std::chrono::microseconds(50));  // long enough for others to join
    });
    EXPECT_EQ(sum.load(), 300L * 299 / 2);
    EXPECT_GT(workers_seen.load(), 0) << "batch " << r;
  }
}

TEST(ThreadPoolChunks, CallerSleepsWhileAWorkerFinishesALongChunk) {
  // The caller's spin runs out while a worker still holds a chunk: it must sleep and be woken.
  ThreadPool pool(2);
  for (int r = 0; r < 5; ++r) {
    std::atomic<int> done{0};
    std::atomic<bool> worker_started{false};
    const auto t0 = std::chrono::steady_clock::now();
    pool.run(2, [&](std::size_t, std::size_t, int w) {
      if (w != 0) {
        worker_started = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(3));
      } else {  // the caller's chunk: wait (bounded) until the worker holds the other one
        while (!worker_started && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2))
          std::this_thread::yield();
      }
      done++;
    });
    EXPECT_EQ(done.load(), 2);  // run() returned only after the worker's long chunk
    EXPECT_TRUE(worker_started.load());
  }
}
