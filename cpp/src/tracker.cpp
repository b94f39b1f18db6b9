#include "swarmtrack/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "swarmtrack/periodic.hpp"
#include "swarmtrack/pose_diagnostics.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {

void MotionPrior::validate() const {
  for (int d = 0; d < kDof; ++d)
    if (!(std::isfinite(max_abs_diff[d]) && max_abs_diff[d] >= 0 && std::isfinite(std[d]) && std[d] >= 0))
      throw std::invalid_argument("motion prior: DOF " + std::to_string(d) + " needs finite non-negative values");
}

void CommonOptions::validate() const {
  if (budget < 1) throw std::invalid_argument("budget must be at least 1 evaluation per frame, got " + std::to_string(budget));
  if (max_redraws < 0) throw std::invalid_argument("max_redraws must be >= 0");
}

Tracker::Tracker(std::shared_ptr<Likelihood> likelihood, const MotionPrior& prior, const CommonOptions& common)
    : likelihood_(std::move(likelihood)), model_(likelihood_->model()), prior_(prior), common_(common), rng_(common.seed) {
  prior.validate();
  common.validate();
}

Tracker::~Tracker() = default;

void Tracker::initialise(const RowMatrixXd& poses) {
  if (poses.rows() < 1 || poses.cols() != kDof) throw std::invalid_argument("initial pose: expected (1, 31) or (N, 31)");
  for (Eigen::Index i = 0; i < poses.rows(); ++i) {
    const std::string why = describe_hard_prior_failure(model_, poses.row(i).data());
    if (!why.empty())
      throw std::invalid_argument("initial pose" + (poses.rows() > 1 ? " " + std::to_string(i) : std::string()) +
                                  " fails the hard prior: " + why);
  }
  RowMatrixXd particles(particle_count(), kDof);
  for (int i = 0; i < particle_count(); ++i) particles.row(i) = poses.row(i % poses.rows());
  last_mean_ = particles.colwise().mean().transpose();
  straddle_periodic(particles, nullptr, 0, last_mean_);
  has_previous_ = false;
  frame_ = 0;
  reset(particles);
  initialised_ = true;
}

