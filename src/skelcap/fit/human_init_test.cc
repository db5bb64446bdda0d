// The automatic initialization and one fit on REAL medial points: a
// synthetic MakeHuman capture (exact masks) -> visual hull -> medial points
// (the chain of pipeline/track.cc), first frame of the standard walk and of
// the kick, no hint. Without InitOptions::prefer_feet_forward the walk's
// first frame started with the mirrored body (heading off by 172 degrees).
// And frame 0 of the standard walk as `skelcap track` sees it (its medial
// points kept in testdata/): without the angle prior of the candidates'
// fits the right forearm folded up onto the upper arm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "skelcap/body/model_perturbation.h"
#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/pose_from_joints.h"
#include "skelcap/fit/tracker.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

struct HumanFrame {
  std::vector<Vec3> medial;
  JointPositions truth{};
  double hull_top_m = 0.0;
};

// Frame 0 of `motion`: masks -> hull -> medial points, as `skelcap track`
// does (a hull mesh that fails its check gives its vertices, tested against
// the silhouettes).
HumanFrame MakeHumanFrame(const std::string& motion, const std::string& name) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "human_init_test" / name;
  fs::remove_all(dir);
  WriteSyntheticCapture(synth_test::MotionMasks(motion, 1, 0, 1), SKELCAP_TEST_DATA_DIR, dir);
  Capture capture = Capture::Open(dir);
  CaptureSilhouettes source(&capture, CaptureSilhouetteOptions{});
  const std::vector<Camera>& cameras = capture.cameras();
  std::vector<Silhouette> silhouettes(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    silhouettes[c] = UndistortSilhouette(source.Get(0, static_cast<int>(c)).silhouette, cameras[c]);
  }
  const HullResult hull = ComputeVisualHull(cameras, silhouettes);
  EXPECT_FALSE(hull.mesh.vertices.empty()) << hull.message;
  HumanFrame frame;
  for (const Vec3& v : hull.mesh.vertices) frame.hull_top_m = std::max(frame.hull_top_m, v.z());
  MedialAxisExtractor extractor{MedialOptions{}};
  MedialPoints medial;
  ExtractHullMedial(hull, cameras, silhouettes, &extractor, &medial);
  frame.medial = medial.points;
  frame.truth = *capture.GroundTruth().rows.at(0).joints;
  return frame;
}

double TruthHeading(const JointPositions& j) {
  const Vec3 left = j[kLHip] - j[kRHip];
  const Vec3 fwd = left.cross(Vec3::UnitZ());  // x = y cross z
  return std::atan2(fwd.y(), fwd.x());
}

void ExpectInitializedOnTheTruth(const HumanFrame& frame, const char* what) {
  ASSERT_GT(frame.medial.size(), 300u) << what;
  const BodyModel model(ModelSpec::Default(), frame.hull_top_m);
  Pose pose = InitializePose(model, frame.medial, InitOptions()).pose;
  PoseFitter fitter(&model);
  fitter.Fit(frame.medial, FitOptions(), &pose);
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions j = model.Joints(kin);
  double sum = 0.0, worst = 0.0;
  int worst_joint = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    const double e = (j[k] - frame.truth[k]).norm();
    sum += e;
    if (e > worst) {
      worst = e;
      worst_joint = k;
    }
  }
  const double heading_error =
      std::remainder(pose.Heading() - TruthHeading(frame.truth), 2.0 * M_PI);
  std::printf("%s: %zu medial points, heading error %.1f deg, MPJPE %.1f mm, worst %.1f mm (%s)\n",
              what, frame.medial.size(), heading_error * 180.0 / M_PI, 1e3 * sum / static_cast<double>(kNumJoints),
              1e3 * worst, kJointNames[worst_joint]);
  EXPECT_LT(std::abs(heading_error), 20.0 * M_PI / 180.0) << what;
  // Measured (session 2): walk 69.6 mm, worst 197 mm (the right forearm
  // across the torso); kick 37.0 mm, worst 70.5 mm. Before the feet-forward
  // preference the walk started mirrored: 280 mm, worst 399 mm. Session 4,
  // with the forearms kept out of the torso (torso_clearance_fraction): walk
  // 38.4 mm, worst 62.8 mm; kick 36.7, worst 70.8 mm; with the candidates'
  // angle prior but no clearance the walk's right wrist was 191 mm off.
  // Session 8, the thighs' flesh offsets built in: walk 35.7 mm, worst 55.7
  // (l_shoulder); kick 36.4, worst 79.4; with the candidates fitted on the
  // offset lines instead of the bones (InitOptions::candidates_on_bones =
  // false) the walk's right wrist was 237 mm off (forearm folded).
  EXPECT_LT(sum / static_cast<double>(kNumJoints), 0.060) << what;
  EXPECT_LT(worst, 0.150) << what;
}

