#include "skelcap/eval/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include <nlohmann/json.hpp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

JointPositions Standing(double x) {
  JointPositions p;
  for (int j = 0; j < kNumJoints; ++j) p[j] = Vec3(x + 0.01 * j, 0.02 * j, 0.1 * j);
  return p;
}

JointTable Table(int n) {
  JointTable t;
  for (int f = 0; f < n; ++f) t.rows.push_back({f, Standing(0.1 * f)});
  return t;
}

TEST(MetricsTest, KnownOffsetsGiveKnownErrors) {
  const JointTable truth = Table(10);
  JointTable pred = truth;
  // Frame 3: every joint 20 mm off; frame 7: one joint 150 mm off.
  for (auto& p : *pred.rows[3].joints) p += Vec3(0.02, 0, 0);
  (*pred.rows[7].joints)[kLWrist] += Vec3(0, 0.15, 0);
  const EvalResult r = EvaluateJoints(pred, truth);
  EXPECT_EQ(r.truth_frames, 10);
  EXPECT_EQ(r.compared_frames, 10);
  EXPECT_EQ(r.missing_frames, 0);
  EXPECT_NEAR(r.mpjpe_m, (15 * 0.02 + 0.15) / (10.0 * 15), 1e-12);
  EXPECT_NEAR(r.per_joint_mpjpe_m[kLWrist], (0.02 + 0.15) / 10, 1e-12);
  EXPECT_NEAR(r.per_joint_mpjpe_m[kPelvis], 0.02 / 10, 1e-12);
  EXPECT_NEAR(r.max_m, 0.15, 1e-12);
  EXPECT_EQ(r.median_m, 0.0);
  ASSERT_EQ(r.pck.size(), 3u);
  EXPECT_NEAR(r.pck[0], 149.0 / 150.0, 1e-12);  // all but the wrist within 50 mm
  EXPECT_NEAR(r.pck[2], 1.0, 1e-12);            // 150 mm is inclusive
  EXPECT_EQ(r.mistracked_frames, 1);
  EXPECT_EQ(r.mistracked_frame_ids, std::vector<int>{7});
  ASSERT_FALSE(r.worst_frames.empty());
  EXPECT_EQ(r.worst_frames[0].frame, 3);  // 20 mm mean beats 10 mm mean
  EXPECT_EQ(r.worst_frames[1].worst_joint, kLWrist);
}

TEST(MetricsTest, MissingPredictionsAreMistracked) {
  const JointTable truth = Table(5);
  JointTable pred = truth;
  pred.rows[1].joints.reset();   // no estimate
  pred.rows.erase(pred.rows.begin() + 3);  // no row at all
  const EvalResult r = EvaluateJoints(pred, truth);
  EXPECT_EQ(r.compared_frames, 3);
  EXPECT_EQ(r.missing_frames, 2);
  EXPECT_EQ(r.mistracked_frame_ids, (std::vector<int>{1, 3}));
  EXPECT_EQ(r.mpjpe_m, 0.0);
}

TEST(MetricsTest, TruthFramesWithoutJointsAreSkipped) {
  JointTable truth = Table(4);
  truth.rows[2].joints.reset();
  JointTable pred = Table(4);
  const EvalResult r = EvaluateJoints(pred, truth);
  EXPECT_EQ(r.truth_frames, 3);
  EXPECT_EQ(r.compared_frames, 3);
}

