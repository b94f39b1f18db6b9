#include "swarmtrack/body_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/simd.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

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
[[gnu::always_inline]] inline Vector3d along_z(const RigidFrame& f, double z) { return f.t + z * f.R.col(2); }

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

const std::array<std::string, kLimbs>& limb_names() {
  static const std::array<std::string, kLimbs> names = {
      "torso", "left_thigh", "left_shin", "right_thigh", "right_shin",
      "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm", "head"};
  return names;
}

const std::array<std::string, kJoints>& joint_names() {
  static const std::array<std::string, kJoints> names = {
      "pelvis", "thorax", "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee",
      "right_ankle", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
      "right_elbow", "right_wrist", "neck", "head_top"};
  return names;
}

BodyShape BodyShape::default_adult() {
  // A 1.75 m adult. Radii: (at z = 0, at z = length, x scale, y scale); x is the body's forward axis.
  BodyShape s;
  s.limbs = {{{130, 150, 0.65, 1.0},   // torso, pelvis to neck
              {80, 55, 1, 1},          // left thigh, hip to knee
              {50, 38, 1, 1},          // left shin
              {80, 55, 1, 1},          // right thigh
              {50, 38, 1, 1},          // right shin
              {45, 37, 1, 1},          // left upper arm, shoulder to elbow
              {37, 28, 1, 1},          // left forearm
              {45, 37, 1, 1},          // right upper arm
              {37, 28, 1, 1},          // right forearm
              {75, 85, 1.1, 0.95}}};   // head, neck to top
  s.lengths = {520, 95,  440, 430, 200, 95,  440, 430, 200,
               180, 290, 260, 180, 180, 290, 260, 180, 230};
  return s;
}

PoseParameters PoseParameters::default_limits() {
  // Zero pose: upright, facing +x, left side +y, arms straight backwards; the arms hang at
  // q17 = -pi/2 (left) and q23 = +pi/2 (right). Flexion signs follow from the chain (see docs/design.md#body-model).
  // The pelvis rotation is the body's global orientation, not a joint: q0 in [-pi/2, pi/2] and q1 in
  // [-pi, pi] with a free heading q2 reach every orientation (lying, rolling, flipping).
  const double big = 16 * kPi, room = 1e4;
  PoseParameters p;
  // clang-format off
  const double lo[kDof] = {-kPi / 2, -kPi, -big, -room, -room, -room,
                           -0.6, -0.7, -0.8, -2.6,     // left hip (abduction +), left knee (flexion -)
                           -0.6, -0.7, -0.8, -2.6,     // right hip (abduction -), right knee
                           -0.35, -0.35, -0.6, -3.4, -1.6, -2.6,   // left clavicle, shoulder, elbow (flexion -)
                           -0.35, -0.35, -0.6, 0.3, -1.6, -0.05,   // right clavicle, shoulder, elbow (flexion +)
                           -0.5, -0.8,                 // thorax bend, twist
                           -0.6, -0.8, -1.2};          // head
  const double hi[kDof] = {kPi / 2, kPi, big, room, room, room,
                           0.6, 2.2, 0.8, 0.05,
                           0.6, 2.2, 0.8, 0.05,
                           0.35, 0.35, 1.8, -0.3, 1.6, 0.05,
                           0.35, 0.35, 1.8, 3.4, 1.6, 2.6,
                           1.0, 0.8,
                           0.6, 0.8, 1.2};
  const double sd[kDof] = {0.02, 0.02, 0.03, 15, 15, 8,
                           0.08, 0.08, 0.04, 0.1,
                           0.08, 0.08, 0.04, 0.1,
                           0.01, 0.01, 0.06, 0.06, 0.05, 0.08,
                           0.01, 0.01, 0.06, 0.06, 0.05, 0.08,
                           0.02, 0.02,
                           0.03, 0.03, 0.03};
  // clang-format on
  for (int d = 0; d < kDof; ++d) {
    p.lower[d] = lo[d];
    p.upper[d] = hi[d];
    p.motion_std[d] = sd[d];
  }
  // Hip abduction: outward is +q6 on the left and -q10 on the right (mirrored axes).
  p.lower[6] = -0.4, p.upper[6] = 0.8;
  p.lower[10] = -0.8, p.upper[10] = 0.4;
  return p;
}

