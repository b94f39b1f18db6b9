// The cosine and sine of a pose's angles, all at once: forward kinematics needs 28 of them per pose,
// and the C library's sincos, one call per angle, took about half of its time.
//
// fdlibm's polynomials on [-pi/4, pi/4] after a Cody-Waite reduction by pi/2, in a loop without
// branches over a fixed number of lanes, so it vectorises whole. Within 1.5 ulp of the exact values for
// angles up to 40 radians (2.4 ulp near the limit below), exactly odd and even (sin(-a) = -sin(a),
// cos(-a) = cos(a)), and cos 0 = 1, sin 0 = 0. cpp/kernels/angle_kernels.cpp is compiled once per
// x86-64 level like the outline kernels, with the same IEEE operations in the same order: bit-identical
// on every CPU.
#pragma once

namespace swarmtrack::angles {

constexpr int kLanes = 32;               // a pose's 31 parameters and a spare
constexpr double kMaxAngle = 524288.0;   // 2^19: further out the reduction would lose bits

#define SWARMTRACK_ANGLE_KERNELS(isa)                                     \
  namespace isa {                                                         \
  bool cos_sin(const double* angle, double* cosine, double* sine);        \
  }
SWARMTRACK_ANGLE_KERNELS(isa_v2)
SWARMTRACK_ANGLE_KERNELS(isa_v3)
SWARMTRACK_ANGLE_KERNELS(isa_v4)
SWARMTRACK_ANGLE_KERNELS(isa_portable)
#undef SWARMTRACK_ANGLE_KERNELS

// cosine[i] and sine[i] of angle[i] for kLanes lanes; false when some |angle| exceeds kMaxAngle or is
// not a number (those lanes' values are then not to be used). The best variant for the running CPU.
bool cos_sin(const double* angle, double* cosine, double* sine);

}  // namespace swarmtrack::angles
