#include "skelcap/synth/png_writer.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

cv::Mat Decode(const std::vector<uint8_t>& bytes) {
  return cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<uint8_t*>(bytes.data())),
      cv::IMREAD_UNCHANGED);
}

TEST(PngWriterTest, ColourAndGreyRoundTripThroughOpenCv) {
  cv::Mat colour(37, 53, CV_8UC3), grey(29, 41, CV_8UC1);
  cv::randu(colour, 0, 256);
  cv::randu(grey, 0, 256);
  colour.at<cv::Vec3b>(0, 0) = cv::Vec3b(10, 20, 30);  // B, G, R
  for (int strategy = 0; strategy <= 4; ++strategy) {
    for (int filter = -1; filter <= 4; ++filter) {
      PngOptions o;
      o.strategy = strategy;
      o.filter = filter;
      o.compression = strategy % 2 ? 1 : 6;
      std::vector<uint8_t> bytes;
      EncodePng(colour, o, &bytes);
      const cv::Mat c = Decode(bytes);
      ASSERT_EQ(c.type(), CV_8UC3);
      EXPECT_EQ(cv::norm(c, colour, cv::NORM_INF), 0) << strategy << " " << filter;
      EncodePng(grey, o, &bytes);
      const cv::Mat g = Decode(bytes);
      ASSERT_EQ(g.type(), CV_8UC1);
      EXPECT_EQ(cv::norm(g, grey, cv::NORM_INF), 0) << strategy << " " << filter;
    }
  }
  std::vector<uint8_t> bytes;
  EncodePng(colour, PngOptions{}, &bytes);
  EXPECT_EQ(Decode(bytes).at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
}

TEST(PngWriterTest, NonContinuousRoiIsWrittenRowByRow) {
  cv::Mat big(40, 40, CV_8UC3);
  cv::randu(big, 0, 256);
  const cv::Mat roi = big(cv::Rect(5, 7, 20, 11));
  std::vector<uint8_t> bytes;
  EncodePng(roi, PngOptions{}, &bytes);
  EXPECT_EQ(cv::norm(Decode(bytes), roi, cv::NORM_INF), 0);
}

TEST(PngWriterTest, RejectsOtherTypesAndOptions) {
  std::vector<uint8_t> bytes;
  EXPECT_THROW(EncodePng(cv::Mat(4, 4, CV_16UC1, cv::Scalar(0)), PngOptions{}, &bytes), Error);
  EXPECT_THROW(EncodePng(cv::Mat(), PngOptions{}, &bytes), Error);
  PngOptions o;
  o.compression = 10;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.filter = 5;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace skelcap
