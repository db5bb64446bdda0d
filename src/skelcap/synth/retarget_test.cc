#include "skelcap/synth/retarget.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

const std::filesystem::path kData = SKELCAP_TEST_DATA_DIR;

const MakeHumanBody& Body() {
  static const MakeHumanBody body = LoadMakeHuman(kData / "makehuman");
  return body;
}

Vec3 Point(const Retargeter::ResolvedRow& r, const std::vector<Rigid3>& m, bool end) {
  const int b = end ? r.mh_end_bone : r.mh_start_bone;
  const bool tail = end ? r.mh_end_tail : r.mh_start_tail;
  return m[b] * (tail ? Body().bones[b].tail : Body().bones[b].head);
}

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

class RetargetClipTest : public ::testing::TestWithParam<const char*> {};

// The mapped MakeHuman segments point along the BVH bones (those whose end
// joint is a child of the driving joint) in every frame, and keep their
// MakeHuman lengths.
TEST_P(RetargetClipTest, ReproducesTheBvhBoneDirections) {
  const BvhMotion motion = ReadBvh(kData / "motions/cmu" / GetParam());
  const Retargeter rt(motion, Body().bones, CmuToMakeHumanTable());
  std::vector<Rigid3> m;
  std::vector<Vec3> bvh;
  int checked_rows = 0;
  double worst = 0;
  for (int f = 1; f < motion.NumFrames(); f += 23) {
    rt.Pose(f, &m);
    // Independent forward kinematics of the BVH (io/bvh), in world axes.
    const std::vector<Vec3> g = motion.GlobalPositions(f);
    checked_rows = 0;
    for (const auto& r : rt.Rows()) {
      if (r.mode != RetargetMode::kDirection) continue;
      const BvhJoint& end = motion.joints[r.bvh_end];
      if (end.parent != r.bvh_joint || end.offset.norm() < 1e-9) continue;
      ++checked_rows;
      const Vec3 d_bvh = g[r.bvh_end] - g[r.bvh_joint];
      const Vec3 d_world(d_bvh.x(), -d_bvh.z(), d_bvh.y());  // y up -> z up
      const Vec3 d_mh = Point(r, m, true) - Point(r, m, false);
      worst = std::max(worst, AngleDeg(d_world, d_mh));
      const Vec3 rest_mh =
          (r.mh_end_tail ? Body().bones[r.mh_end_bone].tail : Body().bones[r.mh_end_bone].head) -
          (r.mh_start_tail ? Body().bones[r.mh_start_bone].tail
                           : Body().bones[r.mh_start_bone].head);
      ASSERT_NEAR(d_mh.norm(), rest_mh.norm(), 1e-9);
    }
  }
  // Thighs, shins, feet, toes, upper arms, forearms (x2), lower back, upper
  // back, neck, upper neck, head.
  EXPECT_GE(checked_rows, 17);
  EXPECT_LT(worst, 0.5);
  std::ostringstream os;
  os << worst;
  RecordProperty("worst_angle_deg", os.str());
}

INSTANTIATE_TEST_SUITE_P(CmuClips, RetargetClipTest,
                         ::testing::Values("104_22.bvh", "131_01.bvh", "01_01.bvh", "10_06.bvh"));

TEST(RetargetTest, RootTrajectoryIsTheScaledBvhHipMidpoint) {
  const BvhMotion motion = ReadBvh(kData / "motions/cmu/104_22.bvh");
  const Retargeter rt(motion, Body().bones, CmuToMakeHumanTable());
  // s = MakeHuman leg / BVH leg.
  const auto z = motion.ZeroPosePositions();
  const double bvh_leg =
      (z[motion.FindJoint("LeftLeg")] - z[motion.FindJoint("LeftUpLeg")]).norm() +
      (z[motion.FindJoint("LeftFoot")] - z[motion.FindJoint("LeftLeg")]).norm();
  const auto& b = Body();
  const double mh_leg =
      (b.bones[b.Bone("lowerleg01.L")].head - b.bones[b.Bone("upperleg01.L")].head).norm() +
      (b.bones[b.Bone("foot.L")].head - b.bones[b.Bone("lowerleg01.L")].head).norm();
  EXPECT_NEAR(rt.TrajectoryScale(), mh_leg / bvh_leg, 1e-12);
  std::vector<Rigid3> m;
  std::vector<Vec3> p;
  const int l = b.Bone("upperleg01.L"), r = b.Bone("upperleg01.R");
  for (double f : {1.0, 500.0, 1200.25}) {
    rt.Pose(f, &m);
    rt.BvhPositions(f, &p);
    const Vec3 mh_mid = 0.5 * (m[l] * b.bones[l].head + m[r] * b.bones[r].head);
    const Vec3 bvh_mid =
        0.5 * (p[motion.FindJoint("LeftUpLeg")] + p[motion.FindJoint("RightUpLeg")]);
    EXPECT_LT((mh_mid - bvh_mid).norm(), 1e-9) << f;
  }
}

TEST(RetargetTest, FractionalFramesInterpolate) {
  const BvhMotion motion = ReadBvh(kData / "motions/cmu/104_22.bvh");
  const Retargeter rt(motion, Body().bones, CmuToMakeHumanTable());
  std::vector<Vec3> a, b, h;
  rt.BvhPositions(700, &a);
  rt.BvhPositions(701, &b);
  rt.BvhPositions(700.5, &h);
  // The root translation is lerped; the other joints move less than the
  // distance between the two frames.
  EXPECT_LT((h[0] - 0.5 * (a[0] + b[0])).norm(), 1e-12);
  for (size_t j = 0; j < a.size(); ++j)
    EXPECT_LE((h[j] - a[j]).norm(), (b[j] - a[j]).norm() + 1e-6) << j;
  // Integer frames are the file's frames.
  const auto g = motion.GlobalPositions(700);
  const Vec3 want = rt.TrajectoryScale() * Vec3(g[5].x(), -g[5].z(), g[5].y());
  EXPECT_LT((a[5] - want).norm(), 1e-12);
}

TEST(RetargetTest, AMissingJointIsNamed) {
  BvhMotion motion = ReadBvh(kData / "motions/cmu/10_06.bvh");
  motion.joints[motion.FindJoint("LeftForeArm")].name = "Renamed";
  try {
    Retargeter rt(motion, Body().bones, CmuToMakeHumanTable());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("LeftForeArm"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skelcap
