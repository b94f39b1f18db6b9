#include "swarmtrack/sample_sums.hpp"

#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

std::uint64_t sum_scalar(const std::uint8_t* map, int width, const std::int32_t* u0, const std::int32_t* v0,
                         const std::int32_t* du, const std::int32_t* dv, const std::int32_t* n, int count) {
  std::uint64_t sum = 0;
  for (int i = 0; i < count; ++i) {
    std::int32_t u = u0[i], v = v0[i];
    for (int k = 0; k < n[i]; ++k, u += du[i], v += dv[i]) {
      const std::uint32_t d = 255u - map[(v >> 16) * width + (u >> 16)];
      sum += d * d;
    }
  }
  return sum;
}

#if SWARMTRACK_X86_DISPATCH
// 16 lanes, each on its own line: per iteration every lane with samples left gathers one pixel and steps
// on; lanes whose line has ended load the next lines of the list. Gathers read the aligned 32-bit word
// holding each byte, so no load reaches past the map's last aligned word (allocations are at least
// 4-byte granular), then shift the byte out.
SWARMTRACK_AVX512 std::uint64_t sum_avx512(const std::uint8_t* map, int width, const std::int32_t* u0,
                                           const std::int32_t* v0, const std::int32_t* du, const std::int32_t* dv,
                                           const std::int32_t* n, int count) {
  const __m512i zero = _mm512_setzero_si512(), one = _mm512_set1_epi32(1), w = _mm512_set1_epi32(width);
  const __m512i low = _mm512_set1_epi32(3), byte = _mm512_set1_epi32(0xFF), full = _mm512_set1_epi32(255);
  __m512i u = zero, v = zero, su = zero, sv = zero, left = zero, acc = zero;
  // Each lane adds at most 65025 per iteration: spilled to 64 bits every 2048 iterations, the 16 lanes
  // together stay below 2^32.
  constexpr int kSpill = 2048;
  std::uint64_t sum = 0;
  int next = 0, iterations = 0;
  for (;;) {
    __mmask16 idle = _mm512_cmpeq_epi32_mask(left, zero);
    if (idle && next < count) {
      const int free_lanes = __builtin_popcount(idle);
      const int take = free_lanes < count - next ? free_lanes : count - next;
      const __mmask16 m = static_cast<__mmask16>(_pdep_u32((1u << take) - 1, idle));  // the first take idle lanes
      u = _mm512_mask_expandloadu_epi32(u, m, u0 + next), v = _mm512_mask_expandloadu_epi32(v, m, v0 + next);
      su = _mm512_mask_expandloadu_epi32(su, m, du + next), sv = _mm512_mask_expandloadu_epi32(sv, m, dv + next);
      left = _mm512_mask_expandloadu_epi32(left, m, n + next);
      next += take;
      idle = static_cast<__mmask16>(idle & ~m);  // every listed line has n >= 1
    }
    const __mmask16 active = static_cast<__mmask16>(~idle);
    if (!active) break;  // the list is done and every lane has finished
    const __m512i i = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_srai_epi32(v, 16), w), _mm512_srai_epi32(u, 16));
    const __m512i word = _mm512_mask_i32gather_epi32(zero, active, _mm512_andnot_si512(low, i), map, 1);
    const __m512i value = _mm512_and_si512(_mm512_srlv_epi32(word, _mm512_slli_epi32(_mm512_and_si512(i, low), 3)), byte);
    const __m512i miss = _mm512_sub_epi32(full, value);
    acc = _mm512_mask_add_epi32(acc, active, acc, _mm512_madd_epi16(miss, miss));  // miss < 2^15: madd is miss^2
    u = _mm512_add_epi32(u, su), v = _mm512_add_epi32(v, sv);
    left = _mm512_mask_sub_epi32(left, active, left, one);
    if (++iterations == kSpill) {
      sum += static_cast<std::uint32_t>(_mm512_reduce_add_epi32(acc));
      acc = zero, iterations = 0;
    }
  }
  return sum + static_cast<std::uint32_t>(_mm512_reduce_add_epi32(acc));
}
#endif

}  // namespace

SampleSums::SampleSums(const std::uint8_t* map, int width, bool vectorised) : map_(map), width_(width) {
  sum_fn_ = sum_scalar;
#if SWARMTRACK_X86_DISPATCH
  if (vectorised && cpu_x86_level() >= 4) sum_fn_ = sum_avx512;
#else
  (void)vectorised;
#endif
}

void SampleSums::flush() {
  if (count_) sum_ += sum_fn_(map_, width_, u0_, v0_, du_, dv_, n_, count_);
  count_ = 0;
}

}  // namespace swarmtrack
