#include "skelcap/fit/pose_fitter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "skelcap/core/error.h"
#include "skelcap/fit/pose_from_joints.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"

namespace skelcap {
namespace {

// Files in fit/testdata: a frame's medial points (PLY) and the first row of
// a joint table.
std::filesystem::path TestData(const char* name) {
  return std::filesystem::path(__FILE__).parent_path() / "testdata" / name;
}
JointPositions TestDataJoints(const char* name) {
  return *ReadJointTable(TestData(name)).rows.at(0).joints;
}

double MeanJointError(const BodyModel& model, const Pose& a, const BodyModel& truth_model,
                      const Pose& truth) {
  Kinematics ka, kb;
  model.Forward(a, &ka);
  truth_model.Forward(truth, &kb);
  const JointPositions ja = model.Joints(ka), jb = truth_model.Joints(kb);
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) sum += (ja[j] - jb[j]).norm();
  return sum / static_cast<double>(kNumJoints);
}

Pose Perturb(const Pose& pose, double angle_noise, double pos_noise, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Pose out = pose;
  for (int i = 0; i < kNumJointAngles; ++i) out.angles[i] += angle_noise * g(*rng);
  out.world_from_body.translation += pos_noise * Vec3(g(*rng), g(*rng), g(*rng));
  out.world_from_body.rotation =
      out.world_from_body.rotation * ExpSO3(Vec3(g(*rng), g(*rng), g(*rng)) * 0.5 * angle_noise);
  return out;
}

TEST(PoseFitterTest, RecoversAWalkingPoseFromThePreviousFrame) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  std::mt19937 rng(42);
  const WalkOptions walk;
  PointSamplingOptions sampling;
  for (int frame : {1, 7, 15}) {
    const Pose truth = SyntheticWalkPose(model, walk, frame);
    const std::vector<Vec3> points = SampleMedialPoints(model, truth, sampling, &rng);
    Pose pose = Perturb(SyntheticWalkPose(model, walk, frame - 1), 0.03, 0.01, &rng);
    const double before = MeanJointError(model, pose, model, truth);
    const FitSummary s = fitter.Fit(points, FitOptions(), &pose);
    const double after = MeanJointError(model, pose, model, truth);
    EXPECT_LT(after, 0.03) << "frame " << frame << ": " << s.BriefReport();
    EXPECT_LT(after, before);
    EXPECT_GT(s.log_likelihood, s.initial_log_likelihood);
    EXPECT_NE(s.status, FitSummary::Status::kFailed);
    EXPECT_GT(s.em_iterations, 0);
    EXPECT_GT(s.lm_iterations, 0);
    // Every segment explains points.
    for (int seg = 0; seg < kNumSegments; ++seg) EXPECT_GT(s.segment_support[seg], 5.0) << seg;
  }
}

// Points on the flesh's medial lines (the sampler follows Kinematics::base ->
// tip) of a body whose flesh lies off its bones (the MakeHuman offsets of
// docs/MODEL.md on every limb): the fit that models the offsets puts the
// joints on the bones; the model without them puts them on the flesh lines.
TEST(PoseFitterTest, FleshOffsetsPutTheJointsOnTheBonesNotOnTheFlesh) {
  ModelSpec spec = ModelSpec::Default();
  const Vec3 thigh0(0.0059, -0.0107, 0), thigh1(0.0041, -0.0078, 0);
  const Vec3 shin0(-0.0212, 0.0018, 0), shin1(-0.0067, 0.0001, 0);
  const Vec3 mirror(1, -1, 1);
  spec.segments[kLThigh].flesh_offset_fraction = {thigh0, thigh1};
  spec.segments[kRThigh].flesh_offset_fraction = {thigh0.cwiseProduct(mirror), thigh1.cwiseProduct(mirror)};
  spec.segments[kLShin].flesh_offset_fraction = {shin0, shin1};
  spec.segments[kRShin].flesh_offset_fraction = {shin0.cwiseProduct(mirror), shin1.cwiseProduct(mirror)};
  spec.segments[kSpine].flesh_offset_fraction = {Vec3(0.02, 0, 0), Vec3(0.015, 0, 0)};
  const BodyModel fleshy(spec, 1.75), bare(ModelSpec::Default(), 1.75);
  PoseFitter with(&fleshy), without(&bare);
  std::mt19937 rng(5);
  const WalkOptions walk;
  PointSamplingOptions sampling;
  sampling.outlier_fraction = 0.0;
  sampling.num_phantom_blobs = 0;
  double err_with = 0, err_without = 0;
  for (int frame : {3, 11, 19}) {
    const Pose truth = SyntheticWalkPose(fleshy, walk, frame);
    const std::vector<Vec3> points = SampleMedialPoints(fleshy, truth, sampling, &rng);
    Pose a = truth, b = truth;
    ASSERT_NE(with.Fit(points, FitOptions(), &a).status, FitSummary::Status::kFailed);
    ASSERT_NE(without.Fit(points, FitOptions(), &b).status, FitSummary::Status::kFailed);
    err_with += MeanJointError(fleshy, a, fleshy, truth) / 3;
    err_without += MeanJointError(bare, b, fleshy, truth) / 3;
  }
  EXPECT_LT(err_with, 0.006);
  EXPECT_GT(err_without, err_with + 0.006);
}

