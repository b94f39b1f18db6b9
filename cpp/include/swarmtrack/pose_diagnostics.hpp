// Why a pose fails the hard prior, in terms a user can act on: each DOF outside its limits, and each
// pair of limbs that interpenetrate, by how much (docs/design.md#hard-prior).
#pragma once

#include <string>
#include <vector>

#include "swarmtrack/body_model.hpp"

namespace swarmtrack {

struct LimitViolation {
  int dof;
  double value, lower, upper;
};

struct LimbPenetration {
  int a, b;         // limbs, a < b
  double depth_mm;  // sum of the inscribed radii at the axes' closest points less their distance
};

std::vector<LimitViolation> limit_violations(const BodyModel& model, const double* q);
// Depth of every tested pair, in tested_pairs order (negative: the clearance); needs forward_kinematics.
void pair_depths(const BodyModel& model, const Workspace& ws, double* out);
// The pairs the self-intersection test rejects (depth beyond the model's tolerance), deepest first.
std::vector<LimbPenetration> limb_penetrations(const BodyModel& model, const Workspace& ws);
// "" for a valid pose, else one line: "DOF 19 (left elbow) = 0.3 is outside its limits [-2.6, 0.05]; torso and
// left forearm interpenetrate by 23.4 mm; ... (self_intersection_tolerance_mm = 23.5 would accept them)".
std::string describe_hard_prior_failure(const BodyModel& model, const double* q);

}  // namespace swarmtrack
