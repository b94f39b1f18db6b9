// Forward kinematics: the limb frames and joints of a pose, scalar and eight poses in AVX-512 lanes, the
// markers, is_valid (limits, kinematics, self-intersection), and the batch drivers over the thread pool.
#include "swarmtrack/body_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "body_model_internal.hpp"
#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/simd.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using body_internal::along_z;
using body_internal::kMinLanes;
using body_internal::kPi;

// The frame helpers below are always inlined: forward kinematics makes about forty of these calls per
// pose, and as calls (GCC left them out of line) they cost about 6% of a likelihood evaluation.
//
// Rotations about one axis, as post-multiplications of a frame: R Rx(a), R Ry(a), R Rz(a) change only two
// columns. The sums are those of the full 3x3 product less its exact zero terms, so the result is the
// product's to the bit (up to the sign of an exact zero), at a fraction of the work.
struct CosSin {
  double c, s;
};
CosSin operator-(CosSin a) { return {a.c, -a.s}; }  // the negative angle's
CosSin cos_sin(double a) { return {std::cos(a), std::sin(a)}; }

// The cos and sin of every pose parameter (the translations' go unused), vectorised (angle_kernels.hpp);
// the C library's for angles the kernel does not take.
void pose_cos_sin(const double* q, CosSin* out) {
  double angle[angles::kLanes] = {}, c[angles::kLanes], s[angles::kLanes];
  std::copy_n(q, kDof, angle);
  const bool all_reduced = angles::cos_sin(angle, c, s);
  for (int d = 0; d < kDof; ++d) out[d] = {c[d], s[d]};
  if (!all_reduced)
    for (int d = 0; d < kDof; ++d)
      if (!(std::fabs(q[d]) <= angles::kMaxAngle)) out[d] = cos_sin(q[d]);
}
[[gnu::always_inline]] inline void turn_x(Matrix3d& R, CosSin a) {  // R [1 0 0; 0 c -s; 0 s c]
  const Vector3d y = R.col(1), z = R.col(2);
  R.col(1) = y * a.c + z * a.s, R.col(2) = y * -a.s + z * a.c;
}
[[gnu::always_inline]] inline void turn_y(Matrix3d& R, CosSin a) {  // R [c 0 s; 0 1 0; -s 0 c]
  const Vector3d x = R.col(0), z = R.col(2);
  R.col(0) = x * a.c + z * -a.s, R.col(2) = x * a.s + z * a.c;
}
[[gnu::always_inline]] inline void turn_z(Matrix3d& R, CosSin a) {  // R [c -s 0; s c 0; 0 0 1]
  const Vector3d x = R.col(0), y = R.col(1);
  R.col(0) = x * a.c + y * a.s, R.col(1) = x * -a.s + y * a.c;
}
Matrix3d rot_x(double a) {
  Matrix3d m = Matrix3d::Identity();
  turn_x(m, cos_sin(a));
  return m;
}
Matrix3d rot_y(double a) {
  Matrix3d m = Matrix3d::Identity();
  turn_y(m, cos_sin(a));
  return m;
}
// A sign flip of two axes (a rotation by pi): the product with its diagonal matrix, exactly.
[[gnu::always_inline]] inline void flip(Matrix3d& R, int keep) {
  for (int k = 0; k < 3; ++k)
    if (k != keep) R.col(k) = -R.col(k);
}

// The constant rotation from a clavicle frame to its upper arm's.
const Matrix3d& rarm() {
  static const Matrix3d m = rot_x(-kPi / 2) * Matrix3d(Eigen::Vector3d(-1, -1, 1).asDiagonal()) * rot_y(-kPi / 2);
  return m;
}

