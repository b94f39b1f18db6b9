// Forward kinematics of up to eight poses at once, one per lane of a vector of 8 doubles
// (cpp/kernels/kinematics_kernels.cpp, compiled once per x86-64 level like the other kernels and chosen
// through the one table of kernel_dispatch.hpp). Only the AVX-512 level (x86-64-v4) has this variant:
// the others' table entry is null and forward_kinematics_lanes runs the scalar code. Every lane is its
// pose's forward_kinematics to the bit (the same operations in the same order, no FMA contraction).
#pragma once

namespace swarmtrack {

class BodyModel;
struct Workspace;

namespace kinematics_kernels {

// q[p] -> ws[p] for p < count, 1 <= count <= 8.
using Lanes = void (*)(const BodyModel& model, const double* const* q, int count, Workspace* ws);

#define SWARMTRACK_KINEMATICS_KERNELS(isa) \
  namespace isa {                          \
  extern const Lanes forward_kinematics8;  \
  }
SWARMTRACK_KINEMATICS_KERNELS(isa_v2)
SWARMTRACK_KINEMATICS_KERNELS(isa_v3)
SWARMTRACK_KINEMATICS_KERNELS(isa_v4)
SWARMTRACK_KINEMATICS_KERNELS(isa_portable)
#undef SWARMTRACK_KINEMATICS_KERNELS

}  // namespace kinematics_kernels
}  // namespace swarmtrack
