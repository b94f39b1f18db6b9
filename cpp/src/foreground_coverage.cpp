#include "swarmtrack/foreground_coverage.hpp"

#include <algorithm>
#include <cmath>

#include "swarmtrack/features.hpp"

namespace swarmtrack {

namespace {
std::vector<int> grid(int size, double step) {  // (i + 1/2) step, rounded down, inside [0, size)
  std::vector<int> at;
  for (int i = 0;; ++i) {
    const int x = static_cast<int>(std::floor((i + 0.5) * step));
    if (x >= size) return at;
    at.push_back(x);
  }
}
}  // namespace

ForegroundPoints foreground_points(const FeatureMaps& maps, double grid_px, int max_points) {
  std::vector<int> us, vs;
  const std::vector<int> xs = grid(maps.width, grid_px);
  for (int y : grid(maps.height, grid_px))
    for (int x : xs)
      if (maps.silhouette[static_cast<std::size_t>(y) * maps.width + x] >= 128) us.push_back(x), vs.push_back(y);
  const std::size_t all = us.size();
  const std::size_t n = std::min(all, static_cast<std::size_t>(max_points));
  std::vector<std::size_t> kept(n);
  for (std::size_t i = 0; i < n; ++i) kept[i] = i * all / n;  // every (all / n)-th in raster order
  ForegroundPoints p;
  p.n = static_cast<int>(n);
  const std::size_t lanes = (n + coverage::kGroup - 1) / coverage::kGroup * coverage::kGroup;
  for (std::size_t k = 0; k < lanes; ++k) {
    const std::size_t at = kept[std::min(k, n - 1)];  // padding repeats the last point
    p.u.push_back(static_cast<float>(us[at])), p.v.push_back(static_cast<float>(vs[at]));
  }
  return p;
}

}  // namespace swarmtrack
