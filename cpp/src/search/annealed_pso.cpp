#include "swarmtrack/search/annealed_pso.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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

void AnnealedPSO::prepare_velocity(int n) {
  const double M = swarm_.max_iterations();
  beta_ = options_.beta0 * std::exp(1.0 - n / M);   // Eq. 7
  P_ = std::pow(options_.alpha0, n) * p0_;           // Eq. 6: P_n = alpha0^n P_0
}

void AnnealedPSO::update_velocity(int n, int i, const double* x, const double* pbest, const PoseVector& gbest,
                                  double* v) const {
  // r = r1 | r2 | r3, normals 0..92 of CounterRng::normals(frame, i, n + 1, kVelocity, 0, r, 93): every
  // draw is keyed by the particle, so the thread count changes nothing. The Box-Muller pairs (normals
  // 2k, 2k + 1) cost most of the update; a pair is left out (zero) when its normals only multiply zero
  // differences: r2 where x = pbest (the particle improved last iteration), r3 where x = gbest. Then
  // beta |r| (pbest - x) is +0 whatever r is, so v is the same bit for bit.
  auto needed = [&](int m) {
    if (m < kDof) return true;
    if (m < 2 * kDof) return !(pbest[m - kDof] == x[m - kDof]);
    if (m < 3 * kDof) return !(gbest[m - 2 * kDof] == x[m - 2 * kDof]);
    return false;
  };
  double r[4 * ((3 * kDof + 3) / 4)];  // whole blocks of four
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_), particle = static_cast<std::uint32_t>(i),
                      iteration = static_cast<std::uint32_t>(n + 1);
  for (int b = 0; 4 * b < 3 * kDof; ++b) {
    bool pair_needed[2];
    for (int pair = 0; pair < 2; ++pair) pair_needed[pair] = needed(4 * b + 2 * pair) || needed(4 * b + 2 * pair + 1);
    if (!pair_needed[0] && !pair_needed[1]) {
      std::fill_n(r + 4 * b, 4, 0.0);
      continue;
    }
    const auto u = rng_.uniforms(frame, particle, iteration, Stream::kVelocity, 0, static_cast<std::uint32_t>(b));
    for (int pair = 0; pair < 2; ++pair) {
      double* z = r + 4 * b + 2 * pair;
      if (!pair_needed[pair]) {
        z[0] = z[1] = 0.0;
        continue;
      }
      box_muller(u[2 * pair], u[2 * pair + 1], z[0], z[1]);
    }
  }
  const double beta = beta_;
  for (int d = 0; d < kDof; ++d)  // Eq. 4, no inertia
    v[d] = r[d] * P_[d] + beta * std::abs(r[kDof + d]) * (pbest[d] - x[d]) + beta * std::abs(r[2 * kDof + d]) * (gbest[d] - x[d]);
}

}  // namespace swarmtrack
