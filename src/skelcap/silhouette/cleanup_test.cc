#include "skelcap/silhouette/cleanup.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

TEST(CleanupTest, RemovesSmallBlobsKeepsHandFillsSmallHolesKeepsLargeOnes) {
  cv::Mat raw(200, 300, CV_8U, cv::Scalar(0));
  cv::rectangle(raw, cv::Rect(50, 40, 100, 120), cv::Scalar(255), cv::FILLED);  // body, 12000 px
  cv::rectangle(raw, cv::Rect(80, 70, 30, 40), cv::Scalar(0), cv::FILLED);    // real hole, 1200 px
  cv::rectangle(raw, cv::Rect(60, 140, 4, 4), cv::Scalar(0), cv::FILLED);     // small hole, 16 px
  cv::circle(raw, cv::Point(200, 100), 9, cv::Scalar(255), cv::FILLED);       // "hand", ~250 px
  cv::rectangle(raw, cv::Rect(250, 20, 5, 5), cv::Scalar(255), cv::FILLED);   // blob, 25 px
  raw.at<uint8_t>(180, 20) = 255;                                             // speckle
  cv::rectangle(raw, cv::Rect(150, 60, 12, 1), cv::Scalar(255), cv::FILLED);  // a 1 px "finger"
  CleanupOptions o;
  CleanupWorkspace ws;
  std::vector<CrackContour> contours;
  const CleanupStats st = CleanupMask(raw, o, &ws, &contours);
  const cv::Mat m = ws.Mask();
  EXPECT_EQ(st.components, 2);          // body and hand
  EXPECT_EQ(st.removed_components, 2);  // blob and speckle
  EXPECT_EQ(st.holes, 1);
  EXPECT_EQ(st.filled_holes, 1);
  EXPECT_EQ(m.at<uint8_t>(100, 200), 255);  // hand
  EXPECT_EQ(m.at<uint8_t>(22, 252), 0);     // blob
  EXPECT_EQ(m.at<uint8_t>(180, 20), 0);     // speckle (a tiny component)
  EXPECT_EQ(m.at<uint8_t>(60, 160), 255);   // the finger stays (no opening by default)
  EXPECT_EQ(m.at<uint8_t>(141, 61), 255);   // small hole filled
  EXPECT_EQ(m.at<uint8_t>(90, 95), 0);      // real hole kept
  EXPECT_EQ(st.foreground_px, cv::countNonZero(m));
  int64_t twice = 0;
  for (const auto& c : contours) twice += c.twice_area;
  EXPECT_EQ(twice, 2 * st.foreground_px);
  // A 3x3 opening would erase the finger.
  o.open_radius_px = 1;
  CleanupMask(raw, o, &ws, &contours);
  EXPECT_EQ(ws.Mask().at<uint8_t>(60, 160), 0);
}

TEST(CleanupTest, EverythingOffKeepsTheMaskAndBorderPixelsSurvive) {
  cv::Mat raw(50, 60, CV_8U, cv::Scalar(0));
  raw.at<uint8_t>(10, 10) = 1;
  cv::rectangle(raw, cv::Rect(0, 0, 60, 3), cv::Scalar(255), cv::FILLED);
  CleanupOptions o;
  o.open_radius_px = o.close_radius_px = 0;
  o.min_component_fraction = o.max_hole_fraction = 0.0;
  CleanupWorkspace ws;
  std::vector<CrackContour> contours;
  const CleanupStats st = CleanupMask(raw, o, &ws, &contours);
  EXPECT_EQ(st.foreground_px, 181);
  EXPECT_EQ(st.components, 2);
  // With an opening the 3-pixel band along the image border stays (the
  // border does not erode it).
  o = {};
  o.open_radius_px = 1;
  CleanupMask(raw, o, &ws, &contours);
  EXPECT_EQ(cv::countNonZero(ws.Mask().rowRange(0, 3)), 180);
  o.open_radius_px = -1;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace skelcap