PoseVector BodyModel::default_pose() {
  PoseVector q = PoseVector::Zero();
  q[5] = 950;                     // pelvis height, feet on the floor
  q[9] = q[13] = -0.05;           // knees slightly bent
  q[16] = q[22] = 0.15;           // arms slightly abducted
  q[17] = -kPi / 2, q[23] = kPi / 2;  // arms hanging
  q[19] = -0.2, q[25] = 0.2;      // elbows slightly bent
  return q;
}

const std::array<std::string, kDof>& dof_names() {
  static const std::array<std::string, kDof> names = {
      "pelvis rotation x", "pelvis rotation y", "pelvis rotation z", "pelvis x", "pelvis y", "pelvis z",
      "left hip x", "left hip y", "left hip z", "left knee", "right hip x", "right hip y", "right hip z",
      "right knee", "left clavicle x", "left clavicle y", "left shoulder x", "left shoulder y",
      "left shoulder z", "left elbow", "right clavicle x", "right clavicle y", "right shoulder x",
      "right shoulder y", "right shoulder z", "right elbow", "thorax y", "thorax z", "head x", "head y",
      "head z"};
  return names;
}

BodyModel::BodyModel(const BodyShape& shape, const PoseParameters& params, double self_intersection_tolerance_mm)
    : shape_(shape), params_(params), tolerance_(self_intersection_tolerance_mm) {
  require(std::isfinite(tolerance_) && tolerance_ >= 0,
          "self_intersection_tolerance_mm = " + std::to_string(tolerance_) + " must be finite and >= 0");
  const auto& names = limb_names();
  const char* fields[4] = {"bottom radius", "top radius", "x scale", "y scale"};
  for (int i = 0; i < kLimbs; ++i) {
    const LimbShape& l = shape.limbs[i];
    const double values[4] = {l.bottom_radius, l.top_radius, l.x_scale, l.y_scale};
    for (int f = 0; f < 4; ++f) {
      std::ostringstream who;
      who << "limb " << i << " (" << names[i] << ") " << fields[f] << " = " << values[f]
          << " must be finite and positive";
      require(std::isfinite(values[f]) && values[f] > 0, who.str());
    }
  }
  // The chain uses 14 of the 18 lengths; L[4], L[8], L[12], L[16] (feet and hands) are unused and real
  // files (bodytrack's) may hold 0 there, so they need only be finite.
  for (int k = 0; k < kLengths; ++k) {
    const bool used = k % 4 != 0 || k == 0;
    std::ostringstream who;
    who << "length L[" << k << "] = " << shape.lengths[k]
        << (used ? " must be finite and positive" : " must be finite (unused by the chain)");
    require(std::isfinite(shape.lengths[k]) && (!used || shape.lengths[k] > 0), who.str());
  }
  for (int d = 0; d < kDof; ++d) {
    std::ostringstream who;
    who << "pose parameter " << d << ": need finite min <= max and std >= 0, got min "
        << params.lower[d] << ", max " << params.upper[d] << ", std " << params.motion_std[d];
    require(std::isfinite(params.lower[d]) && std::isfinite(params.upper[d]) &&
                params.lower[d] <= params.upper[d] && std::isfinite(params.motion_std[d]) &&
                params.motion_std[d] >= 0,
            who.str());
  }
  const auto& L = shape.lengths;
  cone_length_ = {L[0], L[2], L[3], L[6], L[7], -L[10], -L[11], -L[14], -L[15], L[17]};
  const int pairs[][2] = {{kTorso, kLeftThigh},     {kLeftThigh, kLeftShin},       {kTorso, kRightThigh},
                          {kRightThigh, kRightShin}, {kTorso, kLeftUpperArm},       {kLeftUpperArm, kLeftForearm},
                          {kTorso, kRightUpperArm},  {kRightUpperArm, kRightForearm}, {kTorso, kHead}};
  for (auto& row : adjacent_) row.fill(false);
  for (const auto& p : pairs) adjacent_[p[0]][p[1]] = adjacent_[p[1]][p[0]] = true;
  for (int a = 0; a < kLimbs; ++a)
    for (int b = a + 1; b < kLimbs; ++b)
      if (!adjacent_[a][b]) tested_pairs_.emplace_back(a, b);
}

