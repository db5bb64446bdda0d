#include "skelcap/io/bvh.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// A two-joint arm with a mixed channel order, a joint with a channel subset
// and an End Site.
constexpr const char* kArm = R"(HIERARCHY
ROOT Base
{
	OFFSET 1 2 3
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT Elbow
	{
		OFFSET 0 10 0
		CHANNELS 1 Xrotation
		End Site
		{
			OFFSET 0 5 0
		}
	}
	JOINT Side
	{
		OFFSET 2 0 0
		CHANNELS 2 Yrotation Yposition
	}
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
10 20 30 90 0 0 90 0 1
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseBvh(text, "test.bvh");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BvhTest, ParsesHierarchyChannelsAndForwardKinematics) {
  const BvhMotion m = ParseBvh(kArm, "arm.bvh");
  ASSERT_EQ(m.joints.size(), 4u);
  EXPECT_EQ(m.joints[0].name, "Base");
  EXPECT_EQ(m.joints[1].name, "Elbow");
  EXPECT_EQ(m.joints[2].name, "Elbow_End");
  EXPECT_TRUE(m.joints[2].end_site);
  EXPECT_EQ(m.joints[3].name, "Side");
  EXPECT_EQ(m.joints[2].parent, 1);
  EXPECT_EQ(m.joints[3].parent, 0);
  EXPECT_EQ(m.num_channels, 9);
  EXPECT_EQ(m.joints[1].first_channel, 6);
  EXPECT_EQ(m.joints[3].first_channel, 7);
  EXPECT_EQ(m.joints[3].channels[1], BvhChannel::kYposition);
  EXPECT_EQ(m.NumFrames(), 2);
  EXPECT_DOUBLE_EQ(m.frame_time_s, 0.5);
  EXPECT_EQ(m.FindJoint("Side"), 3);
  EXPECT_EQ(m.FindJoint("Nope"), -1);

  // Frame 0: everything zero = the zero pose.
  const auto p0 = m.GlobalPositions(0);
  const auto z = m.ZeroPosePositions();
  for (size_t i = 0; i < p0.size(); ++i) EXPECT_LT((p0[i] - z[i]).norm(), 1e-12) << i;
  EXPECT_LT((p0[2] - Vec3(1, 17, 3)).norm(), 1e-12);

  // Frame 1: root at (1,2,3)+(10,20,30) turned 90 deg about z; the elbow bends
  // 90 deg about its x axis; Side slides 1 along its y.
  const auto p1 = m.GlobalPositions(1);
  const Vec3 root(11, 22, 33);
  EXPECT_LT((p1[0] - root).norm(), 1e-9);
  // Rz(90) maps local y to world -x.
  EXPECT_LT((p1[1] - (root + Vec3(-10, 0, 0))).norm(), 1e-9);
  // Elbow's local y rotated by Rx(90) is local z, which Rz(90) keeps: +z.
  EXPECT_LT((p1[2] - (p1[1] + Vec3(0, 0, 5))).norm(), 1e-9);
  // Side: offset (2,0,0) + (0,1,0) in root frame -> Rz(90) * (2,1,0) = (-1,2,0).
  EXPECT_LT((p1[3] - (root + Vec3(-1, 2, 0))).norm(), 1e-9);
}

TEST(BvhTest, RotationChannelsComposeInFileOrder) {
  // Zrotation Xrotation Yrotation = Rz * Rx * Ry.
  const BvhMotion m = ParseBvh(kArm, "arm.bvh");
  std::vector<double> row(9, 0.0);
  row[3] = 30;
  row[4] = 40;
  row[5] = 50;
  const Rigid3 t = m.LocalTransform(row.data(), 0);
  const Mat3 want = (Eigen::AngleAxisd(30 * M_PI / 180, Vec3::UnitZ()) *
                     Eigen::AngleAxisd(40 * M_PI / 180, Vec3::UnitX()) *
                     Eigen::AngleAxisd(50 * M_PI / 180, Vec3::UnitY()))
                        .toRotationMatrix();
  EXPECT_LT((t.rotation - want).norm(), 1e-12);
  EXPECT_LT((t.translation - Vec3(1, 2, 3)).norm(), 1e-12);
}

