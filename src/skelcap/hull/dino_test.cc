// The Middlebury dino (16 real views, data/dino): a closed hull from real
// silhouettes, and the picture docs/images/hull_dino.png (written to the test
// folder; copied by hand).
#include <gtest/gtest.h>

#include <filesystem>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/hull/voxel_carving.h"

namespace skelcap {
namespace {

const std::filesystem::path kDino = std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "dino";

void CheckDino(bool good_only, bool render) {
  // 1.5 px simplification keeps the test short (~9000 contour vertices at 0.7 px).
  const auto sc = hull_test::LoadDino(kDino, good_only, 1.5);
  ASSERT_EQ(sc.cameras.size(), good_only ? 15u : 16u);
  const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes);
  if (getenv("HULL_VERBOSE")) printf("%s (%d contour vertices)\n", r.Report().c_str(), sc.contour_vertices);
  ASSERT_TRUE(r.ok()) << r.Report();
  EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, sc.cameras, sc.silhouettes), 1e-9);
  // The dino's tight box (README) is inside the hull's box; the hull is a
  // bit larger than the dino (dilate 10 > erode 7) but not much.
  const Vec3 lo(-0.061897, -0.018874, -0.057845), hi(0.010897, 0.068227, 0.015495);
  Vec3 mn = r.mesh.vertices[0], mx = mn;
  for (const Vec3& v : r.mesh.vertices) mn = mn.cwiseMin(v), mx = mx.cwiseMax(v);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(mn[a], lo[a] + 0.004) << a;
    EXPECT_GT(mx[a], hi[a] - 0.004) << a;
    EXPECT_GT(mn[a], lo[a] - 0.02) << a;
    EXPECT_LT(mx[a], hi[a] + 0.02) << a;
  }
  double worst_iou = 1;
  for (size_t k = 0; k < sc.cameras.size(); ++k)
    worst_iou = std::min(worst_iou, hull_test::ProjectionIoU(r.mesh, sc.cameras[k], sc.silhouettes[k]));
  // Real silhouettes disagree a little: the hull's projection is inside each
  // silhouette and covers most of it.
  EXPECT_GT(worst_iou, 0.9);
  // Voxel carving at 1 mm (the dino is 7 cm) agrees.
  VoxelCarvingOptions vo;
  vo.box = r.box;
  vo.voxel_size_m = 0.001;
  const VoxelCarvingResult v = CarveVoxels(sc.cameras, sc.silhouettes, vo);
  EXPECT_NEAR(v.volume_m3, r.mesh.Volume(), 0.05 * r.mesh.Volume()) << v.Report();
  if (render) {
    std::filesystem::create_directories(SKELCAP_TEST_TMP_DIR);
    Camera view = sc.cameras[0];
    view.width = 640;
    view.height = 480;
    cv::imwrite(std::string(SKELCAP_TEST_TMP_DIR) + "/hull_dino.png",
                hull_test::RenderFlat(r.mesh, view));
    WritePly(std::string(SKELCAP_TEST_TMP_DIR) + "/hull_dino.ply", r.mesh);
  }
}

TEST(Dino, GoodViewsGiveAClosedHull) { CheckDino(true, true); }
TEST(Dino, AllSixteenViewsGiveAClosedHull) { CheckDino(false, false); }

}  // namespace
}  // namespace skelcap