TEST(PoseFitterTest, CeresBackendReachesTheSamePose) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  std::mt19937 rng(7);
  const Pose truth = SyntheticWalkPose(model, WalkOptions(), 5);
  const std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
  const Pose guess = Perturb(SyntheticWalkPose(model, WalkOptions(), 4), 0.03, 0.01, &rng);
  FitOptions options;
  options.max_em_iterations = 40;
  options.em_tolerance = 1e-7;
  Pose a = guess, b = guess;
  const FitSummary sa = fitter.Fit(points, options, &a);
  options.backend = LmBackend::kCeres;
  const FitSummary sb = fitter.Fit(points, options, &b);
  EXPECT_NEAR(sa.log_likelihood, sb.log_likelihood, 1e-3) << sa.BriefReport() << "\n"
                                                          << sb.BriefReport();
  EXPECT_LT(MeanJointError(model, a, model, b), 2e-3);
}

TEST(PoseFitterTest, TwoOrThreeNearestSegmentsGiveTheAllSegmentsPose) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  std::mt19937 rng(9);
  const Pose truth = SyntheticWalkPose(model, WalkOptions(), 11);
  const std::vector<Vec3> points = SampleMedialPoints(model, truth, PointSamplingOptions(), &rng);
  const Pose guess = Perturb(truth, 0.1, 0.03, &rng);
  FitOptions options;
  options.em_tolerance = 1e-6;
  options.max_em_iterations = 40;
  options.nearest_segments = kNumSegments;
  options.min_pair_weight = 0.0;
  Pose all = guess;
  fitter.Fit(points, options, &all);
  options.nearest_segments = 3;
  options.min_pair_weight = 1e-3;
  Pose three = guess;
  fitter.Fit(points, options, &three);
  EXPECT_LT(MeanJointError(model, all, model, three), 3e-3);
}

TEST(PoseFitterTest, OutlierClassAbsorbsUniformOutliers) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  std::mt19937 rng(3);
  PointSamplingOptions sampling;
  sampling.outlier_fraction = 0.2;
  sampling.num_phantom_blobs = 0;
  const Pose truth = SyntheticWalkPose(model, WalkOptions(), 3);
  int num_outliers = 0;
  const std::vector<Vec3> points = SampleMedialPoints(model, truth, sampling, &rng, &num_outliers);
  FitOptions options;
  options.outlier_class = true;
  Pose pose = truth;
  const FitSummary s = fitter.Fit(points, options, &pose);
  // Most uniform outliers land far from any segment; a few fall near one.
  EXPECT_GT(s.outlier_support, 0.5 * num_outliers);
  // ... and only a few inliers (the feet and the torso sheet fit the model least).
  EXPECT_LT(s.outlier_support, num_outliers + 0.1 * (points.size() - num_outliers));
  EXPECT_LT(MeanJointError(model, pose, model, truth), 0.03);
}

TEST(PoseFitterTest, TooFewPointsIsReportedNotThrown) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  Pose pose;
  pose.angles[3] = 0.25;
  const Pose before = pose;
  const FitSummary s = fitter.Fit(std::vector<Vec3>(5, Vec3::Zero()), FitOptions(), &pose);
  EXPECT_EQ(s.status, FitSummary::Status::kTooFewPoints);
  EXPECT_EQ(pose.angles, before.angles);
  EXPECT_EQ(s.em_iterations, 0);
}

