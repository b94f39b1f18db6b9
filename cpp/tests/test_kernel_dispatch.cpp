// The one dispatch of the per-level kernels: every dispatched kernel runs at the CPU's level capped by
// SWARMTRACK_CPU_LEVEL, and every level gives the same bits.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/kernel_dispatch.hpp"
#include "swarmtrack/normals.hpp"
#include "swarmtrack/simd.hpp"

using namespace swarmtrack;

namespace {

// The levels this CPU can run (the build's baseline x86-64-v2 and up), or the portable build's one.
std::vector<int> runnable_levels() {
#ifdef SWARMTRACK_KERNELS_PER_LEVEL
  std::vector<int> levels;
  for (int level = 2; level <= cpu_x86_level(); ++level) levels.push_back(level);
  return levels;
#else
  return {0};
#endif
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// Every kernel of the table on random inputs, each output appended byte for byte.
std::vector<std::uint8_t> outputs(const kernels::Variant& k, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  std::vector<std::uint8_t> out;
  auto append = [&](const void* p, std::size_t bytes) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out.insert(out.end(), b, b + bytes);
  };
  constexpr int D = search_kernels::kDof;
  for (int trial = 0; trial < 50; ++trial) {
    double r[3 * D], P[D], x[D], pbest[D], gbest[D], v[D], vmax[D];
    for (double* a : {P, x, pbest, gbest, v, vmax})
      for (int d = 0; d < D; ++d) a[d] = normal(rng) * (1 + trial);
    for (double& e : r) e = normal(rng);
    for (double& e : vmax) e = std::abs(e);
    k.eq4_velocity(r, P, 0.7 + 0.01 * trial, x, pbest, gbest, v);
    append(v, sizeof v);
    k.constricted_velocity(r, 0.7298, 2.05, 2.05, x, pbest, gbest, v);
    append(v, sizeof v);
    k.clamp_and_move(vmax, v, x);
    append(v, sizeof v), append(x, sizeof x);
  }
  const std::size_t n = 1000 + seed % 37;  // not a whole number of vectors
  std::vector<std::uint8_t> rgb(3 * n), grey(n), mask(n), sil(n);
  for (auto& e : rgb) e = static_cast<std::uint8_t>(rng());
  for (auto& e : mask) e = rng() % 3 ? 0 : static_cast<std::uint8_t>(rng());
  k.rgb_to_grey_row(rgb.data(), n, grey.data());
  k.mask_to_silhouette(mask.data(), n, sil.data());
  append(grey.data(), n), append(sil.data(), n);
  std::uint8_t claim[256];
  for (int trial = 0; trial < 20; ++trial) {
    k.claimed_values(static_cast<float>(255 * (rng() % 1000) / 1000.0), 1.0f / (1 + trial), 4.0f + trial, claim);
    append(claim, sizeof claim);
  }
  // Two grey intervals per pixel, and the float test of K = 3 components on C = 3 channels.
  std::vector<std::uint8_t> iv(4 * n), classified(n);
  for (std::size_t p = 0; p < n; ++p)
    for (int i = 0; i < 2; ++i) {
      const std::uint8_t a = static_cast<std::uint8_t>(rng()), b = static_cast<std::uint8_t>(rng());
      iv[(2 * i) * n + p] = std::min(a, b), iv[(2 * i + 1) * n + p] = std::max(a, b);
    }
  k.classify_grey(grey.data(), iv.data(), 2, n, classified.data());
  append(classified.data(), n);
  const int C = 3, K = 3;
  std::vector<float> mean(K * C * n), inv_var(K * C * n), tau(K * n);
  for (auto& e : mean) e = static_cast<float>(rng() % 256);
  for (auto& e : inv_var) e = 1.0f / static_cast<float>(1 + rng() % 400);
  for (auto& e : tau) e = static_cast<float>(rng() % 20);
  k.classify_float(rgb.data(), C, K, n, mean.data(), inv_var.data(), tau.data(), classified.data());
  append(classified.data(), n);
  // Normals and uniforms of 1 .. 32 blocks (partial groups of eight on the AVX-512 path).
  double draws[4 * kMaxNormalBlocks];
  for (int blocks = 1; blocks <= kMaxNormalBlocks; ++blocks) {
    const auto c0 = static_cast<std::uint32_t>(rng()), c1 = static_cast<std::uint32_t>(rng());
    k.philox_normals(seed, 7, c0, c1, 3, 0x50000, blocks, draws);
    append(draws, 4 * blocks * sizeof(double));
    k.philox_uniforms(seed, 7, c0, c1, 3, 0x60000, blocks, draws);
    append(draws, 4 * blocks * sizeof(double));
  }
  return out;
}

}  // namespace

