#include "swarmtrack/search/particle_filter.hpp"

#include <cmath>
#include <stdexcept>

namespace swarmtrack {

void PfOptions::validate() const {
  common.validate();
  if (!(std::isfinite(noise_scale) && noise_scale > 0)) throw std::invalid_argument("noise_scale must be > 0");
  if (!(std::isfinite(beta) && beta > 0)) throw std::invalid_argument("beta must be > 0");
}

ParticleFilter::ParticleFilter(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const PfOptions& options)
    : Tracker(std::move(likelihood), prior, options.common), options_(options) {
  options.validate();
}

void ParticleFilter::reset(const RowMatrixXd& particles) {
  particles_ = particles;
  weights_ = Eigen::VectorXd::Constant(particles.rows(), 1.0 / particles.rows());
}

void ParticleFilter::search(const PoseVector& shift, Estimate& out) {
  const int n = particle_count();
  const std::vector<int> idx = resample(weights_, n, 0);
  RowMatrixXd parents(n, kDof);
  for (int i = 0; i < n; ++i) parents.row(i) = particles_.row(idx[i]);
  RowMatrixXd x;
  propagate(parents, shift, options_.noise_scale * prior_.std, 0, x);
  Eigen::VectorXd loglik;
  evaluate(x, loglik, out);
  normalise(loglik, options_.beta, weights_);
  particles_ = x;
  out.particles = x;
  out.weights = weights_;
  out.log_likelihoods = loglik;
  out.iterations = 1;
}

}  // namespace swarmtrack
