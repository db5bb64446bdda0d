#include "skelcap/pipeline/export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

std::vector<std::optional<Pose>> RandomPoses(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::optional<Pose>> poses;
  Vec3 r(0.0, 0.0, 0.3);
  for (int f = 0; f < n; ++f) {
    Pose p;
    // A body that turns more than a full circle over the sequence: the
    // exported Euler curves must stay continuous.
    r = Vec3(0.2 * u(rng), 0.2 * u(rng), 0.3 + 0.5 * f);
    p.world_from_body = Rigid3(ExpSO3(r), Vec3(u(rng), u(rng), 0.9 + 0.1 * u(rng)));
    for (int k = 0; k < kNumJointAngles; ++k) p.angles[k] = 0.9 * u(rng);
    poses.push_back(p);
  }
  return poses;
}

TEST(ExportTest, BvhRoundTripReproducesTheJointsWithinMicrometres) {
  const BodyModel model(ModelSpec::Default(), 1.8);
  const auto poses = RandomPoses(30, 1);
  const BvhMotion motion = MotionFromPoses(model, poses, 27.0);
  EXPECT_NEAR(motion.frame_time_s, 1.0 / 27.0, 1e-15);
  const BvhMotion back = ParseBvh(FormatBvh(motion), "export");
  const JointTable joints = JointsFromExportedBvh(back);
  ASSERT_EQ(joints.rows.size(), poses.size());
  Kinematics kin;
  double worst = 0.0;
  for (size_t f = 0; f < poses.size(); ++f) {
    model.Forward(*poses[f], &kin);
    const JointPositions truth = model.Joints(kin);
    for (int k = 0; k < kNumJoints; ++k)
      worst = std::max(worst, ((*joints.rows[f].joints)[k] - truth[k]).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(ExportTest, EulerCurvesAreContinuous) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const BvhMotion motion = MotionFromPoses(model, RandomPoses(40, 2), 27.0);
  const int hips = motion.FindJoint("Hips");
  ASSERT_GE(hips, 0);
  // The body turns 0.5 rad per frame about z (BVH y): the yaw channel
  // (third rotation, Yrotation) must never jump by more than ~0.5 rad + noise.
  const int yaw = motion.joints[hips].first_channel + 5;
  for (int f = 1; f < motion.NumFrames(); ++f) {
    const double d = motion.Frame(f)[yaw] - motion.Frame(f - 1)[yaw];
    EXPECT_LT(std::abs(d), 50.0) << "frame " << f;
  }
}

TEST(ExportTest, MissingPosesRepeatTheLastOne) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  auto poses = RandomPoses(5, 3);
  const Pose second = *poses[1];
  poses[0].reset();
  poses[2].reset();
  const JointTable joints = JointsFromExportedBvh(MotionFromPoses(model, poses, 30.0));
  ASSERT_EQ(joints.rows.size(), 5u);
  Kinematics kin;
  model.Forward(second, &kin);
  const JointPositions expected = model.Joints(kin);
  for (int f : {0, 1, 2})  // leading gap takes the first pose, inner gap the previous
    EXPECT_LT(((*joints.rows[f].joints)[kHead] - expected[kHead]).norm(), 1e-6) << f;
  std::vector<std::optional<Pose>> none(3);
  EXPECT_THROW(MotionFromPoses(model, none, 27.0), Error);
  EXPECT_THROW(MotionFromPoses(model, poses, 0.0), Error);
}

TEST(ExportTest, ForeignBvhIsRejected) {
  BvhMotion m;
  m.joints.push_back(BvhJoint{"Root", -1, Vec3::Zero(), {}, 0, false});
  m.frame_time_s = 0.1;
  EXPECT_THROW(JointsFromExportedBvh(m), Error);
}

TEST(ExportTest, TrcHasPose2SimLayoutAndYUpMetres) {
  const std::filesystem::path dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "export_test";
  std::filesystem::create_directories(dir);
  JointTable t;
  JointPositions p;
  for (int k = 0; k < kNumJoints; ++k) p[k] = Vec3(0.1 * k, 0.2, 1.5);
  t.rows.push_back({0, p});
  t.rows.push_back({1, std::nullopt});
  const auto path = dir / "motion.trc";
  WriteTrc(path, t, 27.0);
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 8u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\tmotion.trc");
  EXPECT_EQ(lines[2], "27\t27\t2\t15\tm\t27\t1\t2");
  EXPECT_EQ(lines[3].rfind("Frame#\tTime\tpelvis\t\t\tneck", 0), 0u);
  EXPECT_EQ(lines[4].rfind("\t\tX1\tY1\tZ1\tX2", 0), 0u);
  EXPECT_TRUE(lines[5].empty());
  // Frame 1: pelvis (0, 0.2, 1.5) z-up -> (0, 1.5, -0.2) y-up.
  EXPECT_EQ(lines[6].rfind("1\t0.000000\t0.000000\t1.500000\t-0.200000\t0.100000", 0), 0u);
  // Frame 2 has no estimate: empty marker fields.
  EXPECT_EQ(lines[7], "2\t0.037037" + std::string(3 * kNumJoints, '\t'));
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The frame-by-frame writer gives the bytes of the in-memory export, with
// leading frames without a pose, inner gaps and a trailing gap.
TEST(ExportTest, BvhWriterWritesTheBytesOfTheInMemoryExport) {
  const std::filesystem::path dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "export_test";
  std::filesystem::create_directories(dir);
  const BodyModel model(ModelSpec::Default(), 1.75);
  auto poses = RandomPoses(40, 4);
  for (int f : {0, 1, 2, 17, 18, 39}) poses[f].reset();
  const std::filesystem::path path = dir / "writer.bvh";
  {
    BvhExportWriter writer(path, model, 27.0, static_cast<int>(poses.size()));
    for (const auto& p : poses) writer.Add(p);
    EXPECT_EQ(writer.frames_with_pose(), 34);
    writer.Commit();
  }
  EXPECT_EQ(Slurp(path), FormatBvh(MotionFromPoses(model, poses, 27.0)));
}

TEST(ExportTest, BvhWriterRefusesWrongCountsAndNoPoseAndLeavesNothing) {
  const std::filesystem::path dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "export_test_refuse";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const BodyModel model(ModelSpec::Default(), 1.75);
  const auto poses = RandomPoses(3, 5);
  {
    BvhExportWriter writer(dir / "short.bvh", model, 27.0, 4);
    for (const auto& p : poses) writer.Add(p);
    EXPECT_THROW(writer.Commit(), Error);
  }
  {
    BvhExportWriter writer(dir / "long.bvh", model, 27.0, 2);
    writer.Add(poses[0]);
    writer.Add(poses[1]);
    EXPECT_THROW(writer.Add(poses[2]), Error);
  }
  {
    BvhExportWriter writer(dir / "none.bvh", model, 27.0, 2);
    writer.Add(std::nullopt);
    writer.Add(std::nullopt);
    EXPECT_THROW(writer.Commit(), Error);
  }
  EXPECT_THROW(BvhExportWriter(dir / "fps.bvh", model, 0.0, 2), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir));  // no output, no temporary
}

TEST(ExportTest, TrcWriterChecksTheAnnouncedRowCount) {
  const std::filesystem::path dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "export_test_trc";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  JointPositions p;
  for (int k = 0; k < kNumJoints; ++k) p[k] = Vec3(0.1 * k, 0.2, 1.5);
  {
    TrcWriter writer(dir / "a.trc", 30.0, 2, 5);
    writer.Add({5, p});
    EXPECT_THROW(writer.Commit(), Error);
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  TrcWriter writer(dir / "a.trc", 30.0, 2, 5);
  writer.Add({5, p});
  writer.Add({6, std::nullopt});
  EXPECT_THROW(writer.Add({7, p}), Error);
  writer.Commit();
  JointTable t;
  t.rows.push_back({5, p});
  t.rows.push_back({6, std::nullopt});
  WriteTrc(dir / "b.trc", t, 30.0);
  // Same bytes but for the file name on the first line.
  std::string a = Slurp(dir / "a.trc"), b = Slurp(dir / "b.trc");
  EXPECT_NE(a.find("\t30\t6\t2\n"), std::string::npos);  // starts at frame number 6 (1-based)
  a.replace(a.find("a.trc"), 5, "b.trc");
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace skelcap
