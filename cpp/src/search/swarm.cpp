#include "swarmtrack/search/swarm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "swarmtrack/search_kernels.hpp"

namespace swarmtrack {
namespace {
// v = clamp(v, -vmax, vmax), x += v: a per-level kernel (every particle, every pass).
using search_kernels::clamp_and_move;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

void SwarmOptions::validate() const {
  common.validate();
  if (particles < 2) throw std::invalid_argument("particles must be >= 2");
  if (particles > SwarmSchedule::kMaxParticles)
    throw std::invalid_argument("particles must be at most " + std::to_string(SwarmSchedule::kMaxParticles) +
                                ", got " + std::to_string(particles));
  if (common.budget < particles)
    throw std::invalid_argument("budget " + std::to_string(common.budget) + " is smaller than one iteration of " +
                                std::to_string(particles) + " particles");
  if (!(std::isfinite(p0_scale) && p0_scale > 0)) throw std::invalid_argument("p0_scale must be > 0");
  if (!(std::isfinite(clamp_fraction) && clamp_fraction > 0)) throw std::invalid_argument("clamp_fraction must be > 0");
  if (!(root_first >= 0 && root_first < 1)) throw std::invalid_argument("root_first must be in [0, 1)");
  if (neighbours < 0 || 2 * neighbours + 1 > particles)
    throw std::invalid_argument("neighbours must be in [0, (particles - 1) / 2], got " + std::to_string(neighbours));
  if (!(crossover_rate >= 0 && crossover_rate <= 1)) throw std::invalid_argument("crossover_rate must be in [0, 1]");
  if (!(part_spread_rate >= 0 && part_spread_rate <= 1)) throw std::invalid_argument("part_spread_rate must be in [0, 1]");
  if (!(std::isfinite(part_spread_scale) && part_spread_scale > 0))
    throw std::invalid_argument("part_spread_scale must be > 0");
  if (!(stop_tolerance >= 0)) throw std::invalid_argument("stop_tolerance must be >= 0");
  if (stop_patience < 1) throw std::invalid_argument("stop_patience must be >= 1");
  if (min_iterations < 1) throw std::invalid_argument("min_iterations must be >= 1");
}

// One frame of Algorithm 1: the swarm (positions x, velocities v, personal bests and their scores) and
// the steps that change it, each over one particle or one block of them. A step writes only the
// particles it is given and its thread's Local, so the schedule may run it on any thread.
class SwarmTracker::Frame {
  static_assert(SwarmSchedule::kBlock <= kScoreBlock, "the schedule's blocks go to hard_prior_block");

 public:
  // One thread's counts (summed at the end) and scratch, on cache lines of their own.
  struct alignas(64) Local {
    long computed = 0;
    double likelihood_seconds = 0;
    std::vector<int> valid_particles;  // listed for the replacements
    std::vector<double> best_so_far;   // the global best after each iteration, the same on every thread
    Workspace ws;
  };

  Frame(SwarmTracker& tracker, const PoseVector& shift)
      : t_(tracker),
        shift_(shift),
        vmax_(tracker.swarm_.clamp_fraction * tracker.prior_.max_abs_diff),
        frame_(static_cast<std::uint32_t>(tracker.frame_)),
        root_iterations_(static_cast<int>(std::ceil(tracker.swarm_.root_first * tracker.swarm_.max_iterations()))) {
    const int n = tracker.swarm_.particles;
    x.resize(n, kDof), v.setZero(n, kDof), pbest.resize(n, kDof), f.resize(n), fp.resize(n);
    if (keeps_last_bests()) last_pbest_.resize(n, kDof), last_fp_.resize(n);
    valid.resize(static_cast<std::size_t>(n)), slot_.resize(static_cast<std::size_t>(n));
    t_.posed_.resize(static_cast<std::size_t>(n));
  }

  // The global pose and the thorax: what a hierarchical search moves first.
  static bool is_root(int d) { return d < 6 || d == 26 || d == 27; }

  // x^{i,0} ~ N(p^i_{t-1} + shift, P_0) (a hierarchical search spreads only the root's DOFs).
  const double* start_particle(int i) {
    constexpr int kNoiseBlocks = CounterRng::blocks_for(kDof);
    double noise[4 * kNoiseBlocks];
    t_.rng_.normal_blocks(frame_, static_cast<std::uint32_t>(i), 0, Stream::kPropagate, 0, noise, kNoiseBlocks);
    double* xi = x.row(i).data();
    int wide_begin = 0, wide_end = 0;  // the DOFs of a re-spread body part
    if (t_.swarm_.part_spread_rate > 0) {
      const auto u = t_.rng_.uniforms(frame_, static_cast<std::uint32_t>(i), 0, Stream::kPartSpread, 0, 0);
      if (u[0] < t_.swarm_.part_spread_rate) {
        const int p = std::min(kLimbParts - 1, static_cast<int>(u[1] * kLimbParts));
        wide_begin = kBodyPartDofs[p][0], wide_end = kBodyPartDofs[p][1];
      }
    }
    for (int d = 0; d < kDof; ++d) {
      const double scale = d >= wide_begin && d < wide_end ? t_.swarm_.part_spread_scale : 1.0;
      xi[d] = t_.pbest_(i, d) + shift_[d] + (root_iterations_ > 0 && !is_root(d) ? 0.0 : scale * t_.p0_[d] * noise[d]);
    }
    return xi;
  }

