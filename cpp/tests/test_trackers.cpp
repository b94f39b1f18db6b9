#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "bench_scene.hpp"
#include "swarmtrack/rng.hpp"
#include "swarmtrack/search/annealed_particle_filter.hpp"
#include "swarmtrack/search/annealed_pso.hpp"
#include "swarmtrack/search/particle_filter.hpp"
#include "swarmtrack/search/sequential_pso.hpp"

using namespace swarmtrack;

TEST(Rng, PhiloxKnownAnswers) {
  // Random123 known-answer tests.
  EXPECT_EQ(philox4x32_10({0, 0, 0, 0}, 0, 0), (Philox4x32{0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8}));
  EXPECT_EQ(philox4x32_10({0xFFFFFFFF, 0xFFFFFFFF, 0xFFFFFFFF, 0xFFFFFFFF}, 0xFFFFFFFF, 0xFFFFFFFF),
            (Philox4x32{0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD}));
}

TEST(Rng, NormalsHaveUnitMoments) {
  CounterRng rng(42);
  double sum = 0, sq = 0;
  const int n = 31, particles = 4000;
  double z[n];
  for (int i = 0; i < particles; ++i) {
    rng.normals(1, static_cast<std::uint32_t>(i), 0, Stream::kPropagate, 0, z, n);
    for (double x : z) sum += x, sq += x * x;
  }
  const double N = static_cast<double>(n) * particles;
  EXPECT_NEAR(sum / N, 0.0, 0.01);
  EXPECT_NEAR(sq / N, 1.0, 0.02);
}

TEST(Apf, BetaGivesTheSurvivalRate) {
  Eigen::VectorXd l(300);
  for (int i = 0; i < l.size(); ++i) l[i] = -2.0 + 0.3 * std::sin(0.37 * i) + 0.01 * i;
  for (double rate : {0.2, 0.5, 0.8}) {
    const double beta = AnnealedParticleFilter::beta_for_survival(l, rate);
    const Eigen::ArrayXd w = (beta * (l.array() - l.maxCoeff())).exp();
    EXPECT_NEAR(w.sum() * w.sum() / (l.size() * w.square().sum()), rate, 1e-9);
  }
}

// Under ThreadSanitizer (make test-tsan) a smaller budget: the same shares, claims and barriers, with
// fewer of its ~10x slower evaluations (every assertion below also holds at it: checked in Release).
#ifdef __SANITIZE_THREAD__
constexpr int kBudget = 80;
#else
constexpr int kBudget = 400;
#endif

namespace {
std::vector<Estimate> track(int threads, std::uint64_t seed, const std::string& which) {
  const BodyModel model = BodyModel::default_model();
  static const bench::Scene scene = bench::make_scene(BodyModel::default_model(), 240, 180, 3);
  // Learned once: the background model is most of a run's time (above all under the sanitizers).
  static const std::shared_ptr<const Observation> obs = bench::observe(scene);
  LikelihoodOptions lo;
  lo.threads = threads;
  auto lik = std::make_shared<Likelihood>(model, scene.cameras, lo);
  MotionPrior prior;
  prior.max_abs_diff = 2 * model.pose_parameters().motion_std;
  prior.std = model.pose_parameters().motion_std;
  std::unique_ptr<Tracker> t;
  CommonOptions common;
  common.seed = seed;
  common.budget = kBudget;
  if (which == "pf") {
    PfOptions o; o.common = common; t = std::make_unique<ParticleFilter>(lik, prior, o);
  } else if (which == "apf") {
    ApfOptions o; o.common = common; t = std::make_unique<AnnealedParticleFilter>(lik, prior, o);
  } else if (which == "psopf") {
    PsoOptions o; o.swarm.common = common; o.swarm.particles = 20; t = std::make_unique<SequentialPSO>(lik, prior, o);
  } else {
    ApsoOptions o; o.swarm.common = common; o.swarm.particles = 20; t = std::make_unique<AnnealedPSO>(lik, prior, o);
  }
  RowMatrixXd start(1, kDof);
  start.row(0) = scene.pose.transpose();
  t->initialise(start);
  std::vector<Estimate> out;
  for (int f = 0; f < 3; ++f) out.push_back(t->step(obs));
  return out;
}
}  // namespace

TEST(Trackers, SameSeedSameResultOnOneOrTwoThreads) {
  for (const std::string which : {"pf", "apf", "psopf", "apsopf"}) {
    const auto a = track(1, 9, which), b = track(2, 9, which), c = track(2, 10, which);
    for (std::size_t f = 0; f < a.size(); ++f) {
      EXPECT_EQ(a[f].particles, b[f].particles) << which;
      EXPECT_EQ(a[f].weights, b[f].weights) << which;
      EXPECT_EQ(a[f].evaluations, b[f].evaluations) << which;
      EXPECT_LE(a[f].evaluations, kBudget) << which;
    }
    EXPECT_NE(a.back().particles, c.back().particles) << which;
  }
}
