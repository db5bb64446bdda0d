#include "skelcap/fit/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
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

// Medial points sampled on `truth` without those within 8 cm of the left
// forearm (an arm lost in the hull).
std::vector<Vec3> PointsWithoutLeftForearm(const BodyModel& model, const Pose& truth,
                                           std::mt19937* rng) {
  Kinematics kin;
  model.Forward(truth, &kin);
  const Vec3 a = kin.start[kLForearm];
  const Vec3 e = kin.tip[kLForearm] - a;
  std::vector<Vec3> points;
  for (const Vec3& x : SampleMedialPoints(model, truth, PointSamplingOptions(), rng)) {
    const double u = std::clamp((x - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    if ((x - a - u * e).norm() > 0.08) points.push_back(x);
  }
  return points;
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
    // Standing arms down / raised, seated at two pelvis heights; then the
    // flexed-arm re-seeds of the winner (InitOptions::try_flexed_arms: two
    // arms x upper-arm directions x face and shoulder).
    EXPECT_EQ(init.num_candidates,
              4 * InitOptions().num_headings +
                  2 * 2 * static_cast<int>(FlexedArmSeedOptions().upper_arm_directions.size()));
    Kinematics kin;
    model.Forward(init.pose, &kin);
    EXPECT_LT(MaxJointError(model.Joints(kin), TruthJoints(model, truth)), 0.06)
        << "heading " << walk.start_heading_rad << ": " << init.fit.BriefReport();
  }
}

// Points `segment` along `dir_in_body` given the parent's current pose.
void PointSegment(const BodyModel& model, int segment, const Vec3& dir_in_body, Pose* pose) {
  Kinematics kin;
  model.Forward(*pose, &kin);
  const int parent = model.spec().segments[segment].parent;
  const Mat3 world_from_parent = parent < 0 ? kin.root_rotation : kin.rotation[parent];
  const auto ab = model.AnglesForDirection(
      segment, world_from_parent.transpose() * (kin.root_rotation * dir_in_body.normalized()));
  const int k = model.segment_joint(segment);
  pose->angles[2 * k] = ab[0];
  pose->angles[2 * k + 1] = ab[1];
}

// A person on a chair (no chair points): thighs forward, shins down, hands
// on the lap, pelvis at knee height.
Pose SeatedPose(const BodyModel& model, double heading, const Vec3& pelvis_xy) {
  Pose pose;
  pose.world_from_body.rotation = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  pose.world_from_body.translation =
      Vec3(pelvis_xy.x(), pelvis_xy.y(), model.length_m(kLShin) + 0.044 * model.height_m() + 0.01);
  PointSegment(model, kLThigh, Vec3(1.0, 0.2, 0.05), &pose);
  PointSegment(model, kRThigh, Vec3(1.0, -0.15, 0.0), &pose);
  PointSegment(model, kLShin, Vec3(0.25, 0.05, -1.0), &pose);
  PointSegment(model, kRShin, Vec3(-0.1, 0.0, -1.0), &pose);
  PointSegment(model, kLUpperArm, Vec3(0.3, 0.15, -1.0), &pose);
  PointSegment(model, kRUpperArm, Vec3(0.2, -0.15, -1.0), &pose);
  PointSegment(model, kLForearm, Vec3(1.0, -0.1, -0.2), &pose);
  PointSegment(model, kRForearm, Vec3(1.0, 0.2, -0.3), &pose);
  return pose;
}

// The model without flesh offsets (the fit's lines on the bones: the built-in
// model before session 8), for the tests of the start's and the floor's rules
// measured with it.
ModelSpec BonesSpec(ModelSpec spec = ModelSpec::Default()) {
  for (SegmentSpec& seg : spec.segments) seg.flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  return spec;
}

// On the bones model: with the thighs' flesh offsets (built in since session
// 8; candidates on the bones, InitOptions::candidates_on_bones) the
// standing-only start also finds the sitter (5.8 mm at heading -2.5), so the
// seated candidates' effect does not show there.
TEST(TrackerTest, InitializationFindsASeatedPerson) {
  const BodyModel model(BonesSpec(), 1.75);
  std::mt19937 rng(12);
  InitOptions before;  // the candidates before the seated ones: standing only
  before.try_seated = false;
  before.standing_from_top_min_m = 0.0;  // nor hung from the top (it finds the sitter too)
  before.seated_thigh_forward = 1.0;
  for (int h = 0; h < 3; ++h) {
    const double heading = -2.5 + 2.1 * h;
    const Pose truth = SeatedPose(model, heading, Vec3(0.5 * h - 0.5, 0.3, 0.0));
    const std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
    const InitResult init = InitializePose(model, points, InitOptions());
    const double error = MaxJointError(TruthJoints(model, init.pose), TruthJoints(model, truth));
    EXPECT_LT(error, 0.06) << "heading " << heading << ": " << init.fit.BriefReport();
    EXPECT_GT(ThighsForward(model, init.pose), 0.8) << "heading " << heading;
    std::printf("seated, heading %.1f: worst joint %.1f mm\n", heading, 1e3 * error);
    if (h == 0) {  // measured 11:35 UTC: 6.1 mm, standing-only 632 mm
      const InitResult old = InitializePose(model, points, before);
      const double old_error =
          MaxJointError(TruthJoints(model, old.pose), TruthJoints(model, truth));
      std::printf("  standing-only start: worst joint %.1f mm\n", 1e3 * old_error);
      EXPECT_GT(old_error, 0.2);
    }
  }
  const Pose standing = SyntheticWalkPose(model, WalkOptions(), 0);
  EXPECT_LT(ThighsForward(model, standing), 0.6);  // walking is not seated
}

TEST(TrackerTest, FeetPointForwardOnTheTruthAndBackwardOnTheMirroredBody) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(4);
  const WalkOptions walk;
  for (int frame : {0, 7, 15}) {
    const Pose truth = SyntheticWalkPose(model, walk, frame);
    const std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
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
    support +=
        std::string(" ") + kSegmentNames[seg] + "=" + std::to_string(r.fit.segment_support[seg]);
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
  const TrackResult r =
      tracker.Step(PointsWithoutLeftForearm(model, SyntheticWalkPose(model, walk, 1), &rng));
  EXPECT_TRUE(r.unsupported[kLForearm]) << r.fit.segment_support[kLForearm];
  EXPECT_FALSE(r.unsupported[kRForearm]);
}

// Back-off (TrackerOptions::limb_retry_frames): a forearm with no points for
// 14 frames is re-seeded, then left alone while it waits, instead of being
// re-seeded on every frame; the wait is part of the checkpoint state, so a
// tracker restored mid-way gives the same results.
std::vector<TrackResult> TrackWithoutLeftForearm(const BodyModel& model,
                                                 const TrackerOptions& options, int frames,
                                                 int restore_at = -1) {
  std::unique_ptr<Tracker> tracker = std::make_unique<Tracker>(model, options);
  std::mt19937 rng(4);
  const WalkOptions walk;
  std::vector<TrackResult> results;
  for (int f = 0; f < frames; ++f) {
    if (f == restore_at) {
      const TrackerState st = tracker->state();
      tracker = std::make_unique<Tracker>(model, options);
      tracker->Restore(st);
    }
    const Pose truth = SyntheticWalkPose(model, walk, f);
    results.push_back(tracker->Step(
        f == 0 ? SampleMedialPoints(model, truth, PointSamplingOptions(), &rng)
               : PointsWithoutLeftForearm(model, truth, &rng)));
  }
  return results;
}

int FramesWithReseeds(const std::vector<TrackResult>& results) {
  int n = 0;
  for (const TrackResult& r : results) n += r.frame > 0 && r.candidates_tried > 0;
  return n;
}

TEST(TrackerTest, AnUnsupportedLimbBacksOffBetweenReseeds) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  TrackerOptions every_frame;
  every_frame.limb_retry_frames = 0;
  every_frame.limb_patience_frames = 0;
  const auto eager = TrackWithoutLeftForearm(model, every_frame, 15);
  TrackerOptions backoff;  // waits 0, 1, 3, 7
  backoff.limb_retry_frames = 10;
  backoff.limb_patience_frames = 0;
  const auto patient = TrackWithoutLeftForearm(model, backoff, 15);
  std::printf("frames re-seeding the left arm: every frame %d, back-off %d of 14\n",
              FramesWithReseeds(eager), FramesWithReseeds(patient));
  EXPECT_GE(FramesWithReseeds(eager), 10);
  // Frames 1, 2, 4, 8 if the arm never found points; it does now and then,
  // which restarts the count (measured: 7 of 14, 12 without the back-off).
  EXPECT_LE(FramesWithReseeds(patient), 8);
  EXPECT_GE(FramesWithReseeds(patient), 1);
  // The arm stays unsupported on most frames (so the back-off is what stops
  // the re-seeds; measured: 12 of 14 re-seeded without it).
  int unsupported = 0;
  for (int f = 1; f < 15; ++f) {
    unsupported += patient[f].unsupported[kLForearm] || patient[f].unsupported[kLUpperArm];
  }
  EXPECT_GE(unsupported, 10);
  // Restored from a checkpoint mid-wait: identical results.
  const auto resumed = TrackWithoutLeftForearm(model, backoff, 15, 4);
  for (int f = 0; f < 15; ++f) {
    EXPECT_EQ(resumed[f].candidates_tried, patient[f].candidates_tried) << f;
    EXPECT_EQ(resumed[f].params, patient[f].params) << f;
  }
}

