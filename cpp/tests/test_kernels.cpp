// Every compiled variant of the likelihood's kernels gives bit-identical results.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/coverage_kernels.hpp"
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/sample_cost.hpp"
#include "swarmtrack/sample_sums.hpp"
#include "swarmtrack/simd.hpp"

using namespace swarmtrack;

#ifdef SWARMTRACK_KERNELS_PER_LEVEL  // a build without per-level kernels has one variant only
namespace {

// Random limb frames 2-6 m in front of cameras with strong distortion (a camera per lane), some limbs
// behind them; every lane of the call in use.
void random_scene(std::mt19937_64& rng, outline::Params& p, outline::Frames& F) {
  std::uniform_real_distribution<double> u(-1, 1);
  p = outline::Params{};
  p.lanes = outline::kLaneSlots;
  for (int l = 0; l < outline::kLaneSlots; ++l) {
    p.fx[l] = 800 + 200 * u(rng), p.fy[l] = p.fx[l] * (1 + 0.01 * u(rng)), p.cx[l] = 322 + 5 * u(rng);
    p.cy[l] = 244 + 5 * u(rng), p.alpha[l] = 0.001 * u(rng), p.k1[l] = -0.25 + 0.05 * u(rng), p.k2[l] = 0.1 * u(rng);
    p.p1[l] = 0.001 * u(rng), p.p2[l] = 0.001 * u(rng), p.k3[l] = 0.01 * u(rng), p.max_r2[l] = 1.5;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) p.R[3 * r + c][l] = r == c;
    p.T[0][l] = p.T[1][l] = 0, p.T[2][l] = 0;
    p.width[l] = 644, p.height[l] = 488, p.inv_edge_step[l] = 1 / 5.0, p.inv_grid_step[l] = 1 / 10.0, p.cap[l] = 322;
    p.length[l] = 300 * u(rng), p.a0[l] = 60 + 20 * u(rng), p.b0[l] = 50 + 20 * u(rng);
    p.a1[l] = 40 + 20 * u(rng), p.b1[l] = 30 + 20 * u(rng);
    // A random rotation from a random unit quaternion.
    double q[4], n = 0;
    for (double& x : q) n += (x = u(rng)) * x;
    n = std::sqrt(n);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    const double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                         2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                         2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)};
    for (int k = 0; k < 9; ++k) F.R[k][l] = R[k];
    F.t[0][l] = 1500 * u(rng), F.t[1][l] = 1200 * u(rng), F.t[2][l] = l % 5 == 4 ? -500.0 : 4000 + 2000 * u(rng);
  }
}

// The outline kernel's lanes of a random scene (the x86-64-v2 level; every level gives the same).
outline::Lanes random_lanes(std::mt19937_64& rng) {
  outline::Params p;
  outline::Frames F;
  random_scene(rng, p, F);
  outline::Lanes L{};
  outline::isa_v2::outline(p, F, L);
  return L;
}

}  // namespace

