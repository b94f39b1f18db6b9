// The one dispatch of the per-level kernels (cpp/kernels/*.cpp, each compiled once per x86-64 level):
// a table of every kernel's variant for one level, chosen once per process for the running CPU's level
// capped by SWARMTRACK_CPU_LEVEL (simd.hpp), so every dispatched kernel runs at that one level. Tests
// take the table of each level to compare them.
#pragma once

#include <cstddef>
#include <cstdint>

#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/background_kernels.hpp"
#include "swarmtrack/coverage_kernels.hpp"
#include "swarmtrack/edge_row_kernels.hpp"
#include "swarmtrack/image_kernels.hpp"
#include "swarmtrack/kinematics_kernels.hpp"
#include "swarmtrack/limit_kernels.hpp"
#include "swarmtrack/normal_kernels.hpp"
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/sample_sum_kernels.hpp"
#include "swarmtrack/search_kernels.hpp"
#include "swarmtrack/self_intersection_kernels.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack::kernels {

struct Variant {
  void (*outline)(const outline::Params&, const outline::Frames&, outline::Lanes&);
  void (*columns)(const outline::Lanes&, const outline::Columns&);
  int (*grid_lines)(const outline::Lanes&, int, outline::GridCursor&, const LineSlots&, int);
  outline::CameraListing (*list_camera)(const outline::Lanes&, int, bool, const LineSlots&);
  bool (*cos_sin)(const double*, double*, double*);
  void (*clamp_and_move)(const double*, double*, double*);
  void (*eq4_velocity)(const double*, const double*, double, const double*, const double*, const double*, double*);
  void (*constricted_velocity)(const double*, double, double, double, const double*, const double*, const double*,
                               double*);
  void (*rgb_to_grey_row)(const std::uint8_t*, std::size_t, std::uint8_t*);
  void (*mask_to_silhouette)(const std::uint8_t*, std::size_t, std::uint8_t*);
  void (*claimed_values)(float, float, float, std::uint8_t*);
  void (*classify_grey)(const std::uint8_t*, const std::uint8_t*, int, std::size_t, std::uint8_t*);
  void (*classify_float)(const std::uint8_t*, int, int, std::size_t, const float*, const float*, const float*,
                         std::uint8_t*);
  void (*philox_normals)(std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, int,
                         double*);
  void (*philox_uniforms)(std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, int,
                          double*);
  int (*covered)(const outline::Lanes&, int, const coverage::Points&);
  // The explicit-SIMD kernels a level may lack (null there: the callers run their scalar code).
  limit_kernels::WithinLimits within_limits;                           // x86-64-v4 only
  edge_row_kernels::Rows edge_rows;                                    // x86-64-v4 (AVX-512), v3 (AVX2)
  sample_sum_kernels::Sums sample_sums;                                // x86-64-v4 (AVX-512), v3 (AVX2)
  kinematics_kernels::ForwardKinematics forward_kinematics;            // x86-64-v4 only (8 poses)
  self_intersection_kernels::Lanes self_intersection;                  // x86-64-v4 only (8 poses)
  int level;         // 2, 3, 4 (x86-64-v2 .. v4), or 0 for the portable build of other CPUs
  const char* name;  // "x86-64-v4", "x86-64-v3", "x86-64-v2" or "portable"
};

// The variants compiled for a level (2 to 4; below 2 gives level 2's, the baseline of the build). Only a
// level the CPU supports may be called.
Variant for_level(int level);
// The table every dispatched kernel uses: for_level(cpu_x86_level()). Inline, as it is looked up on hot
// paths (each camera's sample sums of every evaluation): a guard check, not a call. No per-level kernel
// file includes this header, so every copy of it is compiled for the build's baseline level.
inline const Variant& chosen() {
  static const Variant v = for_level(cpu_x86_level());
  return v;
}

}  // namespace swarmtrack::kernels
