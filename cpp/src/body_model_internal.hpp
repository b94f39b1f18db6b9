// What the body model sources share (body_shape.cpp, kinematics.cpp, self_intersection.cpp and their
// vector-lane kernels in cpp/kernels/); internal, not part of the public headers.
#pragma once

#include <algorithm>
#include <cmath>

#include "swarmtrack/body_model.hpp"

namespace swarmtrack {
namespace body_internal {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

// The frame helpers below are always inlined: forward kinematics makes about forty of these calls per
// pose, and as calls (GCC left them out of line) they cost about 6% of a likelihood evaluation.
//
// Rotations about one axis, as post-multiplications of a frame: R Rx(a), R Ry(a), R Rz(a) change only two
// columns. The sums are those of the full 3x3 product less its exact zero terms, so the result is the
// product's to the bit (up to the sign of an exact zero), at a fraction of the work.
struct CosSin {
  double c, s;
};
inline CosSin operator-(CosSin a) { return {a.c, -a.s}; }  // the negative angle's
inline CosSin cos_sin(double a) { return {std::cos(a), std::sin(a)}; }

[[gnu::always_inline]] inline void turn_x(Matrix3d& R, CosSin a) {  // R [1 0 0; 0 c -s; 0 s c]
  const Vector3d y = R.col(1), z = R.col(2);
  R.col(1) = y * a.c + z * a.s, R.col(2) = y * -a.s + z * a.c;
}
[[gnu::always_inline]] inline void turn_y(Matrix3d& R, CosSin a) {  // R [c 0 s; 0 1 0; -s 0 c]
  const Vector3d x = R.col(0), z = R.col(2);
  R.col(0) = x * a.c + z * -a.s, R.col(2) = x * a.s + z * a.c;
}
[[gnu::always_inline]] inline void turn_z(Matrix3d& R, CosSin a) {  // R [c -s 0; s c 0; 0 0 1]
  const Vector3d x = R.col(0), y = R.col(1);
  R.col(0) = x * a.c + y * a.s, R.col(1) = x * -a.s + y * a.c;
}

// The constant rotation from a clavicle frame to its upper arm's, and Rx(-pi/2), Rx(pi/2)'s cos and sin:
// one copy for the scalar and the lane kinematics (inline functions share their statics), so both use
// the same bits.
inline const Matrix3d& rarm() {
  static const Matrix3d m = [] {
    Matrix3d x = Matrix3d::Identity(), y = Matrix3d::Identity();
    turn_x(x, cos_sin(-kPi / 2)), turn_y(y, cos_sin(-kPi / 2));
    return Matrix3d(x * Matrix3d(Vector3d(-1, -1, 1).asDiagonal()) * y);
  }();
  return m;
}
inline CosSin minus_quarter_turn() {
  static const CosSin a = cos_sin(-kPi / 2);
  return a;
}
inline CosSin plus_quarter_turn() {
  static const CosSin a = cos_sin(kPi / 2);
  return a;
}

[[gnu::always_inline]] inline Vector3d along_z(const RigidFrame& f, double z) { return f.t + z * f.R.col(2); }

// Fewer poses than this go through the scalar code: a vector group costs about as much for one pose as
// for eight (forward kinematics: 2000 against 660 cycles a pose, self-intersection 580 against 210).
constexpr int kMinLanes = 3;

// Boxes that miss each other by more than kMargin prove the segments' distance exceeds the largest
// possible reach, far beyond rounding (mm, coordinates below 1e5), so skipping such pairs gives exactly
// the full test's answer.
constexpr double kMargin = 1.0;  // mm
// How much limb l's axis box grows on every side: its largest radius and half the margin.
inline double box_growth(const BodyModel& model, int l) {
  return std::max(model.inner_radius(l, 0), model.inner_radius(l, 1)) + 0.5 * kMargin;
}

}  // namespace body_internal
}  // namespace swarmtrack