TEST(KernelDispatch, EveryLevelGivesTheSameBits) {
  const std::vector<int> levels = runnable_levels();
  for (unsigned seed : {1u, 2u, 3u}) {
    const std::vector<std::uint8_t> base = outputs(kernels::for_level(levels.front()), seed);
    for (int level : levels) {
      EXPECT_EQ(kernels::for_level(level).level, level);
      EXPECT_TRUE(same_bytes(outputs(kernels::for_level(level), seed), base)) << "level " << level << " seed " << seed;
    }
  }
}

// The explicit-intrinsics kernels of the table: present at the levels that have their instructions, and
// where present, the portable code's answers (the public functions run the chosen level's, so this calls
// the table's entries of every level directly; the edge rows: test_features_exact.cpp, per level).
TEST(KernelDispatch, ExplicitKernelsAtTheirLevelsGiveThePortableAnswers) {
#ifdef SWARMTRACK_KERNELS_PER_LEVEL
  EXPECT_EQ(kernels::for_level(2).within_limits, nullptr);
  EXPECT_EQ(kernels::for_level(2).edge_rows.edge, nullptr);
  EXPECT_EQ(kernels::for_level(3).within_limits, nullptr);
  EXPECT_NE(kernels::for_level(3).edge_rows.vblur, nullptr);  // AVX2 rows
  EXPECT_NE(kernels::for_level(4).within_limits, nullptr);
  EXPECT_NE(kernels::for_level(4).edge_rows.hblur, nullptr);  // AVX-512 rows
#endif
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  // Poses across and a little beyond the limits, and one NaN: some inside, some outside.
  std::vector<PoseVector> poses(64);
  for (auto& q : poses)
    for (int d = 0; d < kDof; ++d) {
      const double lo = m.pose_parameters().lower[d], hi = m.pose_parameters().upper[d];
      q[d] = lo + (hi - lo) * (1.02 * unit(rng) - 0.01);
    }
  poses[5][7] = std::nan("");
  int inside = 0;
  for (const auto& q : poses) {
    bool ok = true;
    for (int d = 0; d < kDof; ++d) ok = ok && q[d] >= m.tested_lower()[d] && q[d] <= m.tested_upper()[d];
    inside += ok;
  }
  ASSERT_GT(inside, 0);
  ASSERT_LT(inside, 64);
  for (int level : runnable_levels()) {
    const kernels::Variant k = kernels::for_level(level);
    for (std::size_t i = 0; k.within_limits && i < poses.size(); ++i) {
      bool ok = true;
      for (int d = 0; d < kDof; ++d)
        ok = ok && poses[i][d] >= m.tested_lower()[d] && poses[i][d] <= m.tested_upper()[d];
      EXPECT_EQ(k.within_limits(poses[i].data(), m.tested_lower().data(), m.tested_upper().data()), ok)
          << "level " << level << " pose " << i;
    }
  }
}

