// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
// Loops over lanes without branches or calls (selects and sqrt only), so each one vectorises whole.
#include <algorithm>
#include <cmath>

#ifdef __AVX512F__  // the x86-64-v4 build: grid_lines uses AVX-512 permutes
// GCC 12's AVX-512 headers trip its own uninitialised-value warnings (_mm512_undefined_*).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif

#include "swarmtrack/outline_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::outline::SWARMTRACK_ISA {
namespace {

constexpr float kMinDepth = 1.0f;  // Camera::kMinDepth: nearer points count as behind the camera
constexpr float kFixedOne = 65536.0f;

// Pixel of camera-frame point (X, Y, Z) under lane j's plumb-bob model; ok becomes 0 when the point is
// behind the camera or where the lens model folds back.
// iz: 1 / Z (1 when Z is below kMinDepth).
inline void project(const Params& p, int j, float X, float Y, float Z, float iz, float& u, float& v, float& ok) {
  const float x = X * iz, y = Y * iz;
  const float r2 = x * x + y * y;
  const float radial = 1.0f + r2 * (p.k1[j] + r2 * (p.k2[j] + r2 * p.k3[j]));
  const float xd = x * radial + 2.0f * p.p1[j] * x * y + p.p2[j] * (r2 + 2.0f * x * x);
  const float yd = y * radial + p.p1[j] * (r2 + 2.0f * y * y) + 2.0f * p.p2[j] * x * y;
  u = p.fx[j] * (xd + p.alpha[j] * yd) + p.cx[j];
  v = p.fy[j] * yd + p.cy[j];
  ok = Z >= kMinDepth ? ok : 0.0f;
  ok = r2 <= p.max_r2[j] ? ok : 0.0f;
}

// The contour points of lane j's end ellipse at distance s along the axis, semi-axes a and b; X, Y, Z, t:
// the limb's axes and origin in camera coordinates.
inline void contour_end(const Params& p, const float* X, const float* Y, const float* Z, const float* t, Lanes& L,
                        int j, int e, float s, float a, float b, float& ok) {
  const float cx = t[0] + s * Z[0], cy = t[1] + s * Z[1], cz = t[2] + s * Z[2];
  // The viewing ray (from the camera at the origin) is tangent to the ellipse (a cos t, b sin t) where
  // (cos t, sin t) ~ (dy a, -dx b), dx and dy being the centre's coordinates along the limb's x and y.
  const float dx = X[0] * cx + X[1] * cy + X[2] * cz;
  const float dy = Y[0] * cx + Y[1] * cy + Y[2] * cz;
  const float ct0 = dy * a, st0 = -dx * b;
  const float n2 = ct0 * ct0 + st0 * st0;
  const float inv = 1.0f / std::sqrt(n2 > 0 ? n2 : 1.0f);
  const float ct = n2 > 0 ? ct0 * inv : 1.0f, st = n2 > 0 ? st0 * inv : 0.0f;
  const float ox = a * ct * X[0] + b * st * Y[0];
  const float oy = a * ct * X[1] + b * st * Y[1];
  const float oz = a * ct * X[2] + b * st * Y[2];
  // One division for both points' 1 / Z (the divider is the bottleneck of this loop).
  const float z0 = cz + oz, z1 = cz - oz;
  const float s0 = z0 >= kMinDepth ? z0 : 1.0f, s1 = z1 >= kMinDepth ? z1 : 1.0f;
  const float inv01 = 1.0f / (s0 * s1);
  project(p, j, cx + ox, cy + oy, z0, s1 * inv01, L.u[e][0][j], L.v[e][0][j], ok);
  project(p, j, cx - ox, cy - oy, z1, s0 * inv01, L.u[e][1][j], L.v[e][1][j], ok);
  L.depth[e][j] = cz;
}

// Samples on a length at one per step (inv_step = 1 / step): at least one, at most cap.
inline float capped_count(float length, float inv_step, float cap) {
  const float n = std::ceil(length * inv_step);
  return n < 1 ? 1.0f : (n > cap ? cap : n);
}

// Inside lane j's image with a margin for the fixed-point steps: a line between two such points needs no
// per-sample bounds check. 1 or 0.
inline float inside(const Params& p, int j, float u, float v) {
  constexpr float margin = 0.01f;
  float in = u >= -0.5f + margin ? 1.0f : 0.0f;
  in = v >= -0.5f + margin ? in : 0.0f;
  in = u < p.width[j] - 0.5f - margin ? in : 0.0f;
  return v < p.height[j] - 0.5f - margin ? in : 0.0f;
}

// 16.16 fixed point of the first sample (the centre of the first step) and of the step, as integral
// floats: F = floor((x + step / 2 + 1/2) 2^16), dF = floor(step 2^16 + 1/2); pixel = F >> 16.
inline float fixed_start(float x, float step) { return std::floor((x + 0.5f * step + 0.5f) * kFixedOne); }
inline float fixed_step(float step) { return std::floor(step * kFixedOne + 0.5f); }

}  // namespace

