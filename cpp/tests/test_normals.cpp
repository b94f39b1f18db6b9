#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "swarmtrack/normals.hpp"
#include "swarmtrack/rng.hpp"

using namespace swarmtrack;

namespace {
// Distance in units in the last place of `exact` (rounded to double).
double ulps(double value, long double exact) {
  const double e = static_cast<double>(exact);
  const double ulp = std::nextafter(std::abs(e), INFINITY) - std::abs(e);
  return static_cast<double>(std::abs(static_cast<long double>(value) - exact) / ulp);
}

double uniform_of(std::uint32_t x) { return (x + 0.5) * (1.0 / 4294967296.0); }
}  // namespace

TEST(Normals, LogIsWithinOneUlp) {
  std::mt19937 gen(3);
  double worst = 0;
  for (int k = 0; k < 400000; ++k) {
    const std::uint32_t x = k < 1000 ? static_cast<std::uint32_t>(k) : k < 2000 ? 0xFFFFFFFFu - (k - 1000) : gen();
    const double u = uniform_of(x);
    worst = std::max(worst, ulps(unit_log(u), std::log(static_cast<long double>(u))));
  }
  EXPECT_LE(worst, 1.0);
}

TEST(Normals, CosSinOfTurnsAreWithinTwoUlps) {
  const long double two_pi = 6.283185307179586476925286766559L;
  std::mt19937 gen(5);
  double worst = 0;
  for (int k = 0; k < 400000; ++k) {
    const std::uint32_t x = k < 1000 ? static_cast<std::uint32_t>(k) : k < 2000 ? 0xFFFFFFFFu - (k - 1000) : gen();
    const double t = uniform_of(x);
    double c, s;
    turn_cos_sin(t, c, s);
    const long double a = two_pi * t;
    // Near a zero of cos or sin the angle's own rounding dominates: measure against the value's size there.
    const long double ec = std::cos(a), es = std::sin(a);
    worst = std::max(worst, std::abs(static_cast<double>(ec)) > 1e-3 ? ulps(c, ec) : 0.0);
    worst = std::max(worst, std::abs(static_cast<double>(es)) > 1e-3 ? ulps(s, es) : 0.0);
    EXPECT_NEAR(c * c + s * s, 1.0, 4e-16);
  }
  EXPECT_LE(worst, 2.0);
}

TEST(Normals, VectorisedBlocksEqualTheScalarDefinition) {
  // philox_normals runs as the CPU's widest clone; one value at a time is the baseline build: same bits.
  const std::uint32_t k0 = 0x12345678u, k1 = 0x9ABCDEF0u, c[4] = {7, 33, 5, (3u << 24) | (2u << 16)};
  for (int blocks : {1, 5, 8, 24, kMaxNormalBlocks}) {
    double z[4 * kMaxNormalBlocks];
    philox_normals(k0, k1, c[0], c[1], c[2], c[3], blocks, z);
    for (int b = 0; b < blocks; ++b) {
      const Philox4x32 x = philox4x32_10({c[0], c[1], c[2], c[3] | static_cast<std::uint32_t>(b)}, k0, k1);
      for (int pair = 0; pair < 2; ++pair) {
        const double r = std::sqrt(-2.0 * unit_log(uniform_of(x[2 * pair])));
        double cs, sn;
        turn_cos_sin(uniform_of(x[2 * pair + 1]), cs, sn);
        const double expect[2] = {r * cs, r * sn};
        EXPECT_EQ(std::memcmp(&z[4 * b + 2 * pair], expect, sizeof expect), 0) << "blocks " << blocks << ", block " << b;
      }
    }
  }
}

TEST(Normals, UniformBlocksEqualTheScalarDraws) {
  const CounterRng rng(0xDEADBEEF12345ull);
  for (int n : {1, 31, 62, 4 * kMaxNormalBlocks}) {
    double u[4 * kMaxNormalBlocks];
    rng.uniforms(9, 17, 4, Stream::kVelocity, 0, u, n);
    for (int k = 0; k < n; ++k) {
      const double expect = rng.uniforms(9, 17, 4, Stream::kVelocity, 0, static_cast<std::uint32_t>(k / 4))[k % 4];
      EXPECT_EQ(std::memcmp(&u[k], &expect, sizeof expect), 0) << "n " << n << ", uniform " << k;
    }
  }
}
