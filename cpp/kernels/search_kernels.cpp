// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include "swarmtrack/search_kernels.hpp"

#include <algorithm>
#include <cmath>

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::search_kernels::SWARMTRACK_ISA {

void clamp_and_move(const double* vmax, double* v, double* x) {
  for (int d = 0; d < kDof; ++d) {
    v[d] = std::min(vmax[d], std::max(-vmax[d], v[d]));
    x[d] += v[d];
  }
}

void eq4_velocity(const double* r, const double* P, double beta, const double* x, const double* pbest,
                  const double* gbest, double* v) {
  for (int d = 0; d < kDof; ++d)  // no inertia
    v[d] = r[d] * P[d] + beta * std::abs(r[kDof + d]) * (pbest[d] - x[d]) +
           beta * std::abs(r[2 * kDof + d]) * (gbest[d] - x[d]);
}

void constricted_velocity(const double* u, double chi, double c1, double c2, const double* x, const double* pbest,
                          const double* gbest, double* __restrict v) {
  for (int d = 0; d < kDof; ++d) v[d] = chi * (v[d] + c1 * u[d] * (pbest[d] - x[d]));
  for (int d = 0; d < kDof; ++d) v[d] += chi * c2 * u[kDof + d] * (gbest[d] - x[d]);
}

}  // namespace swarmtrack::search_kernels::SWARMTRACK_ISA
