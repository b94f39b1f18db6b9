// The common tracker interface: a search strategy over the shared likelihood, hard prior and motion
// model. `initialise` sets the start; `step(observation)` runs one frame and returns an Estimate.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/likelihood.hpp"
#include "swarmtrack/rng.hpp"

namespace swarmtrack {

// Learned from training data: P_0 = max_abs_diff ("the maximum expected movement of each parameter
// over one time step") and the standard deviation of the inter-frame difference.
struct MotionPrior {
  PoseVector max_abs_diff = PoseVector::Zero();
  PoseVector std = PoseVector::Zero();
  void validate() const;
};

// First order: every particle moves by the estimate's last change; zero order: no drift; position:
// first order on the global position (q3-q5) only, as a body's path is smooth where its joints' angles
// swing back and forth; horizontal: on q3-q4 only (the world's z is up in every layout), as the body
// also bobs up and down with each step.
enum class Dynamics { kFirstOrder, kZeroOrder, kFirstOrderPosition, kFirstOrderHorizontal };

// Options every strategy has.
struct CommonOptions {
  std::uint64_t seed = 0;
  int budget = 1000;                      // likelihood evaluations per frame (Estimate::evaluations)
  Dynamics dynamics = Dynamics::kFirstOrder;
  int max_redraws = 20;                   // PF/APF: redraws of an invalid particle's noise before keeping its parent
  bool reflect_at_limits = false;         // PF/APF: mirror a DOF drawn past a joint limit back inside, not redraw
  void validate() const;
};

// Counting and timing. `evaluations` is what the budget counts: one likelihood value per particle the
// search scored (PF: every particle; APF: every particle of every layer; PSO variants: every particle
// of every iteration). A PSO particle that the hard prior replaced by a copy of a valid particle has
// exactly that particle's likelihood, so the value is copied rather than computed again: it counts in
// `evaluations` (the search used it, as before) but not in `computed_evaluations` (how many the
// likelihood actually computed).
// `likelihood_seconds` is the likelihood's work: for each computed evaluation its forward kinematics
// (shared with the hard prior, which reuses them) and the evaluation itself. The search runs the hard
// prior and the likelihood of a particle in one pass over the worker pool, so the time is summed per
// thread and divided by the pool's thread count: seconds - likelihood_seconds is everything else
// (sampling, hard prior, velocity updates, copies, pool start-up, barriers and load imbalance). The PSO
// variants time their hard prior per block of particles (see hard_prior_block) and their likelihood per
// scored block: a block's kinematics count for the poses that pass the hard prior, at its mean per pose.
struct Estimate {
  int frame = 0;
  RowMatrixXd particles;                  // (N, 31): particles (PF, APF) or personal bests (PSO variants)
  Eigen::VectorXd weights;                // normalised
  Eigen::VectorXd log_likelihoods;
  PoseVector mean_pose = PoseVector::Zero();
  PoseVector best_pose = PoseVector::Zero();
  PoseVector shift = PoseVector::Zero();  // the motion model's predicted change this frame (first-order dynamics)
  double best_log_likelihood = 0;
  long evaluations = 0;                   // likelihood values used (the budget); see above
  long computed_evaluations = 0;          // of which computed (the rest are exact copies)
  int iterations = 0;                     // PSO iterations or APF layers used
  std::vector<double> betas, survival_rates;  // APF: per layer; PF: the one weighting
  std::vector<double> best_per_iteration;     // PSO: global best log-likelihood after each iteration
  double ess = 0;                          // effective sample size of the weights
  double seconds = 0, likelihood_seconds = 0;
};

class Tracker {
 public:
  Tracker(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const CommonOptions& common);
  virtual ~Tracker();
  virtual std::string name() const = 0;
  virtual int particle_count() const = 0;

  // One start pose (1 x 31, copied to every particle) or a particle set (N x 31). Throws
  // std::invalid_argument when a pose is out of limits or self-intersecting.
  void initialise(const RowMatrixXd& poses);
  Estimate step(std::shared_ptr<const Observation> observation);
  int frame() const { return frame_; }
  const Likelihood& likelihood() const { return *likelihood_; }

