#include "skelcap/medial/hull_medial.h"

#include <gtest/gtest.h>

#include <vector>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/medial/silhouette_inside.h"

namespace skelcap {
namespace {

using hull_test::ConvexSilhouette;
using hull_test::CubeVertices;
using hull_test::GeneralCameras;

// A 40 cm box (flat enough to have a medial sheet with balls > 2 cm) seen by
// five cameras: its exact hull is closed.
struct BoxScene {
  std::vector<Camera> cameras;
  std::vector<Silhouette> silhouettes;
  HullResult hull;
};

BoxScene MakeBoxScene() {
  BoxScene s;
  const Vec3 centre(0, 0, 1);
  s.cameras = GeneralCameras(5, centre, 3.0);
  const std::vector<Vec3> cube = CubeVertices(centre, 0.2);
  for (const Camera& c : s.cameras) s.silhouettes.push_back(ConvexSilhouette(c, cube));
  s.hull = ComputeVisualHull(s.cameras, s.silhouettes);
  return s;
}

// Every point projects inside every silhouette (in front of every camera).
bool AllInsideSilhouettes(const MedialPoints& m, const BoxScene& s) {
  const SilhouetteInsideTest inside(s.cameras, s.silhouettes);
  std::vector<uint8_t> flags(m.size(), 0);
  inside.Classify(m.points, flags);
  for (uint8_t f : flags)
    if (!f) return false;
  return true;
}

TEST(HullMedial, AClosedHullUsesTheMeshInsideTest) {
  const BoxScene s = MakeBoxScene();
  ASSERT_TRUE(s.hull.ok()) << s.hull.message;
  MedialAxisExtractor extractor{MedialOptions{}};
  MedialPoints m;
  const HullMedialResult r = ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &m);
  EXPECT_EQ(r.source, HullMedialSource::kMesh);
  EXPECT_GT(m.size(), 0u);
  EXPECT_EQ(r.summary.num_kept, static_cast<int>(m.size()));
  EXPECT_TRUE(AllInsideSilhouettes(m, s));
  // The sampling's own summary comes with it (skelcap medial prints it).
  EXPECT_EQ(r.summary.sampling.points, r.summary.num_surface_points);
  EXPECT_GT(r.summary.sampling.points, 0);
}

TEST(HullMedial, AFailedMeshWithVerticesIsTestedAgainstTheSilhouettes) {
  BoxScene s = MakeBoxScene();
  ASSERT_TRUE(s.hull.ok()) << s.hull.message;
  MedialAxisExtractor extractor{MedialOptions{}};
  MedialPoints by_mesh, by_silhouettes;
  ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &by_mesh);
  // The same mesh declared failed (as when its closed check fails): its
  // vertices and samples still give the centres, judged by the silhouettes.
  s.hull.status = HullStatus::kFailed;
  const HullMedialResult r =
      ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &by_silhouettes);
  EXPECT_EQ(r.source, HullMedialSource::kSilhouettes);
  EXPECT_GT(by_silhouettes.size(), 0u);
  EXPECT_EQ(r.summary.sampling.points, r.summary.num_surface_points);
  EXPECT_GT(r.summary.sampling.points, 0);
  // The same surface points, so the same candidates; both inside tests are
  // exact for this hull, so the same points are kept, in the same order.
  EXPECT_EQ(by_silhouettes.points, by_mesh.points);
}

TEST(HullMedial, NoMeshGivesNothingAndClearsTheOutput) {
  BoxScene s = MakeBoxScene();
  MedialAxisExtractor extractor{MedialOptions{}};
  MedialPoints m;
  ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &m);
  ASSERT_GT(m.size(), 0u);
  s.hull.status = HullStatus::kFailed;
  s.hull.mesh = HullMesh{};
  const HullMedialResult r = ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &m);
  EXPECT_EQ(r.source, HullMedialSource::kNone);
  EXPECT_EQ(m.size(), 0u);
  s.hull.status = HullStatus::kEmpty;
  EXPECT_EQ(ExtractHullMedial(s.hull, s.cameras, s.silhouettes, &extractor, &m).source,
            HullMedialSource::kNone);
}

}  // namespace
}  // namespace skelcap