BodyModel BodyModel::default_model() {
  return BodyModel(BodyShape::default_adult(), PoseParameters::default_limits());
}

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
// Fewer poses than this go through the scalar code: a vector group costs about as much for one pose as
// for eight (forward kinematics: 2000 against 660 cycles a pose, self-intersection 580 against 210).
constexpr int kMinLanes = 3;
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

namespace {
#if SWARMTRACK_X86_DISPATCH
// The 31 pairs of compares in four vectors, without a branch per parameter (a NaN fails both, as in the
// loop below). The search calls this for every particle of every pass.
SWARMTRACK_AVX512 bool within_limits_avx512(const double* q, const double* lower, const double* upper) {
  __mmask8 outside = 0;
  for (int k = 0; k < kDof; k += 8) {
    const __mmask8 lanes = static_cast<__mmask8>(0xFFu >> std::max(0, k + 8 - kDof));
    const __m512d x = _mm512_maskz_loadu_pd(lanes, q + k);
    const __mmask8 above = _mm512_mask_cmp_pd_mask(lanes, x, _mm512_maskz_loadu_pd(lanes, lower + k), _CMP_GE_OQ);
    outside |= lanes & ~_mm512_mask_cmp_pd_mask(above, x, _mm512_maskz_loadu_pd(lanes, upper + k), _CMP_LE_OQ);
  }
  return outside == 0;
}
#endif
}  // namespace

bool within_limits(const BodyModel& model, const double* q) {
  const PoseParameters& p = model.pose_parameters();
#if SWARMTRACK_X86_DISPATCH
  if (cpu_has_avx512()) return within_limits_avx512(q, p.lower.data(), p.upper.data());
#endif
  for (int d = 0; d < kDof; ++d)
    if (!(q[d] >= p.lower[d] && q[d] <= p.upper[d])) return false;
  return true;
}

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

