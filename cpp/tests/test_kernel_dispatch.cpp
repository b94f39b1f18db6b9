// The one dispatch of the per-level kernels: every dispatched kernel runs at the CPU's level capped by
// SWARMTRACK_CPU_LEVEL, and every level gives the same bits.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/kernel_dispatch.hpp"
#include "swarmtrack/normals.hpp"
#include "swarmtrack/sample_cost.hpp"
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
  EXPECT_EQ(kernels::for_level(2).sample_sums.squared_miss, nullptr);
  EXPECT_EQ(kernels::for_level(2).forward_kinematics, nullptr);
  EXPECT_EQ(kernels::for_level(2).self_intersection.self_intersecting, nullptr);
  EXPECT_EQ(kernels::for_level(3).within_limits, nullptr);
  EXPECT_NE(kernels::for_level(3).edge_rows.vblur, nullptr);    // AVX2 rows
  EXPECT_NE(kernels::for_level(3).sample_sums.table, nullptr);  // AVX2 passes
  EXPECT_EQ(kernels::for_level(3).forward_kinematics, nullptr);
  EXPECT_EQ(kernels::for_level(3).self_intersection.segment_distance, nullptr);
  EXPECT_NE(kernels::for_level(4).within_limits, nullptr);
  EXPECT_NE(kernels::for_level(4).edge_rows.hblur, nullptr);           // AVX-512 rows
  EXPECT_NE(kernels::for_level(4).sample_sums.squared_miss, nullptr);  // AVX-512 passes
  EXPECT_NE(kernels::for_level(4).forward_kinematics, nullptr);        // 8-pose lanes
  EXPECT_NE(kernels::for_level(4).self_intersection.self_intersecting, nullptr);
  EXPECT_NE(kernels::for_level(4).self_intersection.segment_distance, nullptr);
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

// The body model's 8-pose lanes and the sample sums' passes, entry by entry at every level this CPU runs
// (the public functions run only the chosen level's): the scalar code's bits and sums where present.
TEST(KernelDispatch, BodyLanesAndSampleSumsAtEveryLevelGiveThePortableAnswers) {
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  // Poses within the limits (about half self-intersect), some with angles past the vector cos/sin's range.
  std::vector<PoseVector> poses(64);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (int d = 0; d < kDof; ++d) {
      const double lo = m.pose_parameters().lower[d], hi = m.pose_parameters().upper[d];
      poses[i][d] = lo + (hi - lo) * unit(rng);
    }
    if (i % 9 == 4) poses[i][6 + i % 25] = 1e7 * (unit(rng) - 0.5);
  }
  std::vector<Workspace> scalar(poses.size());
  std::vector<bool> touching(poses.size());
  int intersecting = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    forward_kinematics(m, poses[i].data(), scalar[i]);
    touching[i] = self_intersecting(m, scalar[i]);
    intersecting += touching[i];
  }
  ASSERT_GT(intersecting, 5);
  ASSERT_LT(intersecting, 59);
  // A map and a list of sample lines for the passes (the paper's square and a gathered table).
  const int W = 64, H = 48;
  std::vector<std::uint8_t> map(W * H);
  for (auto& v : map) v = static_cast<std::uint8_t>(rng());
  constexpr int kLines = 200;
  std::int32_t u0[kLines + 8] = {}, v0[kLines + 8] = {}, du[kLines + 8] = {}, dv[kLines + 8] = {}, n[kLines + 8] = {};
  for (int i = 0; i < kLines; ++i) {
    n[i] = 1 + static_cast<int>(rng() % 30);
    const double a = unit(rng) * (W - 1), b = unit(rng) * (H - 1), c = unit(rng) * (W - 1), d = unit(rng) * (H - 1);
    u0[i] = static_cast<std::int32_t>((a + 0.5) * 65536), v0[i] = static_cast<std::int32_t>((b + 0.5) * 65536);
    du[i] = static_cast<std::int32_t>((c - a) / n[i] * 65536),
    dv[i] = static_cast<std::int32_t>((d - b) / n[i] * 65536);
  }
  const SampleCost costs[] = {SampleCost::power(2.0), SampleCost::power(0.7)};
  std::uint64_t direct[2] = {0, 0};
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < kLines; ++i)
      for (int k = 0; k < n[i]; ++k)
        direct[c] += costs[c].value[map[((v0[i] + k * dv[i]) >> 16) * W + ((u0[i] + k * du[i]) >> 16)]];
  for (int level : runnable_levels()) {
    const kernels::Variant k = kernels::for_level(level);
    if (k.forward_kinematics) {
      for (std::size_t b = 0; b < poses.size(); b += 5) {
        const int count = static_cast<int>(std::min<std::size_t>(1 + b % kPoseLanes, poses.size() - b));
        const double* q[kPoseLanes];
        for (int p = 0; p < count; ++p) q[p] = poses[b + p].data();
        Workspace lanes[kPoseLanes];
        k.forward_kinematics(m.kinematics_lanes(), q, count, reinterpret_cast<double*>(lanes));
        for (int p = 0; p < count; ++p)
          ASSERT_EQ(std::memcmp(&lanes[p], &scalar[b + p], sizeof(Workspace)), 0)
              << "level " << level << " pose " << b + p;
      }
    }
    if (k.self_intersection.self_intersecting) {
      for (std::size_t b = 0; b < poses.size(); b += 7) {
        const int count = static_cast<int>(std::min<std::size_t>(1 + b % kPoseLanes, poses.size() - b));
        bool out[kPoseLanes];
        k.self_intersection.self_intersecting(m.self_intersection_lanes(), reinterpret_cast<const double*>(&scalar[b]),
                                              count, out);
        for (int p = 0; p < count; ++p) ASSERT_EQ(out[p], touching[b + p]) << "level " << level << " pose " << b + p;
      }
    }
    if (k.self_intersection.segment_distance) {
      // The axes of limbs 1 and 5 (a thigh and an upper arm) of eight poses.
      double e[4][3][kPoseLanes];
      for (int p = 0; p < kPoseLanes; ++p) {
        const Eigen::Vector3d ends[4] = {scalar[p].limb[1].t, scalar[p].limb[1].t + 400 * scalar[p].limb[1].R.col(2),
                                         scalar[p].limb[5].t, scalar[p].limb[5].t - 300 * scalar[p].limb[5].R.col(2)};
        for (int i = 0; i < 4; ++i)
          for (int r = 0; r < 3; ++r) e[i][r][p] = ends[i][r];
      }
      const double* rows[4][3];
      for (int i = 0; i < 4; ++i)
        for (int r = 0; r < 3; ++r) rows[i][r] = e[i][r];
      double d2[kPoseLanes], s[kPoseLanes], t[kPoseLanes];
      k.self_intersection.segment_distance(rows[0], rows[1], rows[2], rows[3], d2, s, t);
      for (int p = 0; p < kPoseLanes; ++p) {
        Eigen::Vector3d v[4];
        for (int i = 0; i < 4; ++i) v[i] = Eigen::Vector3d(e[i][0][p], e[i][1][p], e[i][2][p]);
        double s1, t1;
        const double expected = segment_distance_squared(v[0], v[1], v[2], v[3], s1, t1);
        EXPECT_EQ(std::memcmp(&expected, &d2[p], sizeof expected), 0) << "level " << level << " lane " << p;
        EXPECT_EQ(std::memcmp(&s1, &s[p], sizeof s1), 0) << "level " << level << " lane " << p;
        EXPECT_EQ(std::memcmp(&t1, &t[p], sizeof t1), 0) << "level " << level << " lane " << p;
      }
    }
    const sample_sum_kernels::Sum passes[2] = {k.sample_sums.squared_miss, k.sample_sums.table};
    for (int c = 0; c < 2; ++c)
      if (passes[c])
        EXPECT_EQ(passes[c](map.data(), W, costs[c].value.data(), u0, v0, du, dv, n, kLines), direct[c])
            << "level " << level << " cost " << c;
  }
}

