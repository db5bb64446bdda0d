#include "skelcap/core/polygon.h"

#include <gtest/gtest.h>

namespace skelcap {
namespace {

Contour Square(double x0, double y0, double s, bool hole) {
  Contour c;
  c.points = {{x0, y0}, {x0 + s, y0}, {x0 + s, y0 + s}, {x0, y0 + s}};
  c.is_hole = hole;
  return c;
}

TEST(PolygonTest, AreaAndContainmentWithHole) {
  Silhouette s;
  s.contours = {Square(0, 0, 10, false), Square(3, 3, 2, true)};
  FixOrientation(&s);
  EXPECT_GT(SignedArea(s.contours[0].points), 0.0);
  EXPECT_LT(SignedArea(s.contours[1].points), 0.0);
  EXPECT_DOUBLE_EQ(Area(s), 100.0 - 4.0);
  EXPECT_TRUE(Contains(s, Vec2(1, 1)));
  EXPECT_FALSE(Contains(s, Vec2(4, 4)));
  EXPECT_FALSE(Contains(s, Vec2(11, 1)));
}

TEST(PolygonTest, RowCrossingsBoundTheSpansThatContainsSaysAreInside) {
  // A square with a hole and a triangle beside it: at every test row the
  // crossings come sorted in pairs and a point is inside exactly when it lies
  // between xs[2k] and xs[2k+1].
  Silhouette s;
  Contour tri;
  tri.points = {{14, 1}, {20, 1}, {17, 9}};
  s.contours = {Square(0, 0, 10, false), Square(3, 3, 2, true), tri};
  std::vector<double> xs = {42.0};  // cleared first
  RowCrossings(s, 4.0, &xs);
  ASSERT_EQ(xs.size(), 6u);
  EXPECT_DOUBLE_EQ(xs[0], 0.0);
  EXPECT_DOUBLE_EQ(xs[1], 3.0);
  EXPECT_DOUBLE_EQ(xs[2], 5.0);
  EXPECT_DOUBLE_EQ(xs[3], 10.0);
  EXPECT_NEAR(xs[4], 14.0 + 3.0 * 3.0 / 8.0, 1e-12);
  EXPECT_NEAR(xs[5], 20.0 - 3.0 * 3.0 / 8.0, 1e-12);
  for (double y = -0.5; y < 11.0; y += 0.75) {
    RowCrossings(s, y, &xs);
    ASSERT_EQ(xs.size() % 2, 0u) << y;
    for (size_t k = 1; k < xs.size(); ++k) EXPECT_LE(xs[k - 1], xs[k]) << y;
    for (double x = -1.3; x < 22.0; x += 0.37) {
      bool between = false;
      for (size_t k = 0; k + 1 < xs.size(); k += 2) between |= x > xs[k] && x < xs[k + 1];
      EXPECT_EQ(between, Contains(s, Vec2(x, y))) << x << " " << y;
    }
  }
  RowCrossings(s, 12.0, &xs);  // above everything
  EXPECT_TRUE(xs.empty());
}

TEST(PolygonTest, DegenerateContoursHaveNoArea) {
  EXPECT_EQ(SignedArea({}), 0.0);
  EXPECT_EQ(SignedArea({Vec2(0, 0), Vec2(1, 1)}), 0.0);
}

}  // namespace
}  // namespace skelcap
