// The edge + silhouette image likelihood of the paper's section 2.2 (Eq. 1-3), batch-evaluated.
//
// For each camera c and limb: the limb's two occluding-contour lines are found on the end ellipses of
// its cone (the points where the surface is tangent to the viewing ray), projected with full lens
// distortion, and sampled every edge_step_px pixels (at the centres of equal steps); a grid of points
// every silhouette_grid_px pixels is laid inside the projected limb (the quadrilateral of the four
// contour end points). Then
//   w_e(c) = mean over edge samples of (1 - p_e)^2        (Eq. 1)
//   w_s(c) = mean over silhouette samples of (1 - p_s)^2  (Eq. 2)
//   log w  = -sum_c (w_e(c) + w_s(c) [+ w_f(c) + w_k(c)])  (Eq. 3 [+ the foreground and keypoint terms,
//                                                          off by default])
// with p = map value / 255 at the nearest pixel. (1 - p)^2 is the default per-sample cost of both terms;
// edge_cost_exponent and silhouette_cost_exponent make it (1 - p)^e per term (sample_cost.hpp). A sample outside the image counts as p = 0 (no edge,
// background). A limb with a contour end point behind the camera or beyond the range where the lens
// model is monotonic counts as outside, with one sample per contour line and one silhouette sample.
// Sample counts per line are capped at twice the image diagonal over the step. Positions along a line
// are stepped in 16.16 fixed point (nearest pixel = F >> 16), exactly reproducible by the reference.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/camera.hpp"
#include "swarmtrack/features.hpp"
#include "swarmtrack/foreground_coverage.hpp"
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/sample_cost.hpp"

namespace swarmtrack {

struct LikelihoodOptions {
  double edge_step_px = 5.0;         // Brown/PARSEC density: an edge sample every 5 px
  double silhouette_grid_px = 10.0;  // and a 10 x 10 px silhouette grid
  bool use_edges = true;
  bool use_silhouettes = true;
  // Drop samples that fall inside the projection of a nearer, non-adjacent limb.
  bool self_occlusion = false;
  // A sample costs (1 - p)^exponent (the paper: 2), per term; in (0, 16].
  double edge_cost_exponent = 2.0;
  double silhouette_cost_exponent = 2.0;
  // The other side of the silhouette (foreground_coverage.hpp): + foreground_weight x the share of the
  // foreground's grid points (every foreground_grid_px, at most foreground_points) that no limb covers.
  // 0 turns it off (the paper's one-sided likelihood).
  double foreground_weight = 0.0;
  double foreground_grid_px = 16.0;
  int foreground_points = 16;
  // The keypoint term: + keypoint_weight x the confidence-weighted mean over the camera's 2D keypoints
  // (Observation::keypoints) of 1 - exp(-d^2 / (2 keypoint_sigma_px^2)), d the distance in pixels from the
  // keypoint to the model's joint projected (1 behind the camera): a bounded cost, so a wrong detection
  // costs at most its share. 0 turns it off; a camera without keypoints adds 0.
  double keypoint_weight = 0.0;
  double keypoint_sigma_px = 15.0;  // BlazePose at the Brown data's pixel count: docs/real-video.md
  // The floor term, once per pose: + floor_weight x sum over the two ankle joints of
  // (max(0, floor_z - z) / floor_scale_mm)^2 (z up, mm): a body sinking through the floor, which the image
  // terms barely see, costs. 0 turns it off; swarmtrack.presets.with_floor sets floor_z from a start pose.
  double floor_weight = 0.0;
  double floor_z = 0.0;
  double floor_scale_mm = 50.0;
  int threads = 0;  // 0: all hardware threads

  void validate() const;  // throws std::invalid_argument naming the option
};

// Sample points of one pose, for plots and cross-checks: per camera, per limb, pixel coordinates.
struct SamplePoints {
  // [camera][limb] -> flat (u, v) pairs
  std::vector<std::array<std::vector<double>, kLimbs>> edge, silhouette;
  // Whether each sample counted (false: hidden by self-occlusion); same layout, one flag per point.
  std::vector<std::array<std::vector<char>, kLimbs>> edge_used, silhouette_used;
};

class Likelihood {
 public:
  static constexpr int kTermColumns = 6;  // terms(): w_e, w_s, n_e, n_s, w_f, w_k per camera
  Likelihood(const BodyModel& model, const std::vector<Camera>& cameras, const LikelihoodOptions& options);
  ~Likelihood();

  const LikelihoodOptions& options() const { return options_; }
  const BodyModel& model() const { return model_; }
  int cameras() const { return static_cast<int>(cameras_.size()); }
  int threads() const;
  // The persistent worker pool, shared with the search for its per-particle work.
  ThreadPool& pool() const { return *pool_; }

  // Throws std::invalid_argument when the camera count or a map size does not match the cameras.
  void set_observation(std::shared_ptr<const Observation> observation);
  bool has_observation() const { return observation_ != nullptr; }

  double evaluate_one(const double* q, Workspace& ws) const;
  // The same for a pose whose forward kinematics ws already holds (the hard prior computed it).
  double evaluate_posed(const Workspace& ws) const;
  // (n, 31) -> out[n]; parallel over poses, identical results for any thread count.
  void evaluate(const Eigen::Ref<const RowMatrixXd>& poses, double* out) const;
  // Per camera (w_e, w_s), sample counts (n_e, n_s), w_f (the foreground term) and w_k (the keypoint
  // term) of one pose: cameras x 6.
  void terms(const double* q, double* out) const;
  SamplePoints sample_points(const double* q) const;

 private:
  template <typename Sink>
  double evaluate_with(const Workspace& ws, Sink& sink) const;
  double foreground_term(const outline::Lanes& L, int base, int camera) const;  // w_f of one camera
  double keypoint_term(const Workspace& ws, int camera) const;                    // w_k of one camera
  double floor_term(const Workspace& ws) const;                                   // w_g, once per pose
  void require_observation() const;

  BodyModel model_;
  std::vector<Camera> cameras_;
  LikelihoodOptions options_;
  std::shared_ptr<const Observation> observation_;
  std::vector<ForegroundPoints> foreground_;  // per camera, of the observation (empty when the term is off)
  SampleCost edge_cost_, silhouette_cost_;  // the terms' per-sample costs, built once from the options
  std::vector<outline::Params> outline_;  // per group of 4 cameras, lane by lane: projection, limb shapes, sampling
  std::shared_ptr<ThreadPool> pool_;  // ThreadPool::shared, shared with feature extraction
};

// Largest r^2 = x^2 + y^2 of normalised coordinates up to which the radial distortion r (1 + k1 r^2 +
// k2 r^4 + k3 r^6) still grows; beyond it the lens model folds back and points cannot be trusted.
double monotonic_distortion_r2(const Camera& camera);

}  // namespace swarmtrack