// __restrict: the parameters, frames and lanes never alias, so values stay in registers.
void outline(const Params& __restrict p, const Frames& __restrict F, Lanes& __restrict L) {
  const int lanes = p.lanes / kLaneGroup * kLaneGroup;  // whole vectors of 8: no scalar epilogue
  for (int j = 0; j < lanes; ++j) {
    // camera_from_limb = R_cam world_from_limb: columns X, Y, Z and origin t.
    float X[3], Y[3], Z[3], t[3];
    for (int r = 0; r < 3; ++r) {
      const float r0 = p.R[3 * r][j], r1 = p.R[3 * r + 1][j], r2 = p.R[3 * r + 2][j];
      X[r] = r0 * F.R[0][j] + r1 * F.R[3][j] + r2 * F.R[6][j];
      Y[r] = r0 * F.R[1][j] + r1 * F.R[4][j] + r2 * F.R[7][j];
      Z[r] = r0 * F.R[2][j] + r1 * F.R[5][j] + r2 * F.R[8][j];
      t[r] = r0 * F.t[0][j] + r1 * F.t[1][j] + r2 * F.t[2][j] + p.T[r][j];
    }
    float ok = 1.0f;
    contour_end(p, X, Y, Z, t, L, j, 0, 0.0f, p.a0[j], p.b0[j], ok);
    contour_end(p, X, Y, Z, t, L, j, 1, p.length[j], p.a1[j], p.b1[j], ok);
    L.ok[j] = ok;
  }
  for (int j = 0; j < lanes; ++j) {
    for (int side = 0; side < 2; ++side) {  // from the bottom contour point to the top one
      const float u0 = L.u[0][side][j], v0 = L.v[0][side][j], u1 = L.u[1][side][j], v1 = L.v[1][side][j];
      const float du = u1 - u0, dv = v1 - v0;
      const float n = capped_count(std::sqrt(du * du + dv * dv), p.inv_edge_step[j], p.cap[j]);
      const float inv_n = 1.0f / n;
      const float su = du * inv_n, sv = dv * inv_n;
      L.edge_n[side][j] = n;
      L.edge_u0[side][j] = fixed_start(u0, su), L.edge_v0[side][j] = fixed_start(v0, sv);
      L.edge_du[side][j] = fixed_step(su), L.edge_dv[side][j] = fixed_step(sv);
      L.edge_inside[side][j] = inside(p, j, u0, v0) * inside(p, j, u1, v1);
    }
  }
  for (int j = 0; j < lanes; ++j) {
    const float a0u = L.u[0][0][j], a0v = L.v[0][0][j], a1u = L.u[0][1][j], a1v = L.v[0][1][j];
    const float b0u = L.u[1][0][j], b0v = L.v[1][0][j], b1u = L.u[1][1][j], b1v = L.v[1][1][j];
    const float mu = 0.5f * (b0u + b1u - a0u - a1u), mv = 0.5f * (b0v + b1v - a0v - a1v);
    const float wa = std::sqrt((a0u - a1u) * (a0u - a1u) + (a0v - a1v) * (a0v - a1v));
    const float wb = std::sqrt((b0u - b1u) * (b0u - b1u) + (b0v - b1v) * (b0v - b1v));
    const float na = capped_count(std::sqrt(mu * mu + mv * mv), p.inv_grid_step[j], p.cap[j]);
    const float nw = capped_count(0.5f * (wa + wb), p.inv_grid_step[j], p.cap[j]);
    L.grid_na[j] = na, L.grid_nw[j] = nw, L.grid_inv_na[j] = 1.0f / na, L.grid_inv_nw[j] = 1.0f / nw;
    L.grid_inside[j] = L.edge_inside[0][j] * L.edge_inside[1][j];
  }
}

