#include "skelcap/silhouette/foreground.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap {
namespace {

ToyScene SmallScene(double gain, double shadow) {
  ToySceneOptions o;
  o.width = 320;
  o.height = 240;
  o.gain = gain;
  o.shadow_factor = shadow;
  return MakeToyScene(o);
}

TEST(ForegroundTest, ShadowAndGainStayBackgroundFigureIsForeground) {
  const ToyScene s = SmallScene(1.2, 0.55);
  const ForegroundOptions o;
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, {});
  ForegroundClassifier classifier(model, s.plates, o);
  cv::Mat mask;
  classifier.Classify(s.image, &mask);
  const int shadow = cv::countNonZero(s.shadow);
  const int figure = cv::countNonZero(s.mask);
  EXPECT_LT(cv::countNonZero(mask & s.shadow), shadow / 100);
  EXPECT_GT(cv::countNonZero(mask & s.mask), figure * 95 / 100);
  EXPECT_LT(cv::countNonZero(mask & ~s.mask), figure / 50);
  // The global gain was measured on the background.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(classifier.last_gains()[k], 1.2, 0.02);
}

TEST(ForegroundTest, ColourGainsFollowAWhiteBalanceChange) {
  const ToyScene s = SmallScene(1.0, 1.0);
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, {});
  cv::Mat changed;
  cv::multiply(s.plates[0], cv::Scalar(1.1, 0.9, 1.0), changed);
  const cv::Vec3f g = EstimateColourGains(model, changed, 4);
  EXPECT_NEAR(g[0], 1.1, 0.01);
  EXPECT_NEAR(g[1], 0.9, 0.01);
  EXPECT_NEAR(g[2], 1.0, 0.01);
  // Without compensation the same change is largely foreground, with it none.
  ForegroundOptions off;
  off.compensate_colour_gain = false;
  ForegroundClassifier raw(model, {}, off), compensated(model, {}, ForegroundOptions());
  cv::Mat a, b;
  raw.Classify(changed, &a);
  compensated.Classify(changed, &b);
  EXPECT_GT(cv::countNonZero(a), a.total() / 4);
  EXPECT_LT(cv::countNonZero(b), b.total() / 1000);
}

TEST(ForegroundTest, MethodNamesAndOptions) {
  for (auto m : {ForegroundMethod::kHorprasert, ForegroundMethod::kMog2, ForegroundMethod::kKnn})
    EXPECT_EQ(ParseForegroundMethod(ForegroundMethodName(m)), m);
  EXPECT_THROW(ParseForegroundMethod("vibe"), Error);
  ForegroundOptions o;
  o.brightness_max = 0.9;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.gain_sample_step = 0;
  EXPECT_THROW(o.Check(), Error);
  EXPECT_THROW(ForegroundClassifier(BackgroundModel(), {}, ForegroundOptions()), Error);
}

}  // namespace
}  // namespace skelcap