  // The strategy's velocity rule (r: the particle's random numbers), clamped, then x += v; during a
  // hierarchical search's first stage the limbs do not move.
  const double* move(int i, int it, const double* r, const double* gbest) {
    double* xi = x.row(i).data();
    double* vi = v.row(i).data();
    // The attractions p - x and g - x go the short way round on a periodic DOF.
    double pbest_near[kDof], gbest_near[kDof];
    t_.update_velocity(r, xi, t_.attractor_near(pbest.row(i).data(), xi, pbest_near),
                       t_.attractor_near(social_best(i, gbest), xi, gbest_near), vi);
    if (it < root_iterations_)
      for (int d = 0; d < kDof; ++d)
        if (!is_root(d)) vi[d] = 0;
    clamp_and_move(vmax_.data(), vi, xi);
    if (t_.swarm_.crossover_rate > 0 && it >= root_iterations_) cross_over(i, it, xi);
    return xi;
  }

  // After an iteration's bests, the personal bests that the next iteration's crossover and ring read
  // (each thread its share; the moves that read them come after the next barrier, and none writes them).
  void keep_personal_best(int i) {
    if (keeps_last_bests()) last_pbest_.row(i) = pbest.row(i), last_fp_[i] = fp[i];
  }

  // The hard prior of particles [b, e) at q; the valid ones' kinematics go to posed_[slot_[i]].
  void check_hard_prior(const double* const* q, int b, int e, Local& mine) {
    const std::size_t first = static_cast<std::size_t>(b);
    mine.likelihood_seconds += t_.hard_prior_block(q, e - b, &valid[first], &t_.posed_[first], &slot_[first]);
    for (int i = b; i < e; ++i) slot_[i] += b;
  }

  // The likelihood of the valid particles of [b, e), on the kinematics their hard prior left, and
  // their personal bests (a valid particle stays as it is).
  void score(int b, int e, int it, Local& mine) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = b; i < e; ++i)
      if (valid[i]) f[i] = t_.likelihood_->evaluate_posed(t_.posed_[static_cast<std::size_t>(slot_[i])]);
    mine.likelihood_seconds += seconds_since(t0);
    for (int i = b; i < e; ++i)
      if (valid[i]) update_personal_best(i, it), ++mine.computed;
  }

  void list_valid(std::vector<int>& out) const {
    out.clear();
    for (int i = 0; i < static_cast<int>(valid.size()); ++i)
      if (valid[i]) out.push_back(i);
  }

  // An invalid particle becomes a copy of a randomly chosen valid one (with its likelihood: the same
  // pose on the same frame, bit for bit); with none valid, its personal best (at it = 0 last frame's,
  // scored now). mine.valid_particles lists the valid ones, whose rows do not change here.
  void replace_invalid(int i, int it, Local& mine) {
    if (valid[i]) return;
    const std::vector<int>& good = mine.valid_particles;
    if (!good.empty()) {
      const double u = t_.rng_.uniform(frame_, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(it), Stream::kReplace);
      const int j = good[std::min<std::size_t>(good.size() - 1, static_cast<std::size_t>(u * good.size()))];
      x.row(i) = x.row(j);
      f[i] = f[j];
    } else if (it > 0) {
      x.row(i) = pbest.row(i);
      f[i] = fp[i];
    } else {
      x.row(i) = t_.pbest_.row(i);
      const auto t0 = std::chrono::steady_clock::now();
      f[i] = t_.likelihood_->evaluate_one(x.row(i).data(), mine.ws);
      mine.likelihood_seconds += seconds_since(t0);
      ++mine.computed;
    }
    update_personal_best(i, it);
  }

  // Early stop: the global best improved by less than stop_tolerance over the last stop_patience
  // iterations (never before min_iterations).
  bool should_stop(const std::vector<double>& best_so_far) const {
    const SwarmOptions& o = t_.swarm_;
    const int done = static_cast<int>(best_so_far.size());
    return o.early_stop && done >= o.min_iterations && done > o.stop_patience &&
           best_so_far[done - 1] - best_so_far[done - 1 - o.stop_patience] < o.stop_tolerance;
  }

  RowMatrixXd x, v, pbest;
  Eigen::VectorXd f, fp;  // the likelihood of x and of pbest
  std::vector<char> valid;

 private:
  bool keeps_last_bests() const { return t_.swarm_.crossover_rate > 0 || t_.swarm_.neighbours > 0; }