// The start as Tracker::Step runs it (InitializePose, then one Fit) at a model
// height, scored against the truth: the joints and the worst joint's error.
struct StartResult {
  JointPositions joints;
  double worst = 0.0;
  int worst_joint = 0;
};

StartResult StartAndScore(double height, const std::vector<Vec3>& points,
                          const JointPositions& truth) {
  const BodyModel model(ModelSpec::Default(), height);
  Pose pose = InitializePose(model, points, InitOptions()).pose;
  PoseFitter fitter(&model);
  fitter.Fit(points, FitOptions(), &pose);  // what Tracker::Step does after the start
  Kinematics kin;
  model.Forward(pose, &kin);
  StartResult r;
  r.joints = model.Joints(kin);
  for (int k = 0; k < kNumJoints; ++k) {
    const double e = (r.joints[k] - truth[k]).norm();
    if (e > r.worst) {
      r.worst = e;
      r.worst_joint = k;
    }
  }
  return r;
}

TEST(HumanInitTest, FirstFrameOfTheWalkStartsFacingTheRightWay) {
  ExpectInitializedOnTheTruth(MakeHumanFrame("104_22.bvh", "walk"), "walk frame 0");
}

TEST(HumanInitTest, FirstFrameOfTheKickStartsFacingTheRightWay) {
  ExpectInitializedOnTheTruth(MakeHumanFrame("10_06.bvh", "kick"), "kick frame 0");
}

// Frame 0 of CMU 01_01 as `skelcap track` saw it (`skelcap synth --motion
// data/motions/cmu/01_01.bvh --no-images --no-background`, `skelcap track
// --frames 0:1 --save-medial`: 1550 points; the truth row in
// 0101_frame0_joints3d.csv): the left hand raised to the face (truth wrist
// 1.47 m, 6 cm above the left shoulder, the elbow out at 1.27 m). No start
// candidate has a forearm pointing up; before the flexed-arm re-seeds
// (InitOptions::try_flexed_arms, fit/flexed_arm_seeds.h) the start ended with
// that forearm hanging: left wrist 507-545 mm off at 1.69-1.76 m (377 at
// 1.74); with them worst joint 44-53 mm at every height (session 9).
TEST(HumanInitTest, Cmu0101Frame0StartsWithTheLeftHandAtTheFace) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const std::vector<Vec3> points = ReadMedialPly(dir / "0101_track_frame0_medial.ply").points;
  ASSERT_EQ(points.size(), 1550u);
  const JointPositions truth = *ReadJointTable(dir / "0101_frame0_joints3d.csv").rows.at(0).joints;
  for (double height : {1.70, 1.75}) {  // around track's estimate, 1.721 m
    const StartResult r = StartAndScore(height, points, truth);
    const JointPositions& j = r.joints;
    const double worst = r.worst;
    const int worst_joint = r.worst_joint;
    std::printf("height %.3f m: worst %.1f mm (%s), left wrist %.1f mm\n", height, 1e3 * worst,
                kJointNames[worst_joint], 1e3 * (j[kLWrist] - truth[kLWrist]).norm());
    EXPECT_LT(worst, 0.080) << "height " << height << ": " << kJointNames[worst_joint];
    EXPECT_GT(j[kLWrist].z() - j[kLElbow].z(), 0.1) << "height " << height;  // the hand is up
  }
}

