#include "swarmtrack/search/annealed_pso.hpp"

#include <cmath>
#include <stdexcept>

#include "swarmtrack/search_kernels.hpp"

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

namespace {
// Eq. 4 over the 31 parameters: a per-level kernel (4 AVX-512 vectors instead of 16 SSE pairs).
using search_kernels::eq4_velocity;
}  // namespace

void AnnealedPSO::draw_velocity_randoms(int n, int i, double* r) const {
  // r = r1 | r2 | r3, one draw keyed by the particle, so the thread count changes nothing.
  constexpr int kBlocks = CounterRng::blocks_for(3 * kDof);
  static_assert(4 * kBlocks <= kVelocityRandoms, "normal_blocks writes whole blocks");
  rng_.normal_blocks(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n + 1),
                     Stream::kVelocity, 0, r, kBlocks);
}

void AnnealedPSO::update_velocity(const double* r, const double* x, const double* pbest, const double* gbest,
                                  double* v) const {
  eq4_velocity(r, P_.data(), beta_, x, pbest, gbest, v);
}

}  // namespace swarmtrack
