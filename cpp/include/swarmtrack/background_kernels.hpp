// The background model's vector loops: which grey values a component claims, and the grey (intervals)
// and float (Mahalanobis) classifications. cpp/kernels/background_kernels.cpp is compiled once per x86-64
// level and chosen at run time under the cap of SWARMTRACK_CPU_LEVEL (kernel_dispatch.cpp); the float
// expressions are never contracted, so every level gives the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarmtrack::background_kernels {

#define SWARMTRACK_BACKGROUND_KERNELS(isa)                                                                            \
  namespace isa {                                                                                                     \
  void claimed_values(float mean, float inv_var, float tau, std::uint8_t* claim);                                     \
  void classify_grey(const std::uint8_t* x, const std::uint8_t* iv, int n, std::size_t P, std::uint8_t* out);         \
  void classify_float(const std::uint8_t* data, int C, int K, std::size_t P, const float* mean, const float* inv_var, \
                      const float* tau, std::uint8_t* out);                                                           \
  }
SWARMTRACK_BACKGROUND_KERNELS(isa_v2)
SWARMTRACK_BACKGROUND_KERNELS(isa_v3)
SWARMTRACK_BACKGROUND_KERNELS(isa_v4)
SWARMTRACK_BACKGROUND_KERNELS(isa_portable)
#undef SWARMTRACK_BACKGROUND_KERNELS

// The variants for the running CPU's level (at most SWARMTRACK_CPU_LEVEL).
// claim[x] = whether a component (mean, inv_var, tau) claims grey value x: the very float expression of
// classify_float (0 + (d * d) * inv_var <= tau, never contracted), at all 256 values.
void claimed_values(float mean, float inv_var, float tau, std::uint8_t* claim);
// Foreground (255) unless some interval [lo, hi] of the pixel holds its grey value x; iv holds n intervals,
// [interval][lo, hi][pixel] for P pixels.
void classify_grey(const std::uint8_t* x, const std::uint8_t* iv, int n, std::size_t P, std::uint8_t* out);
// Foreground (255) unless one of the K components claims the pixel (C channels, planar parameters).
void classify_float(const std::uint8_t* data, int C, int K, std::size_t P, const float* mean, const float* inv_var,
                    const float* tau, std::uint8_t* out);

}  // namespace swarmtrack::background_kernels
