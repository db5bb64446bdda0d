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

TEST(PolygonTest, DegenerateContoursHaveNoArea) {
  EXPECT_EQ(SignedArea({}), 0.0);
  EXPECT_EQ(SignedArea({Vec2(0, 0), Vec2(1, 1)}), 0.0);
}

}  // namespace
}  // namespace skelcap
