#include "skelcap/fit/flexed_arm_seeds.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "skelcap/core/error.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/fit/tracker.h"

namespace skelcap {
namespace {

// A standing pose facing world +x with the left hand raised to the face
// (CMU 01_01's frame 0: the elbow out and down, the wrist at the chin).
Pose HandAtTheFace(const BodyModel& model) {
  Pose pose;
  pose.world_from_body.translation = Vec3(0.3, -0.2, model.rest_pelvis_height_m());
  for (int s : {kLUpperArm, kRUpperArm}) {
    const int k = model.segment_joint(s);
    const auto ab = model.AnglesForDirection(
        s, Vec3(0.0, s == kLUpperArm ? 0.15 : -0.15, -1.0).normalized());
    pose.angles[2 * k] = ab[0];
    pose.angles[2 * k + 1] = ab[1];
  }
  const std::vector<Pose> seeds = FlexedArmSeeds(model, pose, kLUpperArm, FlexedArmSeedOptions());
  return seeds.front();  // elbow down-out-forward, forearm to the face
}

JointPositions JointsAt(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  return model.Joints(kin);
}

TEST(FlexedArmSeedsTest, EverySeedPointsTheForearmUp) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  Pose pose;
  pose.world_from_body.translation = Vec3(0.0, 0.0, model.rest_pelvis_height_m());
  pose.world_from_body.rotation = Eigen::AngleAxisd(2.0, Vec3::UnitZ()).toRotationMatrix();
  const FlexedArmSeedOptions options;
  for (int upper_arm : {kLUpperArm, kRUpperArm}) {
    const std::vector<Pose> seeds = FlexedArmSeeds(model, pose, upper_arm, options);
    ASSERT_EQ(seeds.size(), 2 * options.upper_arm_directions.size());
    const int elbow = upper_arm == kLUpperArm ? kLElbow : kRElbow;
    const int wrist = upper_arm == kLUpperArm ? kLWrist : kRWrist;
    const int other_wrist = upper_arm == kLUpperArm ? kRWrist : kLWrist;
    const JointPositions rest = JointsAt(model, pose);
    for (const Pose& seed : seeds) {
      const JointPositions j = JointsAt(model, seed);
      EXPECT_GT(j[wrist].z(), j[elbow].z() + 0.1) << kSegmentNames[upper_arm];
      EXPECT_LT(j[elbow].z(), rest[kNeck].z()) << kSegmentNames[upper_arm];
      EXPECT_LT((j[other_wrist] - rest[other_wrist]).norm(), 1e-12);  // the other arm stays
    }
  }
}

TEST(FlexedArmSeedsTest, OptionsWithAnUpperArmPointingUpAreRejected) {
  FlexedArmSeedOptions options;
  options.upper_arm_directions = {Vec3(0.0, 0.5, 0.5)};
  EXPECT_THROW(options.Check(), Error);
  FlexedArmSeedOptions negative;
  negative.min_gain_nats = -0.1;
  EXPECT_THROW(negative.Check(), Error);
}

// The hand at the face, started with that forearm hanging (the start's arms
// down): the plain fit leaves it down, a flexed-arm re-seed brings it up.
TEST(FlexedArmSeedsTest, ReseedRaisesAHangingForearmToTheFace) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const Pose truth = HandAtTheFace(model);
  std::mt19937 rng(7);
  const std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
  Pose start = truth;
  for (int s : {kLUpperArm, kLForearm}) {
    const int k = model.segment_joint(s);
    const auto ab = model.AnglesForDirection(s, s == kLUpperArm ? Vec3(0.0, 0.15, -1.0).normalized()
                                                                : Vec3(0.2, 0.0, -1.0).normalized());
    start.angles[2 * k] = ab[0];
    start.angles[2 * k + 1] = ab[1];
  }
  PoseFitter fitter(&model);
  const FitOptions fit = InitOptions::DefaultFit();
  Pose pose = start;
  FitSummary summary = fitter.Fit(points, fit, &pose);
  const double hanging = (JointsAt(model, pose)[kLWrist] - JointsAt(model, truth)[kLWrist]).norm();
  const int tried =
      ReseedFlexedArms(model, &fitter, points, fit, FlexedArmSeedOptions(), nullptr, &pose, &summary);
  const double raised = (JointsAt(model, pose)[kLWrist] - JointsAt(model, truth)[kLWrist]).norm();
  std::printf("left wrist: %.1f mm after the plain fit, %.1f mm after %d flexed-arm re-seeds\n",
              1e3 * hanging, 1e3 * raised, tried);
  EXPECT_GT(hanging, 0.2);
  EXPECT_LT(raised, 0.03);
  EXPECT_EQ(tried, 12);
  // Nor does one that must gain more than any seed can.
  {
    Pose p = start;
    FitSummary f = fitter.Fit(points, fit, &p);
    const Pose hung = p;
    FlexedArmSeedOptions greedy;
    greedy.min_gain_nats = 10.0;
    ReseedFlexedArms(model, &fitter, points, fit, greedy, nullptr, &p, &f);
    EXPECT_TRUE(p.angles.isApprox(hung.angles));
  }
  // A re-seed that is never acceptable changes nothing.
  Pose kept = start;
  FitSummary kept_fit = fitter.Fit(points, fit, &kept);
  const Pose before = kept;
  ReseedFlexedArms(model, &fitter, points, fit, FlexedArmSeedOptions(),
                   [](const Pose&) { return false; }, &kept, &kept_fit);
  EXPECT_TRUE(kept.angles.isApprox(before.angles));
}

}  // namespace
}  // namespace skelcap
