#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "swarmtrack/normals.hpp"
#include "swarmtrack/rng.hpp"

using namespace swarmtrack;

namespace {
// Distance in units in the last place of `exact` rounded to float.
double ulps(float value, long double exact) {
  const float e = static_cast<float>(exact);
  const float ulp = std::nextafter(std::abs(e), INFINITY) - std::abs(e);
  return static_cast<double>(std::abs(static_cast<long double>(value) - exact) / ulp);
}

// Words that reach both ends of the uniforms' ranges, then random ones.
std::uint32_t word(int k, std::mt19937& gen) {
  return k < 1000 ? static_cast<std::uint32_t>(k << 9) : k < 2000 ? 0xFFFFFFFFu - static_cast<std::uint32_t>((k - 1000) << 8) : gen();
}
}  // namespace

TEST(Normals, LogIsWithinTwoUlpsOfAFloat) {
  std::mt19937 gen(3);
  double worst = 0;
  for (int k = 0; k < 400000; ++k) {
    const float u = box_muller_radius_uniform(word(k, gen));
    ASSERT_GT(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    worst = std::max(worst, ulps(unit_log(u), std::log(static_cast<long double>(u))));
  }
  EXPECT_LE(worst, 2.0);
}

TEST(Normals, CosSinOfTurnsAreWithinTwoUlpsOfAFloat) {
  const long double two_pi = 6.283185307179586476925286766559L;
  std::mt19937 gen(5);
  double worst = 0;
  for (int k = 0; k < 400000; ++k) {
    const float t = box_muller_angle_uniform(word(k, gen));
    ASSERT_GE(t, 0.0f);
    ASSERT_LT(t, 1.0f);
    float c, s;
    turn_cos_sin(t, c, s);
    const long double a = two_pi * t;
    // Near a zero of cos or sin the angle's own rounding dominates: measure against the value's size there.
    const long double ec = std::cos(a), es = std::sin(a);
    worst = std::max(worst, std::abs(static_cast<double>(ec)) > 1e-2 ? ulps(c, ec) : 0.0);
    worst = std::max(worst, std::abs(static_cast<double>(es)) > 1e-2 ? ulps(s, es) : 0.0);
    EXPECT_NEAR(c, static_cast<double>(ec), 2e-7);
    EXPECT_NEAR(s, static_cast<double>(es), 2e-7);
  }
  EXPECT_LE(worst, 2.0);
}

TEST(Normals, VectorisedBlocksEqualTheScalarDefinition) {
  // philox_normals runs on the CPU's widest path; one value at a time is the baseline build: same bits.
  // Many keys and counters, so that every quadrant and both halves of the log's range occur in every lane.
  std::mt19937 gen(11);
  auto word = [&] { return static_cast<std::uint32_t>(gen()); };
  for (int trial = 0; trial < 300; ++trial) {
    const std::uint32_t k0 = word(), k1 = word(), c[4] = {word(), word(), word(), word() & 0xFFFF0000u};
    for (int blocks : {1, 5, 8, 9, 16, 23, 24, kMaxNormalBlocks}) {
      double z[4 * kMaxNormalBlocks];
      philox_normals(k0, k1, c[0], c[1], c[2], c[3], blocks, z);
      for (int b = 0; b < blocks; ++b) {
        const Philox4x32 x = philox4x32_10({c[0], c[1], c[2], c[3] | static_cast<std::uint32_t>(b)}, k0, k1);
        for (int pair = 0; pair < 2; ++pair) {
          const float r = std::sqrt(-2.0f * unit_log(box_muller_radius_uniform(x[2 * pair])));
          float cs, sn;
          turn_cos_sin(box_muller_angle_uniform(x[2 * pair + 1]), cs, sn);
          const double expect[2] = {static_cast<double>(r) * cs, static_cast<double>(r) * sn};
          ASSERT_EQ(std::memcmp(&z[4 * b + 2 * pair], expect, sizeof expect), 0) << "blocks " << blocks << ", block " << b;
        }
      }
    }
  }
}

TEST(Normals, AreStandardNormal) {
  // Moments and tails of 2^17 draws: a wrong constant or a swapped pair shows here.
  const CounterRng rng(77);
  double sum = 0, sum2 = 0, sum4 = 0;
  long beyond2 = 0, n = 0;
  for (std::uint32_t particle = 0; particle < 1024; ++particle) {
    double z[128];
    rng.normals(1, particle, 0, Stream::kPropagate, 0, z, 128);
    for (double v : z) sum += v, sum2 += v * v, sum4 += v * v * v * v, beyond2 += std::abs(v) > 2, ++n;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
  EXPECT_NEAR(sum4 / n, 3.0, 0.06);
  EXPECT_NEAR(static_cast<double>(beyond2) / n, 0.0455, 0.002);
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

TEST(Normals, WholeBlocksAreTheSameDrawAsNormals) {
  // normal_blocks (the PSO velocity's and starts' draw, without a copy) is the same stream as normals.
  const CounterRng rng(0x5EED0001ull);
  for (int blocks : {1, 8, 24, kMaxNormalBlocks}) {
    double whole[4 * kMaxNormalBlocks], counted[4 * kMaxNormalBlocks];
    rng.normal_blocks(3, 41, 7, Stream::kVelocity, 2, whole, blocks);
    rng.normals(3, 41, 7, Stream::kVelocity, 2, counted, 4 * blocks);
    EXPECT_EQ(std::memcmp(whole, counted, sizeof(double) * 4 * blocks), 0) << blocks << " blocks";
  }
  double out[4];
  EXPECT_THROW(rng.normal_blocks(0, 0, 0, Stream::kVelocity, 0, out, kMaxNormalBlocks + 1), std::invalid_argument);
}
