// The features' per-pixel conversions: colour to grey and a mask to a silhouette. cpp/kernels/image_kernels.cpp
// is compiled once per x86-64 level and chosen at run time under the cap of SWARMTRACK_CPU_LEVEL
// (kernel_dispatch.cpp); integer arithmetic, so every level gives the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace swarmtrack::image_kernels {

#define SWARMTRACK_IMAGE_KERNELS(isa)                                                  \
  namespace isa {                                                                      \
  void rgb_to_grey_row(const std::uint8_t* rgb, std::size_t n, std::uint8_t* out);     \
  void mask_to_silhouette(const std::uint8_t* mask, std::size_t n, std::uint8_t* out); \
  }
SWARMTRACK_IMAGE_KERNELS(isa_v2)
SWARMTRACK_IMAGE_KERNELS(isa_v3)
SWARMTRACK_IMAGE_KERNELS(isa_v4)
SWARMTRACK_IMAGE_KERNELS(isa_portable)
#undef SWARMTRACK_IMAGE_KERNELS

// The variants for the running CPU's level (at most SWARMTRACK_CPU_LEVEL).
// OpenCV's fixed-point RGB2GRAY of n pixels: (4899 R + 9617 G + 1868 B + 2^13) >> 14.
void rgb_to_grey_row(const std::uint8_t* rgb, std::size_t n, std::uint8_t* out);
// out[i] = 255 where mask[i] is not 0, else 0.
void mask_to_silhouette(const std::uint8_t* mask, std::size_t n, std::uint8_t* out);

}  // namespace swarmtrack::image_kernels
