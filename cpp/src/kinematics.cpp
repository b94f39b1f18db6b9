// Forward kinematics: the limb frames and joints of a pose (and eight poses at once through the per-level
// kernel, cpp/kernels/kinematics_kernels.cpp), the markers, is_valid (limits, kinematics,
// self-intersection), and the batch drivers over the thread pool.
#include "swarmtrack/body_model.hpp"

#include <algorithm>
#include <cmath>

#include "body_model_internal.hpp"
#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/kernel_dispatch.hpp"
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

static_assert(sizeof(Workspace) == kinematics_kernels::kWorkspaceDoubles * sizeof(double),
              "the kernels read and write a Workspace as a plain array of doubles");
static_assert(kinematics_kernels::kLanes == kPoseLanes, "the kernel's lanes are the batches' blocks");

kinematics_kernels::Model body_internal::kinematics_lanes(const BodyShape& shape) {
  kinematics_kernels::Model m{};
  std::copy(shape.lengths.begin(), shape.lengths.end(), m.length);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.rarm[r][c] = rarm()(r, c);
  // The values forward_kinematics turns by: the same calls, so the same bits.
  const CosSin minus_quarter = cos_sin(-kPi / 2), plus_quarter = cos_sin(kPi / 2);
  m.minus_quarter[0] = minus_quarter.c, m.minus_quarter[1] = minus_quarter.s;
  m.plus_quarter[0] = plus_quarter.c, m.plus_quarter[1] = plus_quarter.s;
  return m;
}

void forward_kinematics_lanes(const BodyModel& model, const double* const* q, int count, Workspace* ws) {
  if (count <= 0) return;
  // The 8-pose lanes of the dispatched level (cpp/kernels/kinematics_kernels.cpp; x86-64-v4 only).
  if (const auto lanes = kernels::chosen().forward_kinematics) {
    int b = 0;
    for (; count - b >= kMinLanes; b += kPoseLanes)
      lanes(model.kinematics_lanes(), q + b, std::min(kPoseLanes, count - b), reinterpret_cast<double*>(ws + b));
    for (; b < count; ++b) forward_kinematics(model, q[b], ws[b]);
    return;
  }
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