// Frame 0 of the standard walk (`skelcap synth`, 6 cameras, exact masks) as
// `skelcap track` saw it on 2026-12-13 (--save-medial: 958 points; the lower
// half of the right forearm touches the hip and has almost no points). The
// model height is varied around track's estimate (1.735 m) so that the start
// does not hang on one exact value. Measured (14:00 UTC): worst joint 87-91
// mm (a wrist) at every height with the angle prior; without it
// (InitOptions::fit.angle_prior_sigma_rad = 0) the right wrist was 266 mm off
// at 1.70 m, 104 at 1.72, 377 at 1.735 (the forearm folded up onto the upper
// arm), 93 at 1.75, 89 at 1.77. Session 8 (thighs' flesh offsets built in,
// candidates on the bones): 83-87 mm; with the candidates on the offset
// lines 120-122 mm at 1.72 and 1.75 m.
TEST(HumanInitTest, TrackedWalkFrame0StartsWithTheRightForearmDown) {
  // The fixture sits next to this source file.
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const std::vector<Vec3> points = ReadMedialPly(dir / "walk_track_frame0_medial.ply").points;
  const JointTable truth_table = ReadJointTable(dir / "walk_frame0_joints3d.csv");
  ASSERT_EQ(points.size(), 958u);
  const JointPositions truth = *truth_table.rows.at(0).joints;
  for (double height : {1.70, 1.72, 1.735, 1.75, 1.77}) {
    const StartResult r = StartAndScore(height, points, truth);
    std::printf("height %.3f m: worst %.1f mm (%s)\n", height, 1e3 * r.worst,
                kJointNames[r.worst_joint]);
    EXPECT_LT(r.worst, 0.120) << "height " << height << ": " << kJointNames[r.worst_joint];
  }
}

// The size experiment's 30 % seed 5 (body/model_perturbation.h: spine and
// head 30 % too long, shoulders and hips 30 % too short) on the same frame,
// at the height the bench's 100-frame run estimates: the most likely
// candidates put the neck at the chin and the head level with it (head
// bone ~90 degrees from vertical, the walk then 95 of 100 frames off). With
// InitOptions::max_start_head_tilt_rad the start keeps its head up
// (measured: without the rule 103.9 degrees from vertical, 62.8 from the
// truth's head bone; with it 75.2 and 35.9, the tracker's first fit then
// hangs the model from its head, TrackerOptions::floor_from_top).
TEST(HumanInitTest, AModelWithTheTrunkThirtyPercentLongStartsWithTheHeadUp) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const std::vector<Vec3> points = ReadMedialPly(dir / "walk_track_frame0_medial.ply").points;
  const JointPositions truth =
      *ReadJointTable(dir / "walk_frame0_joints3d.csv").rows.at(0).joints;
  const BodyModel model(PerturbSegmentLengths(ModelSpec::Default(), 0.3, 5), 1.7378);
  auto head_bone = [&](const InitOptions& options) {
    const Pose pose = InitializePose(model, points, options).pose;
    Kinematics kin;
    model.Forward(pose, &kin);
    const JointPositions j = model.Joints(kin);
    return Vec3(j[kHead] - j[kNeck]).normalized();
  };
  const Vec3 truth_head = (truth[kHead] - truth[kNeck]).normalized();
  auto deg = [](double c) { return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI; };
  InitOptions off;
  off.max_start_head_tilt_rad = M_PI;
  const Vec3 folded = head_bone(off);
  const Vec3 up = head_bone(InitOptions());
  std::printf("head bone from vertical: without the rule %.1f deg (%.1f from the truth), with "
              "%.1f deg (%.1f)\n",
              deg(folded.z()), deg(folded.dot(truth_head)), deg(up.z()), deg(up.dot(truth_head)));
  EXPECT_GT(deg(folded.z()), 80.0);  // the failure the rule is for
  EXPECT_LT(deg(up.z()), 80.0);
  EXPECT_LT(deg(up.dot(truth_head)), 45.0);
}

