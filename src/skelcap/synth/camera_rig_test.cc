#include "skelcap/synth/camera_rig.h"

#include <gtest/gtest.h>

#include <set>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

TEST(CameraRigTest, DefaultRingSeesTheWholeVolume) {
  const CaptureVolume volume;  // 4 m x 4 m x 2 m
  const CameraRigOptions options;
  const std::vector<Camera> cams = MakeCameraRing(options, volume);
  ASSERT_EQ(cams.size(), 6u);
  std::set<std::string> names;
  std::set<long> heights_mm;
  for (const Camera& c : cams) {
    names.insert(c.name);
    EXPECT_EQ(c.width, 780);
    EXPECT_EQ(c.height, 580);
    const Vec3 centre = c.Centre();
    EXPECT_GE(centre.z(), options.min_height_m - 1e-9);
    EXPECT_LE(centre.z(), options.max_height_m + 1e-9);
    heights_mm.insert(std::lround(centre.z() * 1000));
    // Looks at the volume centre: it projects to the principal point.
    const Vec2 px = c.Project(volume.Centre());
    EXPECT_NEAR(px.x(), c.cx, 1e-9);
    EXPECT_NEAR(px.y(), c.cy, 1e-9);
    // The image's up direction is the world's up (no roll).
    EXPECT_LT(c.Project(volume.Centre() + Vec3(0, 0, 0.5)).y(), c.cy);
    EXPECT_TRUE(VolumeInsideImage(c, volume, options.margin_px));
    // The focal length is the largest that fits: 2 % more pushes a corner out.
    Camera tighter = c;
    tighter.fx *= 1.02;
    tighter.fy *= 1.02;
    EXPECT_FALSE(VolumeInsideImage(tighter, volume, options.margin_px)) << c.name;
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_EQ(heights_mm.size(), 6u);
  EXPECT_EQ(*heights_mm.begin(), 1200);
  EXPECT_LE(*heights_mm.rbegin(), 2800);
}

TEST(CameraRigTest, DistortedRingStillFits) {
  CaptureVolume volume;
  volume.min_in_world = Vec3(-1, -1.5, 0);
  volume.max_in_world = Vec3(2, 1, 2.1);
  CameraRigOptions options;
  options.num_cameras = 4;
  for (double k1 : {-0.3, 0.2}) {
    options.k1 = k1;
    options.k2 = 0.05;
    options.p1 = 0.002;
    const std::vector<Camera> cams = MakeCameraRing(options, volume);
    for (const Camera& c : cams) {
      EXPECT_EQ(c.model, DistortionModel::kRadTan);
      EXPECT_DOUBLE_EQ(c.dist[0], k1);
      EXPECT_TRUE(VolumeInsideImage(c, volume, options.margin_px)) << c.name << " k1 " << k1;
    }
  }
}

TEST(CameraRigTest, ExplicitDistanceAndSingleCamera) {
  CameraRigOptions options;
  options.num_cameras = 1;
  options.distance_m = 7.0;
  options.azimuth_offset_rad = 0.0;
  const std::vector<Camera> cams = MakeCameraRing(options, CaptureVolume{});
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_NEAR(cams[0].Centre().x(), 7.0, 1e-12);
  EXPECT_NEAR(cams[0].Centre().y(), 0.0, 1e-12);
  EXPECT_NEAR(cams[0].Centre().z(), 1.2, 1e-12);
}

TEST(CameraRigTest, RejectsBadOptions) {
  CameraRigOptions o;
  o.num_cameras = 0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.min_height_m = 3.0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.k1 = 2.0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.margin_px = 500;
  EXPECT_THROW(o.Check(), Error);
  // A camera inside the volume.
  o = {};
  o.distance_m = 1.0;
  EXPECT_THROW(MakeCameraRing(o, CaptureVolume{}), Error);
  CaptureVolume bad;
  bad.min_in_world.x() = 5;
  EXPECT_THROW(MakeCameraRing(CameraRigOptions{}, bad), Error);
}

}  // namespace
}  // namespace skelcap