// parent · [R | 0]
[[gnu::always_inline]] inline RigidFrame rotate(const RigidFrame& f, const Matrix3d& R) { return {f.R * R, f.t}; }
[[gnu::always_inline]] inline RigidFrame flipped(RigidFrame f, int keep) {
  flip(f.R, keep);
  return f;
}
// parent · T(0, 0, z) and parent · T(0, y, 0): one axis each, so the product is that column times the length.
[[gnu::always_inline]] inline RigidFrame translate_z(const RigidFrame& f, double z) { return {f.R, f.t + f.R.col(2) * z}; }
[[gnu::always_inline]] inline RigidFrame translate_y(const RigidFrame& f, double y) { return {f.R, f.t + f.R.col(1) * y}; }
// parent · [Ry(a) | 0] and parent · [Rx(a) | 0]
[[gnu::always_inline]] inline RigidFrame turned_y(RigidFrame f, CosSin a) {
  turn_y(f.R, a);
  return f;
}
[[gnu::always_inline]] inline RigidFrame turned_x(RigidFrame f, CosSin a) {
  turn_x(f.R, a);
  return f;
}
// parent · [E(a, b, c)^-1 | 0] with E(a, b, c)^-1 = (Rz(c) Rx(a) Ry(b))^T = Ry(-b) Rx(-a) Rz(-c): three
// one-axis turns of the parent (about half the arithmetic of building E^-1 and multiplying by it).
[[gnu::always_inline]] inline RigidFrame turned_euler_inverse(RigidFrame f, CosSin a, CosSin b, CosSin c) {
  turn_y(f.R, -b), turn_x(f.R, -a), turn_z(f.R, -c);
  return f;
}
// The same with a zero angle, whose rotation is the identity: E(0, b, c)^-1 and E(a, b, 0)^-1.
[[gnu::always_inline]] inline RigidFrame turned_euler_inverse_yz(RigidFrame f, CosSin b, CosSin c) {
  turn_y(f.R, -b), turn_z(f.R, -c);
  return f;
}
[[gnu::always_inline]] inline RigidFrame turned_euler_inverse_xy(RigidFrame f, CosSin a, CosSin b) {
  turn_y(f.R, -b), turn_x(f.R, -a);
  return f;
}

}  // namespace

void forward_kinematics(const BodyModel& model, const double* q, Workspace& ws) {
  const auto& L = model.shape().lengths;
  // Each line is the product docs/design.md gives; the elementary rotations (an Euler rotation is three) and
  // the one-axis translations skip the product's exact zero terms (see turn_x).
  static const CosSin minus_quarter = cos_sin(-kPi / 2), plus_quarter = cos_sin(kPi / 2);  // Rx(-+pi/2)
  CosSin a[kDof];
  pose_cos_sin(q, a);
  // Each limb frame is built in its slot of ws (no copies of the ten frames afterwards).
  RigidFrame& P = ws.limb[kTorso];
  P.R = Matrix3d::Identity();
  turn_z(P.R, a[2]), turn_x(P.R, a[0]), turn_y(P.R, a[1]);
  P.t = Vector3d(q[3], q[4], q[5]);
  const RigidFrame hips = flipped(P, 1);  // Ry(pi)
  const RigidFrame& lth = ws.limb[kLeftThigh] = turned_euler_inverse(translate_y(hips, L[1]), a[6], a[7], a[8]);
  const RigidFrame& lsh = ws.limb[kLeftShin] = turned_y(translate_z(lth, L[2]), -a[9]);
  const RigidFrame& rth = ws.limb[kRightThigh] = turned_euler_inverse(translate_y(hips, -L[5]), a[10], a[11], a[12]);
  const RigidFrame& rsh = ws.limb[kRightShin] = turned_y(translate_z(rth, L[6]), -a[13]);
  const RigidFrame chest = flipped(P, 0);  // Rx(pi)
  const RigidFrame th = translate_z(turned_euler_inverse_yz(chest, a[26], a[27]), -L[0]);
  const RigidFrame lcl = translate_z(turned_euler_inverse_xy(turned_x(th, minus_quarter), a[14], a[15]), -L[9]);
  const RigidFrame& lua = ws.limb[kLeftUpperArm] = turned_euler_inverse(rotate(lcl, rarm()), a[16], a[17], a[18]);
  const RigidFrame& lfa = ws.limb[kLeftForearm] = turned_y(translate_z(lua, -L[10]), -a[19]);
  const RigidFrame rcl = translate_z(turned_euler_inverse_xy(turned_x(th, plus_quarter), a[20], a[21]), -L[13]);
  const RigidFrame& rua = ws.limb[kRightUpperArm] = turned_euler_inverse(rotate(rcl, rarm()), a[22], a[23], a[24]);
  const RigidFrame& rfa = ws.limb[kRightForearm] = turned_y(translate_z(rua, -L[14]), -a[25]);
  const RigidFrame& hd = ws.limb[kHead] = turned_euler_inverse(flipped(th, 0), a[28], a[29], a[30]);

  ws.joints[kPelvis] = P.t;
  ws.joints[kThorax] = along_z(P, L[0]);
  ws.joints[kLeftHip] = lth.t;
  ws.joints[kLeftKnee] = lsh.t;
  ws.joints[kLeftAnkle] = along_z(lsh, L[3]);
  ws.joints[kRightHip] = rth.t;
  ws.joints[kRightKnee] = rsh.t;
  ws.joints[kRightAnkle] = along_z(rsh, L[7]);
  ws.joints[kLeftShoulder] = lua.t;
  ws.joints[kLeftElbow] = lfa.t;
  ws.joints[kLeftWrist] = along_z(lfa, -L[11]);
  ws.joints[kRightShoulder] = rua.t;
  ws.joints[kRightElbow] = rfa.t;
  ws.joints[kRightWrist] = along_z(rfa, -L[15]);
  ws.joints[kNeck] = hd.t;
  ws.joints[kHeadTop] = along_z(hd, L[17]);
}

