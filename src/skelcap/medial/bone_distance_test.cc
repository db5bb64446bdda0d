#include "skelcap/medial/bone_distance.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

JointPositions TPose() {
  JointPositions j;
  j[kPelvis] = {0, 0, 1.0};
  j[kNeck] = {0, 0, 1.5};
  j[kHead] = {0, 0, 1.65};
  j[kLShoulder] = {0.2, 0, 1.45};
  j[kLElbow] = {0.5, 0, 1.45};
  j[kLWrist] = {0.75, 0, 1.45};
  j[kRShoulder] = {-0.2, 0, 1.45};
  j[kRElbow] = {-0.5, 0, 1.45};
  j[kRWrist] = {-0.75, 0, 1.45};
  j[kLHip] = {0.1, 0, 0.95};
  j[kLKnee] = {0.1, 0, 0.5};
  j[kLAnkle] = {0.1, 0, 0.08};
  j[kRHip] = {-0.1, 0, 0.95};
  j[kRKnee] = {-0.1, 0, 0.5};
  j[kRAnkle] = {-0.1, 0, 0.08};
  return j;
}

TEST(BoneDistance, AssignsPointsToTheirNearestBoneAndCountsTolerance) {
  MedialPoints m;
  auto add = [&](const Vec3& p) {
    m.points.push_back(p);
    m.radius_m.push_back(0.05);
    m.bisector_angle_rad.push_back(3.0);
  };
  add({0.01, 0.0, 1.2});   // spine, 1 cm
  add({0.0, 0.05, 1.3});   // spine, 5 cm: outside 3 cm
  add({0.6, 0.02, 1.44});  // left forearm, ~2.2 cm
  add({-0.1, 0.0, 0.3});   // right shin, on the bone
  const BoneDistanceStats s = MedialDistanceToBones(m, TPose(), 0.03);
  EXPECT_EQ(s.num_points, 4);
  EXPECT_EQ(s.num_within, 3);
  EXPECT_EQ(s.points[0], 2);  // spine
  EXPECT_EQ(s.within[0], 1);
  EXPECT_EQ(s.points[5], 1);   // l_forearm
  EXPECT_EQ(s.within[11], 1);  // r_shin
  EXPECT_DOUBLE_EQ(s.FractionWithin(), 0.75);
  EXPECT_NE(s.Report().find("l_forearm"), std::string::npos);
}

TEST(BoneDistance, EmptyAndBadTolerance) {
  const BoneDistanceStats s = MedialDistanceToBones(MedialPoints{}, TPose());
  EXPECT_EQ(s.num_points, 0);
  EXPECT_EQ(s.FractionWithin(), 0.0);
  EXPECT_THROW(MedialDistanceToBones(MedialPoints{}, TPose(), 0.0), Error);
}

}  // namespace
}  // namespace skelcap
