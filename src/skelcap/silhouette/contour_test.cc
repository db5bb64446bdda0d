#include "skelcap/silhouette/contour.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap {
namespace {

Silhouette ToSilhouette(const std::vector<CrackContour>& cs) {
  Silhouette s;
  for (const auto& c : cs) s.contours.push_back(c.ToContour());
  return s;
}

// A mask with blobs, holes, islands in holes, thin lines, diagonal links and
// isolated pixels, some touching the image border (silhouette/toy_scene.h).
cv::Mat RandomTestMask(uint32_t seed, int w = 160, int h = 120) {
  RandomMaskOptions o;
  o.width = w;
  o.height = h;
  return skelcap::RandomMask(seed, o);
}

TEST(ContourTest, CrackContoursReproduceTheMaskExactly) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    const cv::Mat mask = RandomTestMask(seed);
    std::vector<CrackContour> cs;
    TraceCrackContours(mask, &cs);
    int64_t twice = 0;
    for (const auto& c : cs) twice += c.twice_area;
    EXPECT_EQ(twice, 2 * static_cast<int64_t>(cv::countNonZero(mask))) << "seed " << seed;

    const Silhouette s = ToSilhouette(cs);
    EXPECT_NEAR(Area(s), cv::countNonZero(mask), 1e-9);
    for (int r = 0; r < mask.rows; ++r)
      for (int c = 0; c < mask.cols; ++c)
        ASSERT_EQ(Contains(s, Vec2(c, r)), mask.at<uint8_t>(r, c) != 0)
            << "seed " << seed << " pixel " << c << "," << r;
    for (const Contour& c : s.contours) {
      EXPECT_EQ(SignedArea(c.points) < 0, c.is_hole);
      for (const Vec2& p : c.points) {
        EXPECT_EQ(p.x() - std::floor(p.x()), 0.5);
        EXPECT_EQ(p.y() - std::floor(p.y()), 0.5);
      }
    }

    // Same components and holes as OpenCV (8-connected foreground).
    std::vector<std::vector<cv::Point>> cv_contours;
    std::vector<cv::Vec4i> hierarchy;
    cv::findContours(mask.clone(), cv_contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
    int cv_outer = 0, cv_holes = 0;
    for (const auto& h : hierarchy) (h[3] < 0 ? cv_outer : cv_holes)++;
    int outer = 0, holes = 0;
    for (const auto& c : cs) (c.is_hole() ? holes : outer)++;
    EXPECT_EQ(outer, cv_outer) << "seed " << seed;
    EXPECT_EQ(holes, cv_holes) << "seed " << seed;
  }
}

TEST(ContourTest, SinglePixelIsAUnitSquare) {
  cv::Mat mask(5, 5, CV_8U, cv::Scalar(0));
  mask.at<uint8_t>(2, 3) = 1;
  std::vector<CrackContour> cs;
  TraceCrackContours(mask, &cs);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].twice_area, 2);
  const Contour c = cs[0].ToContour();
  ASSERT_EQ(c.points.size(), 4u);
  for (const Vec2& p : c.points) {
    EXPECT_EQ(std::abs(p.x() - 3.0), 0.5);
    EXPECT_EQ(std::abs(p.y() - 2.0), 0.5);
  }
}

TEST(ContourTest, DiagonalNeighboursAreOneComponentAndOneHoleIsFourConnected) {
  // Foreground touching at a corner: one 8-connected component.
  cv::Mat diag(4, 4, CV_8U, cv::Scalar(0));
  diag.at<uint8_t>(1, 1) = diag.at<uint8_t>(2, 2) = 255;
  std::vector<CrackContour> cs;
  TraceCrackContours(diag, &cs);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].twice_area, 4);
  EXPECT_EQ(cs[0].corners.size(), 8u);  // passes the shared corner twice

  // A ring whose background inside touches the outside only diagonally: the
  // background is 4-connected, so the inside is a hole.
  cv::Mat ring(5, 5, CV_8U, cv::Scalar(0));
  cv::rectangle(ring, cv::Rect(1, 1, 3, 3), cv::Scalar(255), cv::FILLED);
  ring.at<uint8_t>(2, 2) = 0;
  TraceCrackContours(ring, &cs);
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_EQ(cs[0].twice_area, 18);
  EXPECT_EQ(cs[1].twice_area, -2);
}