Estimate Tracker::step(std::shared_ptr<const Observation> observation) {
  if (!initialised_) throw std::invalid_argument(name() + ": call initialise before step");
  const auto start = std::chrono::steady_clock::now();
  likelihood_->set_observation(std::move(observation));
  ++frame_;
  // First-order dynamics: the last inter-frame change of the estimate (the short way round on a periodic
  // DOF), limited to the learned maximum.
  PoseVector shift = PoseVector::Zero();
  if (common_.dynamics != Dynamics::kZeroOrder && has_previous_) {
    PoseVector change = last_mean_ - previous_mean_;
    for (int d : model_.periodic_dofs()) change[d] = shortest_turn(change[d]);
    shift = change.cwiseMax(-prior_.max_abs_diff).cwiseMin(prior_.max_abs_diff);
  }
  if (common_.dynamics == Dynamics::kFirstOrderPosition || common_.dynamics == Dynamics::kFirstOrderHorizontal) {
    const PoseVector position = shift;
    const int axes = common_.dynamics == Dynamics::kFirstOrderPosition ? 3 : 2;  // x, y, z or x, y
    shift.setZero();
    shift.segment(3, axes) = position.segment(3, axes);
  }
  Estimate out;
  out.frame = frame_;
  out.shift = shift;
  search(shift, out);
  Eigen::Index best;
  out.best_log_likelihood = out.log_likelihoods.maxCoeff(&best);
  out.best_pose = out.particles.row(best).transpose();
  out.mean_pose = weighted_mean(out.particles, out.weights);
  out.ess = 1.0 / out.weights.squaredNorm();
  previous_mean_ = last_mean_;
  last_mean_ = out.mean_pose;
  has_previous_ = true;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

void Tracker::evaluate(const RowMatrixXd& poses, Eigen::VectorXd& loglik, Estimate& out) {
  const auto start = std::chrono::steady_clock::now();
  loglik.resize(poses.rows());
  likelihood_->evaluate(poses, loglik.data());
  out.evaluations += poses.rows();
  out.computed_evaluations += poses.rows();
  out.likelihood_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Tracker::reflect_into_limits(double* q) const {
  // Mirrored at the limit a draw passed (a draw past the far limit too is held at it): a joint at its
  // limit, a straight knee, then moves as freely as one inside, where a redraw would lose half its draws.
  const PoseVector& lower = model_.tested_lower();
  const PoseVector& upper = model_.tested_upper();
  for (int d = 0; d < kDof; ++d) {
    if (q[d] < lower[d]) q[d] = std::min(2 * lower[d] - q[d], upper[d]);
    else if (q[d] > upper[d]) q[d] = std::max(2 * upper[d] - q[d], lower[d]);
  }
}

double Tracker::hard_prior_block(const double* const* q, int count, char* valid, Workspace* ws, int* slot) const {
  using clock = std::chrono::steady_clock;
  int posed = 0, passed = 0;
  const double* within[kScoreBlock];
  for (int k = 0; k < count; ++k)
    if ((valid[k] = within_limits(model_, q[k]))) slot[k] = posed, within[posed++] = q[k];
  const auto t0 = clock::now();
  forward_kinematics_lanes(model_, within, posed, ws);
  const auto t1 = clock::now();
  bool intersecting[kScoreBlock];
  self_intersecting_lanes(model_, ws, posed, intersecting);
  for (int k = 0; k < count; ++k)
    if (valid[k]) valid[k] = !intersecting[slot[k]], passed += valid[k];
  return posed ? std::chrono::duration<double>(t1 - t0).count() * passed / posed : 0.0;
}

std::vector<double> Tracker::pass_clock() const { return std::vector<double>(likelihood_->pool().size(), 0.0); }

void Tracker::account(const std::vector<double>& clock, long evaluations, long computed, Estimate& out) const {
  double sum = 0;
  for (double s : clock) sum += s;
  out.likelihood_seconds += sum / static_cast<double>(clock.size());
  out.evaluations += evaluations;
  out.computed_evaluations += computed;
}

void Tracker::propagate_and_score(const RowMatrixXd& source, const std::vector<int>& parent_of, const PoseVector& shift,
                                  const PoseVector& scale, std::uint32_t iteration, const AdjustParent& adjust,
                                  RowMatrixXd& out, Eigen::VectorXd& loglik, Estimate& est) const {
  const int n = static_cast<int>(parent_of.size());
  out.resize(n, kDof);
  loglik.resize(n);
  const std::uint32_t frame = static_cast<std::uint32_t>(frame_);
  std::vector<double> clock = pass_clock();
  // Blocks of up to kScoreBlock particles: their draws' hard prior in vector lanes (limits, kinematics,
  // self-intersection), the invalid ones drawn again together. A draw is keyed by (particle, attempt), so
  // the poses are those of drawing particle by particle.
  using clock_type = std::chrono::steady_clock;
  likelihood_->pool().run(static_cast<std::size_t>(n), [&](std::size_t begin, std::size_t end, int worker) {
    Workspace ws[kScoreBlock];
    double parent[kScoreBlock][kDof], z[kDof];
    double seconds = 0;
    for (std::size_t b = begin; b < end; b += kScoreBlock) {
      const int count = static_cast<int>(std::min<std::size_t>(kScoreBlock, end - b));
      int pending[kScoreBlock], left = count;  // block members without a valid draw yet
      const double* changed[kScoreBlock];
      int changed_k[kScoreBlock], n_changed = 0;
      for (int k = 0; k < count; ++k) {
        const int p = static_cast<int>(b) + k;
        std::copy_n(source.row(parent_of[static_cast<std::size_t>(p)]).data(), kDof, parent[k]);
        if (adjust && adjust(p, parent[k])) changed[n_changed] = parent[k], changed_k[n_changed++] = k;
        pending[k] = k;
      }
      if (n_changed > 0) {  // the changed parents' hard prior, in vector lanes; an invalid one is put back
        char valid[kScoreBlock];
        int slot[kScoreBlock];
        hard_prior_block(changed, n_changed, valid, ws, slot);
        for (int i = 0; i < n_changed; ++i) {
          const int k = changed_k[i];
          if (!valid[i]) std::copy_n(source.row(parent_of[b + static_cast<std::size_t>(k)]).data(), kDof, parent[k]);
        }
      }
      for (int attempt = 0; attempt <= common_.max_redraws && left > 0; ++attempt) {
        const double* q[kScoreBlock];
        for (int i = 0; i < left; ++i) {
          const int k = pending[i];
          double* row = out.row(static_cast<Eigen::Index>(b) + k).data();
          rng_.normals(frame, static_cast<std::uint32_t>(b + k), iteration, Stream::kPropagate,
                       static_cast<std::uint32_t>(attempt), z, kDof);
          for (int d = 0; d < kDof; ++d) row[d] = parent[k][d] + shift[d] + scale[d] * z[d];
          if (common_.reflect_at_limits) reflect_into_limits(row);
          q[i] = row;
        }
        char valid[kScoreBlock];
        int slot[kScoreBlock];
        seconds += hard_prior_block(q, left, valid, ws, slot);
        int still = 0;
        const auto t0 = clock_type::now();
        for (int i = 0; i < left; ++i) {
          if (valid[i])
            loglik[static_cast<Eigen::Index>(b) + pending[i]] = likelihood_->evaluate_posed(ws[slot[i]]);
          else
            pending[still++] = pending[i];
        }
        seconds += std::chrono::duration<double>(clock_type::now() - t0).count();
        left = still;
      }
      for (int i = 0; i < left; ++i) {  // the parent was valid: keep it rather than an impossible pose
        double* row = out.row(static_cast<Eigen::Index>(b) + pending[i]).data();
        std::copy_n(parent[pending[i]], kDof, row);
        const auto t0 = clock_type::now();
        loglik[static_cast<Eigen::Index>(b) + pending[i]] = likelihood_->evaluate_one(row, ws[0]);
        seconds += std::chrono::duration<double>(clock_type::now() - t0).count();
      }
    }
    clock[static_cast<std::size_t>(worker)] += seconds;
  }, kPoseLanes);
  account(clock, n, n, est);
}

void Tracker::normalise(const Eigen::VectorXd& loglik, double beta, Eigen::VectorXd& weights) {
  const double top = loglik.maxCoeff();
  weights = (beta * (loglik.array() - top)).exp().matrix();
  weights /= weights.sum();
}

PoseVector Tracker::weighted_mean(const RowMatrixXd& particles, const Eigen::VectorXd& weights) const {
  PoseVector mean = particles.transpose() * weights;
  if (model_.periodic_dofs().empty()) return mean;
  Eigen::Index heaviest;
  weights.maxCoeff(&heaviest);
  straddle_periodic(particles, &weights, heaviest, mean);
  return mean;
}

void Tracker::straddle_periodic(const RowMatrixXd& particles, const Eigen::VectorXd* weights, Eigen::Index reference,
                                PoseVector& mean) const {
  // A periodic DOF: the mean of the values brought within half a turn of the reference particle's (the
  // mean of +179 and -179 degrees is 180, not 0). When they all are already, that is the plain mean,
  // which is left as it was, bit for bit.
  const Eigen::Index n = particles.rows();
  for (int d : model_.periodic_dofs()) {
    const double at = particles(reference, d);
    bool straddles = false;
    for (Eigen::Index i = 0; i < n && !straddles; ++i) straddles = near_turn(particles(i, d), at) != particles(i, d);
    if (!straddles) continue;
    double sum = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      sum += (weights ? (*weights)[i] : 1.0 / static_cast<double>(n)) * near_turn(particles(i, d), at);
    mean[d] = sum;
  }
}

const double* Tracker::attractor_near(const double* a, const double* x, double* scratch) const {
  const double* out = a;
  for (int d : model_.periodic_dofs()) {
    const double near = near_turn(a[d], x[d]);
    if (near == a[d]) continue;
    if (out == a) out = std::copy_n(a, kDof, scratch) - kDof;
    scratch[d] = near;
  }
  return out;
}

bool Tracker::crossover(const RowMatrixXd& source, const std::vector<int>& parent_of, int i, std::uint32_t iteration,
                        double rate, double* child) const {
  const int n = static_cast<int>(parent_of.size());
  const auto u = rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), iteration,
                               Stream::kCrossover, 0, 0);
  if (u[0] >= rate) return false;
  const int partner = std::min(n - 1, static_cast<int>(u[1] * n));
  const auto v = rng_.uniforms(static_cast<std::uint32_t>(frame_), static_cast<std::uint32_t>(i), iteration,
                               Stream::kCrossover, 0, 1);
  const double pick[kBodyParts] = {u[2], u[3], v[0], v[1], v[2]};
  for (int p = 0; p < kBodyParts; ++p)
    if (pick[p] < 0.5)
      for (int d = kBodyPartDofs[p][0]; d < kBodyPartDofs[p][1]; ++d) child[d] = source(parent_of[partner], d);
  return true;
}

std::vector<int> Tracker::resample(const Eigen::VectorXd& weights, int n, std::uint32_t iteration) const {
  const double u0 = rng_.uniform(static_cast<std::uint32_t>(frame_), 0, iteration, Stream::kResample);
  std::vector<int> idx(n);
  double cumulative = weights[0];
  int j = 0;
  const int last = static_cast<int>(weights.size()) - 1;
  for (int i = 0; i < n; ++i) {
    const double target = (i + u0) / n;
    while (target > cumulative && j < last) cumulative += weights[++j];
    idx[i] = j;
  }
  return idx;
}

}  // namespace swarmtrack
