#include "skelcap/silhouette/foreground.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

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

TEST(ForegroundTest, HysteresisKeepsWeakPixelsConnectedToStrongOnes) {
  cv::Mat m(20, 30, CV_8U, cv::Scalar(0));
  m(cv::Rect(2, 2, 4, 4)).setTo(255);  // a strong block
  m(cv::Rect(6, 3, 10, 1)).setTo(1);   // a weak arm touching it
  m.at<uint8_t>(4, 16) = 1;            // diagonal continuation (8-connected)
  m(cv::Rect(20, 10, 5, 5)).setTo(1);  // a weak blob on its own
  m.at<uint8_t>(19, 29) = 1;           // weak noise in the corner
  cv::Mat expected = m == 255;
  expected(cv::Rect(6, 3, 10, 1)).setTo(255);
  expected.at<uint8_t>(4, 16) = 255;
  EXPECT_EQ(GrowWeakForeground(&m), 11);
  EXPECT_EQ(cv::countNonZero(m != expected), 0);
}

TEST(ForegroundTest, HysteresisFindsALowContrastLimbNotALowContrastPatch) {
  // A "forearm" whose colour is 3.9 noise spreads off the background (below
  // the 4 s threshold, above the 3.8 s low one) attached to a high-contrast
  // "sleeve", and a patch of the same colour on its own. Exact colours, no
  // noise: the distortions are known to 1e-3 levels.
  const int w = 200, h = 100;
  cv::Mat plate(h, w, CV_8UC3, cv::Scalar(160, 182, 190));
  cv::Mat image = plate.clone();
  image(cv::Rect(40, 40, 30, 20)).setTo(cv::Scalar(45, 55, 190));  // the sleeve
  // The plate colour moved by (-8, 4, 4): brightness 1.002, CD = 9.775
  // levels = 3.91 s with s = 2.5 (the model's min_spread).
  const cv::Rect forearm(70, 46, 60, 8), patch(70, 80, 60, 8);
  image(forearm).setTo(cv::Scalar(152, 186, 194));
  image(patch).setTo(cv::Scalar(152, 186, 194));
  const BackgroundModel model = BackgroundModel::FromImage(plate, {});
  ForegroundOptions o;
  o.compensate_colour_gain = false;
  cv::Mat with, without;
  ClassifyHorprasert(model, image, o, &with);
  o.chroma_threshold_low = o.chroma_threshold;
  ClassifyHorprasert(model, image, o, &without);
  EXPECT_EQ(cv::countNonZero(with(forearm)), forearm.area());
  EXPECT_EQ(cv::countNonZero(without(forearm)), 0);
  EXPECT_EQ(cv::countNonZero(with(patch)), 0);
  EXPECT_EQ(cv::countNonZero(with), forearm.area() + 30 * 20);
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
  o = {};
  o.chroma_threshold_low = o.chroma_threshold + 0.1;
  EXPECT_THROW(o.Check(), Error);
  o.chroma_threshold_low = 0.0;
  EXPECT_THROW(o.Check(), Error);
  EXPECT_THROW(ForegroundClassifier(BackgroundModel(), {}, ForegroundOptions()), Error);
}

}  // namespace
}  // namespace skelcap
