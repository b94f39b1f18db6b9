#include "swarmtrack/search/sequential_pso.hpp"

#include <cmath>
#include <stdexcept>

#include "swarmtrack/search_kernels.hpp"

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

void SequentialPSO::draw_velocity_randoms(int n, int i, double* r) const {
  // Uniforms 0..30 for the cognitive term, 31..61 for the social term, keyed by the particle, so the
  // thread count changes nothing.
  rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n + 1),
                Stream::kVelocity, 0, r, 2 * kDof);
}

namespace {
// Clerc's constricted velocity over the 31 parameters: a per-level kernel (no contraction: the same bits
// on each).
using search_kernels::constricted_velocity;
}  // namespace

void SequentialPSO::update_velocity(const double* u, const double* x, const double* pbest, const double* gbest,
                                    double* v) const {
  constricted_velocity(u, options_.chi, options_.c1, options_.c2, x, pbest, gbest, v);
}

}  // namespace swarmtrack
