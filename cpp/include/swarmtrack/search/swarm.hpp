// What the two PSO strategies share (Zhang et al. 2008 and 2010): per frame, particles start at
// x ~ N(p_{t-1} + shift, P_0), personal bests are reset to the starts and scored on the new frame,
// invalid particles are replaced by randomly chosen valid ones, velocities are clamped to a fraction of
// the maximum inter-frame difference, and the output weights the personal bests by their likelihood.
#pragma once

#include "swarmtrack/search/swarm_schedule.hpp"
#include "swarmtrack/tracker.hpp"

namespace swarmtrack {

struct SwarmOptions {
  CommonOptions common;            // max iterations = budget / particles
  int particles = 50;
  double p0_scale = 1.0;           // P_0 = p0_scale * the prior's max inter-frame difference
  double clamp_fraction = 1.0 / 3.0;
  // Hierarchical search: for the first root_first fraction of the iterations (rounded up, the start
  // included) only the global pose (q0-q5) and the thorax (q26-q27) are spread and move; the limbs stay
  // at the last frame's personal bests until then (0: off, the paper's search).
  double root_first = 0;
  // Crossover of body parts (as the APF's): after each move, with this probability, each body part of
  // the particle (kBodyPartDofs) is, with probability 1/2, replaced by that part of a random partner's
  // personal best as it stood after the last iteration (0: off, the paper's search).
  double crossover_rate = 0;
  // Re-spread of limbs at each frame's start: with this probability a particle draws one limb (a leg or
  // an arm of kBodyPartDofs, chosen at random) with part_spread_scale times P_0, so that a limb the swarm
  // holds in the wrong place can be found again (0: off, the paper's search).
  double part_spread_rate = 0;
  double part_spread_scale = 3;
  // The social term's attractor: 0 the global best (the paper), k > 0 the best personal best of the
  // ring neighbourhood i - k .. i + k as it stood after the last iteration (slower to gather on one pose).
  int neighbours = 0;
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
  // The strategy's velocity rule for iteration n (before clamping), one particle at a time on a pool
  // thread: r its random numbers (draw_velocity_randoms(n, i, r)), x, pbest and v its rows (31 values);
  // v holds the previous velocity on entry. prepare_velocity(n) runs first, on one thread while no
  // velocity is updated, for what all particles share.
  virtual void prepare_velocity(int /*n*/) {}
  virtual void update_velocity(const double* r, const double* x, const double* pbest, const double* gbest,
                               double* v) const = 0;
  // Particle i's random numbers for iteration n's velocity rule, at most kVelocityRandoms of them, keyed
  // by (frame, particle, iteration) only: a thread waiting for the others draws the next iteration's.
  static constexpr int kVelocityRandoms = 96;
  virtual void draw_velocity_randoms(int n, int i, double* r) const = 0;
  SwarmOptions swarm_;
  PoseVector p0_;
  RowMatrixXd pbest_;

 private:
  class Frame;  // one frame's swarm and Algorithm 1's steps over it (swarm.cpp)
  SwarmSchedule schedule_;
  std::vector<Workspace> posed_;  // each particle's kinematics, from its hard prior to its likelihood
};

}  // namespace swarmtrack
