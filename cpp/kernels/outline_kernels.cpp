// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
// Loops over lanes without branches or calls (selects and sqrt only), so each one vectorises whole.
#include <cmath>

#include "swarmtrack/outline_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::outline::SWARMTRACK_ISA {
namespace {

constexpr double kMinDepth = 1.0;  // Camera::kMinDepth: nearer points count as behind the camera
constexpr double kFixedOne = 65536.0;

// Pixel of camera-frame point (X, Y, Z) under the plumb-bob model; ok becomes 0 when the point is behind
// the camera or where the lens model folds back.
// iz: 1 / Z (1 when Z is below kMinDepth).
inline void project(const Params& p, double X, double Y, double Z, double iz, double& u, double& v, double& ok) {
  const double x = X * iz, y = Y * iz;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
  const double xd = x * radial + 2 * p.p1 * x * y + p.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p.p1 * (r2 + 2 * y * y) + 2 * p.p2 * x * y;
  u = p.fx * (xd + p.alpha * yd) + p.cx;
  v = p.fy * yd + p.cy;
  ok = Z >= kMinDepth ? ok : 0.0;
  ok = r2 <= p.max_r2 ? ok : 0.0;
}

// The contour points of lane j's end ellipse at distance s along the axis, semi-axes a and b; X, Y, Z, t:
// the limb's axes and origin in camera coordinates.
inline void contour_end(const Params& p, const double* X, const double* Y, const double* Z, const double* t, Lanes& L,
                        int j, int e, double s, double a, double b, double& ok) {
  const double cx = t[0] + s * Z[0], cy = t[1] + s * Z[1], cz = t[2] + s * Z[2];
  // The viewing ray (from the camera at the origin) is tangent to the ellipse (a cos t, b sin t) where
  // (cos t, sin t) ~ (dy a, -dx b), dx and dy being the centre's coordinates along the limb's x and y.
  const double dx = X[0] * cx + X[1] * cy + X[2] * cz;
  const double dy = Y[0] * cx + Y[1] * cy + Y[2] * cz;
  const double ct0 = dy * a, st0 = -dx * b;
  const double n2 = ct0 * ct0 + st0 * st0;
  const double inv = 1.0 / std::sqrt(n2 > 0 ? n2 : 1.0);
  const double ct = n2 > 0 ? ct0 * inv : 1.0, st = n2 > 0 ? st0 * inv : 0.0;
  const double ox = a * ct * X[0] + b * st * Y[0];
  const double oy = a * ct * X[1] + b * st * Y[1];
  const double oz = a * ct * X[2] + b * st * Y[2];
  // One division for both points' 1 / Z (the divider is the bottleneck of this loop).
  const double z0 = cz + oz, z1 = cz - oz;
  const double s0 = z0 >= kMinDepth ? z0 : 1.0, s1 = z1 >= kMinDepth ? z1 : 1.0;
  const double inv01 = 1.0 / (s0 * s1);
  project(p, cx + ox, cy + oy, z0, s1 * inv01, L.u[e][0][j], L.v[e][0][j], ok);
  project(p, cx - ox, cy - oy, z1, s0 * inv01, L.u[e][1][j], L.v[e][1][j], ok);
  L.depth[e][j] = cz;
}

// Samples on a length at one per step (inv_step = 1 / step): at least one, at most cap.
inline double capped_count(double length, double inv_step, double cap) {
  const double n = std::ceil(length * inv_step);
  return n < 1 ? 1.0 : (n > cap ? cap : n);
}

// Inside the image with a margin for the fixed-point steps: a line between two such points needs no
// per-sample bounds check. 1 or 0.
inline double inside(const Params& p, double u, double v) {
  constexpr double margin = 0.01;
  double in = u >= -0.5 + margin ? 1.0 : 0.0;
  in = v >= -0.5 + margin ? in : 0.0;
  in = u < p.width - 0.5 - margin ? in : 0.0;
  return v < p.height - 0.5 - margin ? in : 0.0;
}

// 16.16 fixed point of the first sample (the centre of the first step) and of the step, as integral
// doubles: F = floor((x + step / 2 + 1/2) 2^16), dF = floor(step 2^16 + 1/2); pixel = F >> 16.
inline double fixed_start(double x, double step) { return std::floor((x + 0.5 * step + 0.5) * kFixedOne); }
inline double fixed_step(double step) { return std::floor(step * kFixedOne + 0.5); }

}  // namespace