// Under whatever cap this process runs (the test below runs it again under each), every kernel of the
// dispatch table is the capped level's, and the dispatched functions are those of the table.
TEST(KernelDispatch, EveryKernelRunsAtTheCappedLevel) {
  const kernels::Variant& c = kernels::chosen();
#ifdef SWARMTRACK_KERNELS_PER_LEVEL
  ASSERT_EQ(c.level, cpu_x86_level());
  if (const char* cap = std::getenv("SWARMTRACK_CPU_LEVEL")) ASSERT_LE(c.level, std::atoi(cap));
#endif
  const kernels::Variant l = kernels::for_level(c.level);
  EXPECT_STREQ(c.name, l.name);
  EXPECT_STREQ(outline::kernel_level(), l.name);
  const void* const chosen_fns[] = {
      reinterpret_cast<const void*>(c.outline),         reinterpret_cast<const void*>(c.columns),
      reinterpret_cast<const void*>(c.grid_lines),      reinterpret_cast<const void*>(c.list_camera),
      reinterpret_cast<const void*>(c.cos_sin),         reinterpret_cast<const void*>(c.clamp_and_move),
      reinterpret_cast<const void*>(c.eq4_velocity),    reinterpret_cast<const void*>(c.constricted_velocity),
      reinterpret_cast<const void*>(c.rgb_to_grey_row), reinterpret_cast<const void*>(c.mask_to_silhouette),
      reinterpret_cast<const void*>(c.claimed_values),  reinterpret_cast<const void*>(c.classify_grey),
      reinterpret_cast<const void*>(c.classify_float),  reinterpret_cast<const void*>(c.philox_normals),
      reinterpret_cast<const void*>(c.philox_uniforms), reinterpret_cast<const void*>(c.within_limits),
      reinterpret_cast<const void*>(c.edge_rows.edge),  reinterpret_cast<const void*>(c.edge_rows.hblur),
      reinterpret_cast<const void*>(c.edge_rows.vblur)};
  const void* const level_fns[] = {
      reinterpret_cast<const void*>(l.outline),         reinterpret_cast<const void*>(l.columns),
      reinterpret_cast<const void*>(l.grid_lines),      reinterpret_cast<const void*>(l.list_camera),
      reinterpret_cast<const void*>(l.cos_sin),         reinterpret_cast<const void*>(l.clamp_and_move),
      reinterpret_cast<const void*>(l.eq4_velocity),    reinterpret_cast<const void*>(l.constricted_velocity),
      reinterpret_cast<const void*>(l.rgb_to_grey_row), reinterpret_cast<const void*>(l.mask_to_silhouette),
      reinterpret_cast<const void*>(l.claimed_values),  reinterpret_cast<const void*>(l.classify_grey),
      reinterpret_cast<const void*>(l.classify_float),  reinterpret_cast<const void*>(l.philox_normals),
      reinterpret_cast<const void*>(l.philox_uniforms), reinterpret_cast<const void*>(l.within_limits),
      reinterpret_cast<const void*>(l.edge_rows.edge),  reinterpret_cast<const void*>(l.edge_rows.hblur),
      reinterpret_cast<const void*>(l.edge_rows.vblur)};
  for (std::size_t i = 0; i < std::size(chosen_fns); ++i) EXPECT_EQ(chosen_fns[i], level_fns[i]) << "kernel " << i;
  // The dispatched entry points give the table's results.
  constexpr int D = search_kernels::kDof;
  double vmax[D], v[D], x[D], v2[D], x2[D];
  for (int d = 0; d < D; ++d) vmax[d] = 0.5, v[d] = v2[d] = d - 15.0, x[d] = x2[d] = 0.1 * d;
  search_kernels::clamp_and_move(vmax, v, x);
  l.clamp_and_move(vmax, v2, x2);
  EXPECT_EQ(std::memcmp(x, x2, sizeof x), 0);
}

#if defined(SWARMTRACK_KERNELS_PER_LEVEL) && defined(__linux__)
TEST(KernelDispatch, TheCapReachesEveryKernel) {
  // The cap is read once per process: run the test above in a fresh process under each cap.
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  ASSERT_GT(len, 0);
  self[len] = 0;
  for (int cap = 2; cap <= 4; ++cap) {
    const std::string command = "SWARMTRACK_CPU_LEVEL=" + std::to_string(cap) + " '" + self +
                                "' --gtest_filter=KernelDispatch.EveryKernelRunsAtTheCappedLevel > /dev/null 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
  }
}
#endif