TEST(Kernels, OutlineVariantsAreBitIdentical) {
  if (cpu_x86_level() < 3) GTEST_SKIP() << "only one kernel variant runs on this CPU";
  std::mt19937_64 rng(5);
  int usable = 0;
  for (int trial = 0; trial < 200; ++trial) {
    outline::Params p;
    outline::Frames F;
    random_scene(rng, p, F);
    // All 48 lanes, the likelihood's 40 for four cameras (AVX-512: two vectors of 16 and one of 8), or 24.
    p.lanes = outline::kLaneSlots - outline::kLaneGroup * (trial % 3 == 0 ? 0 : trial % 3 == 1 ? 1 : 3);
    outline::Lanes a{}, b{}, c{};
    outline::isa_v2::outline(p, F, a);
    outline::isa_v3::outline(p, F, b);
    ASSERT_EQ(0, std::memcmp(&a, &b, sizeof a)) << "trial " << trial;
    if (cpu_x86_level() >= 4) {
      outline::isa_v4::outline(p, F, c);
      ASSERT_EQ(0, std::memcmp(&a, &c, sizeof a)) << "trial " << trial;
    }
    std::vector<std::int32_t> limb, j;
    for (int l = 0; l < outline::kLaneSlots; ++l) {
      usable += a.ok[l] != 0;
      for (int k = 0; k < a.grid_nw[l] && k < 50; ++k) limb.push_back(l), j.push_back(k);
    }
    const int n = static_cast<int>(limb.size());
    std::vector<float> out[3];
    for (int v = 0; v < 3; ++v) {
      out[v].assign(4 * n, 0.0);
      const outline::Columns cols{n, limb.data(), j.data(), out[v].data(), out[v].data() + n, out[v].data() + 2 * n,
                                  out[v].data() + 3 * n};
      if (v == 0) outline::isa_v2::columns(a, cols);
      if (v == 1) outline::isa_v3::columns(a, cols);
      if (v == 2 && cpu_x86_level() >= 4) outline::isa_v4::columns(a, cols);
    }
    ASSERT_EQ(out[0], out[1]) << "trial " << trial;
    if (cpu_x86_level() >= 4) ASSERT_EQ(out[0], out[2]) << "trial " << trial;
  }
  EXPECT_GT(usable, 2000);  // the scenes exercise the projection, not only the rejection
}

// grid_lines gives the columns of columns() as int32 lines, the same on every level, however its room
// splits the work.
// The foreground term's count: the same on every level, and the count of a plain loop over points and limbs.
TEST(Kernels, CoverageCountsAreTheSameOnEveryLevel) {
  if (cpu_x86_level() < 3) GTEST_SKIP() << "only one kernel variant runs on this CPU";
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> pixel(-50.0f, 700.0f);
  long covered_total = 0, points_total = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const outline::Lanes L = random_lanes(rng);
    const int base = outline::kLimbLanes * (trial % outline::kCamerasPerCall);
    const int n = 1 + trial % 40;
    const int groups = (n + coverage::kGroup - 1) / coverage::kGroup;
    std::vector<float> u(groups * coverage::kGroup), v(u.size());
    for (int k = 0; k < n; ++k) u[k] = std::floor(pixel(rng)), v[k] = std::floor(pixel(rng));
    for (std::size_t k = n; k < u.size(); ++k) u[k] = u[n - 1], v[k] = v[n - 1];
    const coverage::Points points{n, groups, u.data(), v.data()};
    int expected = 0;
    for (int k = 0; k < n; ++k) {
      bool in = false;
      for (int l = base; l < base + outline::kLimbLanes; ++l) {
        if (L.ok[l] == 0) continue;
        const float qu[4] = {L.u[0][0][l], L.u[1][0][l], L.u[1][1][l], L.u[0][1][l]};
        const float qv[4] = {L.v[0][0][l], L.v[1][0][l], L.v[1][1][l], L.v[0][1][l]};
        float area = 0;  // twice the signed area, edge by edge
        for (int i = 0; i < 4; ++i) area = area + (qu[i] * qv[(i + 1) & 3] - qu[(i + 1) & 3] * qv[i]);
        const float sign = area < 0 ? -1.0f : 1.0f;
        bool all = true;
        for (int i = 0; i < 4; ++i) {
          const int j = (i + 1) & 3;
          all &= (sign * (qu[j] - qu[i])) * (v[k] - qv[i]) - (sign * (qv[j] - qv[i])) * (u[k] - qu[i]) > 0;
        }
        in |= all;
      }
      expected += in;
    }
    ASSERT_EQ(expected, coverage::isa_v2::covered(L, base, points)) << "trial " << trial;
    ASSERT_EQ(expected, coverage::isa_v3::covered(L, base, points)) << "trial " << trial;
    if (cpu_x86_level() >= 4) ASSERT_EQ(expected, coverage::isa_v4::covered(L, base, points)) << "trial " << trial;
    covered_total += expected, points_total += n;
  }
  EXPECT_GT(covered_total, 0);            // the scenes put points inside outlines
  EXPECT_LT(covered_total, points_total);  // and outside them
}

