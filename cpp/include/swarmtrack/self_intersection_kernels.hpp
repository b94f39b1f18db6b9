// The self-intersection test of up to eight poses at once, one per lane of a vector of 8 doubles, and the
// segment distance of eight segment pairs (cpp/kernels/self_intersection_kernels.cpp, compiled once per
// x86-64 level and chosen through the one table of kernel_dispatch.hpp). Only the AVX-512 level
// (x86-64-v4) has these variants: the others' table entries are null and the scalar code runs. Every
// lane gives its scalar twin's bits (the same operations in the same order, no FMA contraction).
#pragma once

namespace swarmtrack {

class BodyModel;
struct Workspace;

namespace self_intersection_kernels {

// segment_distance_squared_lanes (body_model.hpp): p0[k][l] is coordinate k of pair l's p0.
using SegmentLanes = void (*)(const double* const* p0, const double* const* p1, const double* const* q0,
                              const double* const* q1, double* d2, double* s, double* t);
// self_intersecting(model, ws[p]) -> out[p] for p < count, 1 <= count <= 8.
using PoseLanes = void (*)(const BodyModel& model, const Workspace* ws, int count, bool* out);

#define SWARMTRACK_SELF_INTERSECTION_KERNELS(isa)      \
  namespace isa {                                      \
  extern const SegmentLanes segment_distance_squared8; \
  extern const PoseLanes self_intersecting8;           \
  }
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v2)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v3)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_v4)
SWARMTRACK_SELF_INTERSECTION_KERNELS(isa_portable)
#undef SWARMTRACK_SELF_INTERSECTION_KERNELS

}  // namespace self_intersection_kernels
}  // namespace swarmtrack
