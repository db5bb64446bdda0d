#include "skelcap/synth/makehuman.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

const MakeHumanBody& Body() {
  static const MakeHumanBody body =
      LoadMakeHuman(std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "makehuman");
  return body;
}

TEST(MakeHumanTest, LoadsTheBodyGroupRigAndWeights) {
  const MakeHumanBody& b = Body();
  // The body group of hm08: 13380 vertices and 13378 quads.
  EXPECT_EQ(b.rest_vertices.size(), 13380u);
  EXPECT_EQ(b.triangles.size(), 2u * 13378u);
  EXPECT_EQ(b.bones.size(), 163u);
  EXPECT_EQ(b.bones[0].name, "root");
  EXPECT_EQ(b.bones[0].parent, -1);
  for (size_t i = 1; i < b.bones.size(); ++i) EXPECT_LT(b.bones[i].parent, static_cast<int>(i));
  ASSERT_EQ(b.weights.NumVertices(), 13380);
  for (int v = 0; v < b.weights.NumVertices(); ++v) {
    double sum = 0;
    for (int k = b.weights.begin[v]; k < b.weights.begin[v + 1]; ++k) sum += b.weights.weight[k];
    ASSERT_NEAR(sum, 1.0, 1e-12) << v;
  }
  for (const auto& t : b.triangles)
    for (int i : t) ASSERT_TRUE(i >= 0 && i < 13380);
}

TEST(MakeHumanTest, WorldAxesZUpMetresFacingMinusY) {
  const MakeHumanBody& b = Body();
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const Vec3& v : b.rest_vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double height = hi.z() - lo.z();
  EXPECT_GT(height, 1.5);  // a standing adult in metres, not decimetres
  EXPECT_LT(height, 1.9);
  EXPECT_GT(height, 2 * (hi.y() - lo.y()));  // z is the long axis
  // The left side (".L" bones) is +x; the toes point to -y (the body faces -y).
  EXPECT_GT(b.bones[b.Bone("upperarm01.L")].head.x(), 0.1);
  EXPECT_LT(b.bones[b.Bone("upperarm01.R")].head.x(), -0.1);
  EXPECT_LT(b.bones[b.Bone("toe3-1.L")].head.y(), b.bones[b.Bone("foot.L")].head.y() - 0.05);
  // Joints are symmetric in x.
  const Vec3 l = b.bones[b.Bone("lowerleg01.L")].head, r = b.bones[b.Bone("lowerleg01.R")].head;
  EXPECT_NEAR(l.x(), -r.x(), 1e-3);
  EXPECT_NEAR(l.z(), r.z(), 1e-3);
  // A chain is connected: the knee is the thigh's tail.
  EXPECT_LT((b.bones[b.Bone("upperleg02.L")].tail - l).norm(), 1e-12);
}

TEST(MakeHumanTest, TheSurfaceIsClosed) {
  // Every edge of the body group is shared by exactly two triangles.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : Body().triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], c = t[(k + 1) % 3];
      ++edges[{std::min(a, c), std::max(a, c)}];
    }
  int bad = 0;
  for (const auto& [e, n] : edges) bad += n != 2;
  EXPECT_EQ(bad, 0);
  // Counter-clockwise seen from outside: the signed volume is positive, and
  // that of a human body (about 0.06 m^3 for 1.67 m).
  double volume = 0;
  const auto& v = Body().rest_vertices;
  for (const auto& t : Body().triangles) volume += v[t[0]].dot(v[t[1]].cross(v[t[2]])) / 6.0;
  EXPECT_GT(volume, 0.03);
  EXPECT_LT(volume, 0.12);
}

TEST(MakeHumanTest, StretchSegmentLengthensOnlyThatSegment) {
  MakeHumanBody b = Body();
  const int ul1 = b.Bone("upperleg01.L"), ul2 = b.Bone("upperleg02.L"), ll = b.Bone("lowerleg01.L");
  const Vec3 hip = b.bones[ul1].head, knee = b.bones[ll].head;
  const Vec3 ankle = b.bones[b.Bone("foot.L")].head;
  const Vec3 r_knee = b.bones[b.Bone("lowerleg01.R")].head;
  StretchSegment(hip, knee, 1.25, {ul1, ul2}, {ll}, &b);
  EXPECT_NEAR((b.bones[ll].head - b.bones[ul1].head).norm(), 1.25 * (knee - hip).norm(), 1e-12);
  EXPECT_LT((b.bones[ul2].tail - b.bones[ll].head).norm(), 1e-12);
  // The shin keeps its length, the other leg does not move.
  EXPECT_NEAR((b.bones[b.Bone("foot.L")].head - b.bones[ll].head).norm(), (ankle - knee).norm(),
              1e-12);
  EXPECT_LT((b.bones[b.Bone("lowerleg01.R")].head - r_knee).norm(), 1e-15);
  EXPECT_THROW(StretchSegment(hip, hip, 1.1, {ul1}, {ll}, &b), Error);
}

TEST(MakeHumanTest, MissingFilesNameTheFile) {
  try {
    LoadMakeHuman("/nonexistent/makehuman");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("base.obj"), std::string::npos) << e.what();
  }
}

TEST(MakeHumanTest, MalformedRigIsAnErrorNamingTheFolder) {
  const auto src = std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "makehuman";
  const auto dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "makehuman_bad";
  std::filesystem::create_directories(dir);
  for (const char* f : {"base.obj", "default_weights.mhw"})
    std::filesystem::copy_file(src / f, dir / f, std::filesystem::copy_options::overwrite_existing);
  { std::ofstream(dir / "default.mhskel") << R"({"bones": {"root": 5}, "joints": {}})"; }
  try {
    LoadMakeHuman(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("makehuman_bad"), std::string::npos) << e.what();
  }
  { std::ofstream(dir / "default.mhskel") << "{ not json"; }
  try {
    LoadMakeHuman(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("default.mhskel"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skelcap
