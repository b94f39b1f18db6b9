// The searches' per-particle vector loops over the 31 pose parameters: the velocity updates of PSOPF
// (Clerc's constriction) and APSOPF (Eq. 4) and the swarm's clamp-and-move. cpp/kernels/search_kernels.cpp
// is compiled once per x86-64 level like the likelihood's kernels and chosen at run time under the cap of
// SWARMTRACK_CPU_LEVEL (kernel_dispatch.cpp); no FMA contraction, so every level gives the same bits.
#pragma once

namespace swarmtrack::search_kernels {

constexpr int kDof = 31;  // the pose's parameters (types.hpp's kDof; checked in kernel_dispatch.cpp)

#define SWARMTRACK_SEARCH_KERNELS(isa)                                                                               \
  namespace isa {                                                                                                    \
  void clamp_and_move(const double* vmax, double* v, double* x);                                                     \
  void eq4_velocity(const double* r, const double* P, double beta, const double* x, const double* pbest,             \
                    const double* gbest, double* v);                                                                 \
  void constricted_velocity(const double* u, double chi, double c1, double c2, const double* x, const double* pbest, \
                            const double* gbest, double* v);                                                         \
  }
SWARMTRACK_SEARCH_KERNELS(isa_v2)
SWARMTRACK_SEARCH_KERNELS(isa_v3)
SWARMTRACK_SEARCH_KERNELS(isa_v4)
SWARMTRACK_SEARCH_KERNELS(isa_portable)
#undef SWARMTRACK_SEARCH_KERNELS

// The variants for the running CPU's level (at most SWARMTRACK_CPU_LEVEL).
// v = clamp(v, -vmax, vmax), then x += v.
void clamp_and_move(const double* vmax, double* v, double* x);
// Eq. 4 without inertia: v = r1 P + beta |r2| (pbest - x) + beta |r3| (gbest - x), r = r1 | r2 | r3.
void eq4_velocity(const double* r, const double* P, double beta, const double* x, const double* pbest,
                  const double* gbest, double* v);
// v = chi (v + c1 u1 (pbest - x)), then v += chi c2 u2 (gbest - x), u = u1 | u2.
void constricted_velocity(const double* u, double chi, double c1, double c2, const double* x, const double* pbest,
                          const double* gbest, double* v);

}  // namespace swarmtrack::search_kernels
