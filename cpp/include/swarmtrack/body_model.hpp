// The Brown 31-DOF body model (docs/design.md#body-model): shape, joint limits, forward kinematics,
// joint centres, the 15 HumanEva markers and the hard prior (limits and self-intersection).
//
// BodyModel is immutable; forward kinematics writes into a caller-owned Workspace so that batch code
// allocates nothing per pose (pinocchio's Model/Data split).
#pragma once

#include <algorithm>

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "swarmtrack/kinematics_kernels.hpp"
#include "swarmtrack/self_intersection_kernels.hpp"
#include "swarmtrack/types.hpp"

namespace swarmtrack {

class ThreadPool;

enum Limb : int {
  kTorso, kLeftThigh, kLeftShin, kRightThigh, kRightShin,
  kLeftUpperArm, kLeftForearm, kRightUpperArm, kRightForearm, kHead
};

enum JointIndex : int {
  kPelvis, kThorax, kLeftHip, kLeftKnee, kLeftAnkle, kRightHip, kRightKnee, kRightAnkle,
  kLeftShoulder, kLeftElbow, kLeftWrist, kRightShoulder, kRightElbow, kRightWrist, kNeck, kHeadTop
};

const std::array<std::string, kLimbs>& limb_names();
const std::array<std::string, kJoints>& joint_names();
const std::array<std::string, kDof>& dof_names();  // "pelvis rotation x", ..., "head z"

// One truncated elliptical cone: radius at z = 0 and at z = length, and the cross-section scales.
struct LimbShape {
  double bottom_radius = 0, top_radius = 0, x_scale = 1, y_scale = 1;
};

// BodyShapeParameters.txt: 10 limbs then 18 lengths (mm).
struct BodyShape {
  std::array<LimbShape, kLimbs> limbs{};
  std::array<double, kLengths> lengths{};
  static BodyShape default_adult();  // realistic adult proportions, in mm
};

// PoseParameters.txt: per-DOF motion standard deviation, minimum and maximum.
struct PoseParameters {
  PoseVector motion_std = PoseVector::Zero();
  PoseVector lower = PoseVector::Zero();
  PoseVector upper = PoseVector::Zero();
  static PoseParameters default_limits();  // allow normal human motion
};

class BodyModel {
 public:
  // Throws std::invalid_argument naming the offending value. self_intersection_tolerance_mm: how deep
  // two limbs may interpenetrate before the hard prior rejects the pose (real people's limbs touch;
  // 0, the default, rejects any interpenetration of the inscribed cones).
  // periodic_dofs: the DOFs that are angles turning freely (periodic.hpp); their limits are kept (for
  // the files) but never tested. Without a list, the heading q2 is periodic when its limits span a whole
  // turn (bodytrack's files give -pi..pi; the built-in model several turns), and no other DOF is.
  BodyModel(const BodyShape& shape, const PoseParameters& params, double self_intersection_tolerance_mm = 0,
            const std::optional<std::vector<int>>& periodic_dofs = std::nullopt);
  static BodyModel default_model();
  static PoseVector default_pose();  // standing upright at the origin, arms hanging
  static constexpr int kHeading = 2;
  static constexpr double kWholeTurnSpan = 2 * 3.14159265358979323846 - 1e-3;  // limits this wide: a whole turn

