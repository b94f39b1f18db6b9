#include "swarmtrack/search/swarm.hpp"

#include <algorithm>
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
    : Tracker(std::move(likelihood), prior, options.common), swarm_(options) {
  options.validate();
  p0_ = options.p0_scale * prior_.max_abs_diff;
}

void SwarmTracker::replace_invalid(RowMatrixXd& x, const RowMatrixXd& fallback, std::uint32_t iteration,
                                   const std::vector<char>& valid, Eigen::VectorXd& f, const Eigen::VectorXd* fallback_f,
                                   std::vector<int>& unscored) const {
  std::vector<int>& good = good_;
  good.clear();
  unscored.clear();
  for (int i = 0; i < x.rows(); ++i)
    if (valid[i]) good.push_back(i);
  for (int i = 0; i < x.rows(); ++i) {
    if (valid[i]) continue;
    if (good.empty()) {
      x.row(i) = fallback.row(i);
      if (fallback_f) f[i] = (*fallback_f)[i];
      else unscored.push_back(i);
      continue;
    }
    const double u = rng_.uniform(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), iteration, Stream::kReplace);
    // A valid row never changes here, so it is its own state from before the replacement.
    const int j = good[std::min<std::size_t>(good.size() - 1, static_cast<std::size_t>(u * good.size()))];
    x.row(i) = x.row(j);
    f[i] = f[j];  // the same pose on the same frame: the same likelihood, bit for bit
  }
}

void SwarmTracker::search(const PoseVector& shift, Estimate& out) {
  const int n = swarm_.particles, M = swarm_.max_iterations();
  constexpr int kNoiseBlocks = CounterRng::blocks_for(kDof);
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_);
  const PoseVector vmax = swarm_.clamp_fraction * prior_.max_abs_diff;
  RowMatrixXd x(n, kDof), v = RowMatrixXd::Zero(n, kDof), pbest(n, kDof);
  Eigen::VectorXd fp(n), f(n);
  std::vector<char> valid(n);
  std::vector<int> unscored;
  PoseVector gbest;
  Eigen::Index g = 0;
  int it = 0;
  // Personal bests: at it = 0 reset to the starts, scored on this frame; later the better of the two.
  auto improve = [&](int i) {
    if (it == 0 || f[i] > fp[i]) std::copy_n(x.row(i).data(), kDof, pbest.row(i).data()), fp[i] = f[i];
  };
  for (; it < M; ++it) {
    // One pass over the pool per iteration: each particle moves (it = 0: x^{i,0} ~ N(p^i_{t-1} + shift,
    // P_0); then the velocity rule, clamped), is checked against the hard prior and, when valid, scored.
    if (it > 0) prepare_velocity(it - 1);
    std::vector<double> clock = pass_clock();
    // Each thread keeps its share of the particles from iteration to iteration (their rows stay in its
    // cache) and scores them in whole blocks.
    likelihood_->pool().run_shares(static_cast<std::size_t>(n), [&](std::size_t begin, std::size_t end, int worker) {
      double seconds = 0;
      for (int b = static_cast<int>(begin); b < static_cast<int>(end); b += kScoreBlock) {
        const int count = std::min(kScoreBlock, static_cast<int>(end) - b);
        const double* moved[kScoreBlock];
        for (int i = b; i < b + count; ++i) {
          double* xi = x.row(i).data();
          if (it == 0) {
            double noise[4 * kNoiseBlocks];
            rng_.normal_blocks(frame, static_cast<std::uint32_t>(i), 0, Stream::kPropagate, 0, noise, kNoiseBlocks);
            for (int d = 0; d < kDof; ++d) xi[d] = pbest_(i, d) + shift[d] + p0_[d] * noise[d];
          } else {
            double* vi = v.row(i).data();
            update_velocity(it - 1, i, xi, pbest.row(i).data(), gbest, vi);
            clamp_and_move(vmax.data(), vi, xi);
          }
          moved[i - b] = xi;
        }
        score_block(moved, count, valid.data() + b, f.data() + b, seconds);
        // A valid particle stays as it is, so its personal best can follow now, on this thread; an
        // invalid one's waits for its replacement below.
        for (int i = b; i < b + count; ++i)
          if (valid[i]) improve(i);
      }
      clock[static_cast<std::size_t>(worker)] += seconds;
    }, kScoreBlock);
    long computed = 0;
    for (char ok : valid) computed += ok;
    // Invalid particles become copies of valid ones (with their likelihood); with none valid, their
    // personal best (at it = 0 last frame's, which this frame has not scored yet).
    replace_invalid(x, it == 0 ? pbest_ : pbest, static_cast<std::uint32_t>(it), valid, f, it == 0 ? nullptr : &fp,
                    unscored);
    account(clock, n, computed, out);
    if (!unscored.empty()) {
      RowMatrixXd rows(static_cast<Eigen::Index>(unscored.size()), kDof);
      for (std::size_t k = 0; k < unscored.size(); ++k) rows.row(static_cast<Eigen::Index>(k)) = x.row(unscored[k]);
      Eigen::VectorXd fr;
      evaluate(rows, fr, out);
      out.evaluations -= static_cast<long>(unscored.size());  // already counted above
      for (std::size_t k = 0; k < unscored.size(); ++k) f[unscored[k]] = fr[static_cast<Eigen::Index>(k)];
    }
    for (int i = 0; i < n; ++i)
      if (!valid[i]) improve(i);
    fp.maxCoeff(&g);
    out.best_per_iteration.push_back(fp[g]);
    out.iterations = it + 1;
    const int done = it + 1;
    if (swarm_.early_stop && done >= swarm_.min_iterations && done > swarm_.stop_patience &&
        out.best_per_iteration[done - 1] - out.best_per_iteration[done - 1 - swarm_.stop_patience] < swarm_.stop_tolerance)
      break;
    gbest = pbest.row(g).transpose();
  }
  pbest_ = pbest;
  out.particles = pbest;
  out.log_likelihoods = fp;
  normalise(fp, 1.0, out.weights);  // pi_i = f(p_i) / sum_j f(p_j)
}

}  // namespace swarmtrack