namespace {
// The 16.16 line of the grid column at s (0 to 1) across a limb with corners A0, A1 (bottom) and B0, B1
// (top): from the bottom edge A0 -> A1 to the top edge B0 -> B1, inv_na = 1 / its sample count.
inline void column_line(float s, float inv_na, float a0u, float a0v, float a1u, float a1v, float b0u,
                        float b0v, float b1u, float b1v, float& u0, float& v0, float& du, float& dv) {
  const float bu = a0u + s * (a1u - a0u), bv = a0v + s * (a1v - a0v);
  const float tu = b0u + s * (b1u - b0u), tv = b0v + s * (b1v - b0v);
  const float su = (tu - bu) * inv_na, sv = (tv - bv) * inv_na;
  u0 = fixed_start(bu, su), v0 = fixed_start(bv, sv);
  du = fixed_step(su), dv = fixed_step(sv);
}

// Restrict-qualified parameters (not pointers into one struct) let the compiler gather per-limb values.
void column_lines(int count, const std::int32_t* __restrict limb, const std::int32_t* __restrict column,
                  const float* __restrict inv_nw, const float* __restrict inv_na, const float* __restrict a0u,
                  const float* __restrict a0v, const float* __restrict a1u, const float* __restrict a1v,
                  const float* __restrict b0u, const float* __restrict b0v, const float* __restrict b1u,
                  const float* __restrict b1v, float* __restrict u0, float* __restrict v0, float* __restrict du,
                  float* __restrict dv) {
  for (int c = 0; c < count; ++c) {
    const int l = limb[c];
    column_line((column[c] + 0.5f) * inv_nw[l], inv_na[l], a0u[l], a0v[l], a1u[l], a1v[l], b0u[l], b0v[l], b1u[l],
                b1v[l], u0[c], v0[c], du[c], dv[c]);
  }
}
}  // namespace

// Column j of a limb runs along it at s = (j + 0.5) / nw across it, from the bottom edge (A0 -> A1) to
// the top edge (B0 -> B1), with na samples.
void columns(const Lanes& L, const Columns& C) {
  column_lines(C.count, C.limb, C.j, L.grid_inv_nw, L.grid_inv_na, L.u[0][0], L.v[0][0], L.u[0][1], L.v[0][1], L.u[1][0],
               L.v[1][0], L.u[1][1], L.v[1][1], C.u0, C.v0, C.du, C.dv);
}

