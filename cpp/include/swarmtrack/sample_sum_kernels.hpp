// The vector passes of SampleSums (sample_sums.hpp) over a list of sample lines: cpp/kernels/
// sample_sum_kernels.cpp, compiled once per x86-64 level and chosen through the one table of
// kernel_dispatch.hpp. AVX-512 at x86-64-v4 (16 lanes, expanding loads), AVX2 at x86-64-v3 (8 lanes,
// permuted loads), null at the other levels, where sample_sums.cpp's scalar loop runs. The sums are exact
// integers: every level gives the same result.
#pragma once

#include <cstdint>

namespace swarmtrack::sample_sum_kernels {

// The sum of cost[map[(V >> 16) * width + (U >> 16)]] over the count lines' samples U = u0[i] + k du[i],
// V = v0[i] + k dv[i], k < n[i] (n[i] >= 1). The lists have 8 zeroed entries of room past count (the
// AVX2 pass loads whole vectors).
using Sum = std::uint64_t (*)(const std::uint8_t* map, int width, const std::uint32_t* cost, const std::int32_t* u0,
                              const std::int32_t* v0, const std::int32_t* du, const std::int32_t* dv,
                              const std::int32_t* n, int count);

struct Sums {
  Sum squared_miss;  // the paper's (255 - v)^2, computed in the lanes (cost unread)
  Sum table;         // any other cost, gathered from the table per sample
};

#define SWARMTRACK_SAMPLE_SUM_KERNELS(isa) \
  namespace isa {                          \
  extern const Sums sums;                  \
  }
SWARMTRACK_SAMPLE_SUM_KERNELS(isa_v2)
SWARMTRACK_SAMPLE_SUM_KERNELS(isa_v3)
SWARMTRACK_SAMPLE_SUM_KERNELS(isa_v4)
SWARMTRACK_SAMPLE_SUM_KERNELS(isa_portable)
#undef SWARMTRACK_SAMPLE_SUM_KERNELS

}  // namespace swarmtrack::sample_sum_kernels
