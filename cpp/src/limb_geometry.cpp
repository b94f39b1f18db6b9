#include "swarmtrack/limb_geometry.hpp"

#include <cmath>

#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

constexpr int kLanes = LimbProjector::kLanes;

// Structure of arrays, one lane per limb: the loops below have no branches and no calls, so each
// vectorises as a whole.
struct Lanes {
  double x[3][kLanes], y[3][kLanes], z[3][kLanes], t[3][kLanes];  // limb axes and origin, camera frame
  double u[2][2][kLanes], v[2][2][kLanes];                        // [end][side] contour pixel
  double depth[2][kLanes];
  double ok[kLanes];  // 1 or 0
};

struct Projection {
  double fx, fy, cx, cy, alpha, k1, k2, p1, p2, k3, max_r2;
};

// Pixel of camera-frame point (X, Y, Z); ok becomes 0 when it is behind the camera or where the lens
// model folds back.
inline void project_point(const Projection& p, double X, double Y, double Z, double& u, double& v, double& ok) {
  const double iz = 1.0 / (Z >= Camera::kMinDepth ? Z : 1.0);
  const double x = X * iz, y = Y * iz;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
  const double xd = x * radial + 2 * p.p1 * x * y + p.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p.p1 * (r2 + 2 * y * y) + 2 * p.p2 * x * y;
  u = p.fx * (xd + p.alpha * yd) + p.cx;
  v = p.fy * yd + p.cy;
  ok = Z >= Camera::kMinDepth ? ok : 0.0;
  ok = r2 <= p.max_r2 ? ok : 0.0;
}

// One end of lane j's cone: its centre at distance s along the axis, its ellipse's semi-axes ae, be.
inline void contour_end(const Projection& p, Lanes& L, int j, int e, double s, double ae, double be, double& ok) {
  const double cx = L.t[0][j] + s * L.z[0][j], cy = L.t[1][j] + s * L.z[1][j], cz = L.t[2][j] + s * L.z[2][j];
  // Tangency of the viewing ray (the camera is at the origin) on the end ellipse (a cos t, b sin t):
  // (cos t, sin t) ~ (dy a, -dx b) with dx, dy the centre's coordinates along the limb's x and y.
  const double dx = L.x[0][j] * cx + L.x[1][j] * cy + L.x[2][j] * cz;
  const double dy = L.y[0][j] * cx + L.y[1][j] * cy + L.y[2][j] * cz;
  const double ct0 = dy * ae, st0 = -dx * be;
  const double n2 = ct0 * ct0 + st0 * st0;
  const double inv = 1.0 / std::sqrt(n2 > 0 ? n2 : 1.0);
  const double ct = n2 > 0 ? ct0 * inv : 1.0, st = n2 > 0 ? st0 * inv : 0.0;
  const double ox = ae * ct * L.x[0][j] + be * st * L.y[0][j];
  const double oy = ae * ct * L.x[1][j] + be * st * L.y[1][j];
  const double oz = ae * ct * L.x[2][j] + be * st * L.y[2][j];
  project_point(p, cx + ox, cy + oy, cz + oz, L.u[e][0][j], L.v[e][0][j], ok);
  project_point(p, cx - ox, cy - oy, cz - oz, L.u[e][1][j], L.v[e][1][j], ok);
  L.depth[e][j] = cz;
}

// Branch-free lane loop: vectorised over limbs in the AVX2 and AVX-512 clones.
SWARMTRACK_CLONES
void contour_lanes(const Projection& p, const double* length, const double* a0, const double* b0, const double* a1,
                   const double* b1, Lanes& L) {
  for (int j = 0; j < kLanes; ++j) {
    double ok = 1.0;
    contour_end(p, L, j, 0, 0.0, a0[j], b0[j], ok);
    contour_end(p, L, j, 1, length[j], a1[j], b1[j], ok);
    L.ok[j] = ok;
  }
}

}  // namespace

LimbProjector::LimbProjector(const BodyModel& model, const Camera& camera, double max_r2) {
  for (int l = 0; l < kLimbs; ++l) {
    const LimbShape& s = model.shape().limbs[l];
    length_[l] = model.cone_length(l);
    a_[0][l] = s.bottom_radius * s.x_scale, b_[0][l] = s.bottom_radius * s.y_scale;
    a_[1][l] = s.top_radius * s.x_scale, b_[1][l] = s.top_radius * s.y_scale;
  }
  const CameraParameters& p = camera.params();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R_[3 * r + c] = p.R(r, c);
    T_[r] = p.T[r];
  }
  fx_ = p.fx, fy_ = p.fy, cx_ = p.cx, cy_ = p.cy, alpha_ = p.alpha;
  k1_ = p.dist[0], k2_ = p.dist[1], p1_ = p.dist[2], p2_ = p.dist[3], k3_ = p.dist[4];
  max_r2_ = max_r2;
}

void LimbProjector::project(const Workspace& ws, LimbView* views) const {
  Lanes L{};  // the padding lanes stay zero (their results are ignored)
  for (int l = 0; l < kLimbs; ++l) {
    const RigidFrame& f = ws.limb[l];
    for (int r = 0; r < 3; ++r) {  // camera_from_limb = R_cam * world_from_limb
      const double r0 = R_[3 * r], r1 = R_[3 * r + 1], r2 = R_[3 * r + 2];
      L.x[r][l] = r0 * f.R(0, 0) + r1 * f.R(1, 0) + r2 * f.R(2, 0);
      L.y[r][l] = r0 * f.R(0, 1) + r1 * f.R(1, 1) + r2 * f.R(2, 1);
      L.z[r][l] = r0 * f.R(0, 2) + r1 * f.R(1, 2) + r2 * f.R(2, 2);
      L.t[r][l] = r0 * f.t[0] + r1 * f.t[1] + r2 * f.t[2] + T_[r];
    }
  }
  const Projection p{fx_, fy_, cx_, cy_, alpha_, k1_, k2_, p1_, p2_, k3_, max_r2_};
  contour_lanes(p, length_, a_[0], b_[0], a_[1], b_[1], L);
  for (int l = 0; l < kLimbs; ++l) {
    LimbView& v = views[l];
    v.a0u = L.u[0][0][l], v.a0v = L.v[0][0][l], v.a1u = L.u[0][1][l], v.a1v = L.v[0][1][l];
    v.b0u = L.u[1][0][l], v.b0v = L.v[1][0][l], v.b1u = L.u[1][1][l], v.b1v = L.v[1][1][l];
    v.depth_a = L.depth[0][l], v.depth_b = L.depth[1][l], v.mean_depth = 0.5 * (v.depth_a + v.depth_b);
    v.ok = L.ok[l] != 0.0;
  }
}

}  // namespace swarmtrack