// Patience (TrackerOptions::limb_patience_frames): a forearm without points
// on K of the last W frames is re-seeded every M frames only, or when its
// support rises; the window, the wait and the support at the failure are
// part of the checkpoint state.
TEST(TrackerTest, ALimbLostForLongIsReseededOnlyNowAndThen) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  constexpr int kFrames = 24;
  TrackerOptions eager_options;
  eager_options.limb_patience_frames = 0;
  const auto eager = TrackWithoutLeftForearm(model, eager_options, kFrames);
  TrackerOptions patient_options;
  patient_options.limb_patience_frames = 3;
  patient_options.limb_patience_window = 6;
  patient_options.limb_patience_period = 10;
  patient_options.limb_patience_support_rise = 1e9;  // the period alone
  const auto patient = TrackWithoutLeftForearm(model, patient_options, kFrames);
  std::printf("frames re-seeding the left arm of %d: every frame %d, patient %d\n", kFrames - 1,
              FramesWithReseeds(eager), FramesWithReseeds(patient));
  // Without patience nearly every frame re-seeds the arm (the test's
  // premise); with it, 3 unsupported frames then one try per 10 frames.
  EXPECT_GE(FramesWithReseeds(eager), kFrames - 6);
  EXPECT_LE(FramesWithReseeds(patient), FramesWithReseeds(eager) / 2);
  EXPECT_GE(FramesWithReseeds(patient), 3);
  // Between the tries the arm is tracked (from the prediction), not lost.
  for (int f = 1; f < kFrames; ++f) EXPECT_TRUE(patient[f].has_pose) << f;
  // A wait ends when the support rises: with any rise counted the arm
  // is re-seeded more often than on the period alone.
  TrackerOptions rising_options = patient_options;
  rising_options.limb_patience_support_rise = 0.0;
  const auto rising = TrackWithoutLeftForearm(model, rising_options, kFrames);
  std::printf("support rise 0: %d frames re-seeding\n", FramesWithReseeds(rising));
  EXPECT_GT(FramesWithReseeds(rising), FramesWithReseeds(patient));
  // Restored from a checkpoint in the middle: identical results.
  for (const TrackerOptions& options : {patient_options, rising_options}) {
    const auto uninterrupted = TrackWithoutLeftForearm(model, options, kFrames);
    const auto resumed = TrackWithoutLeftForearm(model, options, kFrames, 9);
    for (int f = 0; f < kFrames; ++f) {
      EXPECT_EQ(resumed[f].candidates_tried, uninterrupted[f].candidates_tried) << f;
      EXPECT_EQ(resumed[f].params, uninterrupted[f].params) << f;
    }
  }
}

