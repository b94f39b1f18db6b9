// Box-Muller normals for many Philox blocks at once. The C library's log, cos and sin are scalar calls
// (they cost most of a PSO velocity update) and their last bits may change with the libm version. Here
// they are fdlibm's polynomials (e_log.c, k_sin.c, k_cos.c; errors below 2 ulp, tested), written without
// branches so that the compiler vectorises them, from IEEE operations only: each ISA variant and the
// NumPy reference (reference/trackers.py) give the same bits.
#include "swarmtrack/normals.hpp"

#include <cmath>
#include <cstring>

#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

constexpr double kLg1 = 6.666666666666735130e-01, kLg2 = 3.999999999940941908e-01, kLg3 = 2.857142874366239149e-01,
                 kLg4 = 2.222219843214978396e-01, kLg5 = 1.818357216161805012e-01, kLg6 = 1.531383769920937332e-01,
                 kLg7 = 1.479819860511658591e-01;
constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kS1 = -1.66666666666666324348e-01, kS2 = 8.33333333332248946124e-03,
                 kS3 = -1.98412698298579493134e-04, kS4 = 2.75573137070700676789e-06,
                 kS5 = -2.50507602534068634195e-08, kS6 = 1.58969099521155010221e-10;
constexpr double kC1 = 4.16666666666666019037e-02, kC2 = -1.38888888888741095749e-03,
                 kC3 = 2.48015872894767294178e-05, kC4 = -2.75573143513906633035e-07,
                 kC5 = 2.08757232129817482790e-09, kC6 = -1.13596475577881948265e-11;
// 2 pi = kTwoPiHi + kTwoPiLo, kTwoPiHi with 19 significant bits: its product with a quarter-turn
// remainder (at most 34 bits) is exact.
constexpr double kTwoPiHi = 6.2831878662109375, kTwoPiLo = -2.5590313510230748e-06;

// log x for a normal x in (0, 1]: x = 2^k m with m in [sqrt(2)/2, sqrt(2)), log m = log(1 + f) from
// s = f / (2 + f) and an odd polynomial.
inline double log_unit(double x) {
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint64_t mantissa_bits = (bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull;  // m in [1, 2)
  double m;
  std::memcpy(&m, &mantissa_bits, sizeof m);
  const double exponent = static_cast<double>(static_cast<std::int32_t>(bits >> 52) - 1023);
  const bool high = m > kSqrt2;
  m = high ? 0.5 * m : m;
  const double k = high ? exponent + 1.0 : exponent;
  const double f = m - 1.0, s = f / (2.0 + f), z = s * s, w = z * z;
  const double r = z * (kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7))) + w * (kLg2 + w * (kLg4 + w * kLg6));
  const double hfsq = 0.5 * f * f;
  return k * kLn2Hi - ((hfsq - (s * (hfsq + r) + k * kLn2Lo)) - f);
}