  const BodyShape& shape() const { return shape_; }
  const PoseParameters& pose_parameters() const { return params_; }
  bool periodic(int dof) const { return periodic_[dof]; }
  const std::vector<int>& periodic_dofs() const { return periodic_dofs_; }
  // The limits the hard prior tests: the pose parameters', -inf..inf on the periodic DOFs.
  const PoseVector& tested_lower() const { return tested_lower_; }
  const PoseVector& tested_upper() const { return tested_upper_; }
  // Signed length of a limb's cone along its local z (the arms run along -z).
  double cone_length(int limb) const { return cone_length_[limb]; }
  // Radius of the inscribed circular cone at fraction t in [0, 1] along the axis (inline: the
  // self-intersection test calls it for every limb and tested pair of every particle).
  double inner_radius(int limb, double t) const {
    const LimbShape& l = shape_.limbs[limb];
    return std::min(l.x_scale, l.y_scale) * (l.bottom_radius + t * (l.top_radius - l.bottom_radius));
  }
  double self_intersection_tolerance() const { return tolerance_; }
  // The distance below which the axes of limbs a and b count as intersecting, at axis fractions s, t:
  // the sum of their inscribed radii less the tolerance (inline: the self-intersection test's inner loop).
  double reach(int a, double s, int b, double t) const {
    return std::max(inner_radius(a, s) + inner_radius(b, t) - tolerance_, 0.0);
  }
  bool adjacent(int a, int b) const { return adjacent_[a][b]; }
  // The non-adjacent limb pairs the self-intersection test checks.
  const std::vector<std::pair<int, int>>& tested_pairs() const { return tested_pairs_; }
  // The model as the 8-pose kernels take it (plain structs: the per-level kernel files are compiled for
  // other CPUs and take no Eigen types), built once with the model.
  const kinematics_kernels::Model& kinematics_lanes() const { return kinematics_lanes_; }
  const self_intersection_kernels::Model& self_intersection_lanes() const { return self_intersection_lanes_; }

 private:
  BodyShape shape_;
  PoseParameters params_;
  double tolerance_ = 0;
  std::array<bool, kDof> periodic_{};
  std::vector<int> periodic_dofs_;
  PoseVector tested_lower_, tested_upper_;
  std::array<double, kLimbs> cone_length_{};
  std::array<std::array<bool, kLimbs>, kLimbs> adjacent_{};
  std::vector<std::pair<int, int>> tested_pairs_;
  kinematics_kernels::Model kinematics_lanes_{};
  self_intersection_kernels::Model self_intersection_lanes_{};
};

// Per-thread scratch space of forward kinematics.
// A rigid transform world_from_frame: x_world = R x_frame + t.
struct RigidFrame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// Per-thread scratch space of forward kinematics.
struct Workspace {
  std::array<RigidFrame, kLimbs> limb;          // world_from_limb (no x/y scaling)
  std::array<Eigen::Vector3d, kJoints> joints;  // joint centres
};

void forward_kinematics(const BodyModel& model, const double* q, Workspace& ws);
// forward_kinematics of count poses (q[i] -> ws[i]), the same bits; at x86-64-v4 kPoseLanes poses at a
// time, one per AVX-512 vector lane (about half the time per pose; kinematics_kernels.hpp).
constexpr int kPoseLanes = 8;
void forward_kinematics_lanes(const BodyModel& model, const double* const* q, int count, Workspace* ws);
// Markers from the joint centres of a Workspace: out is 15 x 3 row-major.
void markers_from_joints(const Workspace& ws, double* out);
bool within_limits(const BodyModel& model, const double* q);
// Needs forward_kinematics(model, q, ws) first.
bool self_intersecting(const BodyModel& model, const Workspace& ws);
// self_intersecting(model, ws[i]) -> out[i] for count workspaces; at x86-64-v4 kPoseLanes at a time
// (self_intersection_kernels.hpp).
void self_intersecting_lanes(const BodyModel& model, const Workspace* ws, int count, bool* out);
// The hard prior of one pose: within the joint limits and not self-intersecting (uses ws as scratch).
bool is_valid(const BodyModel& model, const double* q, Workspace& ws);
// Squared distance between segments [p0, p1] and [q0, q1], with the closest parameters s, t in [0, 1].
double segment_distance_squared(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double& s,
                                double& t);
// The same for kPoseLanes segment pairs at once, the same bits: p0[k][l] is coordinate k of pair l's p0.
void segment_distance_squared_lanes(const double* const* p0, const double* const* p1, const double* const* q0,
                                    const double* const* q1, double* d2, double* s, double* t);

// Batches over (n, 31) row-major poses; outputs are caller-allocated row-major arrays.
void batch_limb_frames(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out_n_10_4_4,
                       ThreadPool& pool);
void batch_joint_centres(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out_n_16_3,
                         ThreadPool& pool);
void batch_markers(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out_n_15_3,
                   ThreadPool& pool);
void batch_self_intersecting(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, bool* out,
                             ThreadPool& pool);
// out[i] = within limits and not self-intersecting.
void batch_is_valid(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, bool* out, ThreadPool& pool);

}  // namespace swarmtrack
