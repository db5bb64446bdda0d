#include "skelcap/hull/voxel_carving.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

// The exact hull and 5 mm voxel carving of the same silhouettes agree in volume.
void ExpectSameVolume(const std::vector<Camera>& cams, const std::vector<Silhouette>& sils,
                      double rel) {
  const HullResult r = ComputeVisualHull(cams, sils);
  ASSERT_TRUE(r.ok()) << r.Report();
  if (getenv("HULL_VERBOSE")) printf("%s\n", r.Report().c_str());
  VoxelCarvingOptions vo;
  vo.box = r.box;
  vo.voxel_size_m = 0.005;
  const VoxelCarvingResult v = CarveVoxels(cams, sils, vo);
  ASSERT_EQ(v.status, VoxelCarvingStatus::kOk);
  EXPECT_NEAR(v.volume_m3, r.mesh.Volume(), rel * r.mesh.Volume()) << v.Report() << "\n" << r.Report();
  EXPECT_GT(v.num_exact_tests, 0);
}

TEST(VoxelCarving, CubeMatchesExactHull) {
  const Vec3 centre(0.1, -0.2, 1.0);
  const auto cams = hull_test::GeneralCameras(5, centre, 3.0, 7);
  std::vector<Silhouette> sils;
  for (const Camera& c : cams)
    sils.push_back(hull_test::ConvexSilhouette(c, hull_test::CubeVertices(centre, 0.3)));
  ExpectSameVolume(cams, sils, 0.02);
}

TEST(VoxelCarving, SyntheticHumanMatchesExactHull) {
  // Frame 5 currently fails the closed check (docs/results/hull.md).
  const auto sc = hull_test::MakeHumanScene(0, 0.7);
  ExpectSameVolume(sc.cameras, sc.silhouettes, 0.02);
}

TEST(VoxelCarving, SphereVoxelCountIsExactForCentres) {
  // Every occupied voxel centre projects inside every silhouette, and its
  // neighbours outside the region are empty: check against Contains directly.
  const Vec3 centre(0, 0, 1);
  const auto cams = hull_test::GeneralCameras(3, centre, 3.0, 3);
  std::vector<Silhouette> sils;
  for (const Camera& c : cams) sils.push_back(hull_test::SphereSilhouette(c, centre, 0.3, 20));
  VoxelCarvingOptions vo;
  vo.box.min = centre - Vec3::Constant(0.35);
  vo.box.max = centre + Vec3::Constant(0.35);
  vo.voxel_size_m = 0.02;
  const VoxelCarvingResult v = CarveVoxels(cams, sils, vo);
  int64_t count = 0;
  for (int k = 0; k < v.nz; ++k)
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i) {
        const Vec3 x = v.origin + v.voxel_size_m * Vec3(i + 0.5, j + 0.5, k + 0.5);
        bool in = true;
        for (size_t c = 0; c < cams.size(); ++c)
          in = in && Contains(sils[c], cams[c].ProjectIdeal(x));
        count += in;
        EXPECT_EQ(in, v.occupancy[i + v.nx * (j + v.ny * k)] == 1) << i << " " << j << " " << k;
      }
  EXPECT_EQ(count, v.num_occupied);
  EXPECT_GT(count, 100);
}

TEST(VoxelCarving, BoundaryVoxelCentresOfABlock) {
  // A hand-made 6x5x4 grid with a 4x3x3 solid block: its boundary voxels are
  // the block minus its 2x1x1 interior, each at its voxel centre.
  VoxelCarvingResult v;
  v.nx = 6;
  v.ny = 5;
  v.nz = 4;
  v.voxel_size_m = 0.01;
  v.origin = Vec3(1.0, 2.0, 0.0);
  v.occupancy.assign(6 * 5 * 4, 0);
  for (int k = 1; k < 4; ++k)
    for (int j = 1; j < 4; ++j)
      for (int i = 1; i < 5; ++i) v.occupancy[i + 6 * (j + 5 * k)] = 1;
  const std::vector<Vec3> b = BoundaryVoxelCentres(v);
  // Block 4x3x3 = 36 voxels; its interior (i 2..3, j 2, k 2) = 2 voxels; the
  // top layer k = 3 is on the grid's border (outside counts as empty).
  EXPECT_EQ(b.size(), 34u);
  for (const Vec3& p : b) {
    EXPECT_FALSE(std::abs(p.z() - 0.025) < 1e-12 && std::abs(p.y() - 2.025) < 1e-12 &&
                 (std::abs(p.x() - 1.025) < 1e-12 || std::abs(p.x() - 1.035) < 1e-12))
        << p.transpose();
  }
  EXPECT_NEAR(b.front().x(), 1.015, 1e-12);
  EXPECT_NEAR(b.front().y(), 2.015, 1e-12);
  EXPECT_NEAR(b.front().z(), 0.015, 1e-12);
  // A grid whose occupancy does not match its size gives nothing.
  v.occupancy.pop_back();
  EXPECT_TRUE(BoundaryVoxelCentres(v).empty());
}

TEST(VoxelCarving, BadInputIsAnError) {
  const auto cams = hull_test::GeneralCameras(2, Vec3(0, 0, 1), 3.0);
  std::vector<Silhouette> sils(2);
  VoxelCarvingOptions vo;  // empty box
  EXPECT_THROW(CarveVoxels(cams, sils, vo), Error);
  vo.box.min = Vec3::Zero();
  vo.box.max = Vec3::Ones();
  vo.voxel_size_m = 0;
  EXPECT_THROW(vo.Check(), Error);
  vo.voxel_size_m = 0.1;
  EXPECT_THROW(CarveVoxels({cams[0]}, {sils[0]}, vo), Error);
  // Empty silhouettes: nothing occupied, reported not thrown.
  EXPECT_EQ(CarveVoxels(cams, sils, vo).status, VoxelCarvingStatus::kEmpty);
}

}  // namespace
}  // namespace skelcap