TEST(BvhTest, ScaleAppliesToOffsetsAndPositionsOnly) {
  BvhReadOptions opt;
  opt.scale = 0.01;
  const BvhMotion m = ParseBvh(kArm, "arm.bvh", opt);
  EXPECT_LT((m.joints[1].offset - Vec3(0, 0.1, 0)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(m.Frame(1)[0], 0.1);   // Xposition scaled
  EXPECT_DOUBLE_EQ(m.Frame(1)[3], 90.0);  // rotation untouched
  EXPECT_DOUBLE_EQ(m.Frame(1)[8], 0.01);  // Side's Yposition scaled
  opt.scale = 0;
  EXPECT_THROW(ParseBvh(kArm, "arm.bvh", opt), Error);
}

TEST(BvhTest, WriterRoundTrips) {
  const BvhMotion m =
      ReadBvh(std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "motions/cmu/10_06.bvh");
  const BvhMotion r = ParseBvh(FormatBvh(m), "roundtrip");
  ASSERT_EQ(r.joints.size(), m.joints.size());
  ASSERT_EQ(r.values.size(), m.values.size());
  for (size_t i = 0; i < m.joints.size(); ++i) {
    EXPECT_EQ(r.joints[i].name, m.joints[i].name);
    EXPECT_EQ(r.joints[i].parent, m.joints[i].parent);
    EXPECT_EQ(r.joints[i].channels, m.joints[i].channels);
    EXPECT_EQ(r.joints[i].first_channel, m.joints[i].first_channel);
    EXPECT_LT((r.joints[i].offset - m.joints[i].offset).norm(), 1e-9);
  }
  double max_diff = 0;
  for (size_t i = 0; i < m.values.size(); ++i)
    max_diff = std::max(max_diff, std::abs(r.values[i] - m.values[i]));
  EXPECT_LT(max_diff, 1e-6);
  EXPECT_DOUBLE_EQ(r.frame_time_s, m.frame_time_s);

  // Through a file too, with CRLF-free text and the same frames.
  const auto dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR);
  std::filesystem::create_directories(dir);
  WriteBvh(m, dir / "roundtrip.bvh");
  const BvhMotion f = ReadBvh(dir / "roundtrip.bvh");
  EXPECT_EQ(f.NumFrames(), m.NumFrames());
}

TEST(BvhTest, ReadsTheCmuConversion) {
  const BvhMotion m =
      ReadBvh(std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "motions/cmu/104_22.bvh");
  EXPECT_EQ(m.NumFrames(), 1839);
  EXPECT_NEAR(m.frame_time_s, 1.0 / 120.0, 1e-6);
  EXPECT_EQ(m.joints[0].channels.size(), 6u);
  for (const char* name :
       {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "Spine", "Spine1", "Neck1",
        "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})
    EXPECT_GE(m.FindJoint(name), 0) << name;
}

TEST(BvhTest, AcceptsCrlfAndBlankLines) {
  std::string text = kArm;
  std::string crlf;
  for (char c : text) {
    if (c == '\n')
      crlf += "\r\n";
    else
      crlf += c;
  }
  crlf += "\r\n\r\n";
  const BvhMotion m = ParseBvh(crlf, "crlf.bvh");
  EXPECT_EQ(m.NumFrames(), 2);
}

TEST(BvhTest, UnknownChannelNamesFileAndLine) {
  std::string text = kArm;
  text.replace(text.find("CHANNELS 1 Xrotation"), 20, "CHANNELS 1 Xrotatio ");
  const std::string e = ErrorOf(text);
  EXPECT_NE(e.find("test.bvh:9:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown channel 'Xrotatio'"), std::string::npos) << e;
}

TEST(BvhTest, WrongValueCountNamesLine) {
  std::string text = kArm;
  text.replace(text.find("10 20 30 90 0 0 90 0 1"), 22, "10 20 30 90 0 0 90 0");
  const std::string e = ErrorOf(text);
  EXPECT_NE(e.find("test.bvh:25:"), std::string::npos) << e;
  EXPECT_NE(e.find("8 values"), std::string::npos) << e;
}

TEST(BvhTest, TruncatedFilesAreErrors) {
  std::string text = kArm;
  // Missing the last frame line.
  const std::string no_last = text.substr(0, text.find("10 20 30"));
  EXPECT_NE(ErrorOf(no_last).find("truncated"), std::string::npos) << ErrorOf(no_last);
  // Cut inside the hierarchy.
  const std::string cut = text.substr(0, text.find("End Site"));
  EXPECT_NE(ErrorOf(cut).find("unexpected end of file"), std::string::npos) << ErrorOf(cut);
  // Not a number.
  std::string bad = text;
  bad.replace(bad.find("OFFSET 0 10 0"), 13, "OFFSET 0 1x 0");
  EXPECT_NE(ErrorOf(bad).find("test.bvh:8: '1x' is not a number"), std::string::npos)
      << ErrorOf(bad);
  // Too many frame lines.
  EXPECT_NE(ErrorOf(text + "1 2 3 4 5 6 7 8 9\n").find("more frame lines"), std::string::npos);
  EXPECT_THROW(ReadBvh("/nonexistent/x.bvh"), Error);
  // A frame count far beyond the file's lines is a truncation, not an allocation.
  std::string liar = text;
  liar.replace(liar.find("Frames: 2"), 9, "Frames: 2000000000");
  EXPECT_NE(ErrorOf(liar).find("truncated"), std::string::npos) << ErrorOf(liar);
}

}  // namespace
}  // namespace skelcap