TEST(TrackerTest, PatienceOptionsAreChecked) {
  TrackerOptions o;
  o.Check();
  o.limb_patience_frames = -1;
  EXPECT_THROW(o.Check(), Error);
  o = TrackerOptions();
  o.limb_patience_window = 33;
  EXPECT_THROW(o.Check(), Error);
  o = TrackerOptions();
  o.limb_patience_window = 4;
  o.limb_patience_frames = 5;  // more than the window
  EXPECT_THROW(o.Check(), Error);
  o = TrackerOptions();
  o.limb_patience_period = 0;
  EXPECT_THROW(o.Check(), Error);
  o = TrackerOptions();
  o.limb_patience_support_rise = -1.0;
  EXPECT_THROW(o.Check(), Error);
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

double BoneAngleDeg(const JointPositions& a, const JointPositions& b, int from, int to) {
  const Vec3 u = a[to] - a[from];
  const Vec3 v = b[to] - b[from];
  return std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / M_PI;
}

// The default model with the spine `factor` times its length.
ModelSpec LongerSpine(double factor) {
  ModelSpec spec = ModelSpec::Default();
  spec.segments[kSpine].length_fraction *= factor;
  return spec;
}

TEST(TrackerTest, StatureExcessIsHowMuchTallerTheModelStandsThanThePoints) {
  const BodyModel truth_model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(3);
  for (int frame : {0, 7, 15}) {
    const Pose truth = SyntheticWalkPose(truth_model, WalkOptions(), frame);
    const std::vector<Vec3> points =
        SampleMedialPoints(truth_model, truth, PointSamplingOptions(), &rng);
    // The right model at the right pose: within the default tolerance.
    EXPECT_LT(StatureExcess(truth_model, truth, points),
              TrackerOptions().floor_from_top_tolerance_m)
        << frame;
    // The same angles on a model whose spine is 20 % longer: taller by 20 %
    // of the spine (its vertical part), whatever the pose's height.
    const BodyModel tall(LongerSpine(1.2), 1.75);
    Pose shifted = truth;
    shifted.world_from_body.translation.z() += 0.3;
    const double spine_m = truth_model.length_m(kSpine);
    EXPECT_NEAR(StatureExcess(tall, shifted, points) - StatureExcess(truth_model, truth, points),
                0.2 * spine_m, 0.01 * spine_m)
        << frame;
  }
  EXPECT_EQ(StatureExcess(truth_model, Pose(), std::vector<Vec3>(10, Vec3::Zero())), 0.0);
}

// A seated pose (thighs forward, shins down) on a 2.3 m body: its top is ~0.7
// of its height; the same pose fitted on a model of any height gives back
// 2.3 m from that top (TrackOptions::height_from_pose). A walking pose keeps
// the height within a few per cent.
TEST(TrackerTest, StatureFromPoseGivesASeatedPersonsStandingHeight) {
  const BodyModel person(ModelSpec::Default(), 2.3), small(ModelSpec::Default(), 1.77);
  EXPECT_NEAR(StandingExtentFraction(small, Pose()), 1.0, 1e-12);
  Pose seated;
  for (int thigh : {kLThigh, kRThigh}) {
    const auto a = person.AnglesForDirection(thigh, Vec3::UnitX());
    seated.angles[2 * person.segment_joint(thigh)] = a[0];
    seated.angles[2 * person.segment_joint(thigh) + 1] = a[1];
  }
  Kinematics kin;
  person.Forward(seated, &kin);
  for (int shin : {kLShin, kRShin}) {
    // Straight down in world = the thigh's frame's own view of -z.
    const Vec3 down = kin.rotation[shin - 1].transpose() * Vec3(0, 0, -1);
    const auto a = person.AnglesForDirection(shin, down);
    seated.angles[2 * person.segment_joint(shin)] = a[0];
    seated.angles[2 * person.segment_joint(shin) + 1] = a[1];
  }
  person.Forward(seated, &kin);
  ASSERT_LT(std::abs(kin.end[kLShin].z() - (kin.start[kLThigh].z() - person.length_m(kLShin))), 1e-9);
  const double fraction = StandingExtentFraction(person, seated);
  EXPECT_GT(fraction, 0.6);
  EXPECT_LT(fraction, 0.8);
  EXPECT_NEAR(StandingExtentFraction(small, seated), fraction, 1e-12);  // the size does not matter
  // The seated person's top, its feet on the floor.
  const double ankle = std::min(kin.end[kLShin].z(), kin.end[kRShin].z());
  const double ext = person.spec().segments[kHeadSegment].extension_fraction;
  const double head_tip =
      kin.start[kHeadSegment].z() + (1.0 + ext) * (kin.end[kHeadSegment].z() - kin.start[kHeadSegment].z());
  // The head's top stands above its primitive's far end by as much as when standing.
  Kinematics rest;
  person.Forward(Pose(), &rest);
  const double rest_tip =
      rest.start[kHeadSegment].z() + (1.0 + ext) * (rest.end[kHeadSegment].z() - rest.start[kHeadSegment].z());
  const double above_tip = person.height_m() - (rest_tip - rest.end[kLShin].z() +
                                                person.spec().ankle_height_fraction * person.height_m());
  ASSERT_GT(above_tip, 0.0);
  const double top = head_tip - ankle + person.spec().ankle_height_fraction * person.height_m() + above_tip;
  std::printf("seated: fraction %.3f, top %.3f m (%.3f of the height)\n", fraction, top, top / 2.3);
  EXPECT_NEAR(StatureFromPose(small, seated, top), 2.3, 1e-9);
  EXPECT_NEAR(StatureFromPose(small, Pose(), 1.77), 1.77, 1e-12);  // standing: the top
  for (int frame : {0, 7, 15}) {
    const Pose walking = SyntheticWalkPose(small, WalkOptions(), frame);
    EXPECT_NEAR(StatureFromPose(small, walking, 1.77), 1.77, 0.03 * 1.77) << frame;
  }
}

// Paper §5's size experiment in small: the person is the default model, the
// tracker's model has a spine 20 % too long (11 cm). Held on the floor by
// its feet, its neck ends near the chin and the head folds forward (the
// walk's seeds 2 and 4 at 20 %: the head > 30 degrees off on most frames);
// hung from the head's points (floor_from_top), every bone keeps its
// direction. Bones models (BonesSpec): with the thighs' flesh offsets in both
// the hung head was 31 deg off at worst (session 8, fit engineer; 46 held).
TEST(TrackerTest, AModelTallerThanThePersonHangsFromTheHeadNotTheFloor) {
  const BodyModel truth_model(BonesSpec(), 1.75);
  const BodyModel wrong(BonesSpec(LongerSpine(1.2)), 1.75);
  WalkOptions walk;
  walk.start_heading_rad = 0.7;
  std::vector<std::vector<Vec3>> frames;
  std::vector<JointPositions> truth;
  std::mt19937 rng(11);
  for (int f = 0; f < 12; ++f) {
    const Pose p = SyntheticWalkPose(truth_model, walk, f);
    frames.push_back(SampleMedialPoints(truth_model, p, PointSamplingOptions(), &rng));
    truth.push_back(TruthJoints(truth_model, p));
  }
  // Worst angle over the frames of the head bone (neck -> head) and of the
  // bench's other bones (spine, arms, legs).
  auto worst_bones_deg = [&](bool floor_from_top, double* offset_m) {
    TrackerOptions options;
    options.floor_from_top = floor_from_top;
    // The floor offset alone: with the length adaptation (on by default)
    // the spine is shortened at frame 7 and the offset measured again on
    // that model is 0 (the model no longer stands taller).
    options.adapt_lengths = false;
    // Nor the temporal prior (on by default since session 11): it holds the
    // start's head, folded forward here, for more frames (46 deg worst hung).
    options.angle_prior_rad_per_s = 0.0;
    Tracker tracker(wrong, options);
    std::array<double, 2> worst{};
    for (size_t f = 0; f < frames.size(); ++f) {
      const TrackResult r = tracker.Step(frames[f]);
      EXPECT_TRUE(r.has_pose);
      *offset_m = r.floor_offset_m;
      for (int s = 0; s < kNumModelSegments; ++s) {
        if (s == kShoulders || s == kHips) continue;
        const auto [a, b] = kModelSegmentJoints[s];
        double& w = worst[s == kHeadSegment ? 0 : 1];
        w = std::max(w, BoneAngleDeg(r.joints, truth[f], a, b));
      }
    }
    std::printf("floor_from_top %d: worst head %.1f deg, other bones %.1f deg, offset %.3f m\n",
                floor_from_top, worst[0], worst[1], *offset_m);
    return worst;
  };
  double offset_m = 0.0;
  const std::array<double, 2> held = worst_bones_deg(false, &offset_m);
  EXPECT_EQ(offset_m, 0.0);
  const std::array<double, 2> hung = worst_bones_deg(true, &offset_m);
  // The floor target lowered by about the spine's excess (11.3 cm) and the
  // right model's excess on these points (+0.052 m, their head spread low;
  // docs/results/size.md, session 6): the start now stands hung with its
  // head up (InitOptions::standing_from_top_min_m, max_start_head_tilt_rad;
  // measured -0.164 m, was -0.113 from a start with the head lower).
  EXPECT_NEAR(offset_m, -0.2 * truth_model.length_m(kSpine) - 0.052, 0.04);
  EXPECT_GT(held[0], 30.0);
  EXPECT_LT(hung[0], 30.0);
  EXPECT_LT(hung[1], 30.0);
}

// A walker tracked facing backwards (the mirrored start of the lead's grid
// cell 1.0 px / 4 cm, session 6, was tracked so for 137 frames): the track
// is restored onto the mirrored body fitted to frame 0 of a synthetic walk
// (1.2 m/s along a straight line), the likelihood and speed checks off. With
// TrackerOptions::backwards_window_s the pelvis's travel against the facing
// flags a frame within about a second and the re-initialization turns the
// body round; without it the track stays mirrored.
TEST(TrackerTest, AWalkerTrackedFacingBackwardsIsFlaggedAndTurnedRound) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  WalkOptions walk;
  walk.circle_radius_m = 0.0;
  walk.start_heading_rad = 0.5;
  auto heading_error = [&](const TrackResult& r, const Pose& truth) {
    return std::abs(std::remainder(Pose::FromParams(r.params).Heading() - truth.Heading(),
                                   2.0 * M_PI));
  };
  for (bool check : {false, true}) {
    TrackerOptions options;
    // Only this check may flag: on synthetic points the mirrored body is
    // so much less likely that the likelihood or speed checks turn it too.
    options.likelihood_drop = 0.0;
    options.max_root_speed_mps = 0.0;
    options.max_joint_speed_mps = 0.0;
    // The start's facing chosen again on the revising frame (frame 4, the
    // frame after the length adaptation) turns this body round there, in
    // both runs: this test is the travel check's.
    options.revise_start_facing = false;
    if (!check) options.backwards_window_s = 0.0;
    std::mt19937 rng(11);
    Tracker tracker(model, options);
    const Pose truth0 = SyntheticWalkPose(model, walk, 0);
    const std::vector<Vec3> points0 = SampleMedialPoints(model, truth0, PointSamplingOptions(), &rng);
    const TrackResult first = tracker.Step(points0);
    ASSERT_LT(heading_error(first, truth0), 0.5);
    Pose mirrored = truth0;
    mirrored.world_from_body.rotation =
        Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix() * truth0.world_from_body.rotation;
    PoseFitter fitter(&model);
    fitter.Fit(points0, FitOptions(), &mirrored);
    TrackerState st = tracker.state();
    st.last = mirrored;
    st.have_before_last = false;
    st.recent_log_likelihoods.clear();
    st.travel.clear();
    Kinematics kin;
    model.Forward(mirrored, &kin);
    st.last_joints = model.Joints(kin);
    tracker.Restore(st);
    int flagged_at = -1;
    double last_error = 0.0;
    for (int f = 1; f <= 45; ++f) {
      const Pose truth = SyntheticWalkPose(model, walk, f);
      const TrackResult r =
          tracker.Step(SampleMedialPoints(model, truth, PointSamplingOptions(), &rng));
      if (r.walking_backwards && flagged_at < 0) flagged_at = f;
      last_error = heading_error(r, truth);
      if (f <= 3) {
        EXPECT_GT(last_error, 2.0) << "frame " << f << " (check " << check << "): the track "
                                   << "should start mirrored: " << r.BriefReport();
      }
    }
    std::printf("check %d: first flagged at frame %d, heading error at frame 45 %.1f deg\n",
                check, flagged_at, last_error * 180.0 / M_PI);
    if (check) {
      EXPECT_GE(flagged_at, 10);  // the pelvis must first travel 0.3 m in a 27-frame window
      EXPECT_LE(flagged_at, 30);
      EXPECT_LT(last_error, 0.5);
    } else {
      EXPECT_EQ(flagged_at, -1);
      EXPECT_GT(last_error, 2.0);
    }
  }
}