TEST(ContourTest, FullAndEmptyMasks) {
  std::vector<CrackContour> cs;
  TraceCrackContours(cv::Mat(7, 9, CV_8U, cv::Scalar(255)), &cs);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].twice_area, 2 * 63);
  EXPECT_EQ(cs[0].corners.size(), 4u);
  TraceCrackContours(cv::Mat(7, 9, CV_8U, cv::Scalar(0)), &cs);
  EXPECT_TRUE(cs.empty());
  TraceCrackContours(cv::Mat(1, 1, CV_8U, cv::Scalar(1)), &cs);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].twice_area, 2);
  EXPECT_THROW(TraceCrackContours(cv::Mat(3, 3, CV_32F), &cs), Error);
}

TEST(ContourTest, FillRestoresEachComponent) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const cv::Mat mask = RandomTestMask(seed);
    std::vector<CrackContour> cs;
    TraceCrackContours(mask, &cs);
    // Each contour fills exactly |area| pixels; the even-odd (xor) union of
    // all fills is the mask.
    cv::Mat rebuilt(mask.size(), CV_8U, cv::Scalar(0));
    cv::Mat one(mask.size(), CV_8U);
    for (const auto& c : cs) {
      one.setTo(0);
      FillCrackContour(c, 1, &one);
      EXPECT_EQ(2 * cv::countNonZero(one), std::abs(c.twice_area));
      cv::bitwise_xor(rebuilt, one, rebuilt);
    }
    EXPECT_EQ(cv::countNonZero((rebuilt != 0) != (mask != 0)), 0) << "seed " << seed;
  }
}

TEST(ContourTest, SimplificationStaysWithinTolerance) {
  const double tol = 0.7;
  const cv::Mat mask = RandomTestMask(7, 300, 200);
  std::vector<CrackContour> cs;
  TraceCrackContours(mask, &cs);
  Silhouette simplified;
  double bound = 0.0;
  size_t before = 0, after = 0;
  for (const auto& c : cs) {
    Contour raw = c.ToContour();
    Contour s;
    s.is_hole = raw.is_hole;
    s.points = SimplifyClosedPolygon(raw.points, tol);
    EXPECT_GE(s.points.size(), 3u);
    EXPECT_LE(s.points.size(), raw.points.size());
    before += raw.points.size();
    after += s.points.size();
    bound += tol * Perimeter(raw.points);
    simplified.contours.push_back(s);
  }
  EXPECT_LT(after, before);
  EXPECT_NEAR(Area(simplified), cv::countNonZero(mask), bound);
  // Pixel centres farther than the tolerance from the boundary keep their side.
  // Distances between pixel centres; the image border bounds the foreground
  // too, hence the zero padding.
  cv::Mat padded, dist_in_padded, dist_out;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::distanceTransform(padded, dist_in_padded, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const cv::Mat dist_in = dist_in_padded(cv::Rect(1, 1, mask.cols, mask.rows));
  cv::distanceTransform(255 - mask, dist_out, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  int checked = 0;
  for (int r = 0; r < mask.rows; ++r)
    for (int c = 0; c < mask.cols; ++c) {
      const bool fg = mask.at<uint8_t>(r, c) != 0;
      // The nearest other-side pixel centre is d away, so the crack boundary
      // is at least d - sqrt(2)/2 away.
      const float d = fg ? dist_in.at<float>(r, c) : dist_out.at<float>(r, c);
      if (d - std::sqrt(0.5) <= tol + 1e-6) continue;
      ++checked;
      ASSERT_EQ(Contains(simplified, Vec2(c, r)), fg) << c << "," << r;
    }
  EXPECT_GT(checked, mask.rows * mask.cols / 2);
}

TEST(ContourTest, SimplifyRejectsBadToleranceAndKeepsTinyPolygons) {
  const std::vector<Vec2> square = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  EXPECT_THROW(SimplifyClosedPolygon(square, 0.0), Error);
  EXPECT_THROW(SimplifyClosedPolygon(square, std::nan("")), Error);
  // A unit square would collapse to a segment at tolerance 1: kept as is.
  EXPECT_EQ(SimplifyClosedPolygon(square, 1.0).size(), 4u);
  // A straight 10-step staircase collapses to its corners.
  std::vector<Vec2> rect;
  for (int x = 0; x <= 10; ++x) rect.emplace_back(x, 0);
  rect.emplace_back(10, 3);
  rect.emplace_back(0, 3);
  EXPECT_EQ(SimplifyClosedPolygon(rect, 0.5).size(), 4u);
}

}  // namespace
}  // namespace skelcap
