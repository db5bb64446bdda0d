// The automatic initialization on the bundled REAL capture (data/real/uu-4cam:
// 4 colour cameras, background videos, no masks, no truth; a person in a
// horse mask sits on a chair, and the chair is part of the silhouettes).
// Silhouettes from background subtraction -> visual hull -> medial points, as
// `skelcap track` computes them, then InitializePose with no hint. With no
// truth, the pose is judged by what the images say:
//  - agreement: points sampled along every segment project inside the
//    silhouette in at least 3 of the 4 cameras;
//  - posture: seated, facing the way the knees point: both thighs forward
//    (ThighsForward), the knees well in front of the hips, the head above
//    the pelvis.
// Before the seated candidates (standing candidates only, feet rule only),
// frame 0 started standing (knees 0.16 m in front of the hips); the mirrored
// body fails the agreement. NOT yet checked, because it does not hold: that
// the torso lies on the torso's points (coverage, printed): the torso is
// drawn forward over the thighs (docs/results/fit.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/geometry.h"
#include "skelcap/core/polygon.h"
#include "skelcap/fit/tracker.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/silhouette/capture_silhouettes.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

struct RealFrame {
  int index = 0;
  std::vector<Camera> cameras;
  std::vector<Silhouette> silhouettes;  // distorted pixels, as read
  std::vector<Vec3> medial;
  double hull_top_m = 0.0;
};

// Frames of the bundled capture through the chain of pipeline/track.cc.
std::vector<RealFrame> MakeRealFrames(const std::vector<int>& indices) {
  Capture capture = Capture::Open(fs::path(SKELCAP_TEST_DATA_DIR) / "real/uu-4cam");
  // The contours these tests were written on (0.7 px, the default): at 0.8 px
  // (measured in session 9) the start without the tilt rule is already
  // upright on frame 0 (13 degrees), so StartsUpright... could no longer show
  // the rule at work; the rule's own checks pass at 0.8 px too.
  CaptureSilhouetteOptions silhouette_options;
  silhouette_options.silhouette.simplify_tolerance_px = 0.7;
  CaptureSilhouettes source(&capture, silhouette_options);
  const std::vector<Camera>& cameras = capture.cameras();
  std::vector<RealFrame> frames;
  for (int f : indices) {
    RealFrame frame;
    frame.index = f;
    frame.cameras = cameras;
    std::vector<Silhouette> undistorted(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c) {
      frame.silhouettes.push_back(source.Get(f, static_cast<int>(c)).silhouette);
      undistorted[c] = UndistortSilhouette(frame.silhouettes.back(), cameras[c]);
    }
    const HullResult hull = ComputeVisualHull(cameras, undistorted);
    EXPECT_FALSE(hull.mesh.vertices.empty()) << "frame " << f << ": " << hull.message;
    for (const Vec3& v : hull.mesh.vertices) frame.hull_top_m = std::max(frame.hull_top_m, v.z());
    MedialAxisExtractor extractor{MedialOptions{}};
    MedialPoints medial;
    ExtractHullMedial(hull, cameras, undistorted, &extractor, &medial);
    frame.medial = medial.points;
    frames.push_back(std::move(frame));
  }
  return frames;
}

struct Verdict {
  double worst_segment_agreement = 1.0;  // fraction of samples inside >= 3 of 4 silhouettes
  int worst_segment = -1;
  double covered = 0.0;  // fraction of medial points within 10 cm of the skeleton (printed only)
  double head_above_pelvis_m = 0.0;
  double knees_forward_m = 0.0;  // mean of the two knees' offset in front of their hips
  double thighs_forward = 0.0;   // ThighsForward
  double feet_forward_m = 0.0;   // printed only: the chair's legs stand beside the feet
  int foot_points = 0;
  bool ok() const {
    return worst_segment_agreement >= 0.6 && head_above_pelvis_m > 0.3 && knees_forward_m > 0.3 &&
           thighs_forward > 0.6;
  }
  std::string Text() const {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "worst segment %s %.2f in >= 3 cameras, covered %.3f, head above pelvis %.2f m, "
                  "knees forward %.2f m, thighs forward %.2f, feet forward %.3f m (%d points)",
                  worst_segment >= 0 ? kSegmentNames[worst_segment] : "-", worst_segment_agreement,
                  covered, head_above_pelvis_m, knees_forward_m, thighs_forward, feet_forward_m,
                  foot_points);
    return buf;
  }
};