// The right arm of `pose` folded across the belly (the forearm inside the
// torso).
Pose RightArmFolded(const BodyModel& model, Pose pose) {
  PointSegment(model, kRUpperArm, Vec3(0.1, 0.35, -1.0), &pose);
  PointSegment(model, kRForearm, Vec3(0.3, 1.0, 0.1), &pose);
  return pose;
}

// Medial points sampled on `truth`, and those of `folded` within 6 cm of its
// right forearm: points inside the torso that an arm lying there can hold
// (the walk's hull gives the torso thick points there).
std::vector<Vec3> PointsWithTorsoPointsOnTheFoldedArm(const BodyModel& model, const Pose& truth,
                                                      const Pose& folded, std::mt19937* rng) {
  std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), rng);
  Kinematics kin;
  model.Forward(folded, &kin);
  const Vec3 a = kin.start[kRForearm];
  const Vec3 e = kin.tip[kRForearm] - a;
  for (const Vec3& x : SampleMedialPoints(model, folded, PointSamplingOptions(), rng)) {
    const double u = std::clamp((x - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    if ((x - a - u * e).norm() < 0.06) points.push_back(x);
  }
  return points;
}

// An arm held inside the torso by points there (the size bench's walk at
// 20 %, seed 15: the right forearm 1.4-5.4 cm from the spine on frames 4-18,
// "tracked" with 8-15 points of support, 35-54 degrees off): after frame 0 of
// the synthetic walk the tracker's state is restored with the right arm
// folded across the belly, and frames 1-8 are tracked on the walk's points
// plus points where the folded forearm lies. With
// TrackerOptions::arm_torso_clearance_fraction the arm is re-seeded out of
// the torso on frame 1 and follows its own points; without it, it stays
// inside, supported.
TEST(TrackerTest, AForearmInsideTheTorsoIsReseededOut) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const WalkOptions walk;
  constexpr double kOn = 0.04;  // the default
  const double clearance_m = kOn * model.height_m();
  for (double fraction : {0.0, kOn}) {
    TrackerOptions options;
    options.arm_torso_clearance_fraction = fraction;
    options.adapt_lengths = false;  // the model is the truth's
    Tracker tracker(model, options);
    std::mt19937 rng(7);
    const TrackResult first = tracker.Step(
        SampleMedialPoints(model, SyntheticWalkPose(model, walk, 0), PointSamplingOptions(), &rng));
    ASSERT_TRUE(first.has_pose);
    TrackerState st = tracker.state();
    const Pose folded = RightArmFolded(model, Pose::FromParams(first.params));
    ASSERT_TRUE(ArmInsideTorso(model, folded, clearance_m));
    st.last = folded;
    st.have_before_last = false;
    Kinematics kin;
    model.Forward(folded, &kin);
    st.last_joints = model.Joints(kin);
    tracker.Restore(st);
    std::vector<bool> inside;
    std::vector<double> wrist_error;
    for (int f = 1; f <= 8; ++f) {
      const Pose truth = SyntheticWalkPose(model, walk, f);
      const TrackResult r = tracker.Step(
          PointsWithTorsoPointsOnTheFoldedArm(model, truth, RightArmFolded(model, truth), &rng));
      ASSERT_TRUE(r.has_pose);
      inside.push_back(ArmInsideTorso(model, Pose::FromParams(r.params), clearance_m));
      wrist_error.push_back((r.joints[kRWrist] - TruthJoints(model, truth)[kRWrist]).norm());
      if (f == 1) std::printf("fraction %.3f, %s\n", fraction, r.BriefReport().c_str());
    }
    std::printf("fraction %.3f: a forearm inside the torso on %ld of frames 1-8; the right wrist "
                "%.3f m off at frame 1, at most %.3f m\n",
                fraction, std::count(inside.begin(), inside.end(), true), wrist_error[0],
                *std::max_element(wrist_error.begin(), wrist_error.end()));
    if (fraction > 0) {
      EXPECT_EQ(std::count(inside.begin(), inside.end(), true), 0);
      EXPECT_LT(*std::max_element(wrist_error.begin(), wrist_error.end()), 0.05);
    } else {
      EXPECT_TRUE(inside[0]);
      EXPECT_GT(wrist_error[0], 0.2);
    }
  }
}