 protected:
  // The strategy's frame search; `shift` is the motion model's predicted change of the pose.
  virtual void search(const PoseVector& shift, Estimate& out) = 0;
  virtual void reset(const RowMatrixXd& particles) = 0;

  // Helpers shared by the strategies.
  // Scores every row (wall time counted as likelihood time).
  void evaluate(const RowMatrixXd& poses, Eigen::VectorXd& loglik, Estimate& out);
  // reflect_at_limits: each DOF of q past a joint limit mirrored back inside it (PF and APF draws).
  void reflect_into_limits(double* q) const;
  // The hard prior of up to kScoreBlock poses at once (q[k]: pose k's 31 values): valid[k] says whether
  // pose k is within the limits and does not intersect itself; then ws[slot[k]] holds its kinematics,
  // for the likelihood (slots 0, 1, ... in order, one per pose within the limits). Returns the
  // kinematics' time in proportion to the valid poses (likelihood work: their likelihood reuses them),
  // timed for the block, as a clock read costs a tenth of the hard prior.
  static constexpr int kScoreBlock = 16;
  double hard_prior_block(const double* const* q, int count, char* valid, Workspace* ws, int* slot) const;
  // Per-thread likelihood seconds of one pass over the pool (indexed by the pool's worker number).
  std::vector<double> pass_clock() const;
  // Adds a pass's likelihood time (summed over threads, divided by the thread count) and counts.
  void account(const std::vector<double>& clock, long evaluations, long computed, Estimate& out) const;
  // Called per particle (on a pool thread) before it is propagated: may change the parent (crossover) and
  // says whether it did; a changed parent that fails the hard prior is put back.
  using AdjustParent = std::function<bool(int i, double* parent)>;
  // One pass over the pool: particle i starts from parent source.row(parent_of[i]) (adjusted), moves to
  // parent + shift + scale .* N(0, 1), redrawn while invalid (then the parent is kept), and is scored.
  void propagate_and_score(const RowMatrixXd& source, const std::vector<int>& parent_of, const PoseVector& shift,
                           const PoseVector& scale, std::uint32_t iteration, const AdjustParent& adjust,
                           RowMatrixXd& out, Eigen::VectorXd& loglik, Estimate& est) const;
  // Deutscher & Reid's crossover of body parts (APF layers, PF frames): with probability `rate`, each body
  // part of particle i becomes, with probability 1/2, that part of a random partner's parent
  // (source.row(parent_of[partner]), as before any crossover). child holds parent i on entry; returns
  // whether it changed (propagate_and_score keeps a changed parent only if it passes the hard prior).
  bool crossover(const RowMatrixXd& source, const std::vector<int>& parent_of, int i, std::uint32_t iteration,
                 double rate, double* child) const;
  static void normalise(const Eigen::VectorXd& loglik, double beta, Eigen::VectorXd& weights);
  // sum_i w_i x_i, circular on the model's periodic DOFs (see tracker.cpp).
  PoseVector weighted_mean(const RowMatrixXd& particles, const Eigen::VectorXd& weights) const;
  // On each periodic DOF whose particles are not all within half a turn of particle `reference`: mean[d]
  // becomes the mean (weights, or equal ones when null) of the values brought there.
  void straddle_periodic(const RowMatrixXd& particles, const Eigen::VectorXd* weights, Eigen::Index reference,
                         PoseVector& mean) const;
  // a itself, or (when a periodic DOF of a is more than half a turn from x's) a copy in scratch with
  // those DOFs brought within half a turn of x: what a velocity rule's attraction p - x should see.
  const double* attractor_near(const double* a, const double* x, double* scratch) const;
  // Systematic resampling: N indices drawn with one uniform of stream kResample.
  std::vector<int> resample(const Eigen::VectorXd& weights, int n, std::uint32_t iteration) const;

  std::shared_ptr<Likelihood> likelihood_;
  const BodyModel& model_;
  MotionPrior prior_;
  CommonOptions common_;
  CounterRng rng_;
  int frame_ = 0;
  bool initialised_ = false;
  PoseVector last_mean_ = PoseVector::Zero(), previous_mean_ = PoseVector::Zero();
  bool has_previous_ = false;
};

}  // namespace swarmtrack