TEST(Kernels, GridLinesMatchColumnsOnEveryLevel) {
  std::mt19937_64 rng(6);
  using GridFn = int (*)(const outline::Lanes&, int, outline::GridCursor&, const LineSlots&, int);
  std::vector<GridFn> levels = {outline::isa_v2::grid_lines};
  if (cpu_x86_level() >= 3) levels.push_back(outline::isa_v3::grid_lines);
  if (cpu_x86_level() >= 4) levels.push_back(outline::isa_v4::grid_lines);
  int lines = 0;
  for (int trial = 0; trial < 200; ++trial) {
    outline::Params p;
    outline::Frames F;
    random_scene(rng, p, F);
    if (trial % 3 == 1)  // wider grids: more than 16 columns a limb
      for (float& g : p.inv_grid_step) g = 1 / 2.5f;
    outline::Lanes L{};
    outline::isa_v2::outline(p, F, L);
    // The expected lines: columns() of every usable lane whose grid lies inside, in order.
    std::vector<std::int32_t> want[5];
    const int first = 10 * (trial % 4), last = first + 10;  // one camera's lanes
    for (int l = first; l < last; ++l) {
      if (L.ok[l] == 0 || L.grid_inside[l] == 0) continue;
      const int nw = static_cast<int>(L.grid_nw[l]);
      std::vector<std::int32_t> limb(nw, l), j(nw);
      for (int k = 0; k < nw; ++k) j[k] = k;
      std::vector<float> f(4 * nw);
      outline::isa_v2::columns(L, {nw, limb.data(), j.data(), f.data(), f.data() + nw, f.data() + 2 * nw, f.data() + 3 * nw});
      for (int k = 0; k < nw; ++k) {
        for (int q = 0; q < 4; ++q) want[q].push_back(static_cast<std::int32_t>(f[q * nw + k]));
        want[4].push_back(static_cast<std::int32_t>(L.grid_na[l]));
      }
    }
    lines += static_cast<int>(want[0].size());
    for (GridFn fn : levels)
      for (int room : {256, 7, 1}) {
        std::vector<std::int32_t> got[5];
        outline::GridCursor at{first, 0};
        std::int32_t buf[5][256];
        while (at.lane < last) {
          const int k = fn(L, last, at, {buf[0], buf[1], buf[2], buf[3], buf[4]}, room);
          ASSERT_GT(k, 0) << "trial " << trial << " room " << room;
          for (int q = 0; q < 5; ++q) got[q].insert(got[q].end(), buf[q], buf[q] + k);
        }
        for (int q = 0; q < 5; ++q) ASSERT_EQ(want[q], got[q]) << "trial " << trial << " room " << room << " field " << q;
      }
  }
  EXPECT_GT(lines, 1000);
}
// list_camera lists, on every level, the edge lines of the camera's usable lanes that lie inside the image
// (limb by limb, side 0 then side 1) and counts and flags every lane as the per-lane rules say.
TEST(Kernels, CameraListingFollowsTheLanesOnEveryLevel) {
  std::mt19937_64 rng(8);
  using ListFn = outline::CameraListing (*)(const outline::Lanes&, int, bool, const LineSlots&);
  std::vector<ListFn> levels = {outline::isa_v2::list_camera};
  if (cpu_x86_level() >= 3) levels.push_back(outline::isa_v3::list_camera);
  if (cpu_x86_level() >= 4) levels.push_back(outline::isa_v4::list_camera);
  int listed = 0, outside = 0, unusable = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const outline::Lanes L = random_lanes(rng);
    const int base = 10 * (trial % 4);
    const bool edges = trial % 5 != 0;
    outline::CameraListing want;
    std::vector<std::int32_t> lines[5];
    for (int l = 0; edges && l < 10; ++l)
      for (int side = 0; side < 2; ++side) {
        const int j = base + l;
        if (L.ok[j] == 0) continue;
        want.edge_samples += static_cast<int>(L.edge_n[side][j]);
        if (L.edge_inside[side][j] == 0) {
          want.edge_outside[side] |= 1u << l;
          continue;
        }
        const float* field[5] = {L.edge_u0[side], L.edge_v0[side], L.edge_du[side], L.edge_dv[side], L.edge_n[side]};
        for (int q = 0; q < 5; ++q) lines[q].push_back(static_cast<std::int32_t>(field[q][j]));
      }
    for (int l = 0; l < 10; ++l) {
      const int j = base + l;
      if (L.ok[j] == 0) {
        want.unusable |= 1u << l;
        continue;
      }
      want.sil_samples += static_cast<int>(L.grid_na[j] * L.grid_nw[j]);
      (L.grid_inside[j] != 0 ? want.grid_inside : want.grid_outside) |= 1u << l;
    }
    listed += static_cast<int>(lines[0].size());
    outside += __builtin_popcount(want.edge_outside[0] | want.edge_outside[1]);
    unusable += __builtin_popcount(want.unusable);
    for (ListFn fn : levels) {
      std::int32_t buf[5][outline::kListingRoom];
      const outline::CameraListing got = fn(L, base, edges, {buf[0], buf[1], buf[2], buf[3], buf[4]});
      ASSERT_EQ(static_cast<int>(lines[0].size()), got.edge_lines) << "trial " << trial;
      for (int q = 0; q < 5; ++q)
        ASSERT_EQ(lines[q], std::vector<std::int32_t>(buf[q], buf[q] + got.edge_lines)) << "trial " << trial << " field " << q;
      EXPECT_EQ(want.edge_samples, got.edge_samples) << "trial " << trial;
      EXPECT_EQ(want.sil_samples, got.sil_samples) << "trial " << trial;
      EXPECT_EQ(want.unusable, got.unusable) << "trial " << trial;
      EXPECT_EQ(want.edge_outside[0], got.edge_outside[0]) << "trial " << trial;
      EXPECT_EQ(want.edge_outside[1], got.edge_outside[1]) << "trial " << trial;
      EXPECT_EQ(want.grid_inside, got.grid_inside) << "trial " << trial;
      EXPECT_EQ(want.grid_outside, got.grid_outside) << "trial " << trial;
    }
  }
  // The scenes cover all three kinds of lane.
  EXPECT_GT(listed, 1000);
  EXPECT_GT(outside, 100);
  EXPECT_GT(unusable, 100);
}

