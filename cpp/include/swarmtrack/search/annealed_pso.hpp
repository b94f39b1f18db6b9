// APSOPF (Zhang et al. 2010, Algorithm 1): v = r1 P_n + beta_n |r2| (p - x) + beta_n |r3| (g - x)
// (Eq. 4, no inertia), P_n = alpha0 P_{n-1} (Eq. 6), beta_n = beta0 exp(1 - n / M) (Eq. 7).
#pragma once

#include "swarmtrack/search/swarm.hpp"

namespace swarmtrack {

struct ApsoOptions {
  SwarmOptions swarm;  // early_stop on by default (the paper reports about 11 of 20 iterations)
  double alpha0 = 0.8;
  double beta0 = 0.5;
  ApsoOptions() { swarm.early_stop = true; }
  void validate() const;
};

class AnnealedPSO : public SwarmTracker {
 public:
  AnnealedPSO(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const ApsoOptions& options);
  std::string name() const override { return "apsopf"; }
  const ApsoOptions& options() const { return options_; }

 protected:
  void prepare_velocity(int n) override;
  void update_velocity(const double* r, const double* x, const double* pbest, const double* gbest,
                       double* v) const override;
  void draw_velocity_randoms(int n, int i, double* r) const override;

 private:
  ApsoOptions options_;
  double beta_ = 0;                   // beta_n of the iteration being updated (Eq. 7)
  PoseVector P_ = PoseVector::Zero();  // P_n (Eq. 6)
};

}  // namespace swarmtrack
