// Forward kinematics of eight poses at once, one per lane of a vector of 8 doubles, with AVX-512
// (cpp/kernels/kinematics_kernels.cpp, compiled once per x86-64 level and chosen through the one table
// of kernel_dispatch.hpp). Only x86-64-v4 has it; at the other levels the entry is null and
// forward_kinematics_lanes runs the scalar forward_kinematics pose by pose. Every lane does the scalar
// code's operations in the same order (no contraction), so each pose's workspace is the same bits.
//
// The kernel files are compiled with other -march flags, so nothing of Eigen or BodyModel crosses into
// them: the body's constants come as a plain struct (built once with the BodyModel, kinematics.cpp) and
// each pose's Workspace as its 168 doubles.
#pragma once

namespace swarmtrack::kinematics_kernels {

constexpr int kDof = 31;      // the pose's parameters (types.hpp's kDof; checked in kernel_dispatch.cpp)
constexpr int kLengths = 18;  // L[0 .. 17] (types.hpp's kLengths)
constexpr int kLanes = 8;     // poses per call (body_model.hpp's kPoseLanes)
// A Workspace as doubles: the ten limb frames (R column-major, then t), then the 16 joints.
constexpr int kWorkspaceDoubles = 10 * 12 + 16 * 3;

// What the lanes need of a BodyModel.
struct Model {
  double length[kLengths];  // the shape's lengths L
  double rarm[3][3];        // the clavicle-to-upper-arm rotation, rarm[row][column]
  double minus_quarter[2];  // cos and sin of -pi/2, as the scalar code has them
  double plus_quarter[2];   // cos and sin of +pi/2
};

// The workspaces of poses q[0 .. count) (1 <= count <= 8) into ws + p * kWorkspaceDoubles.
using ForwardKinematics = void (*)(const Model& model, const double* const* q, int count, double* ws);

#define SWARMTRACK_KINEMATICS_KERNELS(isa)           \
  namespace isa {                                    \
  extern const ForwardKinematics forward_kinematics; \
  }
SWARMTRACK_KINEMATICS_KERNELS(isa_v2)
SWARMTRACK_KINEMATICS_KERNELS(isa_v3)
SWARMTRACK_KINEMATICS_KERNELS(isa_v4)
SWARMTRACK_KINEMATICS_KERNELS(isa_portable)
#undef SWARMTRACK_KINEMATICS_KERNELS

}  // namespace swarmtrack::kinematics_kernels