  // The pose particle i is drawn to: the global best, or in a ring topology the best last personal best
  // among particles i - k .. i + k (the first in that order on a tie).
  const double* social_best(int i, const double* gbest) const {
    const int k = t_.swarm_.neighbours;
    if (k == 0) return gbest;
    const int n = static_cast<int>(last_fp_.size());
    int best = (i - k + n) % n;
    for (int o = -k + 1; o <= k; ++o) {
      const int j = ((i + o) % n + n) % n;
      if (last_fp_[j] > last_fp_[best]) best = j;
    }
    return last_pbest_.row(best).data();
  }

  // Body parts of a random partner's last personal best replace particle i's. The hard prior checks the
  // offspring with every moved particle, and an invalid one is replaced as they are (checking it here,
  // as the APF does, cost 12% more instructions per frame and changed no suite result measured).
  void cross_over(int i, int it, double* xi) const {
    const auto u = t_.rng_.uniforms(frame_, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(it),
                                    Stream::kCrossover, 0, 0);
    if (u[0] >= t_.swarm_.crossover_rate) return;
    const int n = static_cast<int>(last_pbest_.rows());
    const int partner = std::min(n - 1, static_cast<int>(u[1] * n));
    const auto w = t_.rng_.uniforms(frame_, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(it),
                                    Stream::kCrossover, 0, 1);
    const double pick[kBodyParts] = {u[2], u[3], w[0], w[1], w[2]};
    for (int p = 0; p < kBodyParts; ++p)
      if (pick[p] < 0.5)
        for (int d = kBodyPartDofs[p][0]; d < kBodyPartDofs[p][1]; ++d) xi[d] = last_pbest_(partner, d);
  }

  // At it = 0 reset to the start, scored on this frame; later the better of the two.
  void update_personal_best(int i, int it) {
    if (it == 0 || f[i] > fp[i]) std::copy_n(x.row(i).data(), kDof, pbest.row(i).data()), fp[i] = f[i];
  }

  SwarmTracker& t_;
  const PoseVector shift_, vmax_;
  const std::uint32_t frame_;
  const int root_iterations_;  // iterations before the limbs move (hierarchical search)
  std::vector<int> slot_;  // a valid particle's kinematics are posed_[slot_[i]]
  RowMatrixXd last_pbest_;  // the personal bests after the last iteration and their likelihoods, for
  Eigen::VectorXd last_fp_;  // crossover and the ring topology
};

SwarmTracker::SwarmTracker(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const SwarmOptions& options)
    : Tracker(std::move(likelihood), prior, options.common), swarm_(options), schedule_(likelihood_->pool()) {
  options.validate();
  p0_ = options.p0_scale * prior_.max_abs_diff;
}

// Algorithm 1 for one frame. It runs on every thread of the schedule at once: each step goes over the
// whole swarm, each thread doing its share (swarm_schedule.hpp), so it reads as the serial algorithm.
void SwarmTracker::search(const PoseVector& shift, Estimate& out) {
  const int M = swarm_.max_iterations();
  Frame swarm(*this, shift);
  std::vector<Frame::Local> local(static_cast<std::size_t>(schedule_.threads()));
  int iterations = 0;
  // Iteration it moves by the velocity rule of iteration it - 1.
  auto draw = [this](int it, int i, double* r) { draw_velocity_randoms(it - 1, i, r); };
  schedule_.run(swarm_.particles, M, kVelocityRandoms, draw, [&](SwarmSchedule::Thread& team) {
    Frame::Local& mine = local[static_cast<std::size_t>(team.index())];
    const double* gbest = nullptr;
    for (int it = 0; it < M; ++it) {
      // Every particle starts or moves, is checked against the hard prior and, if valid, scored.
      team.move_and_score(
          it, [&](int i) { return it == 0 ? swarm.start_particle(i) : swarm.move(i, it, team.randoms(i), gbest); },
          [&](const double* const* q, int b, int e) { swarm.check_hard_prior(q, b, e, mine); },
          [&](int b, int e) { swarm.score(b, e, it, mine); });
      // What all particles share in the next iteration's velocity rule.
      if (it + 1 < M) team.once([&] { prepare_velocity(it); });
      swarm.list_valid(mine.valid_particles);
      team.for_share([&](int i) { swarm.replace_invalid(i, it, mine), swarm.keep_personal_best(i); });
      // The global best (the personal bests follow each score and replacement).
      const SwarmSchedule::Best& best = team.best(swarm.fp, swarm.pbest);
      mine.best_so_far.push_back(best.value);
      if (team.index() == 0) out.best_per_iteration.push_back(best.value), iterations = it + 1;
      if (swarm.should_stop(mine.best_so_far)) break;
      gbest = best.pose;
    }
  });
  out.iterations = iterations;
  out.evaluations += static_cast<long>(swarm_.particles) * iterations;
  for (const Frame::Local& l : local)
    out.computed_evaluations += l.computed, out.likelihood_seconds += l.likelihood_seconds / schedule_.threads();
  pbest_ = swarm.pbest;
  out.particles = swarm.pbest;
  out.log_likelihoods = swarm.fp;
  normalise(swarm.fp, 1.0, out.weights);  // pi_i = f(p_i) / sum_j f(p_j)
}

}  // namespace swarmtrack
