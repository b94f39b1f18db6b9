// The explicit-SIMD row kernels of the fast edge map (edge_map.cpp): Sobel and threshold of one row, its
// horizontal blur (stored biased by -2^13, with a flag per 32-pixel block that is not all zero) and the
// vertical blur of a window of such rows. cpp/kernels/edge_row_kernels.cpp is compiled once per x86-64
// level and chosen through the one table of kernel_dispatch.hpp: AVX-512 at x86-64-v4, AVX2 at
// x86-64-v3, null at the other levels, where edge_map.cpp's portable rows run. Integer arithmetic (and a
// float division that is exact): every level gives the same bytes.
#pragma once

#include <cstdint>

namespace swarmtrack::edge_row_kernels {

struct Rows {
  // Edges e (0 or 0xFFFF) of grey row g1 between g0 and g2 (s, d: scratch rows; keep: the mask row or null).
  void (*edge)(const std::uint8_t* g0, const std::uint8_t* g1, const std::uint8_t* g2, int w, std::int32_t limit,
               const std::uint8_t* keep, std::int16_t* s, std::int16_t* d, std::uint16_t* e);
  // h = blur of e - 2^13 (e padded by ksize / 2 each side); bit b of nonzero: block b of the blur not zero.
  void (*hblur)(const std::uint16_t* e, int w, const std::uint16_t* k, int ksize, std::uint16_t* h,
                std::uint64_t* nonzero);
  // One output row from the window rows[0 .. ksize) of hblur rows; nonzero: the OR of their flags.
  void (*vblur)(const std::uint16_t* const* rows, const std::int32_t* k, int ksize, int w, std::int32_t kc,
                const std::uint64_t* nonzero, std::uint8_t* out);
};

#define SWARMTRACK_EDGE_ROW_KERNELS(isa) \
  namespace isa {                        \
  extern const Rows rows;                \
  }
SWARMTRACK_EDGE_ROW_KERNELS(isa_v2)
SWARMTRACK_EDGE_ROW_KERNELS(isa_v3)
SWARMTRACK_EDGE_ROW_KERNELS(isa_v4)
SWARMTRACK_EDGE_ROW_KERNELS(isa_portable)
#undef SWARMTRACK_EDGE_ROW_KERNELS

}  // namespace swarmtrack::edge_row_kernels
