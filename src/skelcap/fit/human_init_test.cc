// The automatic initialization and one fit on REAL medial points: a
// synthetic MakeHuman capture (exact masks) -> visual hull -> medial points
// (the chain of pipeline/track.cc), first frame of the standard walk and of
// the kick, no hint. Without InitOptions::prefer_feet_forward the walk's
// first frame started with the mirrored body (heading off by 172 degrees).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/tracker.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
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
              what, frame.medial.size(), heading_error * 180.0 / M_PI, 1e3 * sum / kNumJoints,
              1e3 * worst, kJointNames[worst_joint]);
  EXPECT_LT(std::abs(heading_error), 20.0 * M_PI / 180.0) << what;
  // Measured (08:50 UTC): walk 69.6 mm, worst 197 mm (the right arm folded
  // wrongly; tracking recovers it); kick 37.0 mm, worst 70.5 mm. Before the
  // feet-forward preference the walk started mirrored: 280 mm, worst 399 mm.
  EXPECT_LT(sum / kNumJoints, 0.080) << what;
  EXPECT_LT(worst, 0.250) << what;
}

TEST(HumanInitTest, FirstFrameOfTheWalkStartsFacingTheRightWay) {
  ExpectInitializedOnTheTruth(MakeHumanFrame("104_22.bvh", "walk"), "walk frame 0");
}

TEST(HumanInitTest, FirstFrameOfTheKickStartsFacingTheRightWay) {
  ExpectInitializedOnTheTruth(MakeHumanFrame("10_06.bvh", "kick"), "kick frame 0");
}

}  // namespace
}  // namespace skelcap
