// The second side of the silhouette term: how much of the observed foreground the model leaves uncovered.
//
// The paper's silhouette term (Eq. 2) samples inside the projected model only, so a model that shrinks into
// the foreground (a leg folded inside the body, the hips sunk) costs nothing. This term samples the other way:
// a few grid points of each camera's foreground, fixed per frame, and the share of them that lies inside no
// limb's projected outline (the quadrilateral of its four contour end points, as self-occlusion uses):
//   w_f(c) = weight x (foreground points outside every limb) / (foreground points)
// Points are the silhouette map's pixels >= 128 on a grid every grid_px pixels (at (i + 1/2) grid_px,
// rounded down), thinned to at most max_points by taking every (n / max_points)-th in raster order; the
// test of a point against an outline is coverage_kernels.hpp's.
#pragma once

#include <vector>

#include "swarmtrack/coverage_kernels.hpp"

namespace swarmtrack {

struct FeatureMaps;

// One camera's points, laid out for coverage::covered.
struct ForegroundPoints {
  int n = 0;
  std::vector<float> u, v;
  coverage::Points view() const { return {n, static_cast<int>(u.size() / coverage::kGroup), u.data(), v.data()}; }
};

ForegroundPoints foreground_points(const FeatureMaps& maps, double grid_px, int max_points);

}  // namespace swarmtrack