namespace {
// Per lane, its columns in groups of 8 (one or more vectors of floats): the lane's values are broadcast.
// A group past the grid's end repeats its last column in the spare slots (finite values, not copied out).
int grid_lines_by_lane(const Lanes& __restrict L, int last, GridCursor& at, const LineSlots& out, int room) {
  constexpr int kGroup = 8;
  int count = 0, l = at.lane, j0 = at.j;  // locals: the stores through out cannot change them
  for (; l < last; ++l, j0 = 0) {
    if (L.ok[l] == 0 || L.grid_inside[l] == 0) continue;
    const int nw = static_cast<int>(L.grid_nw[l]);
    const auto na = static_cast<std::int32_t>(L.grid_na[l]);
    const float inv_nw = L.grid_inv_nw[l], inv_na = L.grid_inv_na[l];
    const float a0u = L.u[0][0][l], a0v = L.v[0][0][l], a1u = L.u[0][1][l], a1v = L.v[0][1][l];
    const float b0u = L.u[1][0][l], b0v = L.v[1][0][l], b1u = L.u[1][1][l], b1v = L.v[1][1][l];
    for (; j0 < nw; j0 += kGroup) {
      const int take = std::min({kGroup, nw - j0, room - count});
      if (take <= 0) {
        at = {l, j0};
        return count;
      }
      std::int32_t g[4][kGroup];
#pragma GCC unroll 1  // left whole, the loop is vectorised; unrolled first, it stays scalar
      for (int k = 0; k < kGroup; ++k) {
        const int j = j0 + k < nw ? j0 + k : nw - 1;
        float fu0, fv0, fdu, fdv;
        column_line((j + 0.5f) * inv_nw, inv_na, a0u, a0v, a1u, a1v, b0u, b0v, b1u, b1v, fu0, fv0, fdu, fdv);
        // Inside the image (width and height below 2^15), the 16.16 values fit in 32 bits.
        g[0][k] = static_cast<std::int32_t>(fu0), g[1][k] = static_cast<std::int32_t>(fv0);
        g[2][k] = static_cast<std::int32_t>(fdu), g[3][k] = static_cast<std::int32_t>(fdv);
      }
      for (int k = 0; k < take; ++k)
        out.u0[count + k] = g[0][k], out.v0[count + k] = g[1][k], out.du[count + k] = g[2][k],
        out.dv[count + k] = g[3][k], out.n[count + k] = na;
      count += take;
      if (take < kGroup && j0 + take < nw) {  // out of room inside the group
        at = {l, j0 + take};
        return count;
      }
    }
  }
  at = {l, 0};
  return count;
}

#ifdef __AVX512F__
// AVX-512 (x86-64-v4): the columns of all lanes packed densely, 16 per vector, whatever each grid's
// width (most have 2-4 columns, so one group per lane would leave most of the vector idle). Each
// column's lane values are picked from registers holding up to 32 lanes (two-source permutes). The same
// operations in the same order as column_line: bit-identical to the other levels.
int grid_lines_packed(const Lanes& __restrict L, int last, GridCursor& at, const LineSlots& out, int room) {
  constexpr int kMax = 256;  // columns per call
  alignas(64) std::int32_t pair_lane[kMax + 16], pair_j[kMax + 16];
  if (room > kMax) room = kMax;
  const int first = at.lane;
  int count = 0, l = at.lane, j0 = at.j;
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  // Up to 16 lanes from their first column, all fitting in room (the usual call: one camera): each
  // column's lane and index come from the grids' running column counts, in registers.
  bool scanned = false;
  __m512i starts = _mm512_setzero_si512();  // per lane: its first column's position in the output
  alignas(64) std::int32_t ends[16];        // and its last one's, plus one
  if (at.j == 0 && last - first <= 16) {
    const __mmask16 m = static_cast<__mmask16>((1u << (last - first)) - 1);
    const __m512 zero = _mm512_setzero_ps();
    const __mmask16 ok = _mm512_mask_cmp_ps_mask(m, _mm512_maskz_loadu_ps(m, L.ok + first), zero, _CMP_NEQ_UQ);
    const __mmask16 use = _mm512_mask_cmp_ps_mask(ok, _mm512_maskz_loadu_ps(m, L.grid_inside + first), zero, _CMP_NEQ_UQ);
    const __m512i nw = _mm512_maskz_cvttps_epi32(use, _mm512_maskz_loadu_ps(m, L.grid_nw + first));
    const __m512i none = _mm512_setzero_si512();
    __m512i end = nw;  // inclusive running sum: shifted up by 1, 2, 4 and 8 lanes and added
    end = _mm512_add_epi32(end, _mm512_alignr_epi32(end, none, 15));
    end = _mm512_add_epi32(end, _mm512_alignr_epi32(end, none, 14));
    end = _mm512_add_epi32(end, _mm512_alignr_epi32(end, none, 12));
    end = _mm512_add_epi32(end, _mm512_alignr_epi32(end, none, 8));
    starts = _mm512_sub_epi32(end, nw);
    _mm512_store_si512(ends, end);
    scanned = ends[15] <= room;
  }
  if (scanned) {
    count = ends[15], l = last, j0 = 0;
    goto full;
  }
  for (; l < last; ++l, j0 = 0) {
    if (L.ok[l] == 0 || L.grid_inside[l] == 0) continue;
    const int nw = static_cast<int>(L.grid_nw[l]);
    for (; j0 < nw; j0 += 16) {
      const int take = std::min({16, nw - j0, room - count});
      if (take <= 0) goto full;
      _mm512_storeu_si512(pair_lane + count, _mm512_set1_epi32(l - first));
      _mm512_storeu_si512(pair_j + count, _mm512_add_epi32(iota, _mm512_set1_epi32(j0)));
      count += take;
      if (take < 16 && j0 + take < nw) {
        j0 += take;
        goto full;
      }
    }
  }
  j0 = 0;
full:
  at = {l, j0};
  // Lanes first .. first + 31 (only those below last are ever picked).
  const int lanes = last - first;
  const __mmask16 m_lo = static_cast<__mmask16>(lanes >= 16 ? 0xFFFF : (1u << lanes) - 1);
  const __mmask16 m_hi = static_cast<__mmask16>(lanes >= 32 ? 0xFFFF : lanes <= 16 ? 0 : (1u << (lanes - 16)) - 1);
  struct Pair {
    __m512 lo, hi;
  };
  auto load = [&](const float* p) { return Pair{_mm512_maskz_loadu_ps(m_lo, p + first), _mm512_maskz_loadu_ps(m_hi, p + first + 16)}; };
  const Pair inv_nw = load(L.grid_inv_nw), inv_na = load(L.grid_inv_na), na = load(L.grid_na);
  const Pair a0u = load(L.u[0][0]), a0v = load(L.v[0][0]), a1u = load(L.u[0][1]), a1v = load(L.v[0][1]);
  const Pair b0u = load(L.u[1][0]), b0v = load(L.v[1][0]), b1u = load(L.u[1][1]), b1v = load(L.v[1][1]);
  const __m512 half = _mm512_set1_ps(0.5f), one = _mm512_set1_ps(kFixedOne);
  constexpr int kFloor = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
  auto fixed_start_v = [&](__m512 x, __m512 step) {  // fixed_start: floor((x + step / 2 + 1/2) 2^16)
    return _mm512_roundscale_ps(_mm512_mul_ps(_mm512_add_ps(_mm512_add_ps(x, _mm512_mul_ps(half, step)), half), one), kFloor);
  };
  auto fixed_step_v = [&](__m512 step) {  // fixed_step: floor(step 2^16 + 1/2)
    return _mm512_roundscale_ps(_mm512_add_ps(_mm512_mul_ps(step, one), half), kFloor);
  };
  for (int c = 0; c < count; c += 16) {
    const __mmask16 m = static_cast<__mmask16>(count - c >= 16 ? 0xFFFF : (1u << (count - c)) - 1);
    __m512i idx, jj;
    if (scanned) {
      const __m512i column = _mm512_add_epi32(iota, _mm512_set1_epi32(c));
      idx = _mm512_setzero_si512();
      for (int k = 0; k < last - first; ++k)  // the column's lane: how many grids end at or before it
        idx = _mm512_mask_sub_epi32(idx, _mm512_cmple_epi32_mask(_mm512_set1_epi32(ends[k]), column), idx, _mm512_set1_epi32(-1));
      jj = _mm512_sub_epi32(column, _mm512_permutexvar_epi32(idx, starts));
    } else {
      idx = _mm512_load_si512(pair_lane + c), jj = _mm512_load_si512(pair_j + c);
    }
    auto pick = [&](const Pair& p) { return _mm512_permutex2var_ps(p.lo, idx, p.hi); };
    const __m512 j = _mm512_cvtepi32_ps(jj);
    const __m512 s = _mm512_mul_ps(_mm512_add_ps(j, half), pick(inv_nw));
    const __m512 A0u = pick(a0u), A0v = pick(a0v), B0u = pick(b0u), B0v = pick(b0v);
    const __m512 bu = _mm512_add_ps(A0u, _mm512_mul_ps(s, _mm512_sub_ps(pick(a1u), A0u)));
    const __m512 bv = _mm512_add_ps(A0v, _mm512_mul_ps(s, _mm512_sub_ps(pick(a1v), A0v)));
    const __m512 tu = _mm512_add_ps(B0u, _mm512_mul_ps(s, _mm512_sub_ps(pick(b1u), B0u)));
    const __m512 tv = _mm512_add_ps(B0v, _mm512_mul_ps(s, _mm512_sub_ps(pick(b1v), B0v)));
    const __m512 ina = pick(inv_na);
    const __m512 su = _mm512_mul_ps(_mm512_sub_ps(tu, bu), ina), sv = _mm512_mul_ps(_mm512_sub_ps(tv, bv), ina);
    _mm512_mask_storeu_epi32(out.u0 + c, m, _mm512_cvttps_epi32(fixed_start_v(bu, su)));
    _mm512_mask_storeu_epi32(out.v0 + c, m, _mm512_cvttps_epi32(fixed_start_v(bv, sv)));
    _mm512_mask_storeu_epi32(out.du + c, m, _mm512_cvttps_epi32(fixed_step_v(su)));
    _mm512_mask_storeu_epi32(out.dv + c, m, _mm512_cvttps_epi32(fixed_step_v(sv)));
    _mm512_mask_storeu_epi32(out.n + c, m, _mm512_cvttps_epi32(pick(na)));
  }
  return count;
}
#endif
}  // namespace