// cos and sin of 2 pi t, t in [0, 1]: t - q / 4 for the nearest quarter turn q is exact, so the
// polynomials only see |angle| <= pi / 4, which is rounded once.
inline void cos_sin_turn(double t, double& c, double& s) {
  const double q = std::floor(4.0 * t + 0.5), r = t - 0.25 * q;
  const double x = r * kTwoPiHi + r * kTwoPiLo, z = x * x;
  const double sin_x = x + (z * x) * (kS1 + z * (kS2 + z * (kS3 + z * (kS4 + z * (kS5 + z * kS6)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double cos_x = w + (((1.0 - w) - hz) + z * (z * (kC1 + z * (kC2 + z * (kC3 + z * (kC4 + z * (kC5 + z * kC6)))))));
  const double quadrant = q - 4.0 * std::floor(0.25 * q);  // 0 .. 3
  const bool odd = quadrant == 1.0 || quadrant == 3.0;
  c = ((quadrant == 1.0 || quadrant == 2.0) ? -1.0 : 1.0) * (odd ? sin_x : cos_x);
  s = (quadrant >= 2.0 ? -1.0 : 1.0) * (odd ? cos_x : sin_x);
}

// (x + 0.5) / 2^32 through a signed conversion, which every x86-64 level vectorises; exact.
inline double unit_uniform(std::uint32_t x) {
  return (static_cast<double>(static_cast<std::int32_t>(x ^ 0x80000000u)) + 2147483648.5) * 0x1p-32;
}

// Philox4x32-10 (as philox4x32_10 in rng.hpp) of all blocks side by side: words x0..x3 of block b.
SWARMTRACK_CLONES
void philox_blocks(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks, std::uint32_t* x0,
                   std::uint32_t* x1, std::uint32_t* x2, std::uint32_t* x3) {
  for (int b = 0; b < blocks; ++b) x0[b] = c[0], x1[b] = c[1], x2[b] = c[2], x3[b] = c[3] | static_cast<std::uint32_t>(b);
  for (int round = 0; round < 10; ++round) {
    for (int b = 0; b < blocks; ++b) {
      const std::uint64_t p0 = std::uint64_t{0xD2511F53u} * x0[b], p1 = std::uint64_t{0xCD9E8D57u} * x2[b];
      x0[b] = static_cast<std::uint32_t>(p1 >> 32) ^ x1[b] ^ k0;
      x1[b] = static_cast<std::uint32_t>(p1);
      x2[b] = static_cast<std::uint32_t>(p0 >> 32) ^ x3[b] ^ k1;
      x3[b] = static_cast<std::uint32_t>(p0);
    }
    k0 += 0x9E3779B9u, k1 += 0xBB67AE85u;
  }
}

#if SWARMTRACK_X86_DISPATCH
// The same with the 32 x 32 -> 64-bit multiply of AVX-512 (GCC's vectoriser picks the slow full 64-bit
// one there): eight blocks per register, each word in the low half of a 64-bit lane. Writes whole
// groups of eight blocks.
SWARMTRACK_AVX512 void philox_blocks_avx512(std::uint32_t k0, std::uint32_t k1, const std::uint32_t c[4], int blocks,
                                            std::uint32_t* x0, std::uint32_t* x1, std::uint32_t* x2,
                                            std::uint32_t* x3) {
  const __m512i m0 = _mm512_set1_epi64(0xD2511F53), m1 = _mm512_set1_epi64(0xCD9E8D57);
  for (int g = 0; g < blocks; g += 8) {
    __m512i a = _mm512_set1_epi64(c[0]), b = _mm512_set1_epi64(c[1]), d = _mm512_set1_epi64(c[2]);
    __m512i e = _mm512_or_si512(_mm512_set1_epi64(c[3]), _mm512_setr_epi64(g, g + 1, g + 2, g + 3, g + 4, g + 5, g + 6, g + 7));
    std::uint32_t key0 = k0, key1 = k1;
    for (int round = 0; round < 10; ++round) {
      // Only the low halves are read by the multiply and stored at the end: the high halves may hold anything.
      const __m512i p0 = _mm512_mul_epu32(a, m0), p1 = _mm512_mul_epu32(d, m1);
      a = _mm512_xor_si512(_mm512_xor_si512(_mm512_srli_epi64(p1, 32), b), _mm512_set1_epi64(key0));
      b = p1;
      d = _mm512_xor_si512(_mm512_xor_si512(_mm512_srli_epi64(p0, 32), e), _mm512_set1_epi64(key1));
      e = p0;
      key0 += 0x9E3779B9u, key1 += 0xBB67AE85u;
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x0 + g), _mm512_cvtepi64_epi32(a));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x1 + g), _mm512_cvtepi64_epi32(b));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x2 + g), _mm512_cvtepi64_epi32(d));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(x3 + g), _mm512_cvtepi64_epi32(e));
  }
}
#endif

// The four output words of blocks 0 .. blocks - 1, on the CPU's fastest path.
struct Words {
  std::uint32_t x0[kMaxNormalBlocks], x1[kMaxNormalBlocks], x2[kMaxNormalBlocks], x3[kMaxNormalBlocks];

  Words(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, std::uint32_t c3,
        int blocks) {
    static_assert(kMaxNormalBlocks % 8 == 0, "whole groups of eight blocks");
    const std::uint32_t c[4] = {c0, c1, c2, c3};
#if SWARMTRACK_X86_DISPATCH
    if (cpu_has_avx512()) {
      philox_blocks_avx512(k0, k1, c, blocks, x0, x1, x2, x3);
      return;
    }
#endif
    philox_blocks(k0, k1, c, blocks, x0, x1, x2, x3);
  }
};

}  // namespace

SWARMTRACK_CLONES
void philox_normals(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                    std::uint32_t c3, int blocks, double* out) {
  const Words w(k0, k1, c0, c1, c2, c3, blocks);
  // Pair p = 2b + h is (x_{2h}, x_{2h+1}) of block b: laid out contiguously, the transcendental loop
  // runs on full vectors without shuffles.
  double first[2 * kMaxNormalBlocks], second[2 * kMaxNormalBlocks];
  for (int b = 0; b < blocks; ++b) {
    first[2 * b] = unit_uniform(w.x0[b]), second[2 * b] = unit_uniform(w.x1[b]);
    first[2 * b + 1] = unit_uniform(w.x2[b]), second[2 * b + 1] = unit_uniform(w.x3[b]);
  }
  double radius[2 * kMaxNormalBlocks], cosine[2 * kMaxNormalBlocks], sine[2 * kMaxNormalBlocks];
  for (int p = 0; p < 2 * blocks; ++p) {
    radius[p] = std::sqrt(-2.0 * log_unit(first[p]));
    cos_sin_turn(second[p], cosine[p], sine[p]);
  }
  for (int p = 0; p < 2 * blocks; ++p) out[2 * p] = radius[p] * cosine[p], out[2 * p + 1] = radius[p] * sine[p];
}

SWARMTRACK_CLONES
void philox_uniforms(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                     std::uint32_t c3, int blocks, double* out) {
  const Words w(k0, k1, c0, c1, c2, c3, blocks);
  for (int b = 0; b < blocks; ++b) {
    out[4 * b] = unit_uniform(w.x0[b]), out[4 * b + 1] = unit_uniform(w.x1[b]);
    out[4 * b + 2] = unit_uniform(w.x2[b]), out[4 * b + 3] = unit_uniform(w.x3[b]);
  }
}

double unit_log(double x) { return log_unit(x); }
void turn_cos_sin(double t, double& c, double& s) { cos_sin_turn(t, c, s); }

}  // namespace swarmtrack
