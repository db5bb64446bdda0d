#include "skelcap/synth/scene.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/synth/camera_rig.h"
#include "skelcap/synth/test_meshes.h"

namespace skelcap {
namespace {

struct Rendered {
  std::vector<Camera> cameras;
  std::unique_ptr<SceneRenderer> scene;
  std::vector<cv::Mat3b> images;
  std::vector<cv::Mat1b> masks;
  std::vector<cv::Mat1i> triangle;
  std::vector<BodyMaterial> materials;
};

Rendered Render(const SceneOptions& options, int frame, uint64_t noise_seed = 0) {
  CapsuleWalkerOptions wo;
  const CapsuleWalker walker(wo);
  CameraRigOptions rig;
  rig.num_cameras = 3;
  rig.width = 390;
  rig.height = 290;
  CaptureVolume volume;
  volume.min_in_world = Vec3(-1.8, -1.8, 0);
  volume.max_in_world = Vec3(1.8, 1.8, 2);
  Rendered r;
  r.cameras = MakeCameraRing(rig, volume);
  r.scene = std::make_unique<SceneRenderer>(options, r.cameras, Vec2(0, 0), 11);
  std::vector<Vec3> v, n;
  walker.Pose(frame, &v, nullptr);
  VertexNormals(v, walker.Triangles(), &n);
  cv::Mat1b coverage;
  const FloorShadow shadow = r.scene->MakeShadow(v, walker.Triangles(), &coverage);
  SceneWorkspace ws;
  for (int c = 0; c < 3; ++c) {
    cv::Mat3b image;
    r.scene->RenderImage(c, v, n, walker.Triangles(), walker.TriangleMaterials(), shadow,
                         frame / wo.fps, noise_seed, &image, &ws);
    r.images.push_back(image.clone());
    r.masks.push_back(ws.raster.mask.clone());
    r.triangle.push_back(ws.raster.triangle.clone());
  }
  r.materials = walker.TriangleMaterials();
  return r;
}

// Without noise, shadow or illumination change, every pixel outside the mask
// is the empty plate, and every pixel inside is its material's colour scaled
// by the shading factor in [ambient, ambient + diffuse].
TEST(SceneTest, ImagesAndMasksAgree) {
  SceneOptions o;
  o.sensor_noise_sigma = 0;
  o.shadow_strength = 0;
  o.illumination_amplitude = 0;
  const Rendered r = Render(o, 5);
  for (int c = 0; c < 3; ++c) {
    const cv::Mat3b& img = r.images[c];
    const cv::Mat3b& plate = r.scene->Background(c);
    int fg = 0;
    for (int row = 0; row < img.rows; ++row) {
      for (int col = 0; col < img.cols; ++col) {
        const bool in_mask = r.masks[c](row, col) != 0;
        ASSERT_EQ(in_mask, r.triangle[c](row, col) >= 0);
        if (!in_mask) {
          ASSERT_EQ(img(row, col), plate(row, col))
              << "cam " << c << " (" << col << ", " << row << ")";
          continue;
        }
        ++fg;
        const Rgb& rgb = o.material_rgb[static_cast<int>(r.materials[r.triangle[c](row, col)])];
        const cv::Vec3b px = img(row, col);
        // Scale estimated on the brightest channel; all channels agree.
        int k = 0;
        for (int ch = 1; ch < 3; ++ch)
          if (rgb[2 - ch] > rgb[2 - k]) k = ch;
        const double s = px[k] / static_cast<double>(rgb[2 - k]);
        ASSERT_GE(s, o.ambient - 0.01);
        ASSERT_LE(s, o.ambient + o.diffuse + 0.01);
        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(px[ch], s * rgb[2 - ch], 1.5);
      }
    }
    EXPECT_GT(fg, 500) << "cam " << c;
  }
}

TEST(SceneTest, ShadowDarkensOnlyTheFloorOutsideTheBody) {
  SceneOptions o;
  o.sensor_noise_sigma = 0;
  o.illumination_amplitude = 0;
  o.shadow_strength = 0.4;
  const Rendered r = Render(o, 5);
  for (int c = 0; c < 3; ++c) {
    const cv::Mat3b& plate = r.scene->Background(c);
    int darker = 0;
    for (int row = 0; row < plate.rows; ++row) {
      for (int col = 0; col < plate.cols; ++col) {
        if (r.masks[c](row, col)) continue;
        const cv::Vec3b a = r.images[c](row, col), b = plate(row, col);
        for (int ch = 0; ch < 3; ++ch) ASSERT_LE(a[ch], b[ch]);
        // No pixel darker than the full shadow allows.
        for (int ch = 0; ch < 3; ++ch) ASSERT_GE(a[ch], (1 - o.shadow_strength) * b[ch] - 1);
        darker += a != b;
      }
    }
    EXPECT_GT(darker, 100) << "cam " << c;
  }
}

TEST(SceneTest, NoiseAndIlluminationChangeTheBackground) {
  SceneOptions o;
  o.shadow_strength = 0;
  o.illumination_amplitude = 0.04;
  o.illumination_period_s = 4.0;
  // Frame 27 = 1 s = a quarter period: gain 1.04.
  const Rendered a = Render(o, 27, 123);
  const Rendered b = Render(o, 27, 123);
  const Rendered c = Render(o, 27, 124);
  EXPECT_NEAR(a.scene->Gain(1.0), 1.04, 1e-12);
  EXPECT_EQ(cv::countNonZero(cv::Mat(a.images[0] != b.images[0]).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(cv::Mat(a.images[0] != c.images[0]).reshape(1)), 1000);
  // Background: brighter by ~4 % on average, with noise of the set sigma.
  const cv::Mat3b& plate = a.scene->Background(0);
  double sum_ratio = 0, sum_sq = 0;
  int n = 0;
  for (int row = 0; row < plate.rows; ++row) {
    for (int col = 0; col < plate.cols; ++col) {
      if (a.masks[0](row, col)) continue;
      const double p = plate(row, col)[1], q = a.images[0](row, col)[1];
      if (p < 20 || p > 230) continue;
      sum_ratio += q / p;
      const double e = q - std::lround(p * 1.04);
      sum_sq += e * e;
      ++n;
    }
  }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(sum_ratio / n, 1.04, 0.01);
  EXPECT_NEAR(std::sqrt(sum_sq / n), o.sensor_noise_sigma, 0.3);
}

TEST(SceneTest, PlateShowsFloorAndWalls) {
  const Rendered r = Render(SceneOptions{}, 0);
  // The centre of the volume's floor is tiled floor in every view; the top
  // rows see walls (no pixel is left black).
  for (int c = 0; c < 3; ++c) {
    const cv::Mat3b& plate = r.scene->Background(c);
    cv::Mat1b black;
    cv::inRange(plate, cv::Scalar(0, 0, 0), cv::Scalar(5, 5, 5), black);
    EXPECT_EQ(cv::countNonZero(black), 0) << "cam " << c;
    cv::Scalar mean, stddev;
    cv::meanStdDev(plate, mean, stddev);
    EXPECT_GT(stddev[1], 10.0) << "a textured background";
  }
}

TEST(SceneTest, RejectsBadOptions) {
  SceneOptions o;
  o.light_direction = Vec3(0, 0, -1);
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.shadow_strength = 2;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.illumination_amplitude = 0.6;
  EXPECT_THROW(o.Check(), Error);
  EXPECT_THROW(SceneRenderer(SceneOptions{}, {}, Vec2(0, 0), 1), Error);
}

}  // namespace
}  // namespace skelcap
