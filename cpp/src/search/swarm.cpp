#include "swarmtrack/search/swarm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "swarmtrack/simd.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {
// v = clamp(v, -vmax, vmax), x += v, compiled per x86-64 level (every particle, every pass).
SWARMTRACK_CLONES void clamp_and_move(const double* vmax, double* v, double* x) {
  for (int d = 0; d < kDof; ++d) {
    v[d] = std::min(vmax[d], std::max(-vmax[d], v[d]));
    x[d] += v[d];
  }
}
}  // namespace

void SwarmOptions::validate() const {
  common.validate();
  if (particles < 2) throw std::invalid_argument("particles must be >= 2");
  if (static_cast<std::size_t>(particles) > Shares::kMaxItems)  // the pool's shares index 16-bit items
    throw std::invalid_argument("particles must be at most " + std::to_string(Shares::kMaxItems) + ", got " +
                                std::to_string(particles));
  if (common.budget < particles)
    throw std::invalid_argument("budget " + std::to_string(common.budget) + " is smaller than one iteration of " +
                                std::to_string(particles) + " particles");
  if (!(std::isfinite(p0_scale) && p0_scale > 0)) throw std::invalid_argument("p0_scale must be > 0");
  if (!(std::isfinite(clamp_fraction) && clamp_fraction > 0)) throw std::invalid_argument("clamp_fraction must be > 0");
  if (!(stop_tolerance >= 0)) throw std::invalid_argument("stop_tolerance must be >= 0");
  if (stop_patience < 1) throw std::invalid_argument("stop_patience must be >= 1");
  if (min_iterations < 1) throw std::invalid_argument("min_iterations must be >= 1");
}

SwarmTracker::SwarmTracker(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const SwarmOptions& options)
    : Tracker(std::move(likelihood), prior, options.common), swarm_(options), claims_(likelihood_->pool().size()) {
  options.validate();
  p0_ = options.p0_scale * prior_.max_abs_diff;
}

