#include "skelcap/synth/noise.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/synth/camera_rig.h"

namespace skelcap {
namespace {

struct Fixture {
  Camera camera;
  JointPositions joints;
  cv::Mat1b mask;
};

// A camera of the default ring and a disc-shaped silhouette, feet at the
// volume centre.
Fixture MakeFixture() {
  Fixture f;
  CameraRigOptions rig;
  rig.num_cameras = 1;
  f.camera = MakeCameraRing(rig, CaptureVolume{})[0];
  for (Vec3& j : f.joints) j = Vec3(0, 0, 1);
  f.joints[kLAnkle] = Vec3(0.1, 0, 0.08);
  f.joints[kRAnkle] = Vec3(-0.1, 0, 0.08);
  f.mask = cv::Mat1b(f.camera.height, f.camera.width, uint8_t{0});
  cv::ellipse(f.mask, cv::Point(390, 300), cv::Size(40, 120), 0, 0, 360, cv::Scalar(255),
              cv::FILLED);
  return f;
}

int Diff(const cv::Mat1b& a, const cv::Mat1b& b) { return cv::countNonZero(a != b); }

TEST(NoiseTest, SameSeedSameMaskOtherSeedOtherMask) {
  SilhouetteNoiseOptions o;
  o.hole_rate = 5;
  o.blob_rate = 5;
  o.jitter_px = 2;
  o.shadow_blob = true;
  const Fixture f = MakeFixture();
  cv::Mat1b a = f.mask.clone(), b = f.mask.clone(), c = f.mask.clone();
  const SilhouetteNoiseSummary sa = AddSilhouetteNoise(o, f.camera, f.joints, 42, &a);
  AddSilhouetteNoise(o, f.camera, f.joints, 42, &b);
  AddSilhouetteNoise(o, f.camera, f.joints, 43, &c);
  EXPECT_EQ(Diff(a, b), 0);
  EXPECT_GT(Diff(a, c), 0);
  EXPECT_GT(Diff(a, f.mask), 0);
  EXPECT_EQ(sa.pixels_added + sa.pixels_removed, Diff(a, f.mask));
  // Still a 0/255 mask.
  EXPECT_EQ(cv::countNonZero((a != 0) & (a != 255)), 0);
}

TEST(NoiseTest, DisabledLeavesTheMaskUntouched) {
  const Fixture f = MakeFixture();
  cv::Mat1b m = f.mask.clone();
  const SilhouetteNoiseSummary s = AddSilhouetteNoise({}, f.camera, f.joints, 1, &m);
  EXPECT_EQ(Diff(m, f.mask), 0);
  EXPECT_EQ(s.pixels_added + s.pixels_removed, 0);
}

TEST(NoiseTest, HolesOnlyRemoveAndBlobsOnlyAdd) {
  const Fixture f = MakeFixture();
  SilhouetteNoiseOptions holes;
  holes.hole_rate = 20;
  cv::Mat1b m = f.mask.clone();
  SilhouetteNoiseSummary s = AddSilhouetteNoise(holes, f.camera, f.joints, 5, &m);
  EXPECT_GT(s.holes, 0);
  EXPECT_GT(s.pixels_removed, 0);
  EXPECT_EQ(s.pixels_added, 0);
  SilhouetteNoiseOptions blobs;
  blobs.blob_rate = 20;
  m = f.mask.clone();
  s = AddSilhouetteNoise(blobs, f.camera, f.joints, 5, &m);
  EXPECT_GT(s.blobs, 0);
  EXPECT_EQ(s.pixels_removed, 0);
  EXPECT_GT(s.pixels_added, 0);
}

TEST(NoiseTest, JitterStaysNearTheBoundary) {
  const Fixture f = MakeFixture();
  SilhouetteNoiseOptions o;
  o.jitter_px = 3;
  cv::Mat1b m = f.mask.clone();
  const SilhouetteNoiseSummary s = AddSilhouetteNoise(o, f.camera, f.joints, 9, &m);
  EXPECT_GT(s.pixels_added + s.pixels_removed, 0);
  // Changed pixels lie within jitter_px + 1 of the true boundary.
  cv::Mat1b eroded, dilated;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(11, 11));
  cv::erode(f.mask, eroded, kernel);
  cv::dilate(f.mask, dilated, kernel);
  EXPECT_EQ(cv::countNonZero((m != f.mask) & (eroded != 0)), 0);
  EXPECT_EQ(cv::countNonZero((m != f.mask) & (dilated == 0)), 0);
}

TEST(NoiseTest, ShadowBlobLiesUnderTheFeet) {
  const Fixture f = MakeFixture();
  SilhouetteNoiseOptions o;
  o.shadow_blob = true;
  cv::Mat1b m(f.mask.size(), uint8_t{0});
  AddSilhouetteNoise(o, f.camera, f.joints, 1, &m);
  const Vec2 feet = f.camera.Project(Vec3(0, 0, 0));
  EXPECT_EQ(m(static_cast<int>(std::lround(feet.y())), static_cast<int>(std::lround(feet.x()))),
            255);
  EXPECT_GT(cv::countNonZero(m), 100);
}

TEST(NoiseTest, CalibrationNoiseIsSeededAndSized) {
  CameraRigOptions rig;
  const std::vector<Camera> cams = MakeCameraRing(rig, CaptureVolume{});
  CalibrationNoiseOptions o;
  o.rotation_sigma_rad = 0.01;
  o.translation_sigma_m = 0.02;
  o.focal_sigma = 0.01;
  const std::vector<Camera> a = PerturbCalibration(cams, o, 7);
  const std::vector<Camera> b = PerturbCalibration(cams, o, 7);
  const std::vector<Camera> c = PerturbCalibration(cams, o, 8);
  ASSERT_EQ(a.size(), cams.size());
  for (size_t i = 0; i < cams.size(); ++i) {
    EXPECT_EQ(a[i].cam_from_world.rotation, b[i].cam_from_world.rotation);
    EXPECT_EQ(a[i].fx, b[i].fx);
    EXPECT_NE(a[i].fx, c[i].fx);
    const double angle = Eigen::AngleAxisd(a[i].cam_from_world.rotation *
                                           cams[i].cam_from_world.rotation.transpose())
                             .angle();
    EXPECT_GT(angle, 0.0);
    EXPECT_LT(angle, 6 * 0.01 * std::sqrt(3.0));
    EXPECT_LT((a[i].Centre() - cams[i].Centre()).norm(), 6 * 0.02 * std::sqrt(3.0));
    EXPECT_NEAR(a[i].fx / cams[i].fx, a[i].fy / cams[i].fy, 1e-12);
    EXPECT_NO_THROW(a[i].Check());
  }
  EXPECT_EQ(PerturbCalibration(cams, {}, 7)[0].cam_from_world.rotation,
            cams[0].cam_from_world.rotation);
}

TEST(NoiseTest, RejectsBadOptions) {
  SilhouetteNoiseOptions s;
  s.hole_rate = -1;
  EXPECT_THROW(s.Check(), Error);
  s = {};
  s.jitter_scale_px = 0;
  EXPECT_THROW(s.Check(), Error);
  CalibrationNoiseOptions c;
  c.focal_sigma = 1;
  EXPECT_THROW(c.Check(), Error);
  EXPECT_NE(MixSeed(1, 2, 3), MixSeed(1, 3, 2));
  EXPECT_NE(MixSeed(0, 0, 0), 0u);
}

}  // namespace
}  // namespace skelcap
