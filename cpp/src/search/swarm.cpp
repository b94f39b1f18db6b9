#include "swarmtrack/search/swarm.hpp"

#include <cmath>
#include <stdexcept>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {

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

void SwarmTracker::replace_invalid(RowMatrixXd& x, const RowMatrixXd& fallback, std::uint32_t iteration) const {
  std::vector<char> ok;
  validity(x, ok);
  std::vector<int> good;
  for (int i = 0; i < x.rows(); ++i)
    if (ok[i]) good.push_back(i);
  const RowMatrixXd before = x;
  for (int i = 0; i < x.rows(); ++i) {
    if (ok[i]) continue;
    if (good.empty()) {
      x.row(i) = fallback.row(i);
      continue;
    }
    const double u = rng_.uniform(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), iteration, Stream::kReplace);
    x.row(i) = before.row(good[std::min<std::size_t>(good.size() - 1, static_cast<std::size_t>(u * good.size()))]);
  }
}

void SwarmTracker::search(const PoseVector& shift, Estimate& out) {
  const int n = swarm_.particles, M = swarm_.max_iterations();
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_);
  // x^{i,0} ~ N(p^i_{t-1} + shift, P_0)
  RowMatrixXd x(n, kDof), v = RowMatrixXd::Zero(n, kDof);
  likelihood_->pool().run(static_cast<std::size_t>(n), [&](std::size_t begin, std::size_t end, int) {
    double noise[kDof];
    for (std::size_t i = begin; i < end; ++i) {
      rng_.normals(frame, static_cast<std::uint32_t>(i), 0, Stream::kPropagate, 0, noise, kDof);
      for (int d = 0; d < kDof; ++d) x(i, d) = pbest_(i, d) + shift[d] + p0_[d] * noise[d];
    }
  }, 4);
  replace_invalid(x, pbest_, 0);
  const PoseVector vmax = swarm_.clamp_fraction * prior_.max_abs_diff;
  RowMatrixXd pbest;
  Eigen::VectorXd fp, f;
  Eigen::Index g = 0;
  for (int it = 0; it < M; ++it) {
    evaluate(x, f, out);
    if (it == 0) {
      pbest = x, fp = f;  // personal bests reset to the starts, scored on this frame
    } else {
      for (int i = 0; i < n; ++i)
        if (f[i] > fp[i]) pbest.row(i) = x.row(i), fp[i] = f[i];
    }
    fp.maxCoeff(&g);
    out.best_per_iteration.push_back(fp[g]);
    out.iterations = it + 1;
    const int done = it + 1;
    if (swarm_.early_stop && done >= swarm_.min_iterations && done > swarm_.stop_patience &&
        out.best_per_iteration[done - 1] - out.best_per_iteration[done - 1 - swarm_.stop_patience] < swarm_.stop_tolerance)
      break;
    if (it == M - 1) break;
    update_velocity(it, x, pbest, pbest.row(g).transpose(), v);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < kDof; ++d) v(i, d) = std::min(vmax[d], std::max(-vmax[d], v(i, d)));
    x += v;
    replace_invalid(x, pbest, static_cast<std::uint32_t>(it + 1));
  }
  pbest_ = pbest;
  out.particles = pbest;
  out.log_likelihoods = fp;
  normalise(fp, 1.0, out.weights);  // pi_i = f(p_i) / sum_j f(p_j)
}

}  // namespace swarmtrack
