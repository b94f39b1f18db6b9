// The foreground term's inner loop (foreground_coverage.hpp): how many of a camera's foreground points lie
// inside some limb outline of the outline kernel's lanes. Points come in groups of kGroup lanes with the
// group's bounding box, so a limb whose box misses a group's box is skipped for the whole group. Float arithmetic with no contraction,
// compiled once per x86-64 level like the outline kernels: the same count on every CPU, and the NumPy
// reference (reference/likelihood.py) repeats the operations in float32.
#pragma once

#include <cstdint>

#include "swarmtrack/outline_kernels.hpp"

namespace swarmtrack::coverage {

constexpr int kGroup = 8;

// n points in groups of kGroup: u, v hold groups * kGroup lanes (the last group padded with copies of its
// first point, never counted), box 4 floats per group (u_min, u_max, v_min, v_max).
struct Points {
  int n = 0, groups = 0;
  const float *u = nullptr, *v = nullptr, *box = nullptr;
};

#define SWARMTRACK_COVERAGE_KERNELS(isa)                 \
  namespace isa {                                        \
  int covered(const outline::Lanes& lanes, int base, const Points& points); \
  }
SWARMTRACK_COVERAGE_KERNELS(isa_v2)
SWARMTRACK_COVERAGE_KERNELS(isa_v3)
SWARMTRACK_COVERAGE_KERNELS(isa_v4)
SWARMTRACK_COVERAGE_KERNELS(isa_portable)
#undef SWARMTRACK_COVERAGE_KERNELS

// The points inside the bounding box of some usable limb outline of the camera whose limbs are lanes base ..
// base + kLimbLanes - 1, and on one side of all four of its edges. An outline's vertices in loop order are
// the bottom contour point 0, top 0, top 1, bottom 1.
int covered(const outline::Lanes& lanes, int base, const Points& points);

}  // namespace swarmtrack::coverage
