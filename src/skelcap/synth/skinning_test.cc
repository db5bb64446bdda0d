#include "skelcap/synth/skinning.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace skelcap {
namespace {

const MakeHumanBody& Body() {
  static const MakeHumanBody body =
      LoadMakeHuman(std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "makehuman");
  return body;
}

double MaxDistance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

TEST(SkinningTest, RestPoseSkinsToTheRestMesh) {
  const MakeHumanBody& b = Body();
  std::vector<Vec3> posed;
  SkinLinearBlend(b.rest_vertices, b.weights, std::vector<Rigid3>(b.bones.size()), &posed);
  ASSERT_EQ(posed.size(), b.rest_vertices.size());
  EXPECT_LT(MaxDistance(posed, b.rest_vertices), 1e-14);
}

TEST(SkinningTest, OneRigidMotionOfAllBonesMovesTheMeshRigidly) {
  const MakeHumanBody& b = Body();
  const Rigid3 g(RotationFromRodrigues(Vec3(0.3, -0.2, 1.1)), Vec3(1, 2, 3));
  std::vector<Vec3> posed, want;
  SkinLinearBlend(b.rest_vertices, b.weights, std::vector<Rigid3>(b.bones.size(), g), &posed);
  for (const Vec3& v : b.rest_vertices) want.push_back(g * v);
  EXPECT_LT(MaxDistance(posed, want), 1e-12);
}

TEST(SkinningTest, ABoneMovesOnlyTheVerticesItWeights) {
  const MakeHumanBody& b = Body();
  const int bone = b.Bone("lowerarm01.L");
  std::vector<Rigid3> m(b.bones.size());
  m[bone].translation = Vec3(0, 0, 0.1);
  std::vector<Vec3> posed;
  SkinLinearBlend(b.rest_vertices, b.weights, m, &posed);
  int moved = 0;
  for (int v = 0; v < b.weights.NumVertices(); ++v) {
    double w = 0;
    for (int k = b.weights.begin[v]; k < b.weights.begin[v + 1]; ++k)
      if (b.weights.bone[k] == bone) w = b.weights.weight[k];
    // Translation blends linearly: the vertex rises by w * 0.1.
    ASSERT_NEAR(posed[v].z() - b.rest_vertices[v].z(), 0.1 * w, 1e-14) << v;
    moved += w > 0;
  }
  EXPECT_GT(moved, 100);
}

}  // namespace
}  // namespace skelcap
