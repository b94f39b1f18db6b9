// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include "swarmtrack/coverage_kernels.hpp"

#include <algorithm>

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::coverage::SWARMTRACK_ISA {

namespace {
constexpr int kLimbs = outline::kLimbLanes;
// One camera's outlines, limb by limb: edge i runs from vertex (pu[i], pv[i]) by (du[i], dv[i]).
struct Outlines {
  const float *pu[4], *pv[4];
  float du[4][kLimbs], dv[4][kLimbs];
  float u_min[kLimbs], u_max[kLimbs], v_min[kLimbs], v_max[kLimbs];
  bool ok[kLimbs];  // usable: in front of the camera, inside the lens model
};
}  // namespace

int covered(const outline::Lanes& L, int base, const Points& p) {
  Outlines o;
  const float* us[4] = {L.u[0][0] + base, L.u[1][0] + base, L.u[1][1] + base, L.u[0][1] + base};
  const float* vs[4] = {L.v[0][0] + base, L.v[1][0] + base, L.v[1][1] + base, L.v[0][1] + base};
  for (int i = 0; i < 4; ++i) o.pu[i] = us[i], o.pv[i] = vs[i];
  for (int i = 0; i < 4; ++i)
    for (int l = 0; l < kLimbs; ++l) {
      const int j = (i + 1) & 3;
      o.du[i][l] = us[j][l] - us[i][l], o.dv[i][l] = vs[j][l] - vs[i][l];
    }
  for (int l = 0; l < kLimbs; ++l) {
    o.u_min[l] = std::min(std::min(us[0][l], us[1][l]), std::min(us[2][l], us[3][l]));
    o.u_max[l] = std::max(std::max(us[0][l], us[1][l]), std::max(us[2][l], us[3][l]));
    o.v_min[l] = std::min(std::min(vs[0][l], vs[1][l]), std::min(vs[2][l], vs[3][l]));
    o.v_max[l] = std::max(std::max(vs[0][l], vs[1][l]), std::max(vs[2][l], vs[3][l]));
  }
  for (int l = 0; l < kLimbs; ++l) o.ok[l] = L.ok[base + l] != 0;
  int count = 0;
  for (int g = 0; g < p.groups; ++g) {
    const float* __restrict u = p.u + g * kGroup;
    const float* __restrict v = p.v + g * kGroup;
    const float* box = p.box + 4 * g;
    int inside[kGroup] = {};
    for (int l = 0; l < kLimbs; ++l) {
      if (!o.ok[l] || o.u_max[l] < box[0] || o.u_min[l] > box[1] || o.v_max[l] < box[2] || o.v_min[l] > box[3])
        continue;  // the limb misses the whole group
      for (int k = 0; k < kGroup; ++k) {  // one vector of lanes
        const float x = u[k], y = v[k];
        bool positive = true, negative = true;
        for (int i = 0; i < 4; ++i) {
          const float cross = o.du[i][l] * (y - o.pv[i][l]) - o.dv[i][l] * (x - o.pu[i][l]);
          positive &= cross > 0, negative &= cross < 0;
        }
        const bool in_box = (x >= o.u_min[l]) & (x <= o.u_max[l]) & (y >= o.v_min[l]) & (y <= o.v_max[l]);
        inside[k] |= in_box & (positive | negative);
      }
    }
    const int lanes = p.n - g * kGroup < kGroup ? p.n - g * kGroup : kGroup;
    for (int k = 0; k < lanes; ++k) count += inside[k];
  }
  return count;
}

}  // namespace swarmtrack::coverage::SWARMTRACK_ISA