TEST(TrackerTest, ThinPointIndicesSpreadTheBudgetEvenly) {
  EXPECT_EQ(ThinPointIndices(10, 4), (std::vector<int>{0, 2, 5, 7}));
  EXPECT_EQ(ThinPointIndices(3, 5), (std::vector<int>{0, 1, 2}));  // under the budget: all
  EXPECT_EQ(ThinPointIndices(3, 0), (std::vector<int>{0, 1, 2}));  // no budget
  EXPECT_TRUE(ThinPointIndices(0, 5).empty());
  const std::vector<int> idx = ThinPointIndices(5384, 2000);
  ASSERT_EQ(idx.size(), 2000u);
  EXPECT_EQ(idx.front(), 0);
  for (size_t k = 1; k < idx.size(); ++k) {
    EXPECT_GE(idx[k] - idx[k - 1], 2) << k;  // 5384 / 2000 = 2.69
    EXPECT_LE(idx[k] - idx[k - 1], 3) << k;
  }
  EXPECT_LT(idx.back(), 5384);
}

// Point budget (TrackerOptions::max_fit_points): a frame with 4 times the
// budget (3000 points, 750) is fitted on the budget, gives the pose the full frame gives, and
// judges a limb's support by the share kept (a quarter of the points carry
// a quarter of the support: unscaled, the weakest limb would be flagged).
// Frames 0 .. num_frames - 1 of the synthetic walk, num_points medial
// points each, drawn in turn from one generator seeded with `seed`.
std::vector<std::vector<Vec3>> DenseWalkFrames(const BodyModel& model, uint32_t seed,
                                               int num_points, int num_frames) {
  std::mt19937 rng(seed);
  PointSamplingOptions dense;
  dense.num_points = num_points;
  std::vector<std::vector<Vec3>> frames;
  for (int f = 0; f < num_frames; ++f) {
    frames.push_back(
        SampleMedialPoints(model, SyntheticWalkPose(model, WalkOptions(), f), dense, &rng));
  }
  return frames;
}

