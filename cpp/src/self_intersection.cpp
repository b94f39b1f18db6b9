// The self-intersection test of the hard prior: segment distances and the limb pair test (and eight poses
// at once through the per-level kernel, cpp/kernels/self_intersection_kernels.cpp).
#include "swarmtrack/body_model.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "body_model_internal.hpp"
#include "swarmtrack/kernel_dispatch.hpp"

namespace swarmtrack {
namespace {

using Eigen::Vector3d;
using body_internal::along_z;
using body_internal::kMinLanes;

static_assert(sizeof(Workspace) == self_intersection_kernels::kWorkspaceDoubles * sizeof(double),
              "the kernels read a Workspace as a plain array of doubles");
static_assert(self_intersection_kernels::kMaxPairs >= kLimbs * (kLimbs - 1) / 2, "room for every tested pair");

}  // namespace

double segment_distance_squared(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                                const Vector3d& q1, double& s, double& t) {
  // Minimise |p0 + s u - q0 - t v|^2 over the unit square (convex quadratic).
  const Vector3d u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), d = u.dot(w), e = v.dot(w);
  const double denom = a * c - b * b;
  constexpr double eps = 1e-12;
  if (a <= eps && c <= eps) {
    s = t = 0;
  } else if (a <= eps) {
    s = 0;
    t = std::clamp(e / c, 0.0, 1.0);
  } else if (c <= eps) {
    t = 0;
    s = std::clamp(-d / a, 0.0, 1.0);
  } else {
    // Unconstrained minimum on the line pair (s = 0 when parallel), then clamp each in turn.
    s = denom > eps * a * c ? std::clamp((b * e - c * d) / denom, 0.0, 1.0) : 0.0;
    t = (b * s + e) / c;
    if (t < 0) {
      t = 0;
      s = std::clamp(-d / a, 0.0, 1.0);
    } else if (t > 1) {
      t = 1;
      s = std::clamp((b - d) / a, 0.0, 1.0);
    }
  }
  return (w + s * u - t * v).squaredNorm();
}

namespace {
// Boxes that miss each other by more than kMargin prove the segments' distance exceeds the largest
// possible reach, far beyond rounding (mm, coordinates below 1e5), so skipping such pairs gives exactly
// the full test's answer.
constexpr double kMargin = 1.0;  // mm
// How much limb l's axis box grows on every side: its largest radius and half the margin.
double box_growth(const BodyModel& model, int l) {
  return std::max(model.inner_radius(l, 0), model.inner_radius(l, 1)) + 0.5 * kMargin;
}
// The exact test of limbs i and j, axis segments [pi, ei] and [pj, ej]: closer than their radii there.
bool limbs_touch(const BodyModel& model, int i, int j, const Vector3d& pi, const Vector3d& ei, const Vector3d& pj,
                 const Vector3d& ej) {
  double s, t;
  const double d2 = segment_distance_squared(pi, ei, pj, ej, s, t);
  const double reach = model.reach(i, s, j, t);
  return d2 < reach * reach;
}
}  // namespace

bool self_intersecting(const BodyModel& model, const Workspace& ws) {
  // Most limb pairs are far apart: a pair is tested exactly only when the boxes around its two axis
  // segments, each grown by box_growth, overlap on every axis.
  Vector3d end[kLimbs], lo[kLimbs], hi[kLimbs];
  for (int l = 0; l < kLimbs; ++l) {
    end[l] = along_z(ws.limb[l], model.cone_length(l));
    const double grow = box_growth(model, l);
    lo[l] = ws.limb[l].t.cwiseMin(end[l]).array() - grow;
    hi[l] = ws.limb[l].t.cwiseMax(end[l]).array() + grow;
  }
  for (const auto& [i, j] : model.tested_pairs()) {
    // z first: up for a standing subject, it separates most pairs (legs from arms and head), so most
    // pairs take one or two compares (about 10% less time per pose than x first).
    if (lo[i].z() > hi[j].z() || lo[j].z() > hi[i].z() || lo[i].x() > hi[j].x() || lo[j].x() > hi[i].x() ||
        lo[i].y() > hi[j].y() || lo[j].y() > hi[i].y())
      continue;
    if (limbs_touch(model, i, j, ws.limb[i].t, end[i], ws.limb[j].t, end[j])) return true;
  }
  return false;
}

self_intersection_kernels::Model body_internal::self_intersection_lanes(const BodyModel& model) {
  self_intersection_kernels::Model m{};
  for (int l = 0; l < kLimbs; ++l) {
    const LimbShape& shape = model.shape().limbs[l];
    m.cone_length[l] = model.cone_length(l), m.box_growth[l] = box_growth(model, l);
    // inner_radius's factors, so the lanes do its operations.
    m.radius_scale[l] = std::min(shape.x_scale, shape.y_scale);
    m.bottom_radius[l] = shape.bottom_radius, m.radius_slope[l] = shape.top_radius - shape.bottom_radius;
  }
  m.tolerance = model.self_intersection_tolerance();
  m.pairs = static_cast<int>(model.tested_pairs().size());
  for (int k = 0; k < m.pairs; ++k) std::tie(m.pair_a[k], m.pair_b[k]) = model.tested_pairs()[k];
  return m;
}

void segment_distance_squared_lanes(const double* const* p0, const double* const* p1, const double* const* q0,
                                    const double* const* q1, double* d2, double* s, double* t) {
  // The lanes of the dispatched level (cpp/kernels/self_intersection_kernels.cpp; x86-64-v4 only).
  if (const auto lanes = kernels::chosen().self_intersection.segment_distance) return lanes(p0, p1, q0, q1, d2, s, t);
  for (int l = 0; l < kPoseLanes; ++l) {
    const Vector3d P0(p0[0][l], p0[1][l], p0[2][l]), P1(p1[0][l], p1[1][l], p1[2][l]);
    const Vector3d Q0(q0[0][l], q0[1][l], q0[2][l]), Q1(q1[0][l], q1[1][l], q1[2][l]);
    d2[l] = segment_distance_squared(P0, P1, Q0, Q1, s[l], t[l]);
  }
}

void self_intersecting_lanes(const BodyModel& model, const Workspace* ws, int count, bool* out) {
  // The 8-pose lanes of the dispatched level (cpp/kernels/self_intersection_kernels.cpp; x86-64-v4 only).
  if (const auto lanes = kernels::chosen().self_intersection.self_intersecting) {
    const auto* doubles = reinterpret_cast<const double*>(ws);
    int b = 0;
    for (; count - b >= kMinLanes; b += kPoseLanes)
      lanes(model.self_intersection_lanes(), doubles + b * self_intersection_kernels::kWorkspaceDoubles,
            std::min(kPoseLanes, count - b), out + b);
    for (; b < count; ++b) out[b] = self_intersecting(model, ws[b]);
    return;
  }
  for (int p = 0; p < count; ++p) out[p] = self_intersecting(model, ws[p]);
}

}  // namespace swarmtrack
