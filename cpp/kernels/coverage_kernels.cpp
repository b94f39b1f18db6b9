// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include "swarmtrack/coverage_kernels.hpp"

#include <cstring>

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::coverage::SWARMTRACK_ISA {

namespace {
// Points a register at a time, compare results as lane masks (wider vectors than the registers spill or,
// with SSE, compare lane by lane).
#if defined(__AVX512F__)
constexpr int kWidth = 16;
#elif defined(__AVX__)
constexpr int kWidth = 8;
#else
constexpr int kWidth = 4;
#endif
static_assert(kGroup % kWidth == 0);
typedef float Floats __attribute__((vector_size(4 * kWidth)));
typedef int Mask __attribute__((vector_size(4 * kWidth)));

constexpr int kLimbs = outline::kLimbLanes;
constexpr int kSlots = 16;  // the set-up runs over whole vectors of limbs, the ones past kLimbs zero

// One camera's outlines, limb by limb, oriented: edge i runs from vertex (pu[i], pv[i]) by (du[i], dv[i]),
// negated where the outline runs clockwise, so that a point inside has every edge's cross product > 0.
struct Outlines {
  float pu[4][kSlots], pv[4][kSlots], du[4][kSlots], dv[4][kSlots];
};

Floats load(const float* p) {
  Floats x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
void store(float* p, Floats x) { std::memcpy(p, &x, sizeof x); }

// Loads each camera lane straight from the outline kernel's arrays, whole vectors from limb 0 (the
// arrays hold kLaneSlots lanes, so base + kSlots fits); lanes past the camera's limbs are zeroed before
// any arithmetic, as they may hold anything.
void orient(const outline::Lanes& L, int base, Outlines& o) {
  static_assert(outline::kLanes - outline::kLimbLanes + kSlots <= outline::kLaneSlots);
  const float* corners_u[4] = {L.u[0][0], L.u[1][0], L.u[1][1], L.u[0][1]};  // loop order
  const float* corners_v[4] = {L.v[0][0], L.v[1][0], L.v[1][1], L.v[0][1]};
  Mask index;
  for (int i = 0; i < kWidth; ++i) index[i] = i;
  for (int c = 0; c < kSlots; c += kWidth) {
    const Mask limb = index + c < kLimbs;
    Floats u[4], v[4];
    for (int i = 0; i < 4; ++i) {
      u[i] = (Floats)((Mask)load(corners_u[i] + base + c) & limb);
      v[i] = (Floats)((Mask)load(corners_v[i] + base + c) & limb);
    }
    Floats area = {};  // twice the signed area (shoelace), summed edge by edge in loop order
    for (int i = 0; i < 4; ++i) area = area + (u[i] * v[(i + 1) & 3] - u[(i + 1) & 3] * v[i]);
    const Mask flip = (area < 0) & (int)0x80000000;  // the sign bit where clockwise
    for (int i = 0; i < 4; ++i) {
      const Floats du = u[(i + 1) & 3] - u[i], dv = v[(i + 1) & 3] - v[i];
      store(o.pu[i] + c, u[i]), store(o.pv[i] + c, v[i]);
      store(o.du[i] + c, (Floats)((Mask)du ^ flip)), store(o.dv[i] + c, (Floats)((Mask)dv ^ flip));
    }
  }
}
}  // namespace

int covered(const outline::Lanes& L, int base, const Points& p) {
  Outlines o;
  orient(L, base, o);
  const float* ok = L.ok + base;  // usable: in front of the camera, inside the lens model
  Mask index;
  for (int i = 0; i < kWidth; ++i) index[i] = i;
  int count = 0;
  for (int g = 0; g < p.groups * kGroup; g += kWidth) {
    const Floats x = load(p.u + g), y = load(p.v + g);
    Mask inside = {};
    for (int l = 0; l < kLimbs; ++l) {
      if (ok[l] == 0) continue;
      Mask in = ~Mask{};
      for (int i = 0; i < 4; ++i) in &= o.du[i][l] * (y - o.pv[i][l]) - o.dv[i][l] * (x - o.pu[i][l]) > 0;
      inside |= in;
    }
    const Mask counted = inside & (index < p.n - g);  // padding lanes repeat a point: not counted
    for (int i = 0; i < kWidth; ++i) count -= counted[i];  // a set lane is -1
  }
  return count;
}

}  // namespace swarmtrack::coverage::SWARMTRACK_ISA
