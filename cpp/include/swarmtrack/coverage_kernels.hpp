// The foreground term's inner loop (foreground_coverage.hpp): how many of a camera's foreground points lie
// inside some limb outline of the outline kernel's lanes, a vector of points against one limb at a time.
// Float arithmetic with no contraction, compiled once per x86-64 level like the outline kernels: the same
// count on every CPU, and the NumPy reference (reference/likelihood.py) repeats the operations in float32.
#pragma once

#include <cstdint>

#include "swarmtrack/outline_kernels.hpp"

namespace swarmtrack::coverage {

constexpr int kGroup = 16;

// n points in groups of kGroup: u, v hold groups * kGroup lanes (the last group padded with copies of its
// last point, never counted).
struct Points {
  int n = 0, groups = 0;
  const float *u = nullptr, *v = nullptr;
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

// The points strictly inside some usable limb outline of the camera whose limbs are lanes base ..
// base + kLimbLanes - 1: on the inner side of all four of its edges, the side its signed area (the shoelace
// sum, edge by edge in loop order) gives. An outline's vertices in loop order are the bottom contour point
// 0, top 0, top 1, bottom 1. For a convex outline this is the plain point-in-quadrilateral test; a
// self-crossing one (a limb seen along its axis) covers the part of it its orientation gives.
int covered(const outline::Lanes& lanes, int base, const Points& points);

}  // namespace swarmtrack::coverage