Verdict Judge(const BodyModel& model, const RealFrame& frame, const Pose& pose) {
  Verdict v;
  Kinematics kin;
  model.Forward(pose, &kin);
  for (int s = 0; s < kNumSegments; ++s) {
    constexpr int kSamples = 11;
    int agree = 0;
    for (int i = 0; i < kSamples; ++i) {
      const Vec3 p = kin.start[s] + (kin.end[s] - kin.start[s]) * (i / (kSamples - 1.0));
      int inside = 0;
      for (size_t c = 0; c < frame.cameras.size(); ++c) {
        if (Contains(frame.silhouettes[c], frame.cameras[c].Project(p))) ++inside;
      }
      if (inside >= 3) ++agree;
    }
    const double a = static_cast<double>(agree) / kSamples;
    if (a < v.worst_segment_agreement) {
      v.worst_segment_agreement = a;
      v.worst_segment = s;
    }
  }
  int near = 0;
  for (const Vec3& p : frame.medial) {
    double d = 1e300;
    for (int s = 0; s < kNumSegments; ++s)
      d = std::min(d, PointSegmentDistance(p, kin.start[s], kin.tip[s]));
    if (d < 0.10) ++near;
  }
  v.covered = frame.medial.empty() ? 0.0 : static_cast<double>(near) / frame.medial.size();
  const JointPositions j = model.Joints(kin);
  v.head_above_pelvis_m = j[kHead].z() - j[kPelvis].z();
  const Vec3 fwd = pose.world_from_body.rotation.col(0);
  v.knees_forward_m = 0.5 * ((j[kLKnee] - j[kLHip]).dot(fwd) + (j[kRKnee] - j[kRHip]).dot(fwd));
  v.thighs_forward = ThighsForward(model, pose);
  v.feet_forward_m = FeetForwardOffset(model, pose, frame.medial, &v.foot_points);
  return v;
}

// The judged poses, for a look (joints3d.csv layout, one row).
void WriteJoints(const BodyModel& model, const Pose& pose, int frame, const std::string& what) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "real_init_test";
  fs::create_directories(dir);
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions j = model.Joints(kin);
  std::FILE* f = std::fopen((dir / (what + "_" + std::to_string(frame) + ".csv")).c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fprintf(f, "frame");
  for (int k = 0; k < kNumJoints; ++k)
    std::fprintf(f, ",%s_x,%s_y,%s_z", kJointNames[k], kJointNames[k], kJointNames[k]);
  std::fprintf(f, "\n%d", frame);
  for (int k = 0; k < kNumJoints; ++k)
    std::fprintf(f, ",%.4f,%.4f,%.4f", j[k].x(), j[k].y(), j[k].z());
  std::fprintf(f, "\n");
  std::fclose(f);
}

class RealInitTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    frames_ = new std::vector<RealFrame>(MakeRealFrames({0, 20, 40}));
  }
  static void TearDownTestSuite() {
    delete frames_;
    frames_ = nullptr;
  }
  static std::vector<RealFrame>* frames_;
};
std::vector<RealFrame>* RealInitTest::frames_ = nullptr;

TEST_F(RealInitTest, SeatedPersonStartsAgreeingWithEverySilhouette) {
  for (const RealFrame& frame : *frames_) {
    ASSERT_GT(frame.medial.size(), 200u) << "frame " << frame.index;
    const BodyModel model(ModelSpec::Default(), EstimateHeightFromPoints(frame.medial));
    const InitResult init = InitializePose(model, frame.medial, InitOptions());
    const Verdict v = Judge(model, frame, init.pose);
    WriteJoints(model, init.pose, frame.index, "seated");
    std::printf("frame %d: %zu medial points, height %.3f m: %s\n", frame.index,
                frame.medial.size(), model.height_m(), v.Text().c_str());
    EXPECT_TRUE(v.ok()) << "frame " << frame.index << ": " << v.Text();
  }
}

