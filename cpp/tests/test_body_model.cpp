#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "swarmtrack/body_model.hpp"
#include "swarmtrack/pose_diagnostics.hpp"
#include "swarmtrack/thread_pool.hpp"

using namespace swarmtrack;

namespace {
PoseVector random_pose(const BodyModel& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  PoseVector q;
  const auto& p = m.pose_parameters();
  for (int d = 0; d < kDof; ++d) {
    const double lo = std::max(p.lower[d], -4.0), hi = std::min(p.upper[d], 4.0);
    q[d] = lo + (hi - lo) * u(rng);
  }
  q.segment<3>(3) = Eigen::Vector3d(100, -200, 950);
  return q;
}
}  // namespace

TEST(BodyModel, DefaultPoseJointCentres) {
  const BodyModel m = BodyModel::default_model();
  const auto& L = m.shape().lengths;
  PoseVector q = PoseVector::Zero();
  q[5] = 1000;
  Workspace ws;
  forward_kinematics(m, q.data(), ws);
  // Zero pose: upright, left = +y, legs straight down, head up.
  EXPECT_NEAR((ws.joints[kThorax] - Eigen::Vector3d(0, 0, 1000 + L[0])).norm(), 0, 1e-9);
  EXPECT_NEAR((ws.joints[kLeftHip] - Eigen::Vector3d(0, L[1], 1000)).norm(), 0, 1e-9);
  EXPECT_NEAR((ws.joints[kRightAnkle] - Eigen::Vector3d(0, -L[5], 1000 - L[6] - L[7])).norm(), 0, 1e-9);
  EXPECT_NEAR((ws.joints[kLeftShoulder] - Eigen::Vector3d(0, L[9], 1000 + L[0])).norm(), 0, 1e-9);
  EXPECT_NEAR((ws.joints[kHeadTop] - Eigen::Vector3d(0, 0, 1000 + L[0] + L[17])).norm(), 0, 1e-9);
}

TEST(BodyModel, FramesAreRotationsAndLimbLengthsHold) {
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(3);
  Workspace ws;
  for (int trial = 0; trial < 200; ++trial) {
    const PoseVector q = random_pose(m, rng);
    forward_kinematics(m, q.data(), ws);
    for (int l = 0; l < kLimbs; ++l) {
      const Eigen::Matrix3d& R = ws.limb[l].R;
      EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    }
    const auto& L = m.shape().lengths;
    EXPECT_NEAR((ws.joints[kLeftKnee] - ws.joints[kLeftHip]).norm(), L[2], 1e-9);
    EXPECT_NEAR((ws.joints[kLeftAnkle] - ws.joints[kLeftKnee]).norm(), L[3], 1e-9);
    EXPECT_NEAR((ws.joints[kRightElbow] - ws.joints[kRightShoulder]).norm(), L[14], 1e-9);
    EXPECT_NEAR((ws.joints[kRightWrist] - ws.joints[kRightElbow]).norm(), L[15], 1e-9);
    EXPECT_NEAR((ws.joints[kHeadTop] - ws.joints[kNeck]).norm(), L[17], 1e-9);
  }
}

TEST(BodyModel, SegmentDistanceMatchesDenseSearch) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 100);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Vector3d p0(n(rng), n(rng), n(rng)), p1(n(rng), n(rng), n(rng));
    Eigen::Vector3d q0(n(rng), n(rng), n(rng)), q1(n(rng), n(rng), n(rng));
    if (trial % 10 == 0) q1 = q0 + (p1 - p0);  // parallel segments
    double s, t;
    const double d = std::sqrt(segment_distance_squared(p0, p1, q0, q1, s, t));
    double best = 1e300;
    for (int i = 0; i <= 200; ++i)
      for (int j = 0; j <= 200; ++j)
        best = std::min(best, ((p0 + (p1 - p0) * (i / 200.0)) - (q0 + (q1 - q0) * (j / 200.0))).norm());
    EXPECT_LE(d, best + 1e-9);
    EXPECT_GE(d, best - 3.0);  // the grid step is at most ~3 mm here
    EXPECT_NEAR(d, ((p0 + s * (p1 - p0)) - (q0 + t * (q1 - q0))).norm(), 1e-9);
  }
}