TEST(Kernels, AngleVariantsAreBitIdentical) {
  if (cpu_x86_level() < 3) GTEST_SKIP() << "only one kernel variant runs on this CPU";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    double a[angles::kLanes], c[3][angles::kLanes], s[3][angles::kLanes];
    for (int i = 0; i < angles::kLanes; ++i) a[i] = std::ldexp(u(rng), trial % 20);  // up to 2^19
    EXPECT_TRUE(angles::isa_v2::cos_sin(a, c[0], s[0]));
    angles::isa_v3::cos_sin(a, c[1], s[1]);
    ASSERT_EQ(0, std::memcmp(c[0], c[1], sizeof c[0])) << "trial " << trial;
    ASSERT_EQ(0, std::memcmp(s[0], s[1], sizeof s[0])) << "trial " << trial;
    if (cpu_x86_level() >= 4) {
      angles::isa_v4::cos_sin(a, c[2], s[2]);
      ASSERT_EQ(0, std::memcmp(c[0], c[2], sizeof c[0])) << "trial " << trial;
      ASSERT_EQ(0, std::memcmp(s[0], s[2], sizeof s[0])) << "trial " << trial;
    }
  }
}
#endif

namespace {
// |x - exact| in units of the last place of the exact value (rounded to double).
double ulps(double x, long double exact) {
  const double e = std::fabs(static_cast<double>(exact));
  return static_cast<double>(std::fabs(x - exact) / (std::nextafter(e, INFINITY) - e));
}
}  // namespace

