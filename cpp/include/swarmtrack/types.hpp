// Shared numeric types and sizes of the Brown 31-DOF model.
#pragma once

#include <Eigen/Core>

namespace swarmtrack {

constexpr int kDof = 31;      // pose vector length
constexpr int kLimbs = 10;    // truncated elliptical cones
constexpr int kLengths = 18;  // L[0..17] of BodyShapeParameters.txt
constexpr int kJoints = 16;   // joint centres, order of JointIndex
constexpr int kMarkers = 15;  // HumanEva evaluation markers

// The DOF ranges [first, last) of the body parts that crossover exchanges between particles: the two
// legs, the two arms, and the thorax with the head.
constexpr int kBodyParts = 5;
constexpr int kBodyPartDofs[kBodyParts][2] = {{6, 10}, {10, 14}, {14, 20}, {20, 26}, {26, 31}};
constexpr int kLimbParts = 4;  // the first four body parts: the legs and the arms

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using PoseVector = Eigen::Matrix<double, kDof, 1>;

}  // namespace swarmtrack