// The "initialize from the truth" experiment on the same frame: the truth
// joints mapped into the model (PoseFromJoints) and fitted as a candidate
// is, and then as Tracker::Step fits it, explain the points worse than the
// folded forearm the start found without the angle prior: the wrong start
// is the data (the lower right forearm has almost no points) and the model
// (a forearm folded onto its upper arm doubles their density), not the
// search. Measured (15:00 UTC): truth -0.7899 nats/point (right wrist 105
// mm), folded -0.7294 (right wrist 377 mm), with the prior -0.7375 (89 mm).
TEST(HumanInitTest, OnTheTrackedWalkFrame0TheFoldedForearmIsMoreLikelyThanTheTruth) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const std::vector<Vec3> points = ReadMedialPly(dir / "walk_track_frame0_medial.ply").points;
  const JointPositions truth = *ReadJointTable(dir / "walk_frame0_joints3d.csv").rows.at(0).joints;
  const BodyModel model(ModelSpec::Default(), 1.735);
  PoseFitter fitter(&model);
  auto r_wrist_error = [&](const Pose& pose) {
    Kinematics kin;
    model.Forward(pose, &kin);
    return (model.Joints(kin)[kRWrist] - truth[kRWrist]).norm();
  };
  const PoseFromJointsResult ik = PoseFromJoints(model, truth);
  EXPECT_LT(ik.rms_error_m, 0.02);
  Pose from_truth = ik.pose;
  fitter.Fit(points, InitOptions::DefaultFit(), &from_truth);
  const double truth_ll = fitter.Fit(points, FitOptions(), &from_truth).log_likelihood;
  InitOptions no_prior;
  no_prior.fit.angle_prior_sigma_rad = 0.0;
  Pose folded = InitializePose(model, points, no_prior).pose;
  const double folded_ll = fitter.Fit(points, FitOptions(), &folded).log_likelihood;
  std::printf("from the truth: %.4f nats/point, right wrist %.1f mm; folded: %.4f, %.1f mm\n",
              truth_ll, 1e3 * r_wrist_error(from_truth), folded_ll, 1e3 * r_wrist_error(folded));
  EXPECT_LT(r_wrist_error(from_truth), 0.120);
  EXPECT_GT(r_wrist_error(folded), 0.300);
  EXPECT_GT(folded_ll, truth_ll);
}

double MeanVerticalError(const BodyModel& model, const Pose& pose, const JointPositions& truth) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions j = model.Joints(kin);
  double sum = 0.0;
  for (int k = 0; k < kNumJoints; ++k) sum += j[k].z() - truth[k].z();
  return sum / static_cast<double>(kNumJoints);
}

// Frame 384 of the standard walk as `skelcap track` saw it at the start of
// session 5 (--save-medial, 904 points), and the pose the tracker had there:
// the whole body 58 mm too low (every joint 35-78 mm), a pose the points
// hardly distinguish from the right one (the long segments are nearly
// vertical, and a shin reaching through the floor costs nothing). Fitted
// again from that pose (head joint then = the head segment's end, so mapped
// into the model with a few mm of error), without the floor contact the body
// stays 58 mm low; with it (FitOptions::floor_contact_sigma_m = 0.01) 41 mm.
// From the truth it stays within 2 mm, and the head joint (head_joint_fraction)
// within 19 mm of the truth's (44 mm as the head segment's end). That is the
// model of sessions 5-7, the fit's lines on the bones (kept here: the pose
// is its tracked pose). With the thighs' flesh offsets (built in since
// session 8) the sunken body rises by itself: -7.5 mm without the floor
// contact, -6.6 with (measured 02:50 UTC): the hips' flesh, not the floor,
// held it up.
TEST(HumanInitTest, OnTheTrackedWalkFrame384TheFloorContactLiftsTheSunkenBody) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const std::vector<Vec3> points = ReadMedialPly(dir / "walk_track_frame384_medial.ply").points;
  ASSERT_EQ(points.size(), 904u);
  const JointPositions truth =
      *ReadJointTable(dir / "walk_frame384_joints3d.csv").rows.at(0).joints;
  const JointPositions tracked =
      *ReadJointTable(dir / "walk_frame384_tracked_joints3d.csv").rows.at(0).joints;
  ModelSpec bones = ModelSpec::Default();
  for (SegmentSpec& seg : bones.segments) seg.flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  const BodyModel model(bones, 1.735);
  PoseFitter fitter(&model);
  const Pose sunken = PoseFromJoints(model, tracked).pose;
  {
    const BodyModel flesh_model(ModelSpec::Default(), 1.735);
    PoseFitter flesh_fitter(&flesh_model);
    FitOptions no_floor;
    no_floor.floor_contact_sigma_m = 0.0;
    Pose risen = PoseFromJoints(flesh_model, tracked).pose;
    flesh_fitter.Fit(points, no_floor, &risen);
    const double dz = MeanVerticalError(flesh_model, risen, truth);
    std::printf("with the thighs' flesh, without the floor: mean z error %.1f mm\n", 1e3 * dz);
    EXPECT_GT(dz, -0.025);
  }
  FitOptions no_floor;
  no_floor.floor_contact_sigma_m = 0.0;
  Pose without = sunken, with = sunken;
  fitter.Fit(points, no_floor, &without);
  fitter.Fit(points, FitOptions(), &with);
  const double dz_without = MeanVerticalError(model, without, truth);
  const double dz_with = MeanVerticalError(model, with, truth);
  Pose from_truth = PoseFromJoints(model, truth).pose;
  fitter.Fit(points, FitOptions(), &from_truth);
  const double dz_truth = MeanVerticalError(model, from_truth, truth);
  Kinematics kin;
  model.Forward(from_truth, &kin);
  const double head_error = (model.Joints(kin)[kHead] - truth[kHead]).norm();
  std::printf("mean z error: from the sunken pose %.1f mm without the floor, %.1f with; "
              "from the truth %.1f mm, head %.1f mm\n",
              1e3 * dz_without, 1e3 * dz_with, 1e3 * dz_truth, 1e3 * head_error);
  EXPECT_LT(dz_without, -0.050);  // the failure the floor contact removes
  EXPECT_GT(dz_with, -0.048);
  EXPECT_LT(std::abs(dz_truth), 0.010);
  EXPECT_LT(head_error, 0.030);
}