// __restrict: the parameters, frames and lanes never alias, so values stay in registers.
void outline(const Params& __restrict p, const Frames& __restrict F, Lanes& __restrict L) {
  for (int j = 0; j < kLanes; ++j) {
    // camera_from_limb = R_cam world_from_limb: columns X, Y, Z and origin t.
    double X[3], Y[3], Z[3], t[3];
    for (int r = 0; r < 3; ++r) {
      const double r0 = p.R[3 * r], r1 = p.R[3 * r + 1], r2 = p.R[3 * r + 2];
      X[r] = r0 * F.R[0][j] + r1 * F.R[3][j] + r2 * F.R[6][j];
      Y[r] = r0 * F.R[1][j] + r1 * F.R[4][j] + r2 * F.R[7][j];
      Z[r] = r0 * F.R[2][j] + r1 * F.R[5][j] + r2 * F.R[8][j];
      t[r] = r0 * F.t[0][j] + r1 * F.t[1][j] + r2 * F.t[2][j] + p.T[r];
    }
    double ok = 1.0;
    contour_end(p, X, Y, Z, t, L, j, 0, 0.0, p.a0[j], p.b0[j], ok);
    contour_end(p, X, Y, Z, t, L, j, 1, p.length[j], p.a1[j], p.b1[j], ok);
    L.ok[j] = ok;
  }
  for (int j = 0; j < kLanes; ++j) {
    for (int side = 0; side < 2; ++side) {  // from the bottom contour point to the top one
      const double u0 = L.u[0][side][j], v0 = L.v[0][side][j], u1 = L.u[1][side][j], v1 = L.v[1][side][j];
      const double du = u1 - u0, dv = v1 - v0;
      const double n = capped_count(std::sqrt(du * du + dv * dv), p.inv_edge_step, p.cap);
      const double inv_n = 1.0 / n;
      const double su = du * inv_n, sv = dv * inv_n;
      L.edge_n[side][j] = n;
      L.edge_u0[side][j] = fixed_start(u0, su), L.edge_v0[side][j] = fixed_start(v0, sv);
      L.edge_du[side][j] = fixed_step(su), L.edge_dv[side][j] = fixed_step(sv);
      L.edge_inside[side][j] = inside(p, u0, v0) * inside(p, u1, v1);
    }
  }
  for (int j = 0; j < kLanes; ++j) {
    const double a0u = L.u[0][0][j], a0v = L.v[0][0][j], a1u = L.u[0][1][j], a1v = L.v[0][1][j];
    const double b0u = L.u[1][0][j], b0v = L.v[1][0][j], b1u = L.u[1][1][j], b1v = L.v[1][1][j];
    const double mu = 0.5 * (b0u + b1u - a0u - a1u), mv = 0.5 * (b0v + b1v - a0v - a1v);
    const double wa = std::sqrt((a0u - a1u) * (a0u - a1u) + (a0v - a1v) * (a0v - a1v));
    const double wb = std::sqrt((b0u - b1u) * (b0u - b1u) + (b0v - b1v) * (b0v - b1v));
    const double na = capped_count(std::sqrt(mu * mu + mv * mv), p.inv_grid_step, p.cap);
    const double nw = capped_count(0.5 * (wa + wb), p.inv_grid_step, p.cap);
    L.grid_na[j] = na, L.grid_nw[j] = nw, L.grid_inv_na[j] = 1.0 / na, L.grid_inv_nw[j] = 1.0 / nw;
    L.grid_inside[j] = L.edge_inside[0][j] * L.edge_inside[1][j];
  }
}

namespace {
// Restrict-qualified parameters (not pointers into one struct) let the compiler gather per-limb values.
void column_lines(int count, const std::int32_t* __restrict limb, const std::int32_t* __restrict column,
                  const double* __restrict inv_nw, const double* __restrict inv_na, const double* __restrict a0u,
                  const double* __restrict a0v, const double* __restrict a1u, const double* __restrict a1v,
                  const double* __restrict b0u, const double* __restrict b0v, const double* __restrict b1u,
                  const double* __restrict b1v, double* __restrict u0, double* __restrict v0, double* __restrict du,
                  double* __restrict dv) {
  for (int c = 0; c < count; ++c) {
    const int l = limb[c];
    const double s = (column[c] + 0.5) * inv_nw[l];
    const double bu = a0u[l] + s * (a1u[l] - a0u[l]), bv = a0v[l] + s * (a1v[l] - a0v[l]);
    const double tu = b0u[l] + s * (b1u[l] - b0u[l]), tv = b0v[l] + s * (b1v[l] - b0v[l]);
    const double su = (tu - bu) * inv_na[l], sv = (tv - bv) * inv_na[l];
    u0[c] = fixed_start(bu, su), v0[c] = fixed_start(bv, sv);
    du[c] = fixed_step(su), dv[c] = fixed_step(sv);
  }
}
}  // namespace

// Column j of a limb runs along it at s = (j + 0.5) / nw across it, from the bottom edge (A0 -> A1) to
// the top edge (B0 -> B1), with na samples.
void columns(const Lanes& L, const Columns& C) {
  column_lines(C.count, C.limb, C.j, L.grid_inv_nw, L.grid_inv_na, L.u[0][0], L.v[0][0], L.u[0][1], L.v[0][1], L.u[1][0],
               L.v[1][0], L.u[1][1], L.v[1][1], C.u0, C.v0, C.du, C.dv);
}

}  // namespace swarmtrack::outline::SWARMTRACK_ISA
