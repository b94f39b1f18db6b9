// The self-intersection test of eight poses at once, and the segment distance of eight segment pairs,
// with AVX-512 (cpp/kernels/self_intersection_kernels.cpp, compiled once per x86-64 level and chosen
// through the one table of kernel_dispatch.hpp). Only x86-64-v4 has them; at the other levels the
// entries are null and self_intersection.cpp runs its scalar test. Every branch of the scalar code is
// computed in the lanes by the same operations in the same order: the same answers, the same bits.
//
// As for the kinematics' lanes, no Eigen or BodyModel crosses into the kernel files: the limbs' constants
// come as a plain struct built once with the BodyModel (self_intersection.cpp), the workspaces as doubles.
#pragma once

#include "swarmtrack/kinematics_kernels.hpp"

namespace swarmtrack::self_intersection_kernels {

constexpr int kLimbs = 10;  // types.hpp's kLimbs
constexpr int kMaxPairs = kLimbs * (kLimbs - 1) / 2;
using kinematics_kernels::kWorkspaceDoubles;  // a Workspace as doubles

// What the lanes need of a BodyModel, per limb l: its cone's length, how much its axis box grows, and
// its inscribed radius scale * (bottom + t * slope) at axis fraction t.
struct Model {
  double cone_length[kLimbs], box_growth[kLimbs];
  double radius_scale[kLimbs], bottom_radius[kLimbs], radius_slope[kLimbs];
  double tolerance;  // the model's self_intersection_tolerance
  int pairs;         // the tested pairs (pair_a[k], pair_b[k]), in the model's order
  int pair_a[kMaxPairs], pair_b[kMaxPairs];
};

struct Lanes {
  // out[p]: whether workspace p of ws[0 .. count) self-intersects (1 <= count <= 8; workspace p at
  // ws + p * kWorkspaceDoubles).
  void (*self_intersecting)(const Model& model, const double* ws, int count, bool* out);
  // segment_distance_squared of 8 pairs: p0[k][l] is coordinate k of pair l's p0.
  void (*segment_distance)(const double* const* p0, const double* const* p1, const double* const* q0,
                           const double* const* q1, double* d2, double* s, double* t);
};

#define SWARMTRACK_SELF_INTERSECTION_KERNELS(isa) \
  namespace isa {                                 \
  extern const Lanes lanes;                       \
  }
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v2)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v3)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v4)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_portable)
#undef SWARMTRACK_SELF_INTERSECTION_KERNELS

}  // namespace swarmtrack::self_intersection_kernels
