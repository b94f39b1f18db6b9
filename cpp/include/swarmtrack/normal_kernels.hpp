// The normals' per-level kernels (cpp/kernels/normal_kernels.cpp, compiled once per x86-64 level and
// chosen through kernel_dispatch.hpp under the cap of SWARMTRACK_CPU_LEVEL; normals.hpp declares the
// dispatched philox_normals and philox_uniforms), and the single-precision Box-Muller arithmetic they and
// the scalar test entry points of normals.cpp share.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace swarmtrack::normal_kernels {

#define SWARMTRACK_NORMAL_KERNELS(isa)                                                                           \
  namespace isa {                                                                                                \
  void philox_normals(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,  \
                      std::uint32_t c3, int blocks, double* out);                                                \
  void philox_uniforms(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, \
                       std::uint32_t c3, int blocks, double* out);                                               \
  }
SWARMTRACK_NORMAL_KERNELS(isa_v2)
SWARMTRACK_NORMAL_KERNELS(isa_v3)
SWARMTRACK_NORMAL_KERNELS(isa_v4)
SWARMTRACK_NORMAL_KERNELS(isa_portable)
#undef SWARMTRACK_NORMAL_KERNELS

// FreeBSD msun e_logf.c: log(1 + f) = f - f^2/2 + s (f^2/2 + R(s^2)), s = f / (2 + f).
inline constexpr float kLg1 = 0xaaaaaa.0p-24f, kLg2 = 0xccce13.0p-25f, kLg3 = 0x91e9ee.0p-25f, kLg4 = 0xf89e26.0p-26f;
inline constexpr float kLn2Hi = 6.9313812256e-01f, kLn2Lo = 9.0580006145e-06f;
inline constexpr float kSqrt2 = 1.41421356f;
// Cephes sinf.c / cosf.c on |x| <= pi / 4.
inline constexpr float kS1 = -1.6666654611e-1f, kS2 = 8.3321608736e-3f, kS3 = -1.9515295891e-4f;
inline constexpr float kC1 = 4.166664568298827e-2f, kC2 = -1.388731625493765e-3f, kC3 = 2.443315711809948e-5f;
inline constexpr float kTwoPi = 6.28318530718f;

// log x for a normal x in (0, 1]: x = 2^k m with m in [sqrt(2)/2, sqrt(2)).
inline float log_unit(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint32_t mantissa_bits = (bits & 0x007FFFFFu) | 0x3F800000u;  // m in [1, 2)
  float m;
  std::memcpy(&m, &mantissa_bits, sizeof m);
  const float exponent = static_cast<float>(static_cast<std::int32_t>(bits >> 23) - 127);
  const bool high = m > kSqrt2;
  m = high ? 0.5f * m : m;
  const float k = high ? exponent + 1.0f : exponent;
  const float f = m - 1.0f, s = f / (2.0f + f), z = s * s, w = z * z;
  const float r = z * (kLg1 + w * kLg3) + w * (kLg2 + w * kLg4);
  const float hfsq = 0.5f * f * f;
  return k * kLn2Hi - ((hfsq - (s * (hfsq + r) + k * kLn2Lo)) - f);
}

// cos and sin of 2 pi t, t in [0, 1]: t - q / 4 for the nearest quarter turn q is exact, so the
// polynomials only see |angle| <= pi / 4 (and a hair more where 4 t + 1/2 rounds up), rounded once.
inline void cos_sin_turn(float t, float& c, float& s) {
  const float q = std::floor(4.0f * t + 0.5f), r = t - 0.25f * q;
  const float x = r * kTwoPi, z = x * x;
  const float sin_x = ((kS3 * z + kS2) * z + kS1) * z * x + x;
  const float cos_x = ((kC3 * z + kC2) * z + kC1) * z * z - 0.5f * z + 1.0f;
  const float quadrant = q - 4.0f * std::floor(0.25f * q);  // 0 .. 3
  const bool odd = quadrant == 1.0f || quadrant == 3.0f;
  c = ((quadrant == 1.0f || quadrant == 2.0f) ? -1.0f : 1.0f) * (odd ? sin_x : cos_x);
  s = (quadrant >= 2.0f ? -1.0f : 1.0f) * (odd ? cos_x : sin_x);
}

// The Box-Muller pair's two uniforms, exact in single precision: the radius's from the top 23 bits,
// ((x >> 9) + 1/2) / 2^23 in (0, 1); the angle's from the top 24, (x >> 8) / 2^24 in [0, 1).
inline float radius_uniform(std::uint32_t x) {
  return (static_cast<float>(static_cast<std::int32_t>(x >> 9)) + 0.5f) * 0x1p-23f;
}
inline float angle_uniform(std::uint32_t x) { return static_cast<float>(static_cast<std::int32_t>(x >> 8)) * 0x1p-24f; }

// (x + 0.5) / 2^32 through a signed conversion, which every x86-64 level vectorises; exact.
inline double unit_uniform(std::uint32_t x) {
  return (static_cast<double>(static_cast<std::int32_t>(x ^ 0x80000000u)) + 2147483648.5) * 0x1p-32;
}

}  // namespace swarmtrack::normal_kernels
