// Runtime CPU dispatch for the hot loops. One build runs on every x86-64 CPU and uses AVX2 or AVX-512
// where the CPU has them, at most at the level SWARMTRACK_CPU_LEVEL allows (cpu_x86_level()). All the
// vector code lives in cpp/kernels/, compiled once per level and chosen through one table
// (kernel_dispatch.hpp): the loops the compiler vectorises and the explicit-intrinsics kernels alike
// (these check the level's macros, e.g. __AVX512F__, at compile time; a level without them has a null
// entry and its callers run their portable code). Those per-level files take plain arrays and structs
// only, nothing of Eigen or the body model (the linker may keep any TU's copy of an inline or template
// function, so one compiled for AVX-512 could run on a CPU without it). Every variant gives bit-identical
// results: integer code is exact and floating point is never contracted to FMA (-ffp-contract=off), so
// the NumPy reference still matches.
#pragma once

#include <algorithm>
#include <cstdlib>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define SWARMTRACK_X86_DISPATCH 1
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

// SWARMTRACK_CPU_LEVEL=1..4 in the environment caps the level of every dispatched kernel (cpp/kernels;
// 4 or unset: no cap), so a benchmark on an AVX-512 machine can time the AVX2 and SSE paths. Read once,
// at the first dispatch.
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

}  // namespace swarmtrack
