#include "swarmtrack/sample_sums.hpp"

#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

void write_indices_scalar(std::int32_t* out, std::int32_t u, std::int32_t v, std::int32_t du, std::int32_t dv, int n,
                          int width) {
  for (int k = 0; k < n; ++k, u += du, v += dv) out[k] = (v >> 16) * width + (u >> 16);
}

std::uint64_t sum_scalar(const std::uint8_t* map, const std::int32_t* index, int n) {
  std::uint64_t sum = 0;
  for (int k = 0; k < n; ++k) {
    const std::uint32_t d = 255u - map[index[k]];
    sum += d * d;
  }
  return sum;
}

#if SWARMTRACK_X86_DISPATCH
// Writes whole groups of 16: up to 15 indices past n, which the caller's buffer has room for.
SWARMTRACK_AVX512 void write_indices_avx512(std::int32_t* out, std::int32_t u0, std::int32_t v0, std::int32_t du,
                                            std::int32_t dv, int n, int width) {
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  __m512i u = _mm512_add_epi32(_mm512_set1_epi32(u0), _mm512_mullo_epi32(lane, _mm512_set1_epi32(du)));
  __m512i v = _mm512_add_epi32(_mm512_set1_epi32(v0), _mm512_mullo_epi32(lane, _mm512_set1_epi32(dv)));
  const __m512i step_u = _mm512_set1_epi32(16 * du), step_v = _mm512_set1_epi32(16 * dv);
  const __m512i w = _mm512_set1_epi32(width);
  for (int k = 0; k < n; k += 16) {
    const __m512i row = _mm512_mullo_epi32(_mm512_srai_epi32(v, 16), w);
    _mm512_storeu_si512(out + k, _mm512_add_epi32(row, _mm512_srai_epi32(u, 16)));
    u = _mm512_add_epi32(u, step_u), v = _mm512_add_epi32(v, step_v);
  }
}

// Gathers the aligned 32-bit word holding each byte, so no load reaches past the map's last aligned
// word (allocations are at least 4-byte granular), then shifts the byte out.
SWARMTRACK_AVX512 std::uint64_t sum_avx512(const std::uint8_t* map, const std::int32_t* index, int n) {
  const __m512i low = _mm512_set1_epi32(3), byte = _mm512_set1_epi32(0xFF), full = _mm512_set1_epi32(255);
  __m512i acc = _mm512_setzero_si512();  // per lane at most 65025 * kCapacity / 16 < 2^27
  for (int k = 0; k < n; k += 16) {
    const __mmask16 m = n - k >= 16 ? __mmask16(0xFFFF) : static_cast<__mmask16>((1u << (n - k)) - 1);
    const __m512i i = _mm512_maskz_loadu_epi32(m, index + k);
    const __m512i word = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, _mm512_andnot_si512(low, i), map, 1);
    const __m512i value = _mm512_and_si512(_mm512_srlv_epi32(word, _mm512_slli_epi32(_mm512_and_si512(i, low), 3)), byte);
    const __m512i miss = _mm512_sub_epi32(full, value);
    acc = _mm512_mask_add_epi32(acc, m, acc, _mm512_madd_epi16(miss, miss));  // miss < 2^15: madd is miss^2
  }
  return static_cast<std::uint64_t>(static_cast<std::uint32_t>(_mm512_reduce_add_epi32(acc)));
}
#endif

}  // namespace

SampleSums::SampleSums(const std::uint8_t* map, int width, bool vectorised) : map_(map), width_(width) {
  write_ = write_indices_scalar, sum_fn_ = sum_scalar;
#if SWARMTRACK_X86_DISPATCH
  if (vectorised && cpu_x86_level() >= 4) write_ = write_indices_avx512, sum_fn_ = sum_avx512;
#else
  (void)vectorised;
#endif
}

void SampleSums::add_long_line(std::int32_t u0, std::int32_t v0, std::int32_t du, std::int32_t dv, int n) {
  const int half = n / 2;  // longer than the buffer: in pieces
  add_line(u0, v0, du, dv, half);
  add_line(u0 + half * du, v0 + half * dv, du, dv, n - half);
}

void SampleSums::flush() {
  sum_ += sum_fn_(map_, index_, size_);
  size_ = 0;
}

}  // namespace swarmtrack
