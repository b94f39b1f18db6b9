// The second side of the silhouette term: how much of the observed foreground the model leaves uncovered.
//
// The paper's silhouette term (Eq. 2) samples inside the projected model only, so a model that shrinks into
// the foreground (a leg folded inside the body, the hips sunk) costs nothing. This term samples the other way:
// a few grid points of each camera's foreground, fixed per frame, and the share of them that lies inside no
// limb's projected outline (the quadrilateral of its four contour end points, as self-occlusion uses):
//   w_f(c) = weight x (foreground points outside every limb) / (foreground points)
// Points are the centres (at (i + 1/2) grid_px, rounded down) of the grid_px x grid_px cells (from
// floor(i grid_px)) at least half of whose pixels are foreground (>= 128), so salt noise and thin holes do
// not count; thinned to at most max_points by taking every (n / max_points)-th in raster order. The test of
// a point against an outline is coverage_kernels.hpp's.
#pragma once

#include <vector>

#include "swarmtrack/coverage_kernels.hpp"

namespace swarmtrack {

struct FeatureMaps;

// One camera's points, laid out for coverage::covered.
struct ForegroundPoints {
  int n = 0;
  std::vector<float> u, v, box;
  coverage::Points view() const { return {n, static_cast<int>(box.size() / 4), u.data(), v.data(), box.data()}; }
};

ForegroundPoints foreground_points(const FeatureMaps& maps, double grid_px, int max_points);

}  // namespace swarmtrack
