// PSOPF: canonical PSO with constriction (Clerc & Kennedy 2002) applied per frame as in Zhang et al.
// 2008: v = chi (v + c1 u1 (p - x) + c2 u2 (g - x)), u uniform in [0, 1] per dimension.
#pragma once

#include "swarmtrack/search/swarm.hpp"

namespace swarmtrack {

struct PsoOptions {
  SwarmOptions swarm;
  double chi = 0.7298;
  double c1 = 2.05, c2 = 2.05;
  void validate() const;
};

class SequentialPSO : public SwarmTracker {
 public:
  SequentialPSO(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const PsoOptions& options);
  std::string name() const override { return "psopf"; }
  const PsoOptions& options() const { return options_; }

 protected:
  void update_velocity(const double* r, const double* x, const double* pbest, const double* gbest,
                       double* v) const override;
  void draw_velocity_randoms(int n, int i, double* r) const override;

 private:
  PsoOptions options_;
};

}  // namespace swarmtrack