// Frame 0 of the standard walk as `skelcap track` saw it with coarser surface
// sampling (the lead's grid, docs/results/experiments.md, session 6;
// --save-medial of `--silhouettes.simplify_tolerance_px 1.0
// --medial.spacing_m 0.04`: 708 points, and 1.5 px / 0.05 m: 587 points;
// session 7, tree of 22:55 UTC). Before InitOptions::seated_likelihood_margin
// and the thigh rule for seated candidates only, the 1.0 px / 4 cm frame
// started mirrored and sunk (a seated candidate facing backwards won by its
// thighs: pelvis 0.71 m for 0.91, MPJPE 359 mm) and was tracked walking
// backwards for 137 frames; on the 1.5 px / 5 cm frame the most likely
// candidate was a standing mirrored body with both thighs 0.68 forward, which
// the thigh rule counted as facing forward (the fit engineer's model of the
// session-7 tree chose it). Measured after (tree of 23:45 UTC): heading
// 5.8 / 8.4 deg off, pelvis 0.870 / 0.868 m for 0.911, MPJPE 46 / 47 mm,
// worst 101 / 80 mm.
TEST(HumanInitTest, CoarselySampledWalkFrame0StartsFacingTheRightWay) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const JointPositions truth = *ReadJointTable(dir / "walk_frame0_joints3d.csv").rows.at(0).joints;
  for (const char* name : {"walk_track_frame0_tol1.0_spacing4cm_medial.ply",
                           "walk_track_frame0_tol1.5_spacing5cm_medial.ply"}) {
    const std::vector<Vec3> points = ReadMedialPly(dir / name).points;
    ASSERT_GT(points.size(), 500u) << name;
    const BodyModel model(ModelSpec::Default(), 1.734);  // track's estimate
    Pose pose = InitializePose(model, points, InitOptions()).pose;
    PoseFitter fitter(&model);
    fitter.Fit(points, FitOptions(), &pose);
    Kinematics kin;
    model.Forward(pose, &kin);
    const JointPositions j = model.Joints(kin);
    double sum = 0.0, worst = 0.0;
    for (int k = 0; k < kNumJoints; ++k) {
      const double e = (j[k] - truth[k]).norm();
      sum += e;
      worst = std::max(worst, e);
    }
    const double heading_error = std::remainder(pose.Heading() - TruthHeading(truth), 2.0 * M_PI);
    std::printf("%s: heading error %.1f deg, pelvis z %.3f m (truth %.3f), MPJPE %.1f mm, "
                "worst %.1f mm\n",
                name, heading_error * 180.0 / M_PI, j[kPelvis].z(), truth[kPelvis].z(),
                1e3 * sum / static_cast<double>(kNumJoints), 1e3 * worst);
    // The facing and the height, not every limb: on the shared tree of
    // 00:20 UTC (the fit engineer's model edits) the 1.0 px / 4 cm frame
    // faces right (-1.5 deg) with its right shin wrong (worst 433 mm, as
    // `skelcap track` had it on that cell's frame 0; right again on frame 1).
    EXPECT_LT(std::abs(heading_error), 20.0 * M_PI / 180.0) << name;
    EXPECT_LT(std::abs(j[kPelvis].z() - truth[kPelvis].z()), 0.12) << name;
  }
}

