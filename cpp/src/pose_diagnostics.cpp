#include "swarmtrack/pose_diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace swarmtrack {

namespace {
std::string limb_words(int limb) {
  std::string s = limb_names()[limb];
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}
}  // namespace

std::vector<LimitViolation> limit_violations(const BodyModel& model, const double* q) {
  const PoseParameters& p = model.pose_parameters();
  std::vector<LimitViolation> out;
  for (int d = 0; d < kDof; ++d)  // a periodic DOF is tested for NaN only (its limits are -inf..inf)
    if (!(q[d] >= model.tested_lower()[d] && q[d] <= model.tested_upper()[d]))
      out.push_back({d, q[d], p.lower[d], p.upper[d]});
  return out;
}

void pair_depths(const BodyModel& model, const Workspace& ws, double* out) {
  int k = 0;
  for (const auto& [i, j] : model.tested_pairs()) {
    const Eigen::Vector3d ei = ws.limb[i].t + model.cone_length(i) * ws.limb[i].R.col(2);
    const Eigen::Vector3d ej = ws.limb[j].t + model.cone_length(j) * ws.limb[j].R.col(2);
    double s, t;
    const double d = std::sqrt(segment_distance_squared(ws.limb[i].t, ei, ws.limb[j].t, ej, s, t));
    out[k++] = model.inner_radius(i, s) + model.inner_radius(j, t) - d;
  }
}

std::vector<LimbPenetration> limb_penetrations(const BodyModel& model, const Workspace& ws) {
  std::vector<double> depth(model.tested_pairs().size());
  pair_depths(model, ws, depth.data());
  std::vector<LimbPenetration> out;
  for (std::size_t k = 0; k < depth.size(); ++k)
    if (depth[k] > model.self_intersection_tolerance())
      out.push_back({model.tested_pairs()[k].first, model.tested_pairs()[k].second, depth[k]});
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.depth_mm > y.depth_mm; });
  return out;
}

std::string describe_hard_prior_failure(const BodyModel& model, const double* q) {
  std::ostringstream m;
  m.precision(4);
  const char* sep = "";
  const auto limits = limit_violations(model, q);
  for (const auto& v : limits) {
    m << sep << "DOF " << v.dof << " (" << dof_names()[v.dof] << ") = " << v.value << " is outside its limits ["
      << v.lower << ", " << v.upper << "]";
    sep = "; ";
  }
  if (std::any_of(limits.begin(), limits.end(), [](const auto& v) { return !std::isfinite(v.value); }))
    return m.str();  // no kinematics of a NaN pose
  Workspace ws;
  forward_kinematics(model, q, ws);
  const auto pairs = limb_penetrations(model, ws);
  for (const auto& p : pairs) {
    m << sep << limb_words(p.a) << " and " << limb_words(p.b) << " interpenetrate by " << p.depth_mm << " mm";
    sep = "; ";
  }
  if (!pairs.empty())
    m << " (self_intersection_tolerance_mm = " << std::ceil(pairs.front().depth_mm * 10 + 1e-9) / 10
      << " would accept " << (pairs.size() > 1 ? "them" : "it") << ")";
  return m.str();
}

}  // namespace swarmtrack