namespace {
#if SWARMTRACK_X86_DISPATCH
// model.inner_radius(limb, t) in the lanes: the same operations.
[[gnu::always_inline]] SWARMTRACK_AVX512 inline __m512d inner_radius8(const BodyModel& model, int limb, __m512d t) {
  const LimbShape& l = model.shape().limbs[limb];
  return _mm512_mul_pd(_mm512_set1_pd(std::min(l.x_scale, l.y_scale)),
                       _mm512_add_pd(_mm512_set1_pd(l.bottom_radius), _mm512_mul_pd(t, _mm512_set1_pd(l.top_radius - l.bottom_radius))));
}
[[gnu::always_inline]] SWARMTRACK_AVX512 inline __m512d dot8(const __m512d* a, const __m512d* b) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(a[0], b[0]), _mm512_mul_pd(a[1], b[1])), _mm512_mul_pd(a[2], b[2]));
}
// std::clamp(x, 0, 1): x itself unless below 0 or above 1 (NaN stays NaN, -0 stays -0).
[[gnu::always_inline]] SWARMTRACK_AVX512 inline __m512d clamp_unit8(__m512d x) {
  x = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(x, _mm512_setzero_pd(), _CMP_LT_OQ), x, _mm512_setzero_pd());
  return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(_mm512_set1_pd(1.0), x, _CMP_LT_OQ), x, _mm512_set1_pd(1.0));
}
// segment_distance_squared of eight segment pairs, one per lane (p0[k]: coordinate k of each lane's
// p0): every branch computed, each lane keeping its own branch's values, by the same operations in the
// same order (Eigen's dot and squaredNorm sum left to right), so the same bits.
SWARMTRACK_AVX512 inline __m512d segment_distance_squared8(const __m512d* p0, const __m512d* p1, const __m512d* q0,
                                                           const __m512d* q1, __m512d& s, __m512d& t) {
  __m512d u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = _mm512_sub_pd(p1[k], p0[k]), v[k] = _mm512_sub_pd(q1[k], q0[k]), w[k] = _mm512_sub_pd(p0[k], q0[k]);
  const __m512d a = dot8(u, u), b = dot8(u, v), c = dot8(v, v), d = dot8(u, w), e = dot8(v, w);
  const __m512d denom = _mm512_sub_pd(_mm512_mul_pd(a, c), _mm512_mul_pd(b, b));
  const __m512d eps = _mm512_set1_pd(1e-12), zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  const __mmask8 a_small = _mm512_cmp_pd_mask(a, eps, _CMP_LE_OQ), c_small = _mm512_cmp_pd_mask(c, eps, _CMP_LE_OQ);
  const __m512d s_at_t0 = clamp_unit8(_mm512_div_pd(_mm512_sub_pd(zero, d), a));  // clamp(-d / a)
  // Both long: the lines' closest point (s = 0 when parallel), then t, then clamped in turn.
  const __mmask8 skew = _mm512_cmp_pd_mask(denom, _mm512_mul_pd(_mm512_mul_pd(eps, a), c), _CMP_GT_OQ);
  __m512d sl = _mm512_maskz_mov_pd(skew, clamp_unit8(_mm512_div_pd(_mm512_sub_pd(_mm512_mul_pd(b, e), _mm512_mul_pd(c, d)), denom)));
  __m512d tl = _mm512_div_pd(_mm512_add_pd(_mm512_mul_pd(b, sl), e), c);
  const __mmask8 below = _mm512_cmp_pd_mask(tl, zero, _CMP_LT_OQ);
  const __mmask8 above = static_cast<__mmask8>(~below & _mm512_cmp_pd_mask(tl, one, _CMP_GT_OQ));
  sl = _mm512_mask_blend_pd(below, sl, s_at_t0);
  sl = _mm512_mask_blend_pd(above, sl, clamp_unit8(_mm512_div_pd(_mm512_sub_pd(b, d), a)));
  tl = _mm512_mask_blend_pd(below, tl, zero);
  tl = _mm512_mask_blend_pd(above, tl, one);
  // a short: s = 0, t = clamp(e / c); c short: t = 0, s = clamp(-d / a); both: s = t = 0.
  const __mmask8 only_a = static_cast<__mmask8>(a_small & ~c_small), only_c = static_cast<__mmask8>(c_small & ~a_small);
  const __mmask8 both = static_cast<__mmask8>(a_small & c_small);
  s = _mm512_mask_blend_pd(static_cast<__mmask8>(a_small), sl, zero);
  s = _mm512_mask_blend_pd(only_c, s, s_at_t0);
  t = _mm512_mask_blend_pd(only_a, tl, clamp_unit8(_mm512_div_pd(e, c)));
  t = _mm512_mask_blend_pd(static_cast<__mmask8>(only_c | both), t, zero);
  __m512d r[3];
  for (int k = 0; k < 3; ++k) r[k] = _mm512_sub_pd(_mm512_add_pd(w[k], _mm512_mul_pd(s, u[k])), _mm512_mul_pd(t, v[k]));
  return dot8(r, r);
}

SWARMTRACK_AVX512 void segment_distance_squared_avx512(const double* const* p0, const double* const* p1,
                                                       const double* const* q0, const double* const* q1, double* d2,
                                                       double* s, double* t) {
  __m512d P0[3], P1[3], Q0[3], Q1[3], S, T;
  for (int k = 0; k < 3; ++k)
    P0[k] = _mm512_loadu_pd(p0[k]), P1[k] = _mm512_loadu_pd(p1[k]), Q0[k] = _mm512_loadu_pd(q0[k]), Q1[k] = _mm512_loadu_pd(q1[k]);
  _mm512_storeu_pd(d2, segment_distance_squared8(P0, P1, Q0, Q1, S, T));
  _mm512_storeu_pd(s, S), _mm512_storeu_pd(t, T);
}
#endif
}  // namespace

void segment_distance_squared_lanes(const double* const* p0, const double* const* p1, const double* const* q0,
                                    const double* const* q1, double* d2, double* s, double* t) {
#if SWARMTRACK_X86_DISPATCH
  if (cpu_has_avx512()) return segment_distance_squared_avx512(p0, p1, q0, q1, d2, s, t);
#endif
  for (int l = 0; l < kPoseLanes; ++l) {
    const Vector3d P0(p0[0][l], p0[1][l], p0[2][l]), P1(p1[0][l], p1[1][l], p1[2][l]);
    const Vector3d Q0(q0[0][l], q0[1][l], q0[2][l]), Q1(q1[0][l], q1[1][l], q1[2][l]);
    d2[l] = segment_distance_squared(P0, P1, Q0, Q1, s[l], t[l]);
  }
}