TEST(PoseFitterTest, BadOptionsThrowNamingTheField) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  PoseFitter fitter(&model);
  FitOptions options;
  options.nearest_segments = 0;
  Pose pose;
  try {
    fitter.Fit(std::vector<Vec3>(50, Vec3::Zero()), options, &pose);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nearest_segments"), std::string::npos);
  }
}

TEST(SyntheticPointsTest, WalkStaysInsideTheJointLimits) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const WalkOptions walk;
  for (int frame = 0; frame < 60; ++frame) {
    const Pose pose = SyntheticWalkPose(model, walk, frame);
    for (int k = 0; k < kNumModelJoints; ++k) {
      const SegmentSpec& seg = model.spec().segments[kJointSegment[k]];
      EXPECT_GE(pose.angles[2 * k], seg.alpha_limits[0]) << kModelJointNames[k] << " " << frame;
      EXPECT_LE(pose.angles[2 * k], seg.alpha_limits[1]) << kModelJointNames[k] << " " << frame;
      EXPECT_GE(pose.angles[2 * k + 1], seg.beta_limits[0]) << kModelJointNames[k] << " " << frame;
      EXPECT_LE(pose.angles[2 * k + 1], seg.beta_limits[1]) << kModelJointNames[k] << " " << frame;
    }
    // Feet stay near the floor (the ankle is 0.044 H = 7.7 cm above it when
    // standing), the pelvis moves at the walking speed.
    Kinematics kin;
    model.Forward(pose, &kin);
    EXPECT_LT(std::min(kin.end[kLShin].z(), kin.end[kRShin].z()), 0.15);
  }
  const Vec3 a = SyntheticWalkPose(model, walk, 0).world_from_body.translation;
  const Vec3 b = SyntheticWalkPose(model, walk, 1).world_from_body.translation;
  EXPECT_NEAR((b - a).head<2>().norm() * walk.fps, walk.speed_mps, 0.01);
}

// Frame 288 of the standard walk as `skelcap track` saw it at the start of
// session 6 (--save-medial, 1428 points with their radii) and the pose the
// tracker had there (session 5 code): the right forearm swung back, wrist
// 291 mm off (frames 280-294 were one such episode). The fit from the truth
// stays there (MPJPE 14.5 mm, -1.134 nats/point) and is more likely than the
// tracked pose refitted (-1.34): a tracking problem. Of the 84 points within
// 3 cm of the truth forearm, 58 lie > 5 cm from every fitted segment, left
// to the outlier class. The limb rescue finds that line of thin unexplained
// points from the elbow and takes the forearm there.
TEST(PoseFitterTest, LimbRescueTakesTheStrayForearmToItsUnexplainedPoints) {
  const MedialPoints medial = ReadMedialPly(TestData("walk_track_frame288_medial.ply"));
  const JointPositions truth = TestDataJoints("walk_frame288_joints3d.csv");
  const JointPositions tracked = TestDataJoints("walk_frame288_tracked_joints3d.csv");
  const BodyModel model(ModelSpec::Default(), 1.735);
  auto r_wrist_error = [&](const Pose& pose) {
    Kinematics kin;
    model.Forward(pose, &kin);
    return (model.Joints(kin)[kRWrist] - truth[kRWrist]).norm();
  };
  const Pose start = PoseFromJoints(model, tracked).pose;
  ASSERT_GT(r_wrist_error(start), 0.25);
  const FitOptions options;
  ASSERT_GT(options.limb_rescue_min_points, 0);  // on by default

  PoseFitter fitter(&model);
  Pose without = start;  // no radii: no rescue
  const FitSummary a = fitter.Fit(medial.points, options, &without);
  EXPECT_EQ(a.rescues_tried, 0);
  fitter.SetPointRadii(&medial.radius_m);
  Pose off = start;
  FitOptions no_rescue = options;
  no_rescue.limb_rescue_min_points = 0;
  const FitSummary b = fitter.Fit(medial.points, no_rescue, &off);
  EXPECT_EQ(b.rescues_tried, 0);
  Pose with = start;
  const FitSummary c = fitter.Fit(medial.points, options, &with);
  std::printf("right wrist: no radii %.0f mm (%.4f), rescue off %.0f mm (%.4f), on %.0f mm (%.4f), "
              "%d tried, %d kept\n",
              1e3 * r_wrist_error(without), a.log_likelihood, 1e3 * r_wrist_error(off),
              b.log_likelihood, 1e3 * r_wrist_error(with), c.log_likelihood, c.rescues_tried,
              c.rescues_accepted);
  EXPECT_GT(r_wrist_error(without), 0.2);
  EXPECT_GT(r_wrist_error(off), 0.2);
  EXPECT_LT(r_wrist_error(with), 0.06);
  EXPECT_GE(c.rescues_accepted, 1);
  EXPECT_GT(c.log_likelihood, b.log_likelihood);

  // Radii that do not match the points are refused.
  const std::vector<double> short_radii(medial.points.size() - 1, 0.03);
  fitter.SetPointRadii(&short_radii);
  Pose p = start;
  EXPECT_THROW(fitter.Fit(medial.points, options, &p), Error);
}