TEST(BodyModel, SegmentDistanceInLanesIsTheScalarDistanceBitForBit) {
  // Every branch of the scalar code: general pairs (either end clamped), parallel and collinear ones,
  // one or both segments a point, and lengths at the 1e-12 threshold.
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0, 100);
  std::uniform_int_distribution<int> kind(0, 7);
  int branches[4] = {0, 0, 0, 0};  // s at 0, s at 1, t at 0, t at 1 (clamped ends)
  for (int trial = 0; trial < 500; ++trial) {
    double c[4][3][kPoseLanes];  // p0, p1, q0, q1: coordinate k of lane l
    for (int l = 0; l < kPoseLanes; ++l) {
      Eigen::Vector3d p0(n(rng), n(rng), n(rng)), p1(n(rng), n(rng), n(rng));
      Eigen::Vector3d q0(n(rng), n(rng), n(rng)), q1(n(rng), n(rng), n(rng));
      switch (kind(rng)) {
        case 0: q1 = q0 + (p1 - p0); break;                        // parallel
        case 1: q0 = p0 + 0.3 * (p1 - p0), q1 = p0 + 1.7 * (p1 - p0); break;  // collinear, overlapping
        case 2: p1 = p0; break;                                    // p a point
        case 3: q1 = q0; break;                                    // q a point
        case 4: p1 = p0, q1 = q0; break;                           // both points
        case 5: p1 = p0 + Eigen::Vector3d(1e-6, 0, 0); break;      // |u|^2 = 1e-12
        default: break;
      }
      const Eigen::Vector3d* ends[4] = {&p0, &p1, &q0, &q1};
      for (int e = 0; e < 4; ++e)
        for (int k = 0; k < 3; ++k) c[e][k][l] = (*ends[e])[k];
    }
    const double* rows[4][3];
    for (int e = 0; e < 4; ++e)
      for (int k = 0; k < 3; ++k) rows[e][k] = c[e][k];
    double d2[kPoseLanes], s[kPoseLanes], t[kPoseLanes];
    segment_distance_squared_lanes(rows[0], rows[1], rows[2], rows[3], d2, s, t);
    for (int l = 0; l < kPoseLanes; ++l) {
      Eigen::Vector3d v[4];
      for (int e = 0; e < 4; ++e) v[e] = Eigen::Vector3d(c[e][0][l], c[e][1][l], c[e][2][l]);
      double s1, t1;
      const double e2 = segment_distance_squared(v[0], v[1], v[2], v[3], s1, t1);
      ASSERT_EQ(std::memcmp(&e2, &d2[l], sizeof e2), 0) << "trial " << trial << " lane " << l << ": " << e2 << " " << d2[l];
      ASSERT_EQ(std::memcmp(&s1, &s[l], sizeof s1), 0) << "trial " << trial << " lane " << l;
      ASSERT_EQ(std::memcmp(&t1, &t[l], sizeof t1), 0) << "trial " << trial << " lane " << l;
      branches[0] += s1 == 0, branches[1] += s1 == 1, branches[2] += t1 == 0, branches[3] += t1 == 1;
    }
  }
  for (int b = 0; b < 4; ++b) EXPECT_GT(branches[b], 50) << "clamped end " << b;
}

TEST(BodyModel, WithinLimitsChecksEveryParameterAtItsBounds) {
  // Each parameter in turn at, just inside and just outside each bound, and NaN; the rest random inside.
  // (The AVX-512 path tests the 31 parameters in four vectors: this catches a lane it drops.) No DOF
  // periodic here: the default model's heading is, and its limits are not tested (next test).
  const BodyModel m(BodyShape::default_adult(), PoseParameters::default_limits(), 0, std::vector<int>{});
  const PoseParameters& p = m.pose_parameters();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int outside = 0;
  for (int d = 0; d < kDof; ++d)
    for (int k = 0; k < 7; ++k) {
      PoseVector q;
      for (int e = 0; e < kDof; ++e) q[e] = p.lower[e] + unit(rng) * (p.upper[e] - p.lower[e]);
      const double values[7] = {p.lower[d], p.upper[d], std::nextafter(p.lower[d], -1e9), std::nextafter(p.upper[d], 1e9),
                                std::nextafter(p.lower[d], 1e9), std::nextafter(p.upper[d], -1e9), std::nan("")};
      q[d] = values[k];
      const bool expected = k < 2 || k == 4 || k == 5;
      EXPECT_EQ(within_limits(m, q.data()), expected) << "parameter " << d << " case " << k;
      outside += !expected;
    }
  EXPECT_EQ(outside, 3 * kDof);
}