namespace {
#if SWARMTRACK_X86_DISPATCH
// forward_kinematics for eight poses at once, one per lane of a vector of 8 doubles. Every helper does
// its scalar twin's operations in the same order (no contraction: -ffp-contract=off), so each lane is
// that pose's forward_kinematics to the bit (tested). Eigen's 3x3 product sums its three terms left to
// right, as rotate8 does.
typedef double D8 __attribute__((vector_size(64)));
struct CosSin8 {
  D8 c, s;
};
struct Frame8 {
  D8 R[3][3], t[3];  // R[row][column]
};
[[gnu::always_inline]] SWARMTRACK_AVX512 inline CosSin8 neg(const CosSin8& a) { return {a.c, -a.s}; }
[[gnu::always_inline]] SWARMTRACK_AVX512 inline CosSin8 broadcast(CosSin a) { return {D8{} + a.c, D8{} + a.s}; }
// R Rx(a), R Ry(a), R Rz(a): turn_x, turn_y, turn_z on columns (i, j).
[[gnu::always_inline]] SWARMTRACK_AVX512 inline void turn_lanes(Frame8& f, int i, int j, const CosSin8& a) {
  for (int r = 0; r < 3; ++r) {
    const D8 x = f.R[r][i], y = f.R[r][j];
    f.R[r][i] = x * a.c + y * a.s, f.R[r][j] = x * -a.s + y * a.c;
  }
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline void turn_x8(Frame8& f, const CosSin8& a) { turn_lanes(f, 1, 2, a); }
[[gnu::always_inline]] SWARMTRACK_AVX512 inline void turn_y8(Frame8& f, const CosSin8& a) { turn_lanes(f, 2, 0, a); }
[[gnu::always_inline]] SWARMTRACK_AVX512 inline void turn_z8(Frame8& f, const CosSin8& a) { turn_lanes(f, 0, 1, a); }
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 flipped8(Frame8 f, int keep) {
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      if (k != keep) f.R[r][k] = -f.R[r][k];
  return f;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 translated8(Frame8 f, int axis, double length) {
  for (int r = 0; r < 3; ++r) f.t[r] = f.t[r] + f.R[r][axis] * length;
  return f;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 rotate8(const Frame8& f, const Matrix3d& M) {
  Frame8 g = f;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) g.R[r][c] = f.R[r][0] * M(0, c) + f.R[r][1] * M(1, c) + f.R[r][2] * M(2, c);
  return g;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 turned_y8(Frame8 f, const CosSin8& a) {
  turn_y8(f, a);
  return f;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 turned_x8(Frame8 f, const CosSin8& a) {
  turn_x8(f, a);
  return f;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline Frame8 turned_euler_inverse8(Frame8 f, const CosSin8& a, const CosSin8& b,
                                                                            const CosSin8& c) {
  turn_y8(f, neg(b)), turn_x8(f, neg(a)), turn_z8(f, neg(c));
  return f;
}

[[gnu::always_inline]] SWARMTRACK_AVX512 inline D8 lanes(const double* x) {
  D8 v;
  std::memcpy(&v, x, sizeof v);
  return v;
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline void along_z8(const Frame8& f, double z, D8* t) {
  for (int r = 0; r < 3; ++r) t[r] = f.t[r] + z * f.R[r][2];
}

// The Workspace as 168 doubles: the ten limb frames (R column-major, then t), then the joints.
constexpr int kWorkspaceDoubles = kLimbs * 12 + kJoints * 3;
static_assert(sizeof(Workspace) == kWorkspaceDoubles * sizeof(double), "Workspace is a plain array of doubles");

SWARMTRACK_AVX512 void forward_kinematics_avx512(const BodyModel& model, const double* const* q, int count,
                                                 Workspace* ws) {
  const auto& L = model.shape().lengths;
  static const CosSin minus_quarter = cos_sin(-kPi / 2), plus_quarter = cos_sin(kPi / 2);
  // Parameter d of lane p at d * 8 + p (missing lanes repeat the last pose), then its cos and sin, as
  // pose_cos_sin does per pose.
  constexpr int kAngles = (kDof * 8 + angles::kLanes - 1) / angles::kLanes * angles::kLanes;
  alignas(64) double angle[kAngles] = {}, cs[kAngles], sn[kAngles];
  for (int p = 0; p < 8; ++p)
    for (int d = 0; d < kDof; ++d) angle[d * 8 + p] = q[p < count ? p : count - 1][d];
  for (int k = 0; k < kAngles; k += angles::kLanes)
    if (!angles::cos_sin(angle + k, cs + k, sn + k))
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
  Frame8 lcl = turned_x8(th, broadcast(minus_quarter));
  turn_y8(lcl, neg(a[15])), turn_x8(lcl, neg(a[14]));
  lcl = translated8(lcl, 2, -L[9]);
  const Frame8 lua = turned_euler_inverse8(rotate8(lcl, rarm()), a[16], a[17], a[18]);
  const Frame8 lfa = turned_y8(translated8(lua, 2, -L[10]), neg(a[19]));
  Frame8 rcl = turned_x8(th, broadcast(plus_quarter));
  turn_y8(rcl, neg(a[21])), turn_x8(rcl, neg(a[20]));
  rcl = translated8(rcl, 2, -L[13]);
  const Frame8 rua = turned_euler_inverse8(rotate8(rcl, rarm()), a[22], a[23], a[24]);
  const Frame8 rfa = turned_y8(translated8(rua, 2, -L[14]), neg(a[25]));
  const Frame8 hd = turned_euler_inverse8(flipped8(th, 0), a[28], a[29], a[30]);

  // The Workspace's doubles, lane by lane, then transposed into the poses' workspaces.
  D8 out[kWorkspaceDoubles + 8];
  const Frame8* frames[kLimbs];
  frames[kTorso] = &P, frames[kLeftThigh] = &lth, frames[kLeftShin] = &lsh, frames[kRightThigh] = &rth;
  frames[kRightShin] = &rsh, frames[kLeftUpperArm] = &lua, frames[kLeftForearm] = &lfa;
  frames[kRightUpperArm] = &rua, frames[kRightForearm] = &rfa, frames[kHead] = &hd;
  for (int l = 0; l < kLimbs; ++l) {
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) out[l * 12 + c * 3 + r] = frames[l]->R[r][c];
    for (int r = 0; r < 3; ++r) out[l * 12 + 9 + r] = frames[l]->t[r];
  }
  D8* joint = out + kLimbs * 12;  // joint j at joint + 3 j
  for (int r = 0; r < 3; ++r) {
    joint[3 * kPelvis + r] = P.t[r], joint[3 * kLeftHip + r] = lth.t[r], joint[3 * kLeftKnee + r] = lsh.t[r];
    joint[3 * kRightHip + r] = rth.t[r], joint[3 * kRightKnee + r] = rsh.t[r];
    joint[3 * kLeftShoulder + r] = lua.t[r], joint[3 * kLeftElbow + r] = lfa.t[r];
    joint[3 * kRightShoulder + r] = rua.t[r], joint[3 * kRightElbow + r] = rfa.t[r], joint[3 * kNeck + r] = hd.t[r];
  }
  along_z8(P, L[0], joint + 3 * kThorax), along_z8(lsh, L[3], joint + 3 * kLeftAnkle);
  along_z8(rsh, L[7], joint + 3 * kRightAnkle), along_z8(lfa, -L[11], joint + 3 * kLeftWrist);
  along_z8(rfa, -L[15], joint + 3 * kRightWrist), along_z8(hd, L[17], joint + 3 * kHeadTop);
  for (int k = kWorkspaceDoubles; k < kWorkspaceDoubles + 8; ++k) out[k] = D8{};
  // 8 x 8 blocks transposed in registers: out[k + i] lane p goes to pose p's double k + i.
  for (int k = 0; k < kWorkspaceDoubles; k += 8) {
    __m512d m[8];
    for (int i = 0; i < 8; ++i) m[i] = reinterpret_cast<__m512d>(out[k + i]);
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
    const int take = std::min(8, kWorkspaceDoubles - k);
    const __mmask8 mask = static_cast<__mmask8>((1u << take) - 1);
    for (int p = 0; p < count; ++p)
      _mm512_mask_storeu_pd(reinterpret_cast<double*>(&ws[p]) + k, mask, rows[p]);
  }
}
#endif
}  // namespace

void forward_kinematics_lanes(const BodyModel& model, const double* const* q, int count, Workspace* ws) {
  if (count <= 0) return;
#if SWARMTRACK_X86_DISPATCH
  if (cpu_has_avx512()) {
    int b = 0;
    for (; count - b >= kMinLanes; b += kPoseLanes) forward_kinematics_avx512(model, q + b, std::min(kPoseLanes, count - b), ws + b);
    for (; b < count; ++b) forward_kinematics(model, q[b], ws[b]);
    return;
  }
#endif
  for (int p = 0; p < count; ++p) forward_kinematics(model, q[p], ws[p]);
}

void markers_from_joints(const Workspace& ws, double* out) {
  // HumanEva order; the neck/thorax marker is the pair (torso top, head base): its midpoint.
  static const int joint_of_marker[kMarkers] = {-1, kPelvis, kLeftShoulder, kLeftElbow, kLeftWrist,
                                                kRightShoulder, kRightElbow, kRightWrist, kLeftHip,
                                                kLeftKnee, kLeftAnkle, kRightHip, kRightKnee,
                                                kRightAnkle, kHeadTop};
  for (int m = 0; m < kMarkers; ++m) {
    const Vector3d p = m == 0 ? Vector3d(0.5 * (ws.joints[kThorax] + ws.joints[kNeck]))
                              : ws.joints[joint_of_marker[m]];
    out[3 * m] = p.x(), out[3 * m + 1] = p.y(), out[3 * m + 2] = p.z();
  }
}

bool is_valid(const BodyModel& model, const double* q, Workspace& ws) {
  if (!within_limits(model, q)) return false;  // cheap test first
  forward_kinematics(model, q, ws);
  return !self_intersecting(model, ws);
}

namespace {
// per_block(first, count, ws): poses first to first + count - 1 (at most kPoseLanes) in ws[0 .. count),
// their forward kinematics computed in vector lanes.
template <typename PerBlock>
void for_each_block(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, ThreadPool& pool,
                    PerBlock per_block) {
  pool.run(static_cast<std::size_t>(poses.rows()), [&](std::size_t begin, std::size_t end, int) {
    Workspace ws[kPoseLanes];
    const double* q[kPoseLanes];
    for (std::size_t b = begin; b < end; b += kPoseLanes) {
      const int count = static_cast<int>(std::min<std::size_t>(kPoseLanes, end - b));
      for (int k = 0; k < count; ++k) q[k] = poses.row(static_cast<Eigen::Index>(b + k)).data();
      forward_kinematics_lanes(model, q, count, ws);
      per_block(b, count, ws);
    }
  }, 64);
}
// per_pose(i, ws) with ws holding pose i's forward kinematics.
template <typename PerPose>
void for_each_posed(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, ThreadPool& pool,
                    PerPose per_pose) {
  for_each_block(model, poses, pool, [&](std::size_t first, int count, const Workspace* ws) {
    for (int k = 0; k < count; ++k) per_pose(first + k, ws[k]);
  });
}
}  // namespace

void batch_limb_frames(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out,
                       ThreadPool& pool) {
  for_each_posed(model, poses, pool, [&](std::size_t i, const Workspace& ws) {
    for (int l = 0; l < kLimbs; ++l) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> m(out + (i * kLimbs + l) * 16);
      m.setIdentity();
      m.topLeftCorner<3, 3>() = ws.limb[l].R;
      m.topRightCorner<3, 1>() = ws.limb[l].t;
    }
  });
}

void batch_joint_centres(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out,
                         ThreadPool& pool) {
  for_each_posed(model, poses, pool, [&](std::size_t i, const Workspace& ws) {
    for (int j = 0; j < kJoints; ++j)
      for (int k = 0; k < 3; ++k) out[(i * kJoints + j) * 3 + k] = ws.joints[j][k];
  });
}

void batch_markers(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, double* out,
                   ThreadPool& pool) {
  for_each_posed(model, poses, pool,
                 [&](std::size_t i, const Workspace& ws) { markers_from_joints(ws, out + i * kMarkers * 3); });
}

void batch_self_intersecting(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, bool* out,
                             ThreadPool& pool) {
  for_each_block(model, poses, pool, [&](std::size_t first, int count, const Workspace* ws) {
    self_intersecting_lanes(model, ws, count, out + first);
  });
}

void batch_is_valid(const BodyModel& model, const Eigen::Ref<const RowMatrixXd>& poses, bool* out,
                    ThreadPool& pool) {
  // is_valid pose by pose, in blocks (the kinematics of poses outside the limits go unused).
  for_each_block(model, poses, pool, [&](std::size_t first, int count, const Workspace* ws) {
    self_intersecting_lanes(model, ws, count, out + first);
    for (std::size_t i = first; i < first + count; ++i)
      out[i] = within_limits(model, poses.row(static_cast<Eigen::Index>(i)).data()) && !out[i];
  });
}

}  // namespace swarmtrack