// The head-top term's target (FitOptions::head_top_sigma_m) on the
// synthetic walk's frame-0 medial points at the truth pose: the top of the
// head's medial balls, which a raised hand above the head (explained by the
// raised arm) and a tall phantom beside the body leave where it is.
TEST(PoseFitterTest, HeadTopOfPointsIsTheHeadsTopNotARaisedHandNorAPhantomBeside) {
  const MedialPoints medial = ReadMedialPly(TestData("walk_track_frame0_medial.ply"));
  const JointPositions truth = TestDataJoints("walk_frame0_joints3d.csv");
  const BodyModel model(ModelSpec::Default(), 1.735);
  const Pose pose = PoseFromJoints(model, truth).pose;
  const FitOptions options;
  const double top = HeadTopOfPoints(model, pose, medial.points, medial.radius_m, options);
  std::printf("head top of the points %.3f m, truth head joint %.3f, model height %.3f\n", top,
              truth[kHead].z(), model.height_m());
  ASSERT_TRUE(std::isfinite(top));
  EXPECT_GT(top, truth[kHead].z());
  EXPECT_NEAR(top, model.height_m(), 0.06);  // the person's top, the walk's height

  // The right arm raised above the head, and points along its forearm.
  Pose raised = pose;
  Kinematics kin;
  model.Forward(pose, &kin);
  const Vec3 up_in_body = pose.world_from_body.rotation.transpose() * Vec3::UnitZ();
  const int ju = model.segment_joint(kRUpperArm);
  const auto ab = model.AnglesForDirection(kRUpperArm, up_in_body);
  raised.angles[2 * ju] = ab[0];
  raised.angles[2 * ju + 1] = ab[1];
  raised.angles[2 * model.segment_joint(kRForearm)] = 0.0;
  raised.angles[2 * model.segment_joint(kRForearm) + 1] = 0.0;
  Kinematics kr;
  model.Forward(raised, &kr);
  ASSERT_GT(kr.end[kRForearm].z(), top + 0.15);  // the hand well above the head
  std::vector<Vec3> points = medial.points;
  std::vector<double> radii = medial.radius_m;
  for (int i = 0; i <= 20; ++i) {
    points.push_back(kr.base[kRForearm] + (i / 20.0) * (kr.tip[kRForearm] - kr.base[kRForearm]));
    radii.push_back(0.03);
  }
  const double with_hand = HeadTopOfPoints(model, raised, points, radii, options);
  EXPECT_NEAR(with_hand, top, 0.01);
  // The same points at the pose with the arm down would count as the top:
  // the arm's primitive is what leaves them out.
  EXPECT_GT(HeadTopOfPoints(model, pose, points, radii, options), top + 0.1);

  // A phantom column beside the body, 0.35 m from the neck: outside the radius.
  std::vector<Vec3> phantom = medial.points;
  std::vector<double> phantom_radii = medial.radius_m;
  const Vec3 neck = kin.start[kHeadSegment];
  for (int i = 0; i < 20; ++i) {
    phantom.push_back(Vec3(neck.x() + 0.35, neck.y(), neck.z() + 0.02 * i));
    phantom_radii.push_back(0.05);
  }
  EXPECT_EQ(HeadTopOfPoints(model, pose, phantom, phantom_radii, options), top);
  // Too few points above the neck: no target.
  FitOptions strict = options;
  strict.head_top_rank = 100000;
  EXPECT_TRUE(std::isnan(HeadTopOfPoints(model, pose, medial.points, medial.radius_m, strict)));
}