namespace {
#if SWARMTRACK_X86_DISPATCH
// self_intersecting for eight workspaces at once: the boxes of every pose in the lanes of a vector (the
// same operations as above: the same boxes to the bit), then for each pair whose boxes overlap in some
// lane, limbs_touch in the lanes (the same operations again).
SWARMTRACK_AVX512 void self_intersecting_avx512(const BodyModel& model, const Workspace* ws, int count, bool* out) {
  const __mmask8 poses = static_cast<__mmask8>((1u << count) - 1);
  constexpr long kStride = sizeof(Workspace) / sizeof(double);
  const __m512i stride = _mm512_setr_epi64(0, kStride, 2 * kStride, 3 * kStride, 4 * kStride, 5 * kStride, 6 * kStride, 7 * kStride);
  __m512d origin[kLimbs][3], end[kLimbs][3], lo[kLimbs][3], hi[kLimbs][3];
  for (int l = 0; l < kLimbs; ++l) {
    // The limb's z axis and origin (its doubles 6 to 11: R column-major, then t), a pose per lane.
    __m512d axis[6];
    const double* first = reinterpret_cast<const double*>(ws) + l * 12 + 6;
    for (int k = 0; k < 6; ++k) axis[k] = _mm512_mask_i64gather_pd(_mm512_setzero_pd(), poses, stride, first + k, 8);
    const __m512d length = _mm512_set1_pd(model.cone_length(l)), grow = _mm512_set1_pd(box_growth(model, l));
    for (int r = 0; r < 3; ++r) {
      const __m512d t = origin[l][r] = axis[3 + r], e = end[l][r] = _mm512_add_pd(t, _mm512_mul_pd(length, axis[r]));  // along_z
      // min_pd(e, t) is std::min(t, e), as Eigen's cwiseMin, also for NaN and signed zeros; so for max.
      lo[l][r] = _mm512_sub_pd(_mm512_min_pd(e, t), grow), hi[l][r] = _mm512_add_pd(_mm512_max_pd(e, t), grow);
    }
  }
  __mmask8 found = 0;
  for (const auto& [i, j] : model.tested_pairs()) {
    __mmask8 overlap = static_cast<__mmask8>(poses & ~found);
    for (int r : {2, 0, 1})  // not (lo > hi), as the scalar test skips a pair
      overlap = _mm512_mask_cmp_pd_mask(overlap, lo[i][r], hi[j][r], _CMP_NGT_UQ) &
                _mm512_mask_cmp_pd_mask(overlap, lo[j][r], hi[i][r], _CMP_NGT_UQ);
    if (!overlap) continue;
    __m512d s, t;
    const __m512d d2 = segment_distance_squared8(origin[i], end[i], origin[j], end[j], s, t);
    // model.reach in the lanes: the same operations (max(x, 0) is x for the positive sums).
    const __m512d reach = _mm512_max_pd(_mm512_sub_pd(_mm512_add_pd(inner_radius8(model, i, s), inner_radius8(model, j, t)),
                                                      _mm512_set1_pd(model.self_intersection_tolerance())),
                                        _mm512_setzero_pd());
    found |= _mm512_mask_cmp_pd_mask(overlap, d2, _mm512_mul_pd(reach, reach), _CMP_LT_OQ);
  }
  for (int p = 0; p < count; ++p) out[p] = found >> p & 1;
}
#endif
}  // namespace

void self_intersecting_lanes(const BodyModel& model, const Workspace* ws, int count, bool* out) {
#if SWARMTRACK_X86_DISPATCH
  if (cpu_has_avx512()) {
    int b = 0;
    for (; count - b >= kMinLanes; b += kPoseLanes) self_intersecting_avx512(model, ws + b, std::min(kPoseLanes, count - b), out + b);
    for (; b < count; ++b) out[b] = self_intersecting(model, ws[b]);
    return;
  }
#endif
  for (int p = 0; p < count; ++p) out[p] = self_intersecting(model, ws[p]);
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