// Every entry point of a variant, in one order.
static std::vector<const void*> entry_points(const kernels::Variant& v) {
  return {reinterpret_cast<const void*>(v.outline),
          reinterpret_cast<const void*>(v.columns),
          reinterpret_cast<const void*>(v.grid_lines),
          reinterpret_cast<const void*>(v.list_camera),
          reinterpret_cast<const void*>(v.cos_sin),
          reinterpret_cast<const void*>(v.clamp_and_move),
          reinterpret_cast<const void*>(v.eq4_velocity),
          reinterpret_cast<const void*>(v.constricted_velocity),
          reinterpret_cast<const void*>(v.rgb_to_grey_row),
          reinterpret_cast<const void*>(v.mask_to_silhouette),
          reinterpret_cast<const void*>(v.claimed_values),
          reinterpret_cast<const void*>(v.classify_grey),
          reinterpret_cast<const void*>(v.classify_float),
          reinterpret_cast<const void*>(v.philox_normals),
          reinterpret_cast<const void*>(v.philox_uniforms),
          reinterpret_cast<const void*>(v.covered),
          reinterpret_cast<const void*>(v.within_limits),
          reinterpret_cast<const void*>(v.edge_rows.edge),
          reinterpret_cast<const void*>(v.edge_rows.hblur),
          reinterpret_cast<const void*>(v.edge_rows.vblur),
          reinterpret_cast<const void*>(v.sample_sums.squared_miss),
          reinterpret_cast<const void*>(v.sample_sums.table),
          reinterpret_cast<const void*>(v.forward_kinematics),
          reinterpret_cast<const void*>(v.self_intersection.self_intersecting),
          reinterpret_cast<const void*>(v.self_intersection.segment_distance)};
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
  const std::vector<const void*> chosen_fns = entry_points(c), level_fns = entry_points(l);
  for (std::size_t i = 0; i < chosen_fns.size(); ++i) EXPECT_EQ(chosen_fns[i], level_fns[i]) << "kernel " << i;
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