// The real seated capture's signature (docs/results/tracking.md, sessions
// 11-13): the head has a handful of medial points and the fit leaves it folded
// onto the neck. On the walk's frame 0 with the head's points taken away but
// its 6 highest, from the truth pose with the head folded down: without the
// term the head stays folded; with it the head tip rises to the target (the
// top less FitOptions::head_top_gap_m) and the rest of the body stays put.
TEST(PoseFitterTest, HeadTopTermLiftsAFoldedHeadThatHasFewPoints) {
  const MedialPoints medial = ReadMedialPly(TestData("walk_track_frame0_medial.ply"));
  const JointPositions truth = TestDataJoints("walk_frame0_joints3d.csv");
  const BodyModel model(ModelSpec::Default(), 1.735);
  const Pose truth_pose = PoseFromJoints(model, truth).pose;
  // The head's points (above the neck) but the 6 with the highest ball tops.
  std::vector<int> head;
  std::vector<Vec3> points;
  std::vector<double> radii;
  for (size_t i = 0; i < medial.points.size(); ++i) {
    if (medial.points[i].z() > truth[kNeck].z()) {
      head.push_back(static_cast<int>(i));
    } else {
      points.push_back(medial.points[i]);
      radii.push_back(medial.radius_m[i]);
    }
  }
  const auto top_of = [&](int i) { return medial.points[i].z() + medial.radius_m[i]; };
  std::sort(head.begin(), head.end(), [&](int a, int b) { return top_of(a) > top_of(b); });
  ASSERT_GT(head.size(), 20u);
  for (int k = 0; k < 6; ++k) {
    points.push_back(medial.points[head[k]]);
    radii.push_back(medial.radius_m[head[k]]);
  }
  // The head folded: of its joint's angles at their limits, the lowest tip.
  const auto tip_z = [&](const Pose& p) {
    Kinematics k;
    model.Forward(p, &k);
    return k.tip[kHeadSegment].z();
  };
  Pose start = truth_pose;
  const int jh = model.segment_joint(kHeadSegment);
  const SegmentSpec& hs = model.spec().segments[kHeadSegment];
  for (double a : {hs.alpha_limits[0], hs.alpha_limits[1]}) {
    for (double b : {hs.beta_limits[0], hs.beta_limits[1]}) {
      Pose p = truth_pose;
      p.angles[2 * jh] = a;
      p.angles[2 * jh + 1] = b;
      if (tip_z(p) < tip_z(start)) start = p;
    }
  }
  FitOptions on;
  on.head_top_sigma_m = 0.02;
  const double target = HeadTopOfPoints(model, start, points, radii, on) - on.head_top_gap_m;
  ASSERT_TRUE(std::isfinite(target));
  ASSERT_LT(tip_z(start), target - 0.05);
  PoseFitter fitter(&model);
  fitter.SetPointRadii(&radii);
  Pose off_pose = start, on_pose = start;
  fitter.Fit(points, FitOptions(), &off_pose);
  fitter.Fit(points, on, &on_pose);
  std::printf("head tip z: truth %.3f, start %.3f, target %.3f, off %.3f, on %.3f\n",
              tip_z(truth_pose), tip_z(start), target, tip_z(off_pose), tip_z(on_pose));
  EXPECT_LT(tip_z(off_pose), target - 0.04);
  EXPECT_GT(tip_z(on_pose), target - 0.02);
  // The legs and pelvis: no further from the truth than the term-free fit's.
  const auto lower_error = [&](const Pose& p) {
    Kinematics kt, kp;
    model.Forward(truth_pose, &kt);
    model.Forward(p, &kp);
    const JointPositions jt = model.Joints(kt), jp = model.Joints(kp);
    double sum = 0.0;
    for (int j : {kPelvis, kLHip, kRHip, kLKnee, kRKnee, kLAnkle, kRAnkle}) sum += (jt[j] - jp[j]).norm();
    return sum / 7.0;
  };
  std::printf("legs and pelvis, mean error: off %.1f mm, on %.1f mm\n", 1e3 * lower_error(off_pose),
              1e3 * lower_error(on_pose));
  EXPECT_LT(lower_error(on_pose), lower_error(off_pose) + 0.005);
}

}  // namespace
}  // namespace skelcap
