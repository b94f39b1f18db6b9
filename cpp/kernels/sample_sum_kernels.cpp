// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt): the
// AVX-512 passes at x86-64-v4, the AVX2 passes at x86-64-v3, null entries at the other levels
// (sample_sums.cpp's scalar loop runs there).
#include "swarmtrack/sample_sum_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>  // (simd.hpp includes it for GCC only)

#include "swarmtrack/simd.hpp"  // <immintrin.h> without GCC 12's AVX-512 header warnings
#endif

namespace swarmtrack::sample_sum_kernels::SWARMTRACK_ISA {

#if defined(__AVX512F__)
namespace {

// The cost at the pixels of 16.16 positions (u, v) in lanes m, 0 in the others. The pixel index row *
// width + column comes from one 16-bit multiply-add: the row is V's upper half (V >> 16 in place), the
// column U >> 16 in the lower half, and both, like the width, are below 2^15 (w holds width << 16 | 1).
// Gathers read the aligned 32-bit word holding each byte, so no load reaches past the map's last aligned
// word (allocations are at least 4-byte granular), then shift the byte out. The paper's (255 - v)^2 is
// computed (kTable false); any other cost is gathered from the table.
template <bool kTable>
inline __m512i sample_cost(const std::uint8_t* map, const std::uint32_t* cost, __m512i w, __m512i u, __m512i v,
                           __mmask16 m) {
  const __m512i low = _mm512_set1_epi32(3), byte = _mm512_set1_epi32(0xFF);
  const __m512i i = _mm512_madd_epi16(_mm512_mask_blend_epi16(0xAAAAAAAAu, _mm512_srli_epi32(u, 16), v), w);
  const __m512i word = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, _mm512_andnot_si512(low, i), map, 1);
  const __m512i value = _mm512_and_si512(_mm512_srlv_epi32(word, _mm512_slli_epi32(_mm512_and_si512(i, low), 3)), byte);
  if constexpr (kTable) {
    return _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, value, cost, 4);
  } else {
    (void)cost;
    const __m512i miss = _mm512_maskz_sub_epi32(m, byte, value);
    return _mm512_madd_epi16(miss, miss);  // miss < 2^15: madd is miss^2
  }
}

// 16 lanes, each on its own line: per iteration every lane with samples left gathers its next two pixels
// and steps on; lanes whose line has ended load the next lines of the list (an expanding load). Two
// samples a lane per iteration halve the refills, whose masks and loads form the loop's longest chain.
template <bool kTable>
std::uint64_t sum_avx512(const std::uint8_t* map, int width, const std::uint32_t* cost, const std::int32_t* u0,
                         const std::int32_t* v0, const std::int32_t* du, const std::int32_t* dv, const std::int32_t* n,
                         int count) {
  const __m512i zero = _mm512_setzero_si512(), one = _mm512_set1_epi32(1), two = _mm512_set1_epi32(2);
  const __m512i w = _mm512_set1_epi32(width << 16 | 1);
  __m512i u = zero, v = zero, su = zero, sv = zero, left = zero, acc = zero;
  // Each lane adds at most 2 x 65025 (SampleCost::kMaxValue) per iteration: spilled to 64 bits every 1024
  // iterations, the 16 lanes together stay below 2^32.
  constexpr int kSpill = 1024;
  std::uint64_t sum = 0;
  int next = 0, iterations = 0;
  for (;;) {
    __mmask16 idle = _mm512_cmple_epi32_mask(left, zero);  // left is -1 after an odd line's last sample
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
    const __mmask16 second = _mm512_mask_cmpgt_epi32_mask(active, left, one);
    const __m512i u1 = _mm512_add_epi32(u, su), v1 = _mm512_add_epi32(v, sv);
    acc = _mm512_add_epi32(acc, _mm512_add_epi32(sample_cost<kTable>(map, cost, w, u, v, active),
                                                 sample_cost<kTable>(map, cost, w, u1, v1, second)));
    u = _mm512_add_epi32(u1, su), v = _mm512_add_epi32(v1, sv);
    left = _mm512_sub_epi32(left, two);
    if (++iterations == kSpill) {
      sum += static_cast<std::uint32_t>(_mm512_reduce_add_epi32(acc));
      acc = zero, iterations = 0;
    }
  }
  return sum + static_cast<std::uint32_t>(_mm512_reduce_add_epi32(acc));
}

}  // namespace