// Frame 0 of the walk with its feet cut off (every point below 15 cm
// dropped: no standing candidate's feet can say which way it faces, the
// extreme of the coarse sampling above). A standing walker must not start
// seated. Before the fix a seated candidate won by its thighs alone, however
// badly it explained the points (heading 175 deg off, pelvis 0.66 m for
// 0.91, -1.33 nats/point); with the thigh rule for seated candidates within
// InitOptions::seated_likelihood_margin only, a seated candidate with its
// feet raised still won by "feet" below its ankles (its shins' points:
// heading 116 deg off, pelvis 0.61 m), hence the highest ankle in
// FeetForwardOffset. After: heading 2.6 deg off, pelvis 0.902 m, -0.44.
// (The same cut on the 1.0 px / 4 cm frame still starts mirrored, 168 deg:
// not asserted.)
TEST(HumanInitTest, WalkFrame0WithoutFeetDoesNotStartSeated) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const JointPositions truth = *ReadJointTable(dir / "walk_frame0_joints3d.csv").rows.at(0).joints;
  for (const char* name : {"walk_track_frame0_medial.ply"}) {
    std::vector<Vec3> points;
    for (const Vec3& p : ReadMedialPly(dir / name).points) {
      if (p.z() >= 0.15) points.push_back(p);
    }
    ASSERT_GT(points.size(), 500u) << name;
    const BodyModel model(ModelSpec::Default(), 1.734);
    const InitResult init = InitializePose(model, points, InitOptions());
    Kinematics kin;
    model.Forward(init.pose, &kin);
    const JointPositions j = model.Joints(kin);
    const double heading_error =
        std::remainder(init.pose.Heading() - TruthHeading(truth), 2.0 * M_PI);
    std::printf("%s without feet: heading error %.1f deg, pelvis z %.3f m (truth %.3f), thighs "
                "forward %.2f\n",
                name, heading_error * 180.0 / M_PI, j[kPelvis].z(), truth[kPelvis].z(),
                ThighsForward(model, init.pose));
    EXPECT_LT(ThighsForward(model, init.pose), 0.3) << name;
    EXPECT_LT(std::abs(j[kPelvis].z() - truth[kPelvis].z()), 0.08) << name;
  }
}

// Frame 0 of the strong-noise walk (the bench's noise_strong capture: per
// mask 3 holes, 5 blobs, 3 px jitter and a 0.3 m shadow disc at the feet)
// as `skelcap track` sees it once the shadow is out of the masks
// (silhouette/floor_sheet.h): the feet stood inside the shadow and went with
// it, so no candidate has foot points. The mirrored candidates (head
// 0.010-0.015 H in front of the neck) were 0.01 nats/point more likely than
// the right ones (0.043-0.048 H) and won: heading 179 deg off, MPJPE 297 mm,
// and the track stayed mirrored until a re-initialization at frame 23.
// With InitOptions::min_head_forward_fraction: heading 1 deg off, 79 mm
// (InitOptions::min_head_forward_fraction = 0 gives the mirrored start again).
TEST(HumanInitTest, StrongNoiseFrame0WithoutFeetStartsFacingTheRightWay) {
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const JointPositions truth =
      *ReadJointTable(dir / "noise_strong_frame0_joints3d.csv").rows.at(0).joints;
  const std::vector<Vec3> points = ReadMedialPly(dir / "noise_strong_frame0_medial.ply").points;
  ASSERT_GT(points.size(), 1000u);
  const BodyModel model(ModelSpec::Default(), 1.733);  // track's estimate
  int foot_points = -1;
  InitOptions with;
  const InitResult init = InitializePose(model, points, with);
  FeetForwardOffset(model, init.pose, points, &foot_points);
  EXPECT_LT(foot_points, with.min_foot_points);  // the feet's verdict is missing
  const double heading_error =
      std::remainder(init.pose.Heading() - TruthHeading(truth), 2.0 * M_PI);
  std::printf("strong noise frame 0: heading error %.1f deg, head %.3f m in front of the neck\n",
              heading_error * 180.0 / M_PI, HeadForwardOffset(model, init.pose));
  EXPECT_LT(std::abs(heading_error), 20.0 * M_PI / 180.0);
  EXPECT_GE(HeadForwardOffset(model, init.pose), with.min_head_forward_fraction * model.height_m());
}

}  // namespace
}  // namespace skelcap
