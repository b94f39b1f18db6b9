// Runtime CPU dispatch for the hot loops. One build runs on every x86-64 CPU and uses AVX2 or AVX-512
// where the CPU has them, at most at the level SWARMTRACK_CPU_LEVEL allows (cpu_x86_level()). The vector
// code lives in cpp/kernels/, compiled once per level and chosen through one table (kernel_dispatch.hpp):
// the loops the compiler vectorises and the explicit-intrinsics kernels alike (these check the level's
// macros, e.g. __AVX512F__, at compile time; a level without them has a null entry). Code that needs
// Eigen or the body model stays out of those per-level files (the linker may keep any TU's copy of an
// inline or template function, so one compiled for AVX-512 could run on a CPU without it): the body
// model's lanes (kinematics.cpp, self_intersection.cpp) and the likelihood's sample sums
// (sample_sums.cpp) still pick their AVX-512 or AVX2 code with cpu_has_avx512() or cpu_has_avx2(),
// which the cap limits too. Every variant gives bit-identical results: integer code is
// exact and floating point is never contracted to FMA (-ffp-contract=off), so the NumPy reference still
// matches.
#pragma once

#include <algorithm>
#include <cstdlib>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define SWARMTRACK_X86_DISPATCH 1
#define SWARMTRACK_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,bmi2")))
#define SWARMTRACK_AVX2 __attribute__((target("avx2,bmi2")))
#else
#define SWARMTRACK_X86_DISPATCH 0
#endif

#if SWARMTRACK_X86_DISPATCH
// GCC 12's AVX-512 headers trip its own uninitialised-value warnings (_mm512_undefined_*).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif

namespace swarmtrack {

// SWARMTRACK_CPU_LEVEL=1..4 in the environment caps the level the dispatched kernels use (cpp/kernels,
// the body model's AVX-512 lanes and the sample sums' passes; 4 or unset: no cap),
// so a benchmark on an AVX-512 machine can time the AVX2 and SSE paths. Read once, at the first dispatch.
inline int cpu_level_cap() {
#if SWARMTRACK_X86_DISPATCH
  static const int cap = [] {
    const char* v = std::getenv("SWARMTRACK_CPU_LEVEL");
    return v && v[0] >= '1' && v[0] <= '4' && !v[1] ? v[0] - '0' : 4;
  }();
  return cap;
#else
  return 0;
#endif
}

// What the running CPU offers (within the cap); the answers are fixed for the life of the process.
inline bool cpu_has_avx512() {
#if SWARMTRACK_X86_DISPATCH
  static const bool yes = cpu_level_cap() >= 4 && __builtin_cpu_supports("avx512f") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512dq");
  return yes;
#else
  return false;
#endif
}

// The x86-64 micro-architecture level of the CPU (1 to 4; 0 on other CPUs), for code compiled per level.
inline int cpu_x86_level() {
#if SWARMTRACK_X86_DISPATCH
  static const int level = std::min(cpu_level_cap(), __builtin_cpu_supports("x86-64-v4")   ? 4
                                                     : __builtin_cpu_supports("x86-64-v3") ? 3
                                                     : __builtin_cpu_supports("x86-64-v2") ? 2
                                                                                           : 1);
  return level;
#else
  return 0;
#endif
}

inline bool cpu_has_avx2() {
#if SWARMTRACK_X86_DISPATCH
  static const bool yes = cpu_level_cap() >= 3 && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi2");
  return yes;
#else
  return false;
#endif
}

}  // namespace swarmtrack
