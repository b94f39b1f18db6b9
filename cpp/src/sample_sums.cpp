#include "swarmtrack/sample_sums.hpp"

#include <algorithm>

#include "swarmtrack/kernel_dispatch.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

std::uint64_t sum_scalar(const std::uint8_t* map, int width, const std::uint32_t* cost, const std::int32_t* u0,
                         const std::int32_t* v0, const std::int32_t* du, const std::int32_t* dv, const std::int32_t* n,
                         int count) {
  std::uint64_t sum = 0;
  for (int i = 0; i < count; ++i) {
    std::int32_t u = u0[i], v = v0[i];
    for (int k = 0; k < n[i]; ++k, u += du[i], v += dv[i]) sum += cost[map[(v >> 16) * width + (u >> 16)]];
  }
  return sum;
}

}  // namespace

SampleSums::SampleSums(const std::uint8_t* map, int width, const SampleCost& cost, int max_level)
    : map_(map), width_(width), cost_(cost.value.data()) {
  // The vector passes of the dispatched level (cpp/kernels/sample_sum_kernels.cpp: AVX-512 at 4, AVX2 at
  // 3), or of max_level if that is lower; without them (null) the scalar loop.
  const sample_sum_kernels::Sums sums =
      max_level >= cpu_x86_level() ? kernels::chosen().sample_sums : kernels::for_level(max_level).sample_sums;
  sum_fn_ = cost.squared_miss ? sums.squared_miss : sums.table;
  if (!sum_fn_) sum_fn_ = sum_scalar;
}

void SampleSums::flush() {
  if (!count_) return;
  for (std::int32_t* a : {u0_, v0_, du_, dv_, n_}) std::fill(a + count_, a + count_ + 8, 0);
  sum_ += sum_fn_(map_, width_, cost_, u0_, v0_, du_, dv_, n_, count_);
  count_ = 0;
}

}  // namespace swarmtrack
