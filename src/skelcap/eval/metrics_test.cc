#include "skelcap/eval/metrics.h"

#include <gtest/gtest.h>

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

TEST(MetricsTest, BadOptionsAndEmptyTruthThrow) {
  const JointTable truth = Table(2);
  EvalOptions bad;
  bad.mistrack_threshold_m = 0.0;
  EXPECT_THROW(EvaluateJoints(truth, truth, bad), Error);
  bad = {};
  bad.pck_thresholds_m = {-1.0};
  EXPECT_THROW(EvaluateJoints(truth, truth, bad), Error);
  EXPECT_THROW(EvaluateJoints(truth, JointTable{}, {}), Error);
}

}  // namespace
}  // namespace skelcap
