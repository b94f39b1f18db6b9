// The joint-limit test of one pose in AVX-512 vectors: the 31 pairs of compares in four vectors, without
// a branch per parameter (cpp/kernels/limit_kernels.cpp, compiled once per x86-64 level and chosen
// through the one table of kernel_dispatch.hpp). Only x86-64-v4 has it; at the other levels the entry is
// null and within_limits runs its loop. Compares only: the same answer at every level (a NaN fails).
#pragma once

namespace swarmtrack::limit_kernels {

constexpr int kDof = 31;  // the pose's parameters (types.hpp's kDof; checked in kernel_dispatch.cpp)

// lower[d] <= q[d] <= upper[d] for all 31 parameters d.
using WithinLimits = bool (*)(const double* q, const double* lower, const double* upper);

#define SWARMTRACK_LIMIT_KERNELS(isa)      \
  namespace isa {                          \
  extern const WithinLimits within_limits; \
  }
SWARMTRACK_LIMIT_KERNELS(isa_v2)
SWARMTRACK_LIMIT_KERNELS(isa_v3)
SWARMTRACK_LIMIT_KERNELS(isa_v4)
SWARMTRACK_LIMIT_KERNELS(isa_portable)
#undef SWARMTRACK_LIMIT_KERNELS

}  // namespace swarmtrack::limit_kernels