TEST(BodyModel, PeriodicDofsHaveNoLimitsButNaNIsNeverWithin) {
  const BodyModel m = BodyModel::default_model();
  ASSERT_EQ(m.periodic_dofs(), std::vector<int>{BodyModel::kHeading});  // its heading spans several turns
  PoseVector q = BodyModel::default_pose();
  for (const double heading : {m.pose_parameters().upper[2] + 1.0, m.pose_parameters().lower[2] - 100.0, 1e12}) {
    q[2] = heading;
    EXPECT_TRUE(within_limits(m, q.data())) << heading;
  }
  q[2] = std::nan("");
  EXPECT_FALSE(within_limits(m, q.data()));
  q[2] = 0;
  q[1] = 4.0;  // beyond q1's limits of -pi..pi
  EXPECT_FALSE(within_limits(m, q.data()));
  const BodyModel marked(m.shape(), m.pose_parameters(), 0, std::vector<int>{1, 2});
  EXPECT_TRUE(within_limits(marked, q.data()));
  PoseParameters narrow = m.pose_parameters();
  narrow.lower[2] = -3, narrow.upper[2] = 3;  // less than a whole turn: the heading has limits
  EXPECT_TRUE(BodyModel(m.shape(), narrow).periodic_dofs().empty());
  EXPECT_THROW(BodyModel(m.shape(), narrow, 0, std::vector<int>{31}), std::invalid_argument);
}

TEST(BodyModel, HardPrior) {
  const BodyModel m = BodyModel::default_model();
  EXPECT_EQ(m.tested_pairs().size(), 45u - 9u);  // every pair but the 9 joints
  PoseVector q = BodyModel::default_pose();
  Workspace ws;
  forward_kinematics(m, q.data(), ws);
  EXPECT_TRUE(within_limits(m, q.data()));
  EXPECT_FALSE(self_intersecting(m, ws));
  // Left knee bent forwards beyond its limit.
  PoseVector bad = q;
  bad[9] = 0.5;
  EXPECT_FALSE(within_limits(m, bad.data()));
  // Left forearm folded across the torso: inside the limits, but intersecting.
  PoseVector cross = q;
  cross[16] = -0.6;
  cross[19] = -2.4;
  cross[18] = 1.5;
  forward_kinematics(m, cross.data(), ws);
  EXPECT_TRUE(within_limits(m, cross.data()));
  EXPECT_TRUE(self_intersecting(m, ws));
  // Legs crossed: left thigh swung across the right one.
  PoseVector legs = q;
  legs[6] = -0.4;
  legs[10] = 0.4;
  forward_kinematics(m, legs.data(), ws);
  EXPECT_TRUE(self_intersecting(m, ws));
}

TEST(BodyModel, RejectsBadShape) {
  BodyShape s = BodyShape::default_adult();
  s.lengths[3] = -1;
  EXPECT_THROW(BodyModel(s, PoseParameters::default_limits()), std::invalid_argument);
  s = BodyShape::default_adult();
  s.limbs[2].top_radius = std::nan("");
  EXPECT_THROW(BodyModel(s, PoseParameters::default_limits()), std::invalid_argument);
  PoseParameters p = PoseParameters::default_limits();
  p.lower[4] = p.upper[4] + 1;
  EXPECT_THROW(BodyModel(BodyShape::default_adult(), p), std::invalid_argument);
  EXPECT_THROW(BodyModel(BodyShape::default_adult(), PoseParameters::default_limits(), -1), std::invalid_argument);
}

TEST(BodyModel, UnusedLengthsNeedOnlyBeFinite) {
  BodyShape s = BodyShape::default_adult();
  for (int k : {4, 8, 12, 16}) s.lengths[k] = k == 8 ? -3 : 0;  // feet and hands: not in the chain
  EXPECT_NO_THROW(BodyModel(s, PoseParameters::default_limits()));
  s.lengths[12] = INFINITY;
  EXPECT_THROW(BodyModel(s, PoseParameters::default_limits()), std::invalid_argument);
  s = BodyShape::default_adult();
  s.lengths[17] = 0;  // the head's length is used
  try {
    BodyModel(s, PoseParameters::default_limits());
    FAIL() << "L[17] = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "length L[17] = 0 must be finite and positive");
  }
}

