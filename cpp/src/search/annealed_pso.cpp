#include "swarmtrack/search/annealed_pso.hpp"

#include <cmath>
#include <stdexcept>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {

void ApsoOptions::validate() const {
  swarm.validate();
  if (!(alpha0 > 0 && alpha0 < 1)) throw std::invalid_argument("alpha0 must be in (0, 1), got " + std::to_string(alpha0));
  if (!(beta0 > 0 && beta0 < 1)) throw std::invalid_argument("beta0 must be in (0, 1), got " + std::to_string(beta0));
}

AnnealedPSO::AnnealedPSO(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const ApsoOptions& options)
    : SwarmTracker(std::move(likelihood), prior, options.swarm), options_(options) {
  options.validate();
}

void AnnealedPSO::update_velocity(int n, const RowMatrixXd& x, const RowMatrixXd& pbest, const PoseVector& gbest,
                                  RowMatrixXd& v) const {
  const double M = swarm_.max_iterations();
  const double beta = options_.beta0 * std::exp(1.0 - n / M);   // Eq. 7
  const PoseVector P = std::pow(options_.alpha0, n) * p0_;      // Eq. 6: P_n = alpha0^n P_0
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_);
  // Per particle on the pool: every draw is keyed by the particle, so the thread count changes nothing.
  likelihood_->pool().run(static_cast<std::size_t>(x.rows()), [&](std::size_t begin, std::size_t end, int) {
    double r[3 * kDof];
    for (std::size_t i = begin; i < end; ++i) {
      rng_.normals(frame, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n + 1), Stream::kVelocity, 0, r,
                   3 * kDof);
      for (int d = 0; d < kDof; ++d)  // Eq. 4, no inertia
        v(i, d) = r[d] * P[d] + beta * std::abs(r[kDof + d]) * (pbest(i, d) - x(i, d)) +
                  beta * std::abs(r[2 * kDof + d]) * (gbest[d] - x(i, d));
    }
  }, 4);
}

}  // namespace swarmtrack
