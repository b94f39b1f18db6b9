// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt): the
// 8-lane forward kinematics at x86-64-v4 (kinematics_kernels.hpp), a null entry at the other levels
// (kinematics.cpp's scalar forward_kinematics runs there).
#include "swarmtrack/kinematics_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

#if defined(__AVX512F__)
#include <immintrin.h>  // (simd.hpp includes it for GCC only)

#include <cmath>
#include <cstring>

#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/simd.hpp"  // <immintrin.h> without GCC 12's AVX-512 header warnings
#endif

namespace swarmtrack::kinematics_kernels::SWARMTRACK_ISA {

#if defined(__AVX512F__)
namespace {

// Every helper does its scalar twin's operations (kinematics.cpp) in the same order (no contraction:
// -ffp-contract=off), so each lane is that pose's forward_kinematics to the bit (tested). Eigen's 3x3
// product sums its three terms left to right, as rotate8 does.
typedef double D8 __attribute__((vector_size(64)));
struct CosSin8 {
  D8 c, s;
};
struct Frame8 {
  D8 R[3][3], t[3];  // R[row][column]
};
// The limbs, in the order of body_model.hpp's Limb, and the joints, in that of JointIndex.
enum {
  kTorso,
  kLeftThigh,
  kLeftShin,
  kRightThigh,
  kRightShin,
  kLeftUpperArm,
  kLeftForearm,
  kRightUpperArm,
  kRightForearm,
  kHead,
  kLimbs
};
enum {
  kPelvis,
  kThorax,
  kLeftHip,
  kLeftKnee,
  kLeftAnkle,
  kRightHip,
  kRightKnee,
  kRightAnkle,
  kLeftShoulder,
  kLeftElbow,
  kLeftWrist,
  kRightShoulder,
  kRightElbow,
  kRightWrist,
  kNeck,
  kHeadTop,
  kJoints
};
static_assert(kLimbs * 12 + kJoints * 3 == kWorkspaceDoubles, "a Workspace is the limb frames, then the joints");

[[gnu::always_inline]] inline CosSin8 neg(const CosSin8& a) { return {a.c, -a.s}; }
[[gnu::always_inline]] inline CosSin8 broadcast(const double* cs) { return {D8{} + cs[0], D8{} + cs[1]}; }
// R Rx(a), R Ry(a), R Rz(a): turn_x, turn_y, turn_z on columns (i, j).
[[gnu::always_inline]] inline void turn_lanes(Frame8& f, int i, int j, const CosSin8& a) {
  for (int r = 0; r < 3; ++r) {
    const D8 x = f.R[r][i], y = f.R[r][j];
    f.R[r][i] = x * a.c + y * a.s, f.R[r][j] = x * -a.s + y * a.c;
  }
}
[[gnu::always_inline]] inline void turn_x8(Frame8& f, const CosSin8& a) { turn_lanes(f, 1, 2, a); }
[[gnu::always_inline]] inline void turn_y8(Frame8& f, const CosSin8& a) { turn_lanes(f, 2, 0, a); }
[[gnu::always_inline]] inline void turn_z8(Frame8& f, const CosSin8& a) { turn_lanes(f, 0, 1, a); }
[[gnu::always_inline]] inline Frame8 flipped8(Frame8 f, int keep) {
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      if (k != keep) f.R[r][k] = -f.R[r][k];
  return f;
}
[[gnu::always_inline]] inline Frame8 translated8(Frame8 f, int axis, double length) {
  for (int r = 0; r < 3; ++r) f.t[r] = f.t[r] + f.R[r][axis] * length;
  return f;
}
[[gnu::always_inline]] inline Frame8 rotate8(const Frame8& f, const double (&M)[3][3]) {
  Frame8 g = f;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) g.R[r][c] = f.R[r][0] * M[0][c] + f.R[r][1] * M[1][c] + f.R[r][2] * M[2][c];
  return g;
}
[[gnu::always_inline]] inline Frame8 turned_y8(Frame8 f, const CosSin8& a) {
  turn_y8(f, a);
  return f;
}
[[gnu::always_inline]] inline Frame8 turned_x8(Frame8 f, const CosSin8& a) {
  turn_x8(f, a);
  return f;
}
[[gnu::always_inline]] inline Frame8 turned_euler_inverse8(Frame8 f, const CosSin8& a, const CosSin8& b,
                                                           const CosSin8& c) {
  turn_y8(f, neg(b)), turn_x8(f, neg(a)), turn_z8(f, neg(c));
  return f;
}

[[gnu::always_inline]] inline D8 lanes(const double* x) {
  D8 v;
  std::memcpy(&v, x, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void along_z8(const Frame8& f, double z, D8* t) {
  for (int r = 0; r < 3; ++r) t[r] = f.t[r] + z * f.R[r][2];
}

void forward_kinematics_avx512(const Model& model, const double* const* q, int count, double* ws) {
  const double* L = model.length;
  // Parameter d of lane p at d * 8 + p (missing lanes repeat the last pose), then its cos and sin, as
  // kinematics.cpp's pose_cos_sin does per pose (this level's angle kernel: the dispatched one).
  constexpr int kAngles = (kDof * 8 + angles::kLanes - 1) / angles::kLanes * angles::kLanes;
  alignas(64) double angle[kAngles] = {}, cs[kAngles], sn[kAngles];
  for (int p = 0; p < 8; ++p)
    for (int d = 0; d < kDof; ++d) angle[d * 8 + p] = q[p < count ? p : count - 1][d];
  for (int k = 0; k < kAngles; k += angles::kLanes)
    if (!angles::SWARMTRACK_ISA::cos_sin(angle + k, cs + k, sn + k))
      for (int i = k; i < k + angles::kLanes; ++i)
        if (!(std::fabs(angle[i]) <= angles::kMaxAngle)) cs[i] = std::cos(angle[i]), sn[i] = std::sin(angle[i]);
  CosSin8 a[kDof];
  for (int d = 0; d < kDof; ++d) a[d] = {lanes(cs + d * 8), lanes(sn + d * 8)};

  Frame8 P{};
  for (int r = 0; r < 3; ++r) P.R[r][r] = D8{} + 1.0;
  turn_z8(P, a[2]), turn_x8(P, a[0]), turn_y8(P, a[1]);
  for (int r = 0; r < 3; ++r) P.t[r] = lanes(angle + (3 + r) * 8);
  const Frame8 hips = flipped8(P, 1);
  const Frame8 lth = turned_euler_inverse8(translated8(hips, 1, L[1]), a[6], a[7], a[8]);
  const Frame8 lsh = turned_y8(translated8(lth, 2, L[2]), neg(a[9]));
  const Frame8 rth = turned_euler_inverse8(translated8(hips, 1, -L[5]), a[10], a[11], a[12]);
  const Frame8 rsh = turned_y8(translated8(rth, 2, L[6]), neg(a[13]));
  Frame8 th = flipped8(P, 0);
  turn_y8(th, neg(a[26])), turn_z8(th, neg(a[27]));
  th = translated8(th, 2, -L[0]);
  Frame8 lcl = turned_x8(th, broadcast(model.minus_quarter));
  turn_y8(lcl, neg(a[15])), turn_x8(lcl, neg(a[14]));
  lcl = translated8(lcl, 2, -L[9]);
  const Frame8 lua = turned_euler_inverse8(rotate8(lcl, model.rarm), a[16], a[17], a[18]);
  const Frame8 lfa = turned_y8(translated8(lua, 2, -L[10]), neg(a[19]));
  Frame8 rcl = turned_x8(th, broadcast(model.plus_quarter));
  turn_y8(rcl, neg(a[21])), turn_x8(rcl, neg(a[20]));
  rcl = translated8(rcl, 2, -L[13]);
  const Frame8 rua = turned_euler_inverse8(rotate8(rcl, model.rarm), a[22], a[23], a[24]);
  const Frame8 rfa = turned_y8(translated8(rua, 2, -L[14]), neg(a[25]));
  const Frame8 hd = turned_euler_inverse8(flipped8(th, 0), a[28], a[29], a[30]);

  // Where each of the Workspace's doubles is, lane by lane (the frames themselves, and the six joints
  // along a z axis), then transposed into the poses' workspaces: no copy of the frames is made.
  D8 tip[6][3];
  along_z8(P, L[0], tip[0]), along_z8(lsh, L[3], tip[1]), along_z8(rsh, L[7], tip[2]);
  along_z8(lfa, -L[11], tip[3]), along_z8(rfa, -L[15], tip[4]), along_z8(hd, L[17], tip[5]);
  const D8 zero{};
  const D8* at[kWorkspaceDoubles + 8];
  const Frame8* frames[kLimbs];
  frames[kTorso] = &P, frames[kLeftThigh] = &lth, frames[kLeftShin] = &lsh, frames[kRightThigh] = &rth;
  frames[kRightShin] = &rsh, frames[kLeftUpperArm] = &lua, frames[kLeftForearm] = &lfa;
  frames[kRightUpperArm] = &rua, frames[kRightForearm] = &rfa, frames[kHead] = &hd;
  for (int l = 0; l < kLimbs; ++l) {
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) at[l * 12 + c * 3 + r] = &frames[l]->R[r][c];
    for (int r = 0; r < 3; ++r) at[l * 12 + 9 + r] = &frames[l]->t[r];
  }
  const D8** joint = at + kLimbs * 12;    // joint j at joint + 3 j
  const Frame8* origin_of[kJoints] = {};  // the joints at a frame's origin
  origin_of[kPelvis] = &P, origin_of[kLeftHip] = &lth, origin_of[kLeftKnee] = &lsh, origin_of[kRightHip] = &rth;
  origin_of[kRightKnee] = &rsh, origin_of[kLeftShoulder] = &lua, origin_of[kLeftElbow] = &lfa;
  origin_of[kRightShoulder] = &rua, origin_of[kRightElbow] = &rfa, origin_of[kNeck] = &hd;
  const int tip_of[6] = {kThorax, kLeftAnkle, kRightAnkle, kLeftWrist, kRightWrist, kHeadTop};
  for (int j = 0; j < kJoints; ++j)
    if (origin_of[j])
      for (int r = 0; r < 3; ++r) joint[3 * j + r] = &origin_of[j]->t[r];
  for (int k = 0; k < 6; ++k)
    for (int r = 0; r < 3; ++r) joint[3 * tip_of[k] + r] = &tip[k][r];
  for (int k = kWorkspaceDoubles; k < kWorkspaceDoubles + 8; ++k) at[k] = &zero;
  // 8 x 8 blocks transposed in registers: *at[k + i] lane p goes to pose p's double k + i.
  for (int k = 0; k < kWorkspaceDoubles; k += 8) {
    __m512d m[8];
    for (int i = 0; i < 8; ++i) m[i] = reinterpret_cast<__m512d>(*at[k + i]);
    const __m512d t0 = _mm512_unpacklo_pd(m[0], m[1]), t1 = _mm512_unpackhi_pd(m[0], m[1]);
    const __m512d t2 = _mm512_unpacklo_pd(m[2], m[3]), t3 = _mm512_unpackhi_pd(m[2], m[3]);
    const __m512d t4 = _mm512_unpacklo_pd(m[4], m[5]), t5 = _mm512_unpackhi_pd(m[4], m[5]);
    const __m512d t6 = _mm512_unpacklo_pd(m[6], m[7]), t7 = _mm512_unpackhi_pd(m[6], m[7]);
    const __m512d u0 = _mm512_shuffle_f64x2(t0, t2, 0x88), u1 = _mm512_shuffle_f64x2(t1, t3, 0x88);
    const __m512d u2 = _mm512_shuffle_f64x2(t0, t2, 0xDD), u3 = _mm512_shuffle_f64x2(t1, t3, 0xDD);
    const __m512d u4 = _mm512_shuffle_f64x2(t4, t6, 0x88), u5 = _mm512_shuffle_f64x2(t5, t7, 0x88);
    const __m512d u6 = _mm512_shuffle_f64x2(t4, t6, 0xDD), u7 = _mm512_shuffle_f64x2(t5, t7, 0xDD);
    const __m512d rows[8] = {_mm512_shuffle_f64x2(u0, u4, 0x88), _mm512_shuffle_f64x2(u1, u5, 0x88),
                             _mm512_shuffle_f64x2(u2, u6, 0x88), _mm512_shuffle_f64x2(u3, u7, 0x88),
                             _mm512_shuffle_f64x2(u0, u4, 0xDD), _mm512_shuffle_f64x2(u1, u5, 0xDD),
                             _mm512_shuffle_f64x2(u2, u6, 0xDD), _mm512_shuffle_f64x2(u3, u7, 0xDD)};
    const int take = kWorkspaceDoubles - k < 8 ? kWorkspaceDoubles - k : 8;  // (no std::min: see simd.hpp)
    const __mmask8 mask = static_cast<__mmask8>((1u << take) - 1);
    for (int p = 0; p < count; ++p) _mm512_mask_storeu_pd(ws + p * kWorkspaceDoubles + k, mask, rows[p]);
  }
}

}  // namespace

const ForwardKinematics forward_kinematics = forward_kinematics_avx512;
#else
const ForwardKinematics forward_kinematics = nullptr;
#endif

}  // namespace swarmtrack::kinematics_kernels::SWARMTRACK_ISA
