// Real silhouettes that once crashed the hull: frame 170 of the standard
// walk with its silhouettes computed from the colour images (Horprasert,
// the session-5 defaults), written as masks by `skelcap silhouettes
// --compute --frames 170:171` into testdata/colour_walk_170 (6 cameras,
// 780x580, calibration of the synthetic walk). Two vertices of one face's
// loops land on the same rounded 2D point of its plane, so the face's
// constrained triangulation got a constraint from a vertex to itself and
// CGAL's walk segfaulted inside ComputeVisualHull (`skelcap track
// --silhouettes.use_masks false` died on that frame). The hull must return:
// a closed mesh, or a failure that says why.
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/silhouette/silhouette_extractor.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

TEST(DegenerateFrameTest, CoincidentFaceVerticesAreReportedNotACrash) {
  const Capture capture = Capture::Open(fs::path(__FILE__).parent_path() / "testdata" / "colour_walk_170");
  ASSERT_EQ(capture.num_cameras(), 6);
  std::vector<Silhouette> silhouettes;
  for (int c = 0; c < capture.num_cameras(); ++c) {
    SilhouetteResult r;
    SilhouetteFromMask(capture.Mask(0, c), SilhouetteOptions{}, &r);
    ASSERT_FALSE(r.silhouette.contours.empty()) << "camera " << c;
    silhouettes.push_back(r.silhouette);
  }
  const HullResult hull = ComputeVisualHull(capture.cameras(), silhouettes);
  if (hull.status == HullStatus::kOk || hull.status == HullStatus::kSplit) {
    EXPECT_EQ(CheckClosedManifold(hull.mesh), "");
  } else {
    ASSERT_EQ(hull.status, HullStatus::kFailed) << hull.message;
    EXPECT_NE(hull.message.find("plane"), std::string::npos) << hull.message;
  }
  // The cones still meet: the (possibly broken) mesh has the body's volume.
  EXPECT_GT(hull.mesh.Volume(), 0.05);
  EXPECT_LT(hull.mesh.Volume(), 0.12);
}

}  // namespace
}  // namespace skelcap
