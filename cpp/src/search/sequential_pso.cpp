#include "swarmtrack/search/sequential_pso.hpp"

#include <cmath>
#include <stdexcept>

namespace swarmtrack {

void PsoOptions::validate() const {
  swarm.validate();
  if (!(chi > 0 && chi <= 1)) throw std::invalid_argument("chi must be in (0, 1]");
  if (!(c1 >= 0 && c2 >= 0)) throw std::invalid_argument("c1 and c2 must be >= 0");
}

SequentialPSO::SequentialPSO(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const PsoOptions& options)
    : SwarmTracker(std::move(likelihood), prior, options.swarm), options_(options) {
  options.validate();
}

void SequentialPSO::update_velocity(int n, int i, const double* x, const double* pbest, const PoseVector& gbest,
                                    double* v) const {
  // Uniforms 0..30 for the cognitive term, 31..61 for the social term, keyed by the particle, so the
  // thread count changes nothing.
  double u[2 * kDof];
  rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n + 1),
                Stream::kVelocity, 0, u, 2 * kDof);
  for (int d = 0; d < kDof; ++d) v[d] = options_.chi * (v[d] + options_.c1 * u[d] * (pbest[d] - x[d]));
  for (int d = 0; d < kDof; ++d) v[d] += options_.chi * options_.c2 * u[kDof + d] * (gbest[d] - x[d]);
}

}  // namespace swarmtrack
