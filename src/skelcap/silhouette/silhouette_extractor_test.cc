#include "skelcap/silhouette/silhouette_extractor.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap {
namespace {

// Smaller than a real frame to keep the test fast; the figure is the same.
ToySceneOptions SmallScene() {
  ToySceneOptions o;
  o.width = 390;
  o.height = 290;
  return o;
}

SilhouetteResult RunScene(const ToyScene& scene, const SilhouetteOptions& options) {
  const BackgroundModel model = BackgroundModel::FromFrames(scene.plates, options.background);
  SilhouetteExtractor extractor(model, scene.plates, options, "cam0");
  return extractor.Extract(scene.image, 3);
}

TEST(SilhouetteExtractorTest, ToySceneWithShadowAndGain) {
  const ToyScene scene = MakeToyScene(SmallScene());
  const SilhouetteOptions options;
  const SilhouetteResult r = RunScene(scene, options);
  ASSERT_EQ(r.status, SilhouetteStatus::kOk) << r.message;
  EXPECT_NE(r.message.find("camera 'cam0', frame 3"), std::string::npos) << r.message;
  EXPECT_GE(MaskIoU(r.mask, scene.mask), 0.97) << r.Report();
  // The cast shadow stays background.
  const int shadow_px = cv::countNonZero(scene.shadow);
  ASSERT_GT(shadow_px, 500);
  EXPECT_LT(cv::countNonZero(r.mask & scene.shadow), shadow_px / 100) << r.Report();
  // The separated hand is kept as its own component; the gap between the
  // akimbo arm and the torso stays a hole.
  EXPECT_GT(cv::countNonZero(r.mask(scene.hand)), scene.hand.area() / 2);
  EXPECT_GE(r.components, 2);
  EXPECT_GE(r.holes, 1);
  EXPECT_EQ(r.mask.at<uint8_t>(scene.arm_gap), 0);
  // The polygons agree with the mask: area within tolerance x perimeter,
  // containment away from the boundary.
  double perimeter = 0.0;
  for (const Contour& c : r.silhouette.contours) perimeter += Perimeter(c.points);
  EXPECT_NEAR(Area(r.silhouette), static_cast<double>(r.foreground_px),
              options.simplify_tolerance_px * perimeter);
  EXPECT_EQ(r.foreground_px, cv::countNonZero(r.mask));
  cv::Mat inner, outer;
  cv::erode(r.mask, inner, cv::Mat(), cv::Point(-1, -1), 2);
  cv::dilate(r.mask, outer, cv::Mat(), cv::Point(-1, -1), 2);
  for (int y = 0; y < r.mask.rows; y += 2)
    for (int x = 0; x < r.mask.cols; x += 2) {
      if (inner.at<uint8_t>(y, x)) {
        ASSERT_TRUE(Contains(r.silhouette, Vec2(x, y))) << x << "," << y;
      }
      if (!outer.at<uint8_t>(y, x)) {
        ASSERT_FALSE(Contains(r.silhouette, Vec2(x, y))) << x << "," << y;
      }
    }
  EXPECT_GE(r.classify_ms, 0.0);
  EXPECT_GE(r.total_ms, r.classify_ms);
}

TEST(SilhouetteExtractorTest, UnsimplifiedPolygonsAreExact) {
  const ToyScene scene = MakeToyScene(SmallScene());
  SilhouetteOptions options;
  options.simplify_tolerance_px = 0.0;
  const SilhouetteResult r = RunScene(scene, options);
  ASSERT_EQ(r.status, SilhouetteStatus::kOk);
  EXPECT_DOUBLE_EQ(Area(r.silhouette), static_cast<double>(cv::countNonZero(r.mask)));
  for (int y = 0; y < r.mask.rows; ++y)
    for (int x = 0; x < r.mask.cols; ++x)
      ASSERT_EQ(Contains(r.silhouette, Vec2(x, y)), r.mask.at<uint8_t>(y, x) != 0);
}

TEST(SilhouetteExtractorTest, OpencvSubtractorsRunOnTheSameData) {
  const ToyScene scene = MakeToyScene(SmallScene());
  for (ForegroundMethod m : {ForegroundMethod::kMog2, ForegroundMethod::kKnn}) {
    SilhouetteOptions options;
    options.foreground.method = m;
    const SilhouetteResult r = RunScene(scene, options);
    // The figure is found (the frozen OpenCV models misread the global gain
    // as foreground in places, so the bound is loose).
    EXPECT_NE(r.status, SilhouetteStatus::kEmpty) << ForegroundMethodName(m);
    const cv::Mat hit = r.mask & scene.mask;
    EXPECT_GT(cv::countNonZero(hit), cv::countNonZero(scene.mask) * 9 / 10)
        << ForegroundMethodName(m) << ": " << r.Report();
  }
}

TEST(SilhouetteExtractorTest, EmptyAndFullSilhouettesAreFlaggedNotThrown) {
  const ToyScene scene = MakeToyScene(SmallScene());
  const SilhouetteOptions options;
  const BackgroundModel model = BackgroundModel::FromFrames(scene.plates, options.background);
  SilhouetteExtractor extractor(model, {}, options, "cam1");
  // The empty scene itself.
  SilhouetteResult r = extractor.Extract(scene.plates[0], 0);
  EXPECT_EQ(r.status, SilhouetteStatus::kEmpty) << r.Report();
  EXPECT_TRUE(r.empty());
  EXPECT_TRUE(r.silhouette.empty());
  EXPECT_EQ(cv::countNonZero(r.mask), 0);
  // Colours inverted everywhere: all foreground.
  cv::Mat inverted;
  cv::bitwise_not(scene.plates[0], inverted);
  r = extractor.Extract(inverted, 1);
  EXPECT_EQ(r.status, SilhouetteStatus::kFull) << r.Report();
  EXPECT_TRUE(r.full());
  EXPECT_TRUE(r.touches_border);
  EXPECT_NE(r.message.find("frame 1"), std::string::npos);
}

TEST(SilhouetteExtractorTest, WrongImageSizeOrTypeThrowsNamingCameraAndFrame) {
  const ToyScene scene = MakeToyScene(SmallScene());
  const SilhouetteOptions options;
  SilhouetteExtractor extractor(BackgroundModel::FromImage(scene.plates[0], options.background), {},
                                options, "cam7");
  cv::Mat small;
  cv::resize(scene.image, small, cv::Size(), 0.5, 0.5);
  try {
    extractor.Extract(small, 12);
    FAIL() << "no exception";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cam7"), std::string::npos) << what;
    EXPECT_NE(what.find("frame 12"), std::string::npos) << what;
    EXPECT_NE(what.find("195x145"), std::string::npos) << what;
  }
  cv::Mat gray;
  cv::cvtColor(scene.image, gray, cv::COLOR_BGR2GRAY);
  EXPECT_THROW(extractor.Extract(gray, 0), Error);
  EXPECT_THROW(extractor.Extract(cv::Mat(), 0), Error);
}

TEST(SilhouetteExtractorTest, OptionsCheckNamesTheField) {
  auto expect_throw = [](SilhouetteOptions o, const std::string& field) {
    try {
      o.Check();
      FAIL() << field << ": no exception";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  SilhouetteOptions o;
  EXPECT_NO_THROW(o.Check());
  o.simplify_tolerance_px = -1;
  expect_throw(o, "simplify_tolerance_px");
  o = {};
  o.full_fraction = 0;
  expect_throw(o, "full_fraction");
  o = {};
  o.foreground.brightness_min = 1.2;
  expect_throw(o, "brightness_min");
  o = {};
  o.foreground.chroma_threshold = 0;
  expect_throw(o, "chroma_threshold");
  o = {};
  o.cleanup.min_component_fraction = 1.0;
  expect_throw(o, "min_component_fraction");
  o = {};
  o.background.min_spread = 0;
  expect_throw(o, "min_spread");
  o = {};
  o.update_rate = 1.5;
  expect_throw(o, "update_rate");
}

TEST(SilhouetteExtractorTest, SlowUpdateFollowsTheBackground) {
  ToySceneOptions so = SmallScene();
  so.gain = 1.0;
  so.shadow_factor = 1.0;
  const ToyScene scene = MakeToyScene(so);
  SilhouetteOptions options;
  options.update_rate = 0.5;
  const BackgroundModel model = BackgroundModel::FromImage(scene.plates[0], options.background);
  SilhouetteExtractor extractor(model, {}, options, "cam0");
  // A lit-up scene: the model mean moves towards it away from the figure.
  cv::Mat brighter;
  scene.image.convertTo(brighter, -1, 1.2);
  const SilhouetteResult r = extractor.Extract(brighter, 0);
  ASSERT_EQ(r.status, SilhouetteStatus::kOk) << r.Report();
  const cv::Vec4f before = model.At(5, 5);
  const cv::Vec4f after = extractor.model().At(5, 5);
  const cv::Vec3b seen = brighter.at<cv::Vec3b>(5, 5);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(after[k], 0.5 * (before[k] + seen[k]), 1e-3);
  // Under the figure the model does not move.
  const cv::Point in(scene.mask.cols / 2, scene.mask.rows / 2);
  ASSERT_TRUE(scene.mask.at<uint8_t>(in));
  EXPECT_EQ(model.At(in.y, in.x), extractor.model().At(in.y, in.x));
}

TEST(SilhouetteFromMaskTest, MasksReadFromFilesGiveTheSameSilhouette) {
  const ToyScene scene = MakeToyScene(SmallScene());
  SilhouetteOptions options;
  options.simplify_tolerance_px = 0.0;
  SilhouetteResult r;
  SilhouetteFromMask(scene.mask, options, &r);
  EXPECT_EQ(r.status, SilhouetteStatus::kOk);
  EXPECT_TRUE(r.from_mask_file);
  EXPECT_EQ(r.foreground_px, cv::countNonZero(scene.mask));
  EXPECT_DOUBLE_EQ(Area(r.silhouette), static_cast<double>(r.foreground_px));
  EXPECT_EQ(r.components, 2);  // body and hand
  EXPECT_EQ(r.holes, 1);       // the akimbo arm
  SilhouetteFromMask(cv::Mat(10, 10, CV_8U, cv::Scalar(0)), options, &r);
  EXPECT_EQ(r.status, SilhouetteStatus::kEmpty);
  EXPECT_THROW(SilhouetteFromMask(cv::Mat(10, 10, CV_8UC3), options, &r), Error);
}

}  // namespace
}  // namespace skelcap
