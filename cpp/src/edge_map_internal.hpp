// What the edge map's driver (edge_map.cpp) and its row kernels (cpp/kernels/edge_row_kernels.cpp) share;
// internal, not part of the public headers.
#pragma once

#include <cstdint>

namespace swarmtrack {
namespace edge_internal {
// Internal linkage: the row kernels' TUs are compiled for AVX2 and AVX-512, and the linker must not pick
// their copies of these functions for the baseline code of edge_map.cpp (nor the other way round).
namespace {

// BORDER_REFLECT_101's source of index i in [0, n).
inline int reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// The Sobel rows' entries left and right of the image (x = -1 and w, at [0] and [w + 1]), by BORDER_REFLECT_101.
inline void reflect_ends(std::int16_t* s, std::int16_t* d, int w) {
  const int left = reflect101(-1, w) + 1, right = reflect101(w, w) + 1;
  s[0] = s[left], d[0] = d[left], s[w + 1] = s[right], d[w + 1] = d[right];
}

}  // namespace
}  // namespace edge_internal
}  // namespace swarmtrack