// TrackOptions::height_from_pose on the real capture: the seated person's
// hull top is ~1.77 m, the first pose on that model reaches ~0.73 of its
// standing extent, so the standing height is ~2.3 m (the images say 2.3-2.5
// in these units: data/real/uu-4cam/README.md "Scale").
TEST_F(RealInitTest, TheSeatedStartsPoseGivesAStandingHeightAboveTheHullTop) {
  const RealFrame& frame = frames_->front();
  const BodyModel model(ModelSpec::Default(), frame.hull_top_m);
  Tracker tracker(model, TrackerOptions());
  const TrackResult r = tracker.Step(frame.medial);
  ASSERT_TRUE(r.has_pose);
  const Pose pose = Pose::FromParams(r.params);
  const double fraction = StandingExtentFraction(model, pose);
  const double height = StatureFromPose(model, pose, frame.hull_top_m);
  std::printf("frame 0: hull top %.3f m, the first pose reaches %.3f of standing: height %.3f m\n",
              frame.hull_top_m, fraction, height);
  EXPECT_LT(fraction, 0.8);
  EXPECT_GT(height, 2.15);
  EXPECT_LT(height, 2.5);
}

// The checks are not satisfied by any pose: the initialization before the
// seated candidates and the mirrored body fail them.
TEST_F(RealInitTest, ChecksRejectTheStandingStartAndTheMirroredBody) {
  const RealFrame& frame = frames_->front();
  const BodyModel model(ModelSpec::Default(), EstimateHeightFromPoints(frame.medial));
  InitOptions standing;  // the initialization before the seated candidates
  standing.try_seated = false;
  standing.seated_thigh_forward = 1.0;  // never: only the feet say which way is forward
  const Pose standing_pose = InitializePose(model, frame.medial, standing).pose;
  WriteJoints(model, standing_pose, frame.index, "standing");
  const Verdict s = Judge(model, frame, standing_pose);
  std::printf("standing-only start: %s\n", s.Text().c_str());
  EXPECT_FALSE(s.ok()) << s.Text();

  Pose mirrored = InitializePose(model, frame.medial, InitOptions()).pose;
  mirrored.world_from_body.rotation =
      Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix() * mirrored.world_from_body.rotation;
  PoseFitter fitter(&model);
  fitter.Fit(frame.medial, FitOptions(), &mirrored);
  WriteJoints(model, mirrored, frame.index, "mirrored");
  const Verdict m = Judge(model, frame, mirrored);
  std::printf("mirrored start (refitted): %s\n", m.Text().c_str());
  EXPECT_FALSE(m.ok()) << m.Text();
}

// Through `skelcap track` the start was a coin flip in the body height: at
// 1.72, 1.766 (the estimate) and 1.82 m the most likely candidate lay with
// its spine sideways or tilted 42-73 degrees (docs/results/experiments.md,
// session 7). A person starts upright (InitOptions::max_start_spine_tilt_rad).
TEST_F(RealInitTest, StartsUprightAtEveryHeightNearTheEstimate) {
  const RealFrame& frame = frames_->front();
  auto tilt_deg = [](const BodyModel& model, const Pose& pose) {
    Kinematics kin;
    model.Forward(pose, &kin);
    const Vec3 d = kin.end[kSpine] - kin.start[kSpine];
    return std::acos(std::clamp(d.z() / d.norm(), -1.0, 1.0)) * 180.0 / M_PI;
  };
  for (double h : {1.72, 1.766, 1.82}) {
    const BodyModel model(ModelSpec::Default(), h);
    const Pose pose = InitializePose(model, frame.medial, InitOptions()).pose;
    const Verdict v = Judge(model, frame, pose);
    std::printf("height %.3f m: spine %.1f deg from vertical: %s\n", h, tilt_deg(model, pose),
                v.Text().c_str());
    EXPECT_LT(tilt_deg(model, pose), 35.0) << "height " << h;
    EXPECT_GT(v.knees_forward_m, 0.2) << "height " << h << ": " << v.Text();
  }
  // Without the rule the estimated height's most likely start is tilted
  // (44 degrees on this frame).
  InitOptions off;
  off.max_start_spine_tilt_rad = M_PI;
  const BodyModel model(ModelSpec::Default(), 1.766);
  EXPECT_GT(tilt_deg(model, InitializePose(model, frame.medial, off).pose), 35.0);
}

}  // namespace
}  // namespace skelcap
