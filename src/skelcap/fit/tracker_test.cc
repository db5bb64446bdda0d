#include "skelcap/fit/tracker.h"

#include <gtest/gtest.h>

#include <random>

#include "skelcap/core/error.h"
#include "skelcap/fit/synthetic_points.h"

namespace skelcap {
namespace {

double MaxJointError(const JointPositions& a, const JointPositions& b) {
  double worst = 0;
  for (int j = 0; j < kNumJoints; ++j) worst = std::max(worst, (a[j] - b[j]).norm());
  return worst;
}

JointPositions TruthJoints(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  return model.Joints(kin);
}

TEST(TrackerTest, StartsByItselfAndTracksAWalk) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  Tracker tracker(model, TrackerOptions());
  std::mt19937 rng(5);
  WalkOptions walk;
  walk.start_heading_rad = 2.0;  // not a heading the initialization tries exactly
  for (int f = 0; f < 30; ++f) {
    const Pose truth = SyntheticWalkPose(model, walk, f);
    const TrackResult r =
        tracker.Step(SampleMedialPoints(model, truth, PointSamplingOptions(), &rng));
    ASSERT_TRUE(r.has_pose);
    EXPECT_EQ(r.frame, f);
    if (f == 0) {
      EXPECT_EQ(r.status, FrameStatus::kInitialized);
    } else {  // a limb may be re-seeded when its support dips
      EXPECT_TRUE(r.status == FrameStatus::kTracked || r.status == FrameStatus::kLimbRecovered)
          << r.BriefReport();
    }
    EXPECT_LT(MaxJointError(r.joints, TruthJoints(model, truth)), 0.05) << r.BriefReport();
    // The outputs agree with each other.
    Kinematics kin;
    model.Forward(Pose::FromParams(r.params), &kin);
    EXPECT_LT((kin.end[kLShin] - r.segment_end[kLShin]).norm(), 1e-9);
    EXPECT_LT((r.joints[kLAnkle] - r.segment_end[kLShin]).norm(), 1e-12);
  }
}

TEST(TrackerTest, InitializationFindsHeadingAndSidesFromEveryDirection) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(8);
  for (int h = 0; h < 6; ++h) {
    WalkOptions walk;
    walk.start_heading_rad = -3.0 + h * 1.1;
    walk.start_position = Vec3(0.7 * h - 2.0, 1.0, 0.0);
    const Pose truth = SyntheticWalkPose(model, walk, 4);  // mid-stride: knees bent
    const InitResult init = InitializePose(
        model, SampleMedialPoints(model, truth, PointSamplingOptions(), &rng), InitOptions());
    EXPECT_EQ(init.num_candidates, 2 * InitOptions().num_headings);
    Kinematics kin;
    model.Forward(init.pose, &kin);
    EXPECT_LT(MaxJointError(model.Joints(kin), TruthJoints(model, truth)), 0.06)
        << "heading " << walk.start_heading_rad << ": " << init.fit.BriefReport();
  }
}

TEST(TrackerTest, FeetPointForwardOnTheTruthAndBackwardOnTheMirroredBody) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(4);
  const WalkOptions walk;
  for (int frame : {0, 7, 15}) {
    const Pose truth = SyntheticWalkPose(model, walk, frame);
    const std::vector<Vec3> points =
        SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
    int n = 0;
    EXPECT_GT(FeetForwardOffset(model, truth, points, &n), 0.03) << frame;
    EXPECT_GE(n, InitOptions().min_foot_points) << frame;
    // The mirrored body fitted to the same points (as an initialization
    // candidate facing the other way is): ankles in the same places, the
    // feet behind them.
    Pose mirrored = truth;
    mirrored.world_from_body.rotation =
        Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix() * truth.world_from_body.rotation;
    PoseFitter fitter(&model);
    fitter.Fit(points, InitOptions::DefaultFit(), &mirrored);
    ASSERT_GT(std::abs(std::remainder(mirrored.Heading() - truth.Heading(), 2 * M_PI)), M_PI / 2)
        << frame << ": the mirrored start turned around";
    EXPECT_LT(FeetForwardOffset(model, mirrored, points), 0.0) << frame;
  }
  int n = -1;
  EXPECT_EQ(FeetForwardOffset(model, SyntheticWalkPose(model, walk, 0), {}, &n), 0.0);
  EXPECT_EQ(n, 0);
}

