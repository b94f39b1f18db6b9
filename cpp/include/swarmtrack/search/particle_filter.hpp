// PF (Condensation, Isard & Blake 1998): resample, propagate with the motion model, weight.
#pragma once

#include "swarmtrack/tracker.hpp"

namespace swarmtrack {

struct PfOptions {
  CommonOptions common;        // budget = number of particles
  double noise_scale = 1.0;    // diffusion std = noise_scale * the prior's inter-frame std
  double beta = 1.0;           // weights exp(beta * log-likelihood)
  // In (0, 1): instead of beta, each frame's beta is the one that gives this survival rate (effective
  // sample size / N), as an APF layer picks it; 0: the fixed beta.
  double survival_rate = 0.0;
  // Crossover of body parts between the resampled parents before they move, as the APF's (0: off, the
  // paper's PF): a limb one particle holds right can join a body another holds right.
  double crossover_rate = 0.0;
  void validate() const;
};

class ParticleFilter : public Tracker {
 public:
  ParticleFilter(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const PfOptions& options);
  std::string name() const override { return "pf"; }
  int particle_count() const override { return options_.common.budget; }
  const PfOptions& options() const { return options_; }

 protected:
  void search(const PoseVector& shift, Estimate& out) override;
  void reset(const RowMatrixXd& particles) override;

 private:
  PfOptions options_;
  RowMatrixXd particles_;
  Eigen::VectorXd weights_;
};

}  // namespace swarmtrack
