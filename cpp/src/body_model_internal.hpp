// What the body model sources share (body_shape.cpp, kinematics.cpp, self_intersection.cpp); internal,
// not part of the public headers.
#pragma once

#include "swarmtrack/body_model.hpp"

namespace swarmtrack {
namespace body_internal {

using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

[[gnu::always_inline]] inline Vector3d along_z(const RigidFrame& f, double z) { return f.t + z * f.R.col(2); }

// Fewer poses than this go through the scalar code: a vector group costs about as much for one pose as
// for eight (forward kinematics: 2000 against 660 cycles a pose, self-intersection 580 against 210).
constexpr int kMinLanes = 3;

// The model's constants as the 8-pose kernels take them (BodyModel builds them once): kinematics.cpp and
// self_intersection.cpp, which hold the scalar code whose operations the lanes repeat.
kinematics_kernels::Model kinematics_lanes(const BodyShape& shape);
self_intersection_kernels::Model self_intersection_lanes(const BodyModel& model);

}  // namespace body_internal
}  // namespace swarmtrack