TEST(TrackerTest, APointBudgetFitsAnEvenShareAndScalesTheSupportThresholds) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const WalkOptions walk;
  const std::vector<std::vector<Vec3>> frames = DenseWalkFrames(model, 11, 3000, 3);
  TrackerOptions all;
  all.max_fit_points = 0;
  all.min_support_ratio = 0.0;
  Tracker full(model, all);
  std::vector<TrackResult> full_results;
  for (const auto& points : frames) full_results.push_back(full.Step(points));
  // The threshold: 0.6 x the weakest head/limb support of the full fits.
  double weakest = 1e9;
  for (const TrackResult& r : full_results) {
    for (int s = kHeadSegment; s < kNumSegments; ++s) {
      weakest = std::min(weakest, r.fit.segment_support[s]);
    }
  }
  std::printf("weakest head/limb support of the full frames: %.1f points\n", weakest);
  TrackerOptions budget = all;
  budget.max_fit_points = 750;
  budget.min_limb_support = 0.6 * weakest;
  all.min_limb_support = 0.6 * weakest;
  Tracker thin(model, budget);
  double thin_weakest = 1e9;
  for (int f = 0; f < 3; ++f) {
    // The last frame through the entry point with radii (too wide for a
    // limb rescue: the same fit as without them).
    const std::vector<double> radii(frames[f].size(), 1.0);
    const TrackResult r = f < 2 ? thin.Step(frames[f]) : thin.Step(frames[f], radii);
    ASSERT_TRUE(r.has_pose) << r.BriefReport();
    EXPECT_EQ(r.fit.num_points, 750) << f;
    EXPECT_EQ(full_results[f].fit.num_points, static_cast<int>(frames[f].size()));
    const Pose truth = SyntheticWalkPose(model, walk, f);
    EXPECT_LT(MaxJointError(r.joints, TruthJoints(model, truth)), 0.05) << r.BriefReport();
    EXPECT_LT(MaxJointError(r.joints, full_results[f].joints), 0.03) << r.BriefReport();
    // The log-likelihood per point is that of the whole frame.
    EXPECT_NEAR(r.fit.log_likelihood, full_results[f].fit.log_likelihood, 0.1);
    for (int s = kHeadSegment; s < kNumSegments; ++s) {
      EXPECT_FALSE(r.unsupported[s]) << f << " " << kSegmentNames[s] << " support "
                                     << r.fit.segment_support[s];
      thin_weakest = std::min(thin_weakest, r.fit.segment_support[s]);
    }
  }
  // Unscaled, the threshold would have flagged the weakest limb.
  std::printf("weakest head/limb support of the thinned frames: %.1f points\n", thin_weakest);
  EXPECT_LT(thin_weakest, budget.min_limb_support);
}

