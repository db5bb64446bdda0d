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

// The bit depth is the IHDR byte at offset 24 (8-byte signature, chunk length
// and type, width, height).
int BitDepth(const std::vector<uint8_t>& bytes) { return bytes.size() > 24 ? bytes[24] : -1; }

TEST(PngWriterTest, BinaryMasksAreWrittenOneBitAndDecodeToTheSamePixels) {
  // Widths that are and are not a multiple of 8, a ROI (row stride != width).
  cv::Mat big(61, 83, CV_8UC1, cv::Scalar(0));
  cv::RNG rng(7);
  for (int r = 0; r < big.rows; ++r)
    for (int c = 0; c < big.cols; ++c)
      if (rng.uniform(0, 3) == 0) big.at<uint8_t>(r, c) = 255;
  big.at<uint8_t>(0, 0) = 255;
  big.at<uint8_t>(60, 82) = 255;
  for (const cv::Mat& mask : {big, big(cv::Rect(0, 0, 64, 10)), big(cv::Rect(3, 5, 13, 17))}) {
    std::vector<uint8_t> bytes;
    EncodePng(mask, PngOptions{}, &bytes);
    EXPECT_EQ(BitDepth(bytes), 1) << mask.cols;
    for (const int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_GRAYSCALE}) {
      const cv::Mat g = cv::imdecode(bytes, flags);
      ASSERT_EQ(g.type(), CV_8UC1) << mask.cols;
      EXPECT_EQ(cv::norm(g, mask, cv::NORM_INF), 0) << mask.cols;
    }
    PngOptions eight;
    eight.grey_bit_depth = 8;
    EncodePng(mask, eight, &bytes);
    EXPECT_EQ(BitDepth(bytes), 8);
    EXPECT_EQ(cv::norm(Decode(bytes), mask, cv::NORM_INF), 0);
  }
  // A grey image with any other value stays 8-bit; forcing 1 bit refuses it.
  cv::Mat grey = big.clone();
  grey.at<uint8_t>(30, 30) = 128;
  std::vector<uint8_t> bytes;
  EncodePng(grey, PngOptions{}, &bytes);
  EXPECT_EQ(BitDepth(bytes), 8);
  EXPECT_EQ(cv::norm(Decode(bytes), grey, cv::NORM_INF), 0);
  PngOptions one;
  one.grey_bit_depth = 1;
  EXPECT_THROW(EncodePng(grey, one, &bytes), Error);
  EncodePng(big, one, &bytes);
  EXPECT_EQ(BitDepth(bytes), 1);
  // All-black and all-white masks.
  for (const int v : {0, 255}) {
    const cv::Mat flat(9, 11, CV_8UC1, cv::Scalar(v));
    EncodePng(flat, PngOptions{}, &bytes);
    EXPECT_EQ(BitDepth(bytes), 1);
    EXPECT_EQ(cv::norm(Decode(bytes), flat, cv::NORM_INF), 0) << v;
  }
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
  o = {};
  o.grey_bit_depth = 4;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace skelcap
