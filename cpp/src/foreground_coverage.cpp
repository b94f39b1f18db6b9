#include "swarmtrack/foreground_coverage.hpp"

#include <algorithm>
#include <cmath>

#include "swarmtrack/features.hpp"

namespace swarmtrack {

namespace {
std::vector<int> cell_edges(int size, double step) {  // floor(i step) up to the cell past the image's end
  std::vector<int> at{0};
  for (int i = 1; at.back() < size; ++i) at.push_back(std::min(size, static_cast<int>(std::floor(i * step))));
  return at;
}
}  // namespace

ForegroundPoints foreground_points(const FeatureMaps& maps, double grid_px, int max_points) {
  // Grid cells at least half foreground (pixels >= 128), each standing at its centre pixel: isolated noise
  // pixels and thin holes do not change which cells count.
  const std::vector<int> xs = cell_edges(maps.width, grid_px), ys = cell_edges(maps.height, grid_px);
  const int nx = static_cast<int>(xs.size()) - 1, ny = static_cast<int>(ys.size()) - 1;
  std::vector<int> count(static_cast<std::size_t>(nx) * ny, 0);
  for (int j = 0; j < ny; ++j)
    for (int y = ys[j]; y < ys[j + 1]; ++y) {
      const std::uint8_t* row = maps.silhouette.data() + static_cast<std::size_t>(y) * maps.width;
      for (int i = 0; i < nx; ++i)
        for (int x = xs[i]; x < xs[i + 1]; ++x) count[static_cast<std::size_t>(j) * nx + i] += row[x] >= 128;
    }
  std::vector<int> us, vs;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int area = (xs[i + 1] - xs[i]) * (ys[j + 1] - ys[j]);
      if (2 * count[static_cast<std::size_t>(j) * nx + i] >= area)
        us.push_back(std::min(maps.width - 1, static_cast<int>(std::floor((i + 0.5) * grid_px)))),
            vs.push_back(std::min(maps.height - 1, static_cast<int>(std::floor((j + 0.5) * grid_px))));
    }
  const std::size_t all = us.size();
  const std::size_t n = std::min(all, static_cast<std::size_t>(max_points));
  std::vector<std::size_t> kept(n);
  for (std::size_t i = 0; i < n; ++i) kept[i] = i * all / n;  // every (all / n)-th in raster order
  ForegroundPoints p;
  p.n = static_cast<int>(n);
  const std::size_t groups = (n + coverage::kGroup - 1) / coverage::kGroup;
  for (std::size_t g = 0; g < groups; ++g) {
    float box[4] = {INFINITY, -INFINITY, INFINITY, -INFINITY};
    for (std::size_t k = 0; k < static_cast<std::size_t>(coverage::kGroup); ++k) {
      const std::size_t at = kept[std::min(g * coverage::kGroup + k, n - 1)];  // padding repeats the last point
      const float u = static_cast<float>(us[at]), v = static_cast<float>(vs[at]);
      p.u.push_back(u), p.v.push_back(v);
      box[0] = std::min(box[0], u), box[1] = std::max(box[1], u);
      box[2] = std::min(box[2], v), box[3] = std::max(box[3], v);
    }
    p.box.insert(p.box.end(), box, box + 4);
  }
  return p;
}

}  // namespace swarmtrack