// The lines' fixed-point values are integral floats, converted to int32: inside the image (sides below 2^15)
// they fit.
CameraListing list_camera(const Lanes& __restrict L, int base, bool edges, const LineSlots& out) {
  CameraListing c;
#ifdef __AVX512F__  // one vector for the camera's 10 lanes; each field's listed lanes compressed, stored whole
  constexpr __mmask16 kCamera = (1u << kLimbLanes) - 1;
  const __m512 zero = _mm512_setzero_ps();
  auto load = [&](const float* p) { return _mm512_maskz_loadu_ps(kCamera, p + base); };
  const __mmask16 ok = _mm512_mask_cmp_ps_mask(kCamera, load(L.ok), zero, _CMP_NEQ_UQ);
  c.unusable = kCamera & ~ok;
  if (edges) {
    // Per limb its two lines, side 0 then side 1 (the order of the scalar loop): each field's two sides
    // interleaved, lanes 0-7 in one vector, 8-9 in another, then compressed.
    const __m512i lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
    const __m512i hi = _mm512_add_epi32(lo, _mm512_set1_epi32(8));
    __mmask16 in[2];
    __m512i n[2];
    for (int side = 0; side < 2; ++side) {
      n[side] = _mm512_cvttps_epi32(load(L.edge_n[side]));
      c.edge_samples += _mm512_mask_reduce_add_epi32(ok, n[side]);
      in[side] = _mm512_mask_cmp_ps_mask(ok, load(L.edge_inside[side]), zero, _CMP_NEQ_UQ);
      c.edge_outside[side] = ok & ~in[side];
    }
    const unsigned both = _pdep_u32(in[0], 0x55555555u) | _pdep_u32(in[1], 0xAAAAAAAAu);
    const __mmask16 in_lo = static_cast<__mmask16>(both), in_hi = static_cast<__mmask16>(both >> 16);
    const int n_lo = __builtin_popcount(in_lo);
    auto put = [&](std::int32_t* to, __m512i side0, __m512i side1) {
      _mm512_storeu_si512(to, _mm512_maskz_compress_epi32(in_lo, _mm512_permutex2var_epi32(side0, lo, side1)));
      _mm512_storeu_si512(to + n_lo, _mm512_maskz_compress_epi32(in_hi, _mm512_permutex2var_epi32(side0, hi, side1)));
    };
    auto put_field = [&](std::int32_t* to, const float (&f)[2][kLaneSlots]) {
      put(to, _mm512_cvttps_epi32(load(f[0])), _mm512_cvttps_epi32(load(f[1])));
    };
    put_field(out.u0, L.edge_u0), put_field(out.v0, L.edge_v0), put_field(out.du, L.edge_du), put_field(out.dv, L.edge_dv);
    put(out.n, n[0], n[1]);
    c.edge_lines = n_lo + __builtin_popcount(in_hi);
  }
  const __m512i grid = _mm512_mullo_epi32(_mm512_cvttps_epi32(load(L.grid_na)), _mm512_cvttps_epi32(load(L.grid_nw)));
  c.sil_samples = _mm512_mask_reduce_add_epi32(ok, grid);
  c.grid_inside = _mm512_mask_cmp_ps_mask(ok, load(L.grid_inside), zero, _CMP_NEQ_UQ);
  c.grid_outside = ok & ~c.grid_inside;
#else
  for (int l = 0; edges && l < kLimbLanes; ++l)
    for (int side = 0; side < 2; ++side) {
      const int j = base + l;
      if (L.ok[j] == 0) continue;
      const auto n = static_cast<std::int32_t>(L.edge_n[side][j]);
      c.edge_samples += n;
      if (L.edge_inside[side][j] == 0) {
        c.edge_outside[side] |= 1u << l;
        continue;
      }
      out.u0[c.edge_lines] = static_cast<std::int32_t>(L.edge_u0[side][j]);
      out.v0[c.edge_lines] = static_cast<std::int32_t>(L.edge_v0[side][j]);
      out.du[c.edge_lines] = static_cast<std::int32_t>(L.edge_du[side][j]);
      out.dv[c.edge_lines] = static_cast<std::int32_t>(L.edge_dv[side][j]);
      out.n[c.edge_lines++] = n;
    }
  for (int l = 0; l < kLimbLanes; ++l) {
    const int j = base + l;
    if (L.ok[j] == 0) {
      c.unusable |= 1u << l;
      continue;
    }
    c.sil_samples += static_cast<int>(L.grid_na[j]) * static_cast<int>(L.grid_nw[j]);
    (L.grid_inside[j] != 0 ? c.grid_inside : c.grid_outside) |= 1u << l;
  }
#endif
  return c;
}

int grid_lines(const Lanes& L, int last, GridCursor& at, const LineSlots& out, int room) {
#ifdef __AVX512F__
  if (last - at.lane <= 32) return grid_lines_packed(L, last, at, out, room);
#endif
  return grid_lines_by_lane(L, last, at, out, room);
}

}  // namespace swarmtrack::outline::SWARMTRACK_ISA
