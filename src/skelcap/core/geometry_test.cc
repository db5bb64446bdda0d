#include "skelcap/core/geometry.h"

#include <gtest/gtest.h>

namespace skelcap {
namespace {

TEST(PointSegmentDistanceTest, InsideBeyondEitherEndAndDegenerate) {
  const Vec3 a(0, 0, 0), b(2, 0, 0);
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(1, 3, 4), a, b), 5.0);    // beside the middle
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(-3, 4, 0), a, b), 5.0);   // before a: to a
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(5, 0, 4), a, b), 5.0);    // past b: to b
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(0.5, 0, 0), a, b), 0.0);  // on it
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(1, 2, 2), b, b), 3.0);    // a point segment
  EXPECT_DOUBLE_EQ(PointSegmentDistance(Vec3(1, 3, 4), b, a), 5.0);    // either direction
}

}  // namespace
}  // namespace skelcap
