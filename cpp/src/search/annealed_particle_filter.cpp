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
  const double top = loglik.maxCoeff();
  const double n = static_cast<double>(loglik.size());
  auto survival = [&](double beta) {
    const Eigen::ArrayXd w = (beta * (loglik.array() - top)).exp();
    return w.sum() * w.sum() / (n * w.square().sum());
  };
  // Survival falls monotonically from 1 (beta = 0); bisect log(beta).
  double lo = std::log(1e-6), hi = std::log(1e6);
  if (survival(std::exp(hi)) > rate) return std::exp(hi);  // (nearly) equal likelihoods
  if (survival(std::exp(lo)) < rate) return std::exp(lo);
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (survival(std::exp(mid)) > rate ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

void AnnealedParticleFilter::crossover(const RowMatrixXd& source, const std::vector<int>& parent_of, int i,
                                       std::uint32_t layer, double* child, Workspace& ws) const {
  // Body parts exchanged between particles: legs, arms, and thorax with head. child holds parent i on
  // entry; the partner's parts come from the parents as they were before any crossover.
  static const int parts[5][2] = {{6, 10}, {10, 14}, {14, 20}, {20, 26}, {26, 31}};
  const int n = static_cast<int>(parent_of.size());
  const auto u = rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), layer,
                               Stream::kCrossover, 0, 0);
  if (u[0] >= options_.crossover_rate) return;
  const int partner = std::min(n - 1, static_cast<int>(u[1] * n));
  const auto v = rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), layer,
                               Stream::kCrossover, 0, 1);
  const double pick[5] = {u[2], u[3], v[0], v[1], v[2]};
  double offspring[kDof];
  std::copy_n(child, kDof, offspring);
  for (int p = 0; p < 5; ++p)
    if (pick[p] < 0.5)
      for (int d = parts[p][0]; d < parts[p][1]; ++d) offspring[d] = source(parent_of[partner], d);
  if (is_valid(model_, offspring, ws)) std::copy_n(offspring, kDof, child);  // keep only valid offspring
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
      adjust = [&](int i, double* parent, Workspace& ws) {
        crossover(current, idx, i, static_cast<std::uint32_t>(m), parent, ws);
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
