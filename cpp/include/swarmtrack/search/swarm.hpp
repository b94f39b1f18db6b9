// What the two PSO strategies share (Zhang et al. 2008 and 2010): per frame, particles start at
// x ~ N(p_{t-1} + shift, P_0), personal bests are reset to the starts and scored on the new frame,
// invalid particles are replaced by randomly chosen valid ones, velocities are clamped to a fraction of
// the maximum inter-frame difference, and the output weights the personal bests by their likelihood.
#pragma once

#include "swarmtrack/tracker.hpp"

namespace swarmtrack {

struct SwarmOptions {
  CommonOptions common;            // max iterations = budget / particles
  int particles = 50;
  double p0_scale = 1.0;           // P_0 = p0_scale * the prior's max inter-frame difference
  double clamp_fraction = 1.0 / 3.0;
  // Stop when the global best log-likelihood improved by less than stop_tolerance over the last
  // stop_patience iterations (never before min_iterations).
  bool early_stop = false;
  double stop_tolerance = 1e-3;
  int stop_patience = 3;
  int min_iterations = 5;
  void validate() const;
  int max_iterations() const { return common.budget / particles; }
};

class SwarmTracker : public Tracker {
 public:
  SwarmTracker(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const SwarmOptions& options);
  int particle_count() const override { return swarm_.particles; }

 protected:
  void search(const PoseVector& shift, Estimate& out) override;
  void reset(const RowMatrixXd& particles) override { pbest_ = particles; }
  // The strategy's velocity rule for iteration n (before clamping); rows are particles.
  virtual void update_velocity(int n, const RowMatrixXd& x, const RowMatrixXd& pbest, const PoseVector& gbest,
                               RowMatrixXd& v) const = 0;
  // Replaces invalid rows of x by copies of randomly chosen valid rows (their personal best when none is valid).
  void replace_invalid(RowMatrixXd& x, const RowMatrixXd& fallback, std::uint32_t iteration) const;

  SwarmOptions swarm_;
  PoseVector p0_;
  RowMatrixXd pbest_;
};

}  // namespace swarmtrack