TEST(TrackerTest, AnEmptyFrameIsReportedAndTheTrackContinues) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  Tracker tracker(model, TrackerOptions());
  std::mt19937 rng(2);
  const WalkOptions walk;
  tracker.Step(
      SampleMedialPoints(model, SyntheticWalkPose(model, walk, 0), PointSamplingOptions(), &rng));
  const TrackResult empty = tracker.Step({});
  EXPECT_EQ(empty.status, FrameStatus::kNoPoints);
  EXPECT_FALSE(empty.has_pose);
  const Pose truth = SyntheticWalkPose(model, walk, 2);
  const TrackResult r =
      tracker.Step(SampleMedialPoints(model, truth, PointSamplingOptions(), &rng));
  std::string support;
  for (int seg = 0; seg < kNumSegments; ++seg) {
    support += std::string(" ") + kSegmentNames[seg] + "=" + std::to_string(r.fit.segment_support[seg]);
  }
  // Two frames after the last pose a limb may have to be re-seeded locally.
  EXPECT_TRUE(r.status == FrameStatus::kTracked || r.status == FrameStatus::kLimbRecovered)
      << r.BriefReport() << "; support" << support;
  EXPECT_LT(MaxJointError(r.joints, TruthJoints(model, truth)), 0.05);
}

TEST(TrackerTest, AJumpOfThePersonIsFlaggedAndReinitialized) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  Tracker tracker(model, TrackerOptions());
  std::mt19937 rng(3);
  WalkOptions walk;
  for (int f = 0; f < 8; ++f) {
    tracker.Step(
        SampleMedialPoints(model, SyntheticWalkPose(model, walk, f), PointSamplingOptions(), &rng));
  }
  // The person reappears 1.5 m away, turned around: the prediction is far off.
  walk.start_position += Vec3(1.5, 0.5, 0.0);
  walk.start_heading_rad += 3.0;
  const Pose truth = SyntheticWalkPose(model, walk, 8);
  const TrackResult r =
      tracker.Step(SampleMedialPoints(model, truth, PointSamplingOptions(), &rng));
  EXPECT_EQ(r.status, FrameStatus::kReinitialized) << r.BriefReport();
  EXPECT_GT(r.candidates_tried, 0);
  EXPECT_LT(MaxJointError(r.joints, TruthJoints(model, truth)), 0.06) << r.BriefReport();
}

TEST(TrackerTest, AMissingLimbIsFlagged) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  TrackerOptions options;
  options.reinitialize = false;
  Tracker tracker(model, options);
  std::mt19937 rng(4);
  const WalkOptions walk;
  tracker.Step(
      SampleMedialPoints(model, SyntheticWalkPose(model, walk, 0), PointSamplingOptions(), &rng));
  // Drop every point near the left forearm (an arm lost in the hull).
  const Pose truth = SyntheticWalkPose(model, walk, 1);
  Kinematics kin;
  model.Forward(truth, &kin);
  std::vector<Vec3> points;
  for (const Vec3& x : SampleMedialPoints(model, truth, PointSamplingOptions(), &rng)) {
    const Vec3 e = kin.tip[kLForearm] - kin.start[kLForearm];
    const double u = std::clamp((x - kin.start[kLForearm]).dot(e) / e.squaredNorm(), 0.0, 1.0);
    if ((x - kin.start[kLForearm] - u * e).norm() > 0.08) points.push_back(x);
  }
  const TrackResult r = tracker.Step(points);
  EXPECT_TRUE(r.unsupported[kLForearm]) << r.fit.segment_support[kLForearm];
  EXPECT_FALSE(r.unsupported[kRForearm]);
}

TEST(TrackerTest, PredictionModesAllTrack) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  for (Prediction p : {Prediction::kConstantVelocity, Prediction::kParticleFilter}) {
    TrackerOptions options;
    options.prediction = p;
    options.num_particles = 20;
    Tracker tracker(model, options);
    std::mt19937 rng(6);
    double worst = 0;
    for (int f = 0; f < 10; ++f) {
      const Pose truth = SyntheticWalkPose(model, WalkOptions(), f);
      const TrackResult r =
          tracker.Step(SampleMedialPoints(model, truth, PointSamplingOptions(), &rng));
      worst = std::max(worst, MaxJointError(r.joints, TruthJoints(model, truth)));
    }
    EXPECT_LT(worst, 0.06) << static_cast<int>(p);
  }
}

TEST(TrackerTest, EstimatesHeightFromAStandingPerson) {
  for (double h : {1.55, 1.75, 1.95}) {
    const BodyModel model(ModelSpec::Default(), h);
    std::mt19937 rng(1);
    const std::vector<Vec3> points = SampleMedialPoints(
        model, SyntheticWalkPose(model, WalkOptions(), 0), PointSamplingOptions(), &rng);
    EXPECT_NEAR(EstimateHeightFromPoints(points), h, 0.06 * h);
  }
  EXPECT_EQ(EstimateHeightFromPoints(std::vector<Vec3>(10, Vec3::Zero())), 0.0);
}

TEST(TrackerTest, BadOptionsThrow) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  TrackerOptions options;
  options.fps = 0;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.init.num_headings = 0;
  EXPECT_THROW(Tracker(model, options), Error);
}

}  // namespace
}  // namespace skelcap