TEST(BodyModel, ToleranceInLanesIsTheScalarTestAndTheReportedDepths) {
  std::mt19937_64 rng(29);
  const BodyModel exact = BodyModel::default_model();
  for (double tol : {0.0, 12.5}) {
    const BodyModel m(exact.shape(), exact.pose_parameters(), tol);
    std::vector<Workspace> ws(256);
    for (auto& w : ws) forward_kinematics(m, random_pose(m, rng).data(), w);
    std::vector<char> scalar(ws.size());
    for (std::size_t i = 0; i < ws.size(); i += 16) {
      bool out[16];
      self_intersecting_lanes(m, ws.data() + i, 16, out);
      for (int k = 0; k < 16; ++k) {
        scalar[i + k] = self_intersecting(m, ws[i + k]);
        ASSERT_EQ(out[k], static_cast<bool>(scalar[i + k])) << "tolerance " << tol << ", pose " << i + k;
      }
    }
    int loosened = 0;
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const auto found = limb_penetrations(m, ws[i]);
      EXPECT_EQ(!found.empty(), static_cast<bool>(scalar[i])) << "pose " << i;
      for (const auto& p : found) EXPECT_GT(p.depth_mm, tol);
      loosened += tol > 0 && self_intersecting(exact, ws[i]) && !scalar[i];
    }
    if (tol > 0) EXPECT_GT(loosened, 5);  // the tolerance accepts some poses the exact test rejects
  }
}

TEST(BodyModel, BatchResultsIndependentOfThreads) {
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(9);
  RowMatrixXd poses(3000, kDof);
  for (int i = 0; i < poses.rows(); ++i) poses.row(i) = random_pose(m, rng).transpose();
  for (int i = 0; i < poses.rows(); i += 5) poses(i, 6 + i % 25) = m.pose_parameters().upper[6 + i % 25] + 0.1;
  std::vector<double> a(poses.rows() * kMarkers * 3), b(a.size());
  std::unique_ptr<bool[]> va(new bool[poses.rows()]), vb(new bool[poses.rows()]);
  ThreadPool one(1), two(2);
  batch_markers(m, poses, a.data(), one);
  batch_markers(m, poses, b.data(), two);
  EXPECT_EQ(a, b);
  batch_is_valid(m, poses, va.get(), one);
  batch_is_valid(m, poses, vb.get(), two);
  Workspace ws;
  for (int i = 0; i < poses.rows(); ++i) {
    ASSERT_EQ(va[i], vb[i]);
    ASSERT_EQ(va[i], is_valid(m, poses.row(i).data(), ws)) << "pose " << i;
  }
}

TEST(BodyModel, KinematicsInLanesIsTheScalarKinematicsBitForBit) {
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  // Poses within the limits, far outside them, with angles past the vectorised cos/sin's range, and
  // zero angles (exact zeros in the frames); every count of poses from 1 to 19.
  std::vector<PoseVector> poses;
  for (int i = 0; i < 200; ++i) {
    PoseVector q = random_pose(m, rng);
    if (i % 4 == 1) q *= 50;
    if (i % 4 == 2) q[i % kDof] = 1e7 * u(rng);
    if (i % 4 == 3) q.setZero();
    q.segment<3>(3) = Eigen::Vector3d(3000 * u(rng), 3000 * u(rng), 3000 * u(rng));
    poses.push_back(q);
  }
  for (int count = 1; count < 20; ++count)
    for (int start = 0; start + count <= static_cast<int>(poses.size()); start += 37) {
      std::vector<const double*> q(count);
      for (int k = 0; k < count; ++k) q[k] = poses[start + k].data();
      std::vector<Workspace> lanes(count);
      forward_kinematics_lanes(m, q.data(), count, lanes.data());
      for (int k = 0; k < count; ++k) {
        Workspace one;
        forward_kinematics(m, q[k], one);
        ASSERT_EQ(0, std::memcmp(&one, &lanes[k], sizeof one)) << "pose " << start + k << " of a block of " << count;
      }
    }
}

TEST(BodyModel, SelfIntersectionInLanesIsTheScalarTest) {
  const BodyModel m = BodyModel::default_model();
  std::mt19937_64 rng(23);
  // Random poses within the limits: about half of them intersect. Every count from 1 to 19.
  std::vector<Workspace> ws(400);
  for (auto& w : ws) forward_kinematics(m, random_pose(m, rng).data(), w);
  // Some with a NaN or an infinite coordinate (the scalar test then tests the pair exactly).
  for (int i = 7; i < 400; i += 50) ws[i].limb[i % kLimbs].t[i % 3] = i % 100 == 7 ? NAN : INFINITY;
  int intersecting = 0, total = 0;
  for (int count = 1; count < 20; ++count)
    for (int start = 0; start + count <= static_cast<int>(ws.size()); start += 29) {
      bool out[19];
      self_intersecting_lanes(m, ws.data() + start, count, out);
      for (int k = 0; k < count; ++k) {
        ASSERT_EQ(self_intersecting(m, ws[start + k]), out[k]) << "pose " << start + k << " of a block of " << count;
        intersecting += out[k], ++total;
      }
    }
  EXPECT_GT(intersecting, 100);  // both answers are exercised
  EXPECT_GT(total - intersecting, 100);
}
