// The body model's tables and validation: limb, joint and parameter names, the default shape and pose
// limits, the BodyModel constructor's checks, and the limit test of a pose.
#include "swarmtrack/body_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "body_model_internal.hpp"
#include "swarmtrack/kernel_dispatch.hpp"

namespace swarmtrack {
namespace {

using body_internal::kPi;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

const std::array<std::string, kLimbs>& limb_names() {
  static const std::array<std::string, kLimbs> names = {
      "torso", "left_thigh", "left_shin", "right_thigh", "right_shin",
      "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm", "head"};
  return names;
}

const std::array<std::string, kJoints>& joint_names() {
  static const std::array<std::string, kJoints> names = {
      "pelvis", "thorax", "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee",
      "right_ankle", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
      "right_elbow", "right_wrist", "neck", "head_top"};
  return names;
}

BodyShape BodyShape::default_adult() {
  // A 1.75 m adult. Radii: (at z = 0, at z = length, x scale, y scale); x is the body's forward axis.
  BodyShape s;
  s.limbs = {{{130, 150, 0.65, 1.0},   // torso, pelvis to neck
              {80, 55, 1, 1},          // left thigh, hip to knee
              {50, 38, 1, 1},          // left shin
              {80, 55, 1, 1},          // right thigh
              {50, 38, 1, 1},          // right shin
              {45, 37, 1, 1},          // left upper arm, shoulder to elbow
              {37, 28, 1, 1},          // left forearm
              {45, 37, 1, 1},          // right upper arm
              {37, 28, 1, 1},          // right forearm
              {75, 85, 1.1, 0.95}}};   // head, neck to top
  s.lengths = {520, 95,  440, 430, 200, 95,  440, 430, 200,
               180, 290, 260, 180, 180, 290, 260, 180, 230};
  return s;
}

PoseParameters PoseParameters::default_limits() {
  // Zero pose: upright, facing +x, left side +y, arms straight backwards; the arms hang at
  // q17 = -pi/2 (left) and q23 = +pi/2 (right). Flexion signs follow from the chain (see docs/design.md#body-model).
  // The pelvis rotation is the body's global orientation, not a joint: q0 in [-pi/2, pi/2] and q1 in
  // [-pi, pi] with a free heading q2 reach every orientation (lying, rolling, flipping).
  const double big = 16 * kPi, room = 1e4;
  PoseParameters p;
  // clang-format off
  const double lo[kDof] = {-kPi / 2, -kPi, -big, -room, -room, -room,
                           -0.6, -0.7, -0.8, -2.6,     // left hip (abduction +), left knee (flexion -)
                           -0.6, -0.7, -0.8, -2.6,     // right hip (abduction -), right knee
                           -0.35, -0.35, -0.6, -3.4, -1.6, -2.6,   // left clavicle, shoulder, elbow (flexion -)
                           -0.35, -0.35, -0.6, 0.3, -1.6, -0.05,   // right clavicle, shoulder, elbow (flexion +)
                           -0.5, -0.8,                 // thorax bend, twist
                           -0.6, -0.8, -1.2};          // head
  const double hi[kDof] = {kPi / 2, kPi, big, room, room, room,
                           0.6, 2.2, 0.8, 0.05,
                           0.6, 2.2, 0.8, 0.05,
                           0.35, 0.35, 1.8, -0.3, 1.6, 0.05,
                           0.35, 0.35, 1.8, 3.4, 1.6, 2.6,
                           1.0, 0.8,
                           0.6, 0.8, 1.2};
  const double sd[kDof] = {0.02, 0.02, 0.03, 15, 15, 8,
                           0.08, 0.08, 0.04, 0.1,
                           0.08, 0.08, 0.04, 0.1,
                           0.01, 0.01, 0.06, 0.06, 0.05, 0.08,
                           0.01, 0.01, 0.06, 0.06, 0.05, 0.08,
                           0.02, 0.02,
                           0.03, 0.03, 0.03};
  // clang-format on
  for (int d = 0; d < kDof; ++d) {
    p.lower[d] = lo[d];
    p.upper[d] = hi[d];
    p.motion_std[d] = sd[d];
  }
  // Hip abduction: outward is +q6 on the left and -q10 on the right (mirrored axes).
  p.lower[6] = -0.4, p.upper[6] = 0.8;
  p.lower[10] = -0.8, p.upper[10] = 0.4;
  return p;
}

PoseVector BodyModel::default_pose() {
  PoseVector q = PoseVector::Zero();
  q[5] = 950;                     // pelvis height, feet on the floor
  q[9] = q[13] = -0.05;           // knees slightly bent
  q[16] = q[22] = 0.15;           // arms slightly abducted
  q[17] = -kPi / 2, q[23] = kPi / 2;  // arms hanging
  q[19] = -0.2, q[25] = 0.2;      // elbows slightly bent
  return q;
}

const std::array<std::string, kDof>& dof_names() {
  static const std::array<std::string, kDof> names = {
      "pelvis rotation x", "pelvis rotation y", "pelvis rotation z", "pelvis x", "pelvis y", "pelvis z",
      "left hip x", "left hip y", "left hip z", "left knee", "right hip x", "right hip y", "right hip z",
      "right knee", "left clavicle x", "left clavicle y", "left shoulder x", "left shoulder y",
      "left shoulder z", "left elbow", "right clavicle x", "right clavicle y", "right shoulder x",
      "right shoulder y", "right shoulder z", "right elbow", "thorax y", "thorax z", "head x", "head y",
      "head z"};
  return names;
}

BodyModel::BodyModel(const BodyShape& shape, const PoseParameters& params, double self_intersection_tolerance_mm,
                     const std::optional<std::vector<int>>& periodic_dofs)
    : shape_(shape), params_(params), tolerance_(self_intersection_tolerance_mm) {
  require(std::isfinite(tolerance_) && tolerance_ >= 0,
          "self_intersection_tolerance_mm = " + std::to_string(tolerance_) + " must be finite and >= 0");
  const auto& names = limb_names();
  const char* fields[4] = {"bottom radius", "top radius", "x scale", "y scale"};
  for (int i = 0; i < kLimbs; ++i) {
    const LimbShape& l = shape.limbs[i];
    const double values[4] = {l.bottom_radius, l.top_radius, l.x_scale, l.y_scale};
    for (int f = 0; f < 4; ++f) {
      std::ostringstream who;
      who << "limb " << i << " (" << names[i] << ") " << fields[f] << " = " << values[f]
          << " must be finite and positive";
      require(std::isfinite(values[f]) && values[f] > 0, who.str());
    }
  }
  // The chain uses 14 of the 18 lengths; L[4], L[8], L[12], L[16] (feet and hands) are unused and real
  // files (bodytrack's) may hold 0 there, so they need only be finite.
  for (int k = 0; k < kLengths; ++k) {
    const bool used = k % 4 != 0 || k == 0;
    std::ostringstream who;
    who << "length L[" << k << "] = " << shape.lengths[k]
        << (used ? " must be finite and positive" : " must be finite (unused by the chain)");
    require(std::isfinite(shape.lengths[k]) && (!used || shape.lengths[k] > 0), who.str());
  }
  for (int d = 0; d < kDof; ++d) {
    std::ostringstream who;
    who << "pose parameter " << d << ": need finite min <= max and std >= 0, got min "
        << params.lower[d] << ", max " << params.upper[d] << ", std " << params.motion_std[d];
    require(std::isfinite(params.lower[d]) && std::isfinite(params.upper[d]) &&
                params.lower[d] <= params.upper[d] && std::isfinite(params.motion_std[d]) &&
                params.motion_std[d] >= 0,
            who.str());
  }
  if (periodic_dofs) {
    for (int d : *periodic_dofs) {
      require(d >= 0 && d < kDof, "periodic DOF " + std::to_string(d) + " is not a DOF (0 .. 30)");
      periodic_[d] = true;
    }
  } else {
    periodic_[kHeading] = params.upper[kHeading] - params.lower[kHeading] >= kWholeTurnSpan;
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (int d = 0; d < kDof; ++d) {
    if (periodic_[d]) periodic_dofs_.push_back(d);
    tested_lower_[d] = periodic_[d] ? -inf : params.lower[d];
    tested_upper_[d] = periodic_[d] ? inf : params.upper[d];
  }
  const auto& L = shape.lengths;
  cone_length_ = {L[0], L[2], L[3], L[6], L[7], -L[10], -L[11], -L[14], -L[15], L[17]};
  const int pairs[][2] = {{kTorso, kLeftThigh},     {kLeftThigh, kLeftShin},       {kTorso, kRightThigh},
                          {kRightThigh, kRightShin}, {kTorso, kLeftUpperArm},       {kLeftUpperArm, kLeftForearm},
                          {kTorso, kRightUpperArm},  {kRightUpperArm, kRightForearm}, {kTorso, kHead}};
  for (auto& row : adjacent_) row.fill(false);
  for (const auto& p : pairs) adjacent_[p[0]][p[1]] = adjacent_[p[1]][p[0]] = true;
  for (int a = 0; a < kLimbs; ++a)
    for (int b = a + 1; b < kLimbs; ++b)
      if (!adjacent_[a][b]) tested_pairs_.emplace_back(a, b);
  kinematics_lanes_ = body_internal::kinematics_lanes(shape_);
  self_intersection_lanes_ = body_internal::self_intersection_lanes(*this);
}

BodyModel BodyModel::default_model() {
  return BodyModel(BodyShape::default_adult(), PoseParameters::default_limits());
}

bool within_limits(const BodyModel& model, const double* q) {
  const PoseVector& lower = model.tested_lower();
  const PoseVector& upper = model.tested_upper();
  // The vector test where the dispatched level has it (cpp/kernels/limit_kernels.cpp).
  if (const auto vector_test = kernels::chosen().within_limits) return vector_test(q, lower.data(), upper.data());
  for (int d = 0; d < kDof; ++d)
    if (!(q[d] >= lower[d] && q[d] <= upper[d])) return false;
  return true;
}

}  // namespace swarmtrack
