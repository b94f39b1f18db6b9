// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include "swarmtrack/image_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::image_kernels::SWARMTRACK_ISA {

void rgb_to_grey_row(const std::uint8_t* rgb, std::size_t n, std::uint8_t* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = rgb + 3 * i;
    out[i] = static_cast<std::uint8_t>((4899 * p[0] + 9617 * p[1] + 1868 * p[2] + 8192) >> 14);
  }
}

void mask_to_silhouette(const std::uint8_t* mask, std::size_t n, std::uint8_t* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = mask[i] ? 255 : 0;
}

}  // namespace swarmtrack::image_kernels::SWARMTRACK_ISA