void SwarmTracker::search(const PoseVector& shift, Estimate& out) {
  const int n = swarm_.particles, M = swarm_.max_iterations();
  constexpr int kNoiseBlocks = CounterRng::blocks_for(kDof);
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_);
  const PoseVector vmax = swarm_.clamp_fraction * prior_.max_abs_diff;
  ThreadPool& pool = likelihood_->pool();
  const int T = pool.size();
  RowMatrixXd x(n, kDof), v = RowMatrixXd::Zero(n, kDof), pbest(n, kDof);
  Eigen::VectorXd fp(n), f(n);
  std::vector<char> valid(n);
  std::vector<int> slot(n);  // a valid particle's kinematics are posed_[slot[i]]
  // Per thread: its counts (a cache line of their own: they change during the moves, while the others
  // read the global best's pose) and, after each iteration, the best personal best of its share
  // [w n / T, (w + 1) n / T) (the first, as maxCoeff's), which the global best is chosen from.
  struct alignas(64) ShareResult {
    long computed = 0;
    double likelihood_seconds = 0;
    alignas(64) double value = 0;
    int index = -1;
    double pose[kDof];
  };
  std::vector<ShareResult> result(static_cast<std::size_t>(T));
  int iterations = 0;
  ahead_.resize(static_cast<std::size_t>(2 * n * kVelocityRandoms));
  drawn_for_.assign(static_cast<std::size_t>(2 * n), -1);
  posed_.resize(static_cast<std::size_t>(n));
  // One team for the frame: each iteration every thread moves, checks and scores its own share (then
  // scores what is left of the others' last blocks), they meet, each replaces the invalid particles of
  // its own share and finds its share's best, and they meet again. Two spin barriers an iteration
  // instead of a batch over the pool and a serial step on the calling thread.
  pool.run_team([&](ThreadPool::Team& team, int w) {
    const int lo = w * n / T, hi = (w + 1) * n / T;
    ShareResult& mine = result[static_cast<std::size_t>(w)];
    std::vector<int> good;
    good.reserve(static_cast<std::size_t>(n));
    std::vector<double> best_so_far;  // the global best after each iteration, the same on every thread
    const double* gbest = nullptr;
    Workspace ws;
    double randoms[kVelocityRandoms];
    // Personal bests: at it = 0 reset to the starts, scored on this frame; later the better of the two.
    auto improve = [&](int i, int it) {
      if (it == 0 || f[i] > fp[i]) std::copy_n(x.row(i).data(), kDof, pbest.row(i).data()), fp[i] = f[i];
    };
    // The likelihood of the valid particles of [b, e), on the kinematics their hard prior left in posed_.
    auto score = [&](int b, int e, int it) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = b; i < e; ++i)
        if (valid[i]) f[i] = likelihood_->evaluate_posed(posed_[static_cast<std::size_t>(slot[i])]);
      mine.likelihood_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int i = b; i < e; ++i)
        if (valid[i]) improve(i, it);
    };
    for (int it = 0; it < M; ++it) {
      // This thread's share moves (it = 0: x^{i,0} ~ N(p^i_{t-1} + shift, P_0); then the velocity rule,
      // clamped), is checked against the hard prior in blocks as wide as its vector lanes and, where
      // valid, scored (a valid particle stays as it is, so its personal best follows at once). The last
      // block is scored only after its hard prior, through the claims: this thread from the front, the
      // others from the back once done with theirs, so that the threads end together.
      const int tail = std::max(lo, hi - kScoreBlock);
      for (int b = lo; b < hi;) {
        const int e = b < tail ? std::min(tail, b + kScoreBlock) : hi;
        const double* moved[kScoreBlock];
        for (int i = b; i < e; ++i) {
          double* xi = x.row(i).data();
          if (it == 0) {
            double noise[4 * kNoiseBlocks];
            rng_.normal_blocks(frame, static_cast<std::uint32_t>(i), 0, Stream::kPropagate, 0, noise, kNoiseBlocks);
            for (int d = 0; d < kDof; ++d) xi[d] = pbest_(i, d) + shift[d] + p0_[d] * noise[d];
          } else {
            const std::size_t k = static_cast<std::size_t>((it % 2) * n + i);
            const double* r = &ahead_[k * kVelocityRandoms];
            if (drawn_for_[k] != it) draw_velocity_randoms(it - 1, i, randoms), r = randoms;
            double* vi = v.row(i).data();
            update_velocity(r, xi, pbest.row(i).data(), gbest, vi);
            clamp_and_move(vmax.data(), vi, xi);
          }
          moved[i - b] = xi;
        }
        mine.likelihood_seconds += hard_prior_block(moved, e - b, valid.data() + b, &posed_[static_cast<std::size_t>(b)],
                                                    &slot[static_cast<std::size_t>(b)]);
        for (int i = b; i < e; ++i) slot[i] += b;
        if (e <= tail) score(b, e, it);
        b = e;
      }
      claims_.open(w, static_cast<std::uint32_t>(it), static_cast<std::size_t>(n), static_cast<std::size_t>(tail));
      std::size_t begin, end;
      while (claims_.claim(static_cast<std::uint32_t>(it), w, kScoreBlock, true, begin, end))
        score(static_cast<int>(begin), static_cast<int>(end), it);
      // While the others finish (at both barriers), draw the next iteration's random numbers of this
      // share's first particles (the ones this thread will move first).
      int ahead = lo;
      auto draw_ahead = [&] {
        if (it + 1 >= M || ahead >= hi) return false;
        const std::size_t k = static_cast<std::size_t>(((it + 1) % 2) * n + ahead);
        draw_velocity_randoms(it, ahead, &ahead_[k * kVelocityRandoms]);
        drawn_for_[k] = it + 1;
        ++ahead;
        return true;
      };
      team.sync(draw_ahead);
      // What all particles share in the next iteration's velocity rule (read only in the moves above).
      if (w == 0 && it + 1 < M) prepare_velocity(it);
      // Invalid particles become copies of randomly chosen valid ones (with their likelihood: the same
      // pose on the same frame, bit for bit); with none valid, their personal best (at it = 0 last
      // frame's, scored now). Valid rows do not change here, so any thread may read them.
      good.clear();
      for (int i = 0; i < n; ++i)
        if (valid[i]) good.push_back(i);
      for (int i = lo; i < hi; ++i) {
        if (valid[i]) {
          ++mine.computed;
          continue;
        }
        if (!good.empty()) {
          const double u = rng_.uniform(frame, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(it), Stream::kReplace);
          const int j = good[std::min<std::size_t>(good.size() - 1, static_cast<std::size_t>(u * good.size()))];
          x.row(i) = x.row(j);
          f[i] = f[j];
        } else if (it > 0) {
          x.row(i) = pbest.row(i);
          f[i] = fp[i];
        } else {
          x.row(i) = pbest_.row(i);
          const auto t0 = std::chrono::steady_clock::now();
          f[i] = likelihood_->evaluate_one(x.row(i).data(), ws);
          mine.likelihood_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          ++mine.computed;
        }
        improve(i, it);
      }
      mine.index = -1;
      for (int i = lo; i < hi; ++i)
        if (mine.index < 0 || fp[i] > mine.value) mine.index = i, mine.value = fp[i];
      if (mine.index >= 0) std::copy_n(pbest.row(mine.index).data(), kDof, mine.pose);
      team.sync(draw_ahead);
      // The global best: the first share's on a tie, so the first particle's, as maxCoeff.
      const ShareResult* top = nullptr;
      for (const ShareResult& r : result)
        if (r.index >= 0 && (!top || r.value > top->value)) top = &r;
      best_so_far.push_back(top->value);
      if (w == 0) out.best_per_iteration.push_back(top->value), iterations = it + 1;
      const int done = it + 1;
      if (swarm_.early_stop && done >= swarm_.min_iterations && done > swarm_.stop_patience &&
          best_so_far[done - 1] - best_so_far[done - 1 - swarm_.stop_patience] < swarm_.stop_tolerance)
        break;
      gbest = top->pose;  // rewritten only after the next iteration's moves
    }
  });
  out.iterations = iterations;
  out.evaluations += static_cast<long>(n) * iterations;
  for (const ShareResult& r : result)
    out.computed_evaluations += r.computed, out.likelihood_seconds += r.likelihood_seconds / T;
  pbest_ = pbest;
  out.particles = pbest;
  out.log_likelihoods = fp;
  normalise(fp, 1.0, out.weights);  // pi_i = f(p_i) / sum_j f(p_j)
}

}  // namespace swarmtrack
