#include "swarmtrack/search/annealed_particle_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace swarmtrack {

void ApfOptions::validate() const {
  common.validate();
  if (layers < 1) throw std::invalid_argument("layers must be >= 1");
  if (common.budget / layers < 2)
    throw std::invalid_argument("budget " + std::to_string(common.budget) + " is too small for " +
                                std::to_string(layers) + " layers (need at least 2 particles per layer)");
  if (!(survival_rate > 0 && survival_rate < 1)) throw std::invalid_argument("survival_rate must be in (0, 1)");
  if (!(covariance_decay > 0 && covariance_decay <= 1)) throw std::invalid_argument("covariance_decay must be in (0, 1]");
  if (!(std::isfinite(p0_scale) && p0_scale > 0)) throw std::invalid_argument("p0_scale must be > 0");
  if (!(crossover_rate >= 0 && crossover_rate <= 1)) throw std::invalid_argument("crossover_rate must be in [0, 1]");
}

AnnealedParticleFilter::AnnealedParticleFilter(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior,
                                               const ApfOptions& options)
    : Tracker(std::move(likelihood), prior, options.common), options_(options) {
  options.validate();
}

void AnnealedParticleFilter::reset(const RowMatrixXd& particles) {
  particles_ = particles;
  weights_ = Eigen::VectorXd::Constant(particles.rows(), 1.0 / particles.rows());
}

double AnnealedParticleFilter::beta_for_survival(const Eigen::VectorXd& loglik, double rate) {
  const double n = static_cast<double>(loglik.size());
  const Eigen::ArrayXd d = loglik.array() - loglik.maxCoeff();  // <= 0
  // Survival (sum w)^2 / (n sum w^2), w = exp(beta d), less the rate, and its derivative in x = log beta.
  // Exponents below -700 are raised to it: exp(-700) ~ 1e-304 changes no sum that holds the best
  // particle's 1, and exp's subnormal results cost six times a normal pass (beta = 1e6).
  auto excess = [&](double x, double& slope) {
    const double beta = std::exp(x);
    const Eigen::ArrayXd w = (beta * d).max(-700.0).exp();
    const double s1 = w.sum(), s2 = w.square().sum(), a1 = (w * d).sum(), a2 = (w.square() * d).sum();
    slope = beta * 2.0 * s1 * (a1 * s2 - s1 * a2) / (n * s2 * s2);
    return s1 * s1 / (n * s2) - rate;
  };
  double lo = std::log(1e-6), hi = std::log(1e6), slope;
  if (excess(hi, slope) > 0) return std::exp(hi);  // (nearly) equal likelihoods
  if (excess(lo, slope) < 0) return std::exp(lo);
  // Survival falls monotonically from 1 (beta = 0): Newton's method on log beta, kept inside the bracket
  // (a step that would leave it bisects instead), to 1e-12 in log beta. It starts where survival would
  // equal the rate for normally distributed log-likelihoods, exp(-beta^2 var), and takes a handful of
  // passes over the weights instead of the 60 of bisection (this runs between the layers, on one thread).
  const double var = d.square().mean() - d.mean() * d.mean();
  double x = var > 0 ? 0.5 * std::log(-std::log(rate) / var) : 0.5 * (lo + hi);
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it) {
    const double e = excess(x, slope);
    if (e == 0) break;
    (e > 0 ? lo : hi) = x;
    double next = x - e / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const bool converged = std::abs(next - x) < 1e-12;
    x = next;
    if (converged || hi - lo < 1e-12) break;
  }
  return std::exp(x);
}

void AnnealedParticleFilter::search(const PoseVector& shift, Estimate& out) {
  const int n = particle_count();
  const PoseVector p0 = options_.p0_scale * prior_.max_abs_diff;
  RowMatrixXd current = particles_, x;
  Eigen::VectorXd weights = weights_, loglik;
  for (int m = 0; m < options_.layers; ++m) {
    const std::vector<int> idx = resample(weights, n, static_cast<std::uint32_t>(m));
    AdjustParent adjust;
    if (options_.crossover && m > 0)
      adjust = [&](int i, double* parent) {
        return crossover(current, idx, i, static_cast<std::uint32_t>(m), options_.crossover_rate, parent);
      };
    const PoseVector scale = p0 * std::pow(options_.covariance_decay, 0.5 * m);
    // Resampling, crossover, diffusion and weighting of every particle in one pass over the pool.
    propagate_and_score(current, idx, m == 0 ? shift : PoseVector::Zero(), scale, static_cast<std::uint32_t>(m), adjust,
                        x, loglik, out);
    const double beta = beta_for_survival(loglik, options_.survival_rate);
    normalise(loglik, beta, weights);
    out.betas.push_back(beta);
    out.survival_rates.push_back(1.0 / (weights.squaredNorm() * n));
    current.swap(x);
  }
  particles_ = current;
  weights_ = weights;
  out.particles = std::move(current);
  out.weights = weights;
  out.log_likelihoods = loglik;
  out.iterations = options_.layers;
}

}  // namespace swarmtrack