TEST(Kernels, AnglesAreAccurateAndSymmetric) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const double range : {0.7, 40.0, angles::kMaxAngle}) {
    double worst = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      double a[angles::kLanes], minus[angles::kLanes], c[angles::kLanes], s[angles::kLanes], cm[angles::kLanes],
          sm[angles::kLanes];
      for (int i = 0; i < angles::kLanes; ++i) a[i] = range * u(rng), minus[i] = -a[i];
      ASSERT_TRUE(angles::cos_sin(a, c, s));
      angles::cos_sin(minus, cm, sm);
      for (int i = 0; i < angles::kLanes; ++i) {
        worst = std::max({worst, ulps(c[i], std::cos(static_cast<long double>(a[i]))),
                          ulps(s[i], std::sin(static_cast<long double>(a[i])))});
        ASSERT_EQ(cm[i], c[i]) << a[i];  // even and odd, to the bit
        ASSERT_EQ(sm[i], -s[i]) << a[i];
      }
    }
    // fdlibm's kernels are within 1 ulp on [-pi/4, pi/4]; the reduced argument's rounding adds up to
    // about half an ulp, more for large angles.
    EXPECT_LT(worst, range < 1 ? 1.1 : range < 100 ? 1.5 : 2.5) << "angles up to " << range;
  }
  double a[angles::kLanes] = {}, c[angles::kLanes], s[angles::kLanes];
  ASSERT_TRUE(angles::cos_sin(a, c, s));
  EXPECT_EQ(1.0, c[0]);
  EXPECT_EQ(0.0, s[0]);
  for (const double bad : {2 * angles::kMaxAngle, -1e300, std::nan("")}) {
    a[5] = bad;
    EXPECT_FALSE(angles::cos_sin(a, c, s)) << bad;
  }
}

TEST(Kernels, SampleSumsMatchTheDirectSum) {
  std::mt19937_64 rng(9);
  const int W = 101, H = 77;  // odd sizes: the last pixel's word is not a whole aligned word
  std::vector<std::uint8_t> map(W * H);
  for (auto& v : map) v = static_cast<std::uint8_t>(rng());
  std::uniform_real_distribution<double> u(0, 1);
  // The paper's square (computed in the lanes), a table gathered per sample, and one whose costs are all
  // near the most a sample may cost (the lanes' 32-bit sums must spill in time).
  const SampleCost costs[] = {SampleCost::power(2.0), SampleCost::power(0.7), SampleCost::power(1e-3)};
  EXPECT_TRUE(costs[0].squared_miss);
  EXPECT_FALSE(costs[1].squared_miss);
  EXPECT_GT(costs[2].value[254], 64000u);
  for (int trial = 0; trial < 60; ++trial) {
    const SampleCost& cost = costs[trial % 3];
    // Every pass this CPU has: AVX-512 (level 4), AVX2 (3), scalar (2).
    SampleSums avx512(map.data(), W, cost, 4), avx2(map.data(), W, cost, 3), scalar(map.data(), W, cost, 2);
    std::uint64_t direct = 0;
    for (int line = 0; line < 300; ++line) {
      // A segment between two points inside the image, stepped in 16.16 fixed point.
      const double u0 = u(rng) * (W - 1), v0 = u(rng) * (H - 1), u1 = u(rng) * (W - 1), v1 = u(rng) * (H - 1);
      const int n = 1 + static_cast<int>(u(rng) * (line % 7 == 0 ? 5000 : 40));
      const auto U0 = static_cast<std::int32_t>(std::floor((u0 + 0.5) * 65536));
      const auto V0 = static_cast<std::int32_t>(std::floor((v0 + 0.5) * 65536));
      const auto dU = static_cast<std::int32_t>(std::floor((u1 - u0) / n * 65536));
      const auto dV = static_cast<std::int32_t>(std::floor((v1 - v0) / n * 65536));
      for (int k = 0; k < n; ++k) {
        const std::uint8_t v = map[((V0 + k * dV) >> 16) * W + ((U0 + k * dU) >> 16)];
        const std::uint32_t d = 255u - v;
        direct += trial % 3 == 0 ? d * d : cost.value[v];
      }
      for (SampleSums* s : {&avx512, &avx2, &scalar}) s->add_line(U0, V0, dU, dV, n);
    }
    ASSERT_EQ(direct, avx512.total());
    ASSERT_EQ(direct, avx2.total());
    ASSERT_EQ(direct, scalar.total());
  }
}