// The budget's subset depends on the points, not on their order: the same
// frames shuffled give bit for bit the same track (the real capture's medial
// points come in another order from each hull method).
TEST(TrackerTest, APointBudgetKeepsTheSameSubsetWhateverTheOrder) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const std::vector<std::vector<Vec3>> frames = DenseWalkFrames(model, 5, 2400, 3);
  std::mt19937 rng(5);
  TrackerOptions options;
  options.max_fit_points = 700;
  Tracker a(model, options), b(model, options);
  for (int f = 0; f < 3; ++f) {
    const std::vector<Vec3>& points = frames[static_cast<size_t>(f)];
    std::vector<double> radii(points.size());
    for (size_t i = 0; i < points.size(); ++i) radii[i] = 0.03 + 1e-5 * static_cast<double>(i);
    std::vector<size_t> perm(points.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<Vec3> shuffled(points.size());
    std::vector<double> shuffled_radii(points.size());
    for (size_t i = 0; i < perm.size(); ++i) {
      shuffled[i] = points[perm[i]];
      shuffled_radii[i] = radii[perm[i]];
    }
    const TrackResult ra = a.Step(points, radii);
    const TrackResult rb = b.Step(shuffled, shuffled_radii);
    ASSERT_TRUE(ra.has_pose && rb.has_pose) << f;
    EXPECT_EQ(ra.fit.num_points, 700) << f;
    EXPECT_EQ(ra.params, rb.params) << f << ": " << ra.BriefReport() << " / " << rb.BriefReport();
  }
  // SpatialOrder itself: a permutation, the same point sequence for both.
  const std::vector<Vec3>& points = frames[0];
  const std::vector<Vec3> reversed(points.rbegin(), points.rend());
  const std::vector<int> oa = SpatialOrder(points), ob = SpatialOrder(reversed);
  ASSERT_EQ(oa.size(), points.size());
  std::vector<int> seen(points.size(), 0);
  for (size_t k = 0; k < oa.size(); ++k) {
    ++seen[static_cast<size_t>(oa[k])];
    EXPECT_EQ(points[static_cast<size_t>(oa[k])], reversed[static_cast<size_t>(ob[k])]) << k;
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(points.size()));
}

TEST(TrackerTest, BadOptionsThrow) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  TrackerOptions options;
  options.fps = 0;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.init.num_headings = 0;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.floor_from_top_tolerance_m = -0.01;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.init.seated_likelihood_margin = -0.1;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.backwards_window_s = -1.0;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.backwards_min_travel_m = 0.0;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.max_fit_points = options.fit.min_points - 1;  // a budget below the fit's minimum
  EXPECT_THROW(Tracker(model, options), Error);
  options.max_fit_points = -1;
  EXPECT_THROW(Tracker(model, options), Error);
  options = TrackerOptions();
  options.arm_torso_clearance_fraction = -0.01;
  EXPECT_THROW(Tracker(model, options), Error);
  options.arm_torso_clearance_fraction = 0.2;
  EXPECT_THROW(Tracker(model, options), Error);
}

}  // namespace
}  // namespace skelcap
