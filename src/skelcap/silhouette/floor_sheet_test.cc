#include "skelcap/silhouette/floor_sheet.h"

#include <cmath>
#include <optional>

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/synth/camera_rig.h"

namespace skelcap {
namespace {

// A small scene with exact masks: a vertical cylinder standing on the floor
// (a leg, radius 0.1 m, height 1 m, axis at (0.05, 0, z)) and optionally a
// floor disc (a cast shadow, zero thickness, radius 0.3 m around the
// origin), seen by the default six-camera ring. The masks are ray cast per
// pixel centre.
struct Scene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> masks;
  // Per camera, the height of the cylinder's first hit along each pixel's ray
  // (-1 where the ray misses the cylinder).
  std::vector<cv::Mat1f> cylinder_z;
};

constexpr double kCylRadius = 0.1, kCylHeight = 1.0, kCylX = 0.05, kDiscRadius = 0.3;

// First hit of the ray o + t d (t > 0) with the cylinder, if any.
std::optional<Vec3> HitCylinder(const Vec3& o, const Vec3& d) {
  const double ox = o.x() - kCylX, oy = o.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = 2 * (ox * d.x() + oy * d.y());
  const double c = ox * ox + oy * oy - kCylRadius * kCylRadius;
  const double disc = b * b - 4 * a * c;
  if (a <= 0 || disc < 0) return std::nullopt;
  const double t0 = (-b - std::sqrt(disc)) / (2 * a);
  const double t1 = (-b + std::sqrt(disc)) / (2 * a);
  for (double t : {t0, t1}) {
    if (t <= 0) continue;
    const Vec3 p = o + t * d;
    if (p.z() >= 0 && p.z() <= kCylHeight) return p;
  }
  // The top cap (cameras above it look down on it).
  if (d.z() < 0) {
    const double t = (kCylHeight - o.z()) / d.z();
    const Vec3 p = o + t * d;
    if (t > 0 && std::hypot(p.x() - kCylX, p.y()) <= kCylRadius) return p;
  }
  return std::nullopt;
}

Scene MakeScene(bool with_disc) {
  Scene s;
  CaptureVolume volume;
  volume.min_in_world = Vec3(-1.0, -1.0, 0.0);
  volume.max_in_world = Vec3(1.0, 1.0, 1.2);
  s.cameras = MakeCameraRing(CameraRigOptions{}, volume);
  for (const Camera& cam : s.cameras) {
    cv::Mat m = cv::Mat::zeros(cam.height, cam.width, CV_8U);
    cv::Mat1f cz(cam.height, cam.width, -1.0f);
    const Vec3 o = cam.Centre();
    for (int v = 0; v < cam.height; ++v) {
      for (int u = 0; u < cam.width; ++u) {
        const Vec3 d = cam.RayDirection(Vec2(u + 0.5, v + 0.5));
        const std::optional<Vec3> hit = HitCylinder(o, d);
        bool fg = hit.has_value();
        if (hit) cz(v, u) = static_cast<float>(hit->z());
        if (!fg && with_disc && d.z() < 0) {
          const Vec3 p = o + (-o.z() / d.z()) * d;
          fg = std::hypot(p.x(), p.y()) <= kDiscRadius;
        }
        if (fg) m.at<uint8_t>(v, u) = 255;
      }
    }
    s.masks.push_back(m);
    s.cylinder_z.push_back(cz);
  }
  return s;
}

TEST(FloorSheetTest, RemovesAFloorDiscAndKeepsWhatStandsAboveIt) {
  Scene s = MakeScene(/*with_disc=*/true);
  const std::vector<cv::Mat> before = [&] {
    std::vector<cv::Mat> v;
    for (const cv::Mat& m : s.masks) v.push_back(m.clone());
    return v;
  }();
  const FloorSheetStats stats = RemoveFloorSheet(s.cameras, FloorSheetOptions{}, &s.masks);
  ASSERT_TRUE(stats.ran);
  EXPECT_GT(stats.below_floor_cells, 100);
  EXPECT_GT(stats.sheet_cells, 100);
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    // Pixels of the disc alone (the ray misses the cylinder), and of the
    // cylinder above 0.2 m (higher than the sheet a 0.3 m disc gives).
    int disc = 0, disc_removed = 0, high = 0, high_kept = 0;
    for (int v = 0; v < before[c].rows; ++v) {
      for (int u = 0; u < before[c].cols; ++u) {
        if (before[c].at<uint8_t>(v, u) == 0) continue;
        const bool kept = s.masks[c].at<uint8_t>(v, u) != 0;
        const float z = s.cylinder_z[c](v, u);
        if (z < 0) {
          ++disc;
          disc_removed += kept ? 0 : 1;
        } else if (z > 0.2f) {
          ++high;
          high_kept += kept ? 1 : 0;
        }
      }
    }
    SCOPED_TRACE(s.cameras[c].name);
    ASSERT_GT(disc, 1000);
    EXPECT_GT(disc_removed, 0.85 * disc) << disc_removed << " of " << disc;
    EXPECT_EQ(stats.removed_px[c], cv::countNonZero(before[c] != s.masks[c]));
    EXPECT_GT(high_kept, 0.99 * high) << high_kept << " of " << high;
  }
}

TEST(FloorSheetTest, LeavesALegStandingOnTheFloorUnchanged) {
  // Its cones meet below the floor too (about 3.4 cm under the 20 cm wide
  // leg), but that is far less than a sheet's volume.
  Scene s = MakeScene(/*with_disc=*/false);
  std::vector<cv::Mat> masks;
  for (const cv::Mat& m : s.masks) masks.push_back(m.clone());
  const FloorSheetStats stats = RemoveFloorSheet(s.cameras, FloorSheetOptions{}, &masks);
  EXPECT_TRUE(stats.ran);
  EXPECT_EQ(stats.sheet_cells, 0);
  EXPECT_EQ(stats.TotalRemovedPx(), 0);
  for (size_t c = 0; c < masks.size(); ++c) EXPECT_EQ(cv::countNonZero(masks[c] != s.masks[c]), 0);
}

TEST(FloorSheetTest, OffLeavesTheMasksAlone) {
  Scene s = MakeScene(/*with_disc=*/true);
  std::vector<cv::Mat> masks;
  for (const cv::Mat& m : s.masks) masks.push_back(m.clone());
  FloorSheetOptions off;
  off.enabled = false;
  const FloorSheetStats stats = RemoveFloorSheet(s.cameras, off, &masks);
  EXPECT_FALSE(stats.ran);
  for (size_t c = 0; c < masks.size(); ++c) EXPECT_EQ(cv::countNonZero(masks[c] != s.masks[c]), 0);
}

TEST(FloorSheetTest, BadInputIsNamed) {
  Scene s;
  CaptureVolume volume;
  s.cameras = MakeCameraRing(CameraRigOptions{}, volume);
  std::vector<cv::Mat> masks(s.cameras.size());
  for (size_t c = 0; c < masks.size(); ++c)
    masks[c] = cv::Mat::zeros(s.cameras[c].height, s.cameras[c].width, CV_8U);
  masks[2] = cv::Mat::zeros(10, 10, CV_8U);
  try {
    RemoveFloorSheet(s.cameras, FloorSheetOptions{}, &masks);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam02"), std::string::npos) << e.what();
  }
  FloorSheetOptions bad;
  bad.max_depth_m = bad.min_depth_m;
  EXPECT_THROW(bad.Check(), Error);
  masks.pop_back();
  EXPECT_THROW(RemoveFloorSheet(s.cameras, FloorSheetOptions{}, &masks), Error);
}

}  // namespace
}  // namespace skelcap
