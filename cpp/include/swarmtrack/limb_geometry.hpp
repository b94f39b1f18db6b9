// The outline of every limb as one camera sees it: the two occluding-contour lines of each cone.
//
// On each end ellipse of a limb's cone the contour points are where the surface is tangent to the
// viewing ray; they are projected with the camera's full lens model. All limbs are done together,
// lane by lane, so the compiler vectorises the work over limbs (AVX2/AVX-512 where the CPU has them).
#pragma once

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/camera.hpp"

namespace swarmtrack {

// One limb as seen by one camera: contour end points in pixels, axis depths, usability.
struct LimbView {
  double a0u, a0v, a1u, a1v;  // bottom end (z = 0): the two contour points
  double b0u, b0v, b1u, b1v;  // top end (z = cone length)
  double depth_a, depth_b, mean_depth;
  bool ok;  // false: a contour point is behind the camera or beyond the lens model's monotonic range
};

class LimbProjector {
 public:
  // max_r2: the largest x^2 + y^2 of normalised coordinates the lens model is trusted for.
  LimbProjector(const BodyModel& model, const Camera& camera, double max_r2);
  // Needs forward_kinematics in ws; writes kLimbs views.
  void project(const Workspace& ws, LimbView* views) const;

  static constexpr int kLanes = 12;  // kLimbs rounded up to whole vectors

 private:
  double length_[kLanes] = {}, a_[2][kLanes] = {}, b_[2][kLanes] = {};  // cone length, end semi-axes
  double R_[9], T_[3];
  double fx_, fy_, cx_, cy_, alpha_, k1_, k2_, p1_, p2_, k3_, max_r2_;
};

}  // namespace swarmtrack
