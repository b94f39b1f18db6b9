#include "swarmtrack/search/particle_filter.hpp"

#include <cmath>
#include <stdexcept>

#include "swarmtrack/search/annealed_particle_filter.hpp"  // beta_for_survival

namespace swarmtrack {

void PfOptions::validate() const {
  common.validate();
  if (!(std::isfinite(noise_scale) && noise_scale > 0)) throw std::invalid_argument("noise_scale must be > 0");
  if (!(std::isfinite(beta) && beta > 0)) throw std::invalid_argument("beta must be > 0");
  if (!(survival_rate >= 0 && survival_rate < 1))
    throw std::invalid_argument("survival_rate must be 0 (use beta) or in (0, 1)");
  if (!(crossover_rate >= 0 && crossover_rate <= 1)) throw std::invalid_argument("crossover_rate must be in [0, 1]");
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
  RowMatrixXd x;
  Eigen::VectorXd loglik;
  AdjustParent adjust;
  if (options_.crossover_rate > 0)
    adjust = [&](int i, double* parent) { return crossover(particles_, idx, i, 0, options_.crossover_rate, parent); };
  propagate_and_score(particles_, idx, shift, options_.noise_scale * prior_.std, 0, adjust, x, loglik, out);
  const double beta = options_.survival_rate > 0
                          ? AnnealedParticleFilter::beta_for_survival(loglik, options_.survival_rate)
                          : options_.beta;
  normalise(loglik, beta, weights_);
  out.betas.push_back(beta);
  out.survival_rates.push_back(1.0 / (weights_.squaredNorm() * n));
  out.particles = x;
  particles_ = std::move(x);
  out.weights = weights_;
  out.log_likelihoods = loglik;
  out.iterations = 1;
}

}  // namespace swarmtrack