const Sums sums = {sum_avx512<false>, sum_avx512<true>};
#elif defined(__AVX2__)
namespace {

// Index table for the AVX2 pass, which has no expanding load: entry m (an 8-bit lane mask) permutes
// eight consecutive list entries so that the k-th set bit's lane gets the k-th entry. Built by the
// compiler (constexpr): no code of this file may run before the dispatch has checked the CPU.
struct ExpandTable {
  alignas(32) std::int32_t index[256][8]{};
  constexpr ExpandTable() {
    for (int m = 0; m < 256; ++m)
      for (int lane = 0, k = 0; lane < 8; ++lane) index[m][lane] = (m >> lane & 1) ? k++ : 0;
  }
};
constexpr ExpandTable kExpand{};

inline std::uint32_t sum_lanes_avx2(__m256i x) {
  const __m128i h = _mm_add_epi32(_mm256_castsi256_si128(x), _mm256_extracti128_si256(x, 1));
  const __m128i q = _mm_add_epi32(h, _mm_shuffle_epi32(h, 0x4E));
  return static_cast<std::uint32_t>(_mm_cvtsi128_si32(_mm_add_epi32(q, _mm_shuffle_epi32(q, 0xB1))));
}
// old with its lanes in fill replaced by p[perm[lane]].
inline __m256i expand_avx2(__m256i old, const std::int32_t* p, __m256i perm, __m256i fill) {
  const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  return _mm256_blendv_epi8(old, _mm256_permutevar8x32_epi32(x, perm), fill);
}
// The AVX-512 pass on AVX2's 8 lanes. AVX2 has no expanding load: a plain load of the next 8 entries
// (up to 7 past the list's end, which SampleSums::flush() zeroes) is permuted into the idle lanes and
// blended.
template <bool kTable>
std::uint64_t sum_avx2(const std::uint8_t* map, int width, const std::uint32_t* cost, const std::int32_t* u0,
                       const std::int32_t* v0, const std::int32_t* du, const std::int32_t* dv, const std::int32_t* n,
                       int count) {
  const __m256i zero = _mm256_setzero_si256(), w = _mm256_set1_epi32(width << 16 | 1);  // as in sum_avx512
  const __m256i low = _mm256_set1_epi32(3), byte = _mm256_set1_epi32(0xFF);
  __m256i u = zero, v = zero, su = zero, sv = zero, left = zero, acc = zero;
  // 8 lanes adding at most 65025 (SampleCost::kMaxValue) each per iteration stay below 2^32 for 4096
  // iterations.
  constexpr int kSpill = 4096;
  std::uint64_t sum = 0;
  int next = 0, iterations = 0;
  for (;;) {
    __m256i idle = _mm256_cmpeq_epi32(left, zero);
    unsigned idle_bits = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(idle)));
    if (idle_bits && next < count) {
      const int free_lanes = __builtin_popcount(idle_bits);
      const int take = free_lanes < count - next ? free_lanes : count - next;
      const unsigned m = _pdep_u32((1u << take) - 1, idle_bits);  // the first take idle lanes
      const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(kExpand.index[m]));
      const __m256i fill = _mm256_cmpgt_epi32(
          _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(m)), _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128)),
          zero);
      u = expand_avx2(u, u0 + next, perm, fill), v = expand_avx2(v, v0 + next, perm, fill);
      su = expand_avx2(su, du + next, perm, fill), sv = expand_avx2(sv, dv + next, perm, fill);
      left = expand_avx2(left, n + next, perm, fill);
      next += take;
      idle = _mm256_andnot_si256(fill, idle);  // every listed line has n >= 1
      idle_bits &= ~m;
    }
    if (idle_bits == 0xFF) break;  // the list is done and every lane has finished
    const __m256i active = _mm256_xor_si256(idle, _mm256_set1_epi32(-1));
    const __m256i i = _mm256_madd_epi16(_mm256_blend_epi16(_mm256_srli_epi32(u, 16), v, 0xAA), w);
    const __m256i word =
        _mm256_mask_i32gather_epi32(zero, reinterpret_cast<const int*>(map), _mm256_andnot_si256(low, i), active, 1);
    const __m256i value =
        _mm256_and_si256(_mm256_srlv_epi32(word, _mm256_slli_epi32(_mm256_and_si256(i, low), 3)), byte);
    if constexpr (kTable) {  // the cost of the value from the table, 0 in idle lanes
      acc = _mm256_add_epi32(acc,
                             _mm256_mask_i32gather_epi32(zero, reinterpret_cast<const int*>(cost), value, active, 4));
    } else {
      const __m256i miss = _mm256_and_si256(_mm256_sub_epi32(byte, value), active);  // 255 - v, 0 in idle lanes
      acc = _mm256_add_epi32(acc, _mm256_madd_epi16(miss, miss));                    // miss < 2^15: madd is miss^2
    }
    u = _mm256_add_epi32(u, su), v = _mm256_add_epi32(v, sv);
    left = _mm256_add_epi32(left, active);  // active lanes are -1
    if (++iterations == kSpill) {
      sum += sum_lanes_avx2(acc);
      acc = zero, iterations = 0;
    }
  }
  return sum + sum_lanes_avx2(acc);
}

}  // namespace

const Sums sums = {sum_avx2<false>, sum_avx2<true>};
#else
const Sums sums = {nullptr, nullptr};
#endif

}  // namespace swarmtrack::sample_sum_kernels::SWARMTRACK_ISA
