#include "skelcap/hull/visual_hull.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/hull/hull_test_scenes.h"

namespace skelcap {
namespace {

using hull_test::ConvexSilhouette;
using hull_test::CubeVertices;
using hull_test::GeneralCameras;

void ExpectGoodHull(const HullResult& r, const std::vector<Camera>& cams,
                    const std::vector<Silhouette>& sils, double min_iou = 0.999) {
  ASSERT_TRUE(r.ok()) << r.Report();
  if (getenv("HULL_VERBOSE")) printf("%s\n", r.Report().c_str());
  EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, cams, sils), 1e-9);
  for (size_t k = 0; k < cams.size(); ++k)
    EXPECT_GE(hull_test::ProjectionIoU(r.mesh, cams[k], sils[k]), min_iou) << "camera " << k;
}

TEST(VisualHull, CubeSeenByThreeToEightCameras) {
  const Vec3 centre(0.1, -0.2, 1.0);
  const auto cube = CubeVertices(centre, 0.4);
  for (int n = 3; n <= 8; ++n) {
    const auto cams = GeneralCameras(n, centre, 3.0, 10 + n);
    std::vector<Silhouette> sils;
    for (const Camera& c : cams) sils.push_back(ConvexSilhouette(c, cube));
    const HullResult r = ComputeVisualHull(cams, sils);
    SCOPED_TRACE(r.Report());
    ExpectGoodHull(r, cams, sils);
    EXPECT_EQ(r.num_parts, 1);
    // The hull contains the cube and is bounded by the box.
    EXPECT_GE(r.mesh.Volume(), 0.8 * 0.8 * 0.8 * (1 - 1e-9));
  }
}

}  // namespace
}  // namespace skelcap
namespace skelcap {
namespace {
TEST(VisualHull, PolygonizedSphere) {
  const Vec3 centre(0.0, 0.1, 1.2);
  for (int n = 2; n <= 8; ++n) {
    const auto cams = GeneralCameras(n, centre, 3.0, 100 + n);
    std::vector<Silhouette> sils;
    for (const Camera& c : cams) sils.push_back(hull_test::SphereSilhouette(c, centre, 0.5, 24));
    const HullResult r = ComputeVisualHull(cams, sils);
    SCOPED_TRACE(r.Report());
    ExpectGoodHull(r, cams, sils);
  }
}
}  // namespace
}  // namespace skelcap