TEST(MetricsTest, JsonAndReportCarryTheFigures) {
  const JointTable truth = Table(3);
  JointTable pred = truth;
  for (auto& p : *pred.rows[0].joints) p.z() += 0.03;
  const EvalResult r = EvaluateJoints(pred, truth);
  const nlohmann::json j = r.ToJson();
  EXPECT_EQ(j["format"], "skelcap-eval");
  EXPECT_NEAR(j["mpjpe_mm"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j["per_joint_mm"]["head"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j["pck"]["50"].get<double>(), 1.0, 1e-12);
  EXPECT_NE(r.Report().find("MPJPE 10.0 mm"), std::string::npos);
}

// A skeleton scaled about the pelvis has every joint off by centimetres but
// every bone pointing the right way; a forearm turned by 40 degrees is off by
// direction whatever its length error.
TEST(MetricsTest, BoneDirectionsIgnoreLengthsAndCatchATurnedBone) {
  const JointTable truth = Table(4);
  JointTable pred = truth;
  for (auto& row : pred.rows) {
    const Vec3 pelvis = (*row.joints)[kPelvis];
    for (auto& p : *row.joints) p = pelvis + 0.8 * (p - pelvis);  // every bone 20 % short
  }
  // Frame 2: the right forearm turned by 40 degrees about its elbow (in the x-z plane).
  JointPositions& f2 = *pred.rows[2].joints;
  const Vec3 forearm = f2[kRWrist] - f2[kRElbow];
  const double a = 40.0 * M_PI / 180.0;
  const Eigen::AngleAxisd turn(a, forearm.cross(Vec3::UnitY()).normalized());
  f2[kRWrist] = f2[kRElbow] + turn * forearm;
  pred.rows[3].joints.reset();  // no pose: off by direction too
  const EvalResult r = EvaluateJoints(pred, truth);
  EXPECT_EQ(r.mistracked_frames, 4);  // 20 % shorter bones move the joints > 100 mm
  EXPECT_EQ(r.bone_off_frame_ids, (std::vector<int>{2, 3}));
  EXPECT_EQ(r.bone_off_frames, 2);
  ASSERT_EQ(r.per_frame.size(), 3u);
  EXPECT_NEAR(r.per_frame[0].max_bone_rad, 0.0, 1e-7);
  EXPECT_NEAR(r.per_frame[2].max_bone_rad, a, 1e-9);
  EXPECT_EQ(r.per_frame[2].worst_bone, 5);  // r_forearm
  EXPECT_NEAR(r.per_bone_mean_rad[5], a / 3.0, 1e-9);
  EXPECT_NEAR(r.mean_bone_rad, a / 30.0, 1e-9);
  // A looser threshold lets the 40-degree forearm pass.
  EvalOptions loose;
  loose.bone_threshold_rad = 45.0 * M_PI / 180.0;
  EXPECT_EQ(EvaluateJoints(pred, truth, loose).bone_off_frame_ids, std::vector<int>{3});
  const nlohmann::json j = r.ToJson();
  EXPECT_EQ(j["bone_off_frames"].get<int>(), 2);
  EXPECT_NEAR(j["per_bone_deg"]["r_forearm"].get<double>(), 40.0 / 3.0, 1e-9);
  EXPECT_NE(r.Report().find("frames with a bone > 30 deg off: 2 of 4"), std::string::npos);
}

TEST(MetricsTest, SystematicOffsetsAreInTheTruthsBodyFrame) {
  // A body turning on the spot (heading 0.3 rad per frame, hips 0.2 m apart);
  // the prediction puts the pelvis 20 mm in front of the truth and 5 mm low
  // on every frame (a constant offset in the body frame, not in the world),
  // and the left wrist 30 mm to the left on even frames, to the right on odd
  // ones (no constant offset).
  JointTable truth, pred;
  for (int f = 0; f < 8; ++f) {
    const double h = 0.3 * f;
    const Vec3 fwd(std::cos(h), std::sin(h), 0.0), left(-std::sin(h), std::cos(h), 0.0);
    JointPositions t = Standing(0.0);
    t[kLHip] = Vec3(1, 2, 0.9) + 0.1 * left;
    t[kRHip] = Vec3(1, 2, 0.9) - 0.1 * left;
    JointPositions p = t;
    p[kPelvis] += 0.020 * fwd - Vec3(0, 0, 0.005);
    p[kLWrist] += (f % 2 == 0 ? 0.030 : -0.030) * left;
    truth.rows.push_back({f, t});
    pred.rows.push_back({f, p});
  }
  const EvalResult r = EvaluateJoints(pred, truth);
  EXPECT_EQ(r.offset_frames, 8);
  EXPECT_NEAR(r.per_joint_offset_m[kPelvis].x(), 0.020, 1e-12);
  EXPECT_NEAR(r.per_joint_offset_m[kPelvis].y(), 0.0, 1e-12);
  EXPECT_NEAR(r.per_joint_offset_m[kPelvis].z(), -0.005, 1e-12);
  EXPECT_NEAR(r.per_joint_offset_m[kLWrist].norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.per_joint_offset_m[kNeck].norm(), 0.0, 1e-12);
  // The pelvis' offset is removed, the wrist's alternating error stays.
  EXPECT_NEAR(r.mpjpe_m, (std::hypot(0.020, 0.005) + 0.030) / 15, 1e-12);
  EXPECT_NEAR(r.debiased_mpjpe_m, 0.030 / 15, 1e-12);
  EXPECT_NE(r.Report().find("MPJPE without each joint's constant offset: 2.0 mm"), std::string::npos)
      << r.Report();
  const nlohmann::json j = r.ToJson();
  EXPECT_NEAR(j.at("per_joint_offset_mm").at("pelvis").at("forward").get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(j.at("debiased_mpjpe_mm").get<double>(), 2.0, 1e-9);
  // Truth hips on top of each other (no body frame): no offsets.
  for (auto& row : truth.rows) (*row.joints)[kLHip] = (*row.joints)[kRHip] + Vec3(0, 0, 0.1);
  EXPECT_EQ(EvaluateJoints(pred, truth).offset_frames, 0);
}

TEST(MetricsTest, BadOptionsAndEmptyTruthThrow) {
  const JointTable truth = Table(2);
  EvalOptions bad;
  bad.mistrack_threshold_m = 0.0;
  EXPECT_THROW(EvaluateJoints(truth, truth, bad), Error);
  bad = {};
  bad.pck_thresholds_m = {-1.0};
  EXPECT_THROW(EvaluateJoints(truth, truth, bad), Error);
  bad = {};
  bad.bone_threshold_rad = 0.0;
  EXPECT_THROW(EvaluateJoints(truth, truth, bad), Error);
  EXPECT_THROW(EvaluateJoints(truth, JointTable{}, {}), Error);
}

}  // namespace
}  // namespace skelcap
