// APF (Deutscher & Reid 2005): per frame, `layers` rounds of resample, diffuse (covariance shrinking
// each layer), weight with w^beta_m where beta_m gives the chosen particle survival rate.
#pragma once

#include "swarmtrack/tracker.hpp"

namespace swarmtrack {

struct ApfOptions {
  CommonOptions common;            // budget = layers x particles per layer
  int layers = 5;
  double survival_rate = 0.5;      // target effective sample size / N of every layer
  double covariance_decay = 0.5;   // diffusion covariance of layer m: P_0^2 * decay^m
  double p0_scale = 1.0;           // P_0 = p0_scale * the prior's max inter-frame difference
  bool crossover = false;          // Deutscher & Reid's crossover of body parts between particles
  double crossover_rate = 0.5;
  void validate() const;
  int particles() const { return common.budget / layers; }
};

class AnnealedParticleFilter : public Tracker {
 public:
  AnnealedParticleFilter(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const ApfOptions& options);
  std::string name() const override { return "apf"; }
  int particle_count() const override { return options_.particles(); }
  const ApfOptions& options() const { return options_; }
  // The beta whose weights exp(beta (l - max l)) have effective sample size `rate` * N (Newton on log beta).
  static double beta_for_survival(const Eigen::VectorXd& loglik, double rate);

 protected:
  void search(const PoseVector& shift, Estimate& out) override;
  void reset(const RowMatrixXd& particles) override;

 private:
  ApfOptions options_;
  RowMatrixXd particles_;
  Eigen::VectorXd weights_;
};

}  // namespace swarmtrack
