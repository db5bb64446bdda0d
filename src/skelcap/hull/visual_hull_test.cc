#include "skelcap/hull/visual_hull.h"

#include <gtest/gtest.h>

#include <set>

#include "skelcap/core/error.h"
#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/voxel_carving.h"

namespace skelcap {
namespace {

using hull_test::GeneralCameras;

void ExpectGoodHull(const HullResult& r, const std::vector<Camera>& cams,
                    const std::vector<Silhouette>& sils, double min_iou = 0.999) {
  if (getenv("HULL_DEBUG") && !r.ok()) {
    int f1 = -1, f2 = -1, ea = -1, eb = -1;
    if (sscanf(r.message.c_str(), "edge %d->%d has no", &ea, &eb) == 2) {
      for (size_t f = 0; f < r.mesh.faces.size(); ++f) {
        const auto& fc = r.mesh.faces[f];
        for (size_t k = 0; k < fc.size(); ++k)
          if ((fc[k] == ea || fc[k] == eb)) { (f1 < 0 ? f1 : f2) = static_cast<int>(f); break; }
      }
      for (int v : {ea, eb}) {
        printf("v%d (%.12f %.12f %.12f):", v, r.mesh.vertices[v].x(), r.mesh.vertices[v].y(), r.mesh.vertices[v].z());
        for (const auto& g : r.mesh.vertex_generators[v]) printf(" %d/%d/%d", g.camera, g.contour, g.edge);
        printf("\n");
      }
      for (size_t f = 0; f < r.mesh.faces.size(); ++f) {
        const auto& fc = r.mesh.faces[f];
        bool has = false;
        for (int v : fc) has = has || v == ea || v == eb;
        if (!has) continue;
        const auto& l = r.mesh.face_labels[f];
        printf("face %zu: cam %d contour %d edge %d:", f, l.camera, l.contour, l.edge);
        for (int v : fc) printf(" %d", v);
        printf("\n");
      }
    }
    if (sscanf(r.message.c_str() + r.message.find("(faces"), "(faces %d and %d", &f1, &f2) == 2) {
      for (int f : {f1, f2}) {
        const auto& l = r.mesh.face_labels[f];
        printf("face %d: cam %d contour %d edge %d:", f, l.camera, l.contour, l.edge);
        for (int v : r.mesh.faces[f]) {
          printf(" %d[", v);
          for (const auto& g : r.mesh.vertex_generators[v]) printf("%d/%d/%d ", g.camera, g.contour, g.edge);
          printf("]");
        }
        printf("\n");
      }
    }
  }
  ASSERT_TRUE(r.ok()) << r.Report();
  if (getenv("HULL_VERBOSE")) printf("%s\n", r.Report().c_str());
  EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, cams, sils), 1e-9);
  for (size_t k = 0; k < cams.size(); ++k)
    EXPECT_GE(hull_test::ProjectionIoU(r.mesh, cams[k], sils[k]), min_iou) << "camera " << k;
}

TEST(VisualHull, CubeSeenByThreeToEightCameras) {
  for (int n = 3; n <= 8; ++n) {
    const auto sc = hull_test::CubeScene(n);
    const auto& cams = sc.cameras;
    const auto& sils = sc.silhouettes;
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
  for (int n = 2; n <= 8; ++n) {
    const auto sc = hull_test::SphereScene(n);
    const auto& cams = sc.cameras;
    const auto& sils = sc.silhouettes;
    const HullResult r = ComputeVisualHull(cams, sils);
    SCOPED_TRACE(r.Report());
    ExpectGoodHull(r, cams, sils);
  }
}
}  // namespace
}  // namespace skelcap
namespace skelcap {
namespace {

TEST(VisualHull, StandardWalkFramesAreClosedManifoldAndExact) {
  // The MakeHuman walk of `skelcap synth` (exact masks, 0.7 px contours):
  // closed, 2-manifold, outward hulls whose projection is the silhouette
  // polygon in every camera, and 5 mm voxel carving gives the same volume.
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  const int step = getenv("HULL_WALK_STEP") ? atoi(getenv("HULL_WALK_STEP")) : 46;
  int voxel_checks = 0;
  for (int frame = 0; frame < walk.NumFrames(); frame += step) {
    const double tol = getenv("HULL_WALK_TOL") ? atof(getenv("HULL_WALK_TOL")) : 0.7;
    const auto sc = walk.Frame(frame, tol);
    const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes);
    SCOPED_TRACE("frame " + std::to_string(frame) + ": " + r.Report());
    if (getenv("HULL_VERBOSE")) printf("frame %d: %s\n", frame, r.Report().c_str());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(CheckClosedManifold(r.mesh), "");
    EXPECT_GT(r.mesh.Volume(), 0.03);
    // 1e-8 m, not 1e-9: the hull moves contour vertices where two contours
    // touch by 1e-7 px (their planes by ~1e-9 m); the check uses the input points.
    EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, sc.cameras, sc.silhouettes), 1e-8);
    for (size_t k = 0; k < sc.cameras.size(); ++k) {
      const double iou = hull_test::ProjectionIoU(r.mesh, sc.cameras[k], sc.silhouettes[k]);
      if (getenv("HULL_VERBOSE")) printf("  camera %zu: IoU %.5f\n", k, iou);
      // The hull's projection is inside every silhouette; it is smaller where
      // other views cut in: the simplified (0.7 px) polygons of exact masks
      // are not exactly consistent between views. Measured 0.987-0.997
      // (docs/results/hull.md); exact projections (the convex scenes above)
      // give >= 0.999.
      EXPECT_GE(iou, 0.98) << "camera " << k;
    }
    if (frame % (3 * step) == 0) {
      // 5 mm voxels over the hull's bounding box (grown by 2 cm).
      VoxelCarvingOptions vo;
      vo.box.min = vo.box.max = r.mesh.vertices[0];
      for (const Vec3& v : r.mesh.vertices)
        vo.box.min = vo.box.min.cwiseMin(v), vo.box.max = vo.box.max.cwiseMax(v);
      vo.box.min.array() -= 0.02;
      vo.box.max.array() += 0.02;
      vo.voxel_size_m = 0.005;
      const VoxelCarvingResult v = CarveVoxels(sc.cameras, sc.silhouettes, vo);
      if (getenv("HULL_VERBOSE")) printf("  voxels: %.6f m^3\n", v.volume_m3);
      EXPECT_NEAR(v.volume_m3 / r.mesh.Volume(), 1.0, 0.02);
      ++voxel_checks;
    }
  }
  EXPECT_GE(voxel_checks, 2);
}

// Smallest distance from a contour vertex to the interior of another edge
// (another contour's, or a non-adjacent one of its own), over every camera.
double MinVertexToOtherEdgePx(const std::vector<Silhouette>& sils) {
  double best = 1e300;
  for (const Silhouette& s : sils)
    for (size_t c = 0; c < s.contours.size(); ++c)
      for (size_t i = 0; i < s.contours[c].points.size(); ++i) {
        const Vec2& v = s.contours[c].points[i];
        for (size_t d = 0; d < s.contours.size(); ++d) {
          const auto& q = s.contours[d].points;
          for (size_t j = 0; j < q.size(); ++j) {
            if (d == c && (j == i || (j + 1) % q.size() == i)) continue;
            const Vec2 a = q[j], ab = q[(j + 1) % q.size()] - a;
            const double t = ab.dot(v - a) / ab.squaredNorm();
            if (t <= 1e-6 || t >= 1 - 1e-6) continue;
            best = std::min(best, (a + t * ab - v).norm());
          }
        }
      }
  return best;
}

TEST(VisualHull, CoarseContourThroughTheCornerOfAHole) {
  // Walk frame 287 at 1.5 and 2 px: Douglas-Peucker makes camera 4's outer
  // boundary pass exactly through a corner of a 1x2 px hole (the corner is
  // the midpoint of the simplified edge). The rounded plane of that edge left
  // the corner outside it by ~1e-16 (the hole poking out of the silhouette),
  // and face 128 received crossing loops ("the loops of a face cross") until
  // the hull moved such vertices 1e-7 px off the edge (SeparateVerticesOnEdges).
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  for (double tol : {1.5, 2.0}) {
    // Plain Douglas-Peucker: the silhouette stage's default now keeps contours
    // from touching (SilhouetteOptions::keep_contours_disjoint), which removes
    // this contact from its output; the hull must still cope with it.
    const auto sc = walk.Frame(287, tol, /*keep_contours_disjoint=*/false);
    // The input really has the contact this test is about.
    ASSERT_LT(MinVertexToOtherEdgePx(sc.silhouettes), 1e-9) << tol << " px";
    const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes);
    SCOPED_TRACE(r.Report());
    ASSERT_TRUE(r.ok()) << tol << " px";
    EXPECT_EQ(CheckClosedManifold(r.mesh), "");
    EXPECT_GT(r.mesh.Volume(), 0.03);
    EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, sc.cameras, sc.silhouettes), 1e-8);
    for (size_t k = 0; k < sc.cameras.size(); ++k)
      EXPECT_GE(hull_test::ProjectionIoU(r.mesh, sc.cameras[k], sc.silhouettes[k]), 0.97)
          << "camera " << k;
  }
}

TEST(VisualHull, SyntheticHumanSixCameras) {
  // The CapsuleWalker stick figure of synth, rendered and traced.
  for (int frame : {0, 8, 16, 24, 32}) {
    const auto sc = hull_test::MakeHumanScene(frame, 0.7);
    const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes);
    SCOPED_TRACE(r.Report());
    // Pixel-traced, simplified silhouettes are not exactly consistent between
    // views (each is off the true outline by up to ~0.7 px), so the hull's
    // projection is slightly smaller than each silhouette: measured IoU
    // 0.996-0.998 (docs/results/hull.md), checked here at 0.99.
    ExpectGoodHull(r, sc.cameras, sc.silhouettes, 0.99);
    EXPECT_GT(r.mesh.Volume(), 0.02);
  }
}

TEST(VisualHull, FewerThanTwoCamerasIsAnError) {
  const auto cams = GeneralCameras(1, Vec3(0, 0, 1), 3.0);
  const std::vector<Silhouette> sils{hull_test::SphereSilhouette(cams[0], Vec3(0, 0, 1), 0.3, 12)};
  EXPECT_THROW(ComputeVisualHull(cams, sils), Error);
  EXPECT_THROW(ComputeVisualHull({}, {}), Error);
}

TEST(VisualHull, MismatchedSizesAndBadOptionsAreErrors) {
  const auto cams = GeneralCameras(2, Vec3(0, 0, 1), 3.0);
  const std::vector<Silhouette> one{hull_test::SphereSilhouette(cams[0], Vec3(0, 0, 1), 0.3, 12)};
  EXPECT_THROW(ComputeVisualHull(cams, one), Error);
  HullOptions o;
  o.near_plane_m = 0;
  EXPECT_THROW(o.Check(), Error);
  o = HullOptions();
  o.polar_bins = 0;
  EXPECT_THROW(o.Check(), Error);
  o = HullOptions();
  o.bounding_box.min = Vec3(0, 0, 0);
  o.bounding_box.max = Vec3(1, 0, 1);
  EXPECT_THROW(o.Check(), Error);
}

TEST(VisualHull, DisagreeingSilhouettesGiveEmpty) {
  // Each camera sees a sphere at a different place: no common volume.
  const auto cams = GeneralCameras(3, Vec3(0, 0, 1), 3.0, 5);
  std::vector<Silhouette> sils;
  sils.push_back(hull_test::SphereSilhouette(cams[0], Vec3(0.8, 0, 1), 0.2, 16));
  sils.push_back(hull_test::SphereSilhouette(cams[1], Vec3(-0.8, 0.5, 1), 0.2, 16));
  sils.push_back(hull_test::SphereSilhouette(cams[2], Vec3(0, -0.9, 1.5), 0.2, 16));
  const HullResult r = ComputeVisualHull(cams, sils);
  EXPECT_EQ(r.status, HullStatus::kEmpty) << r.Report();
  EXPECT_TRUE(r.mesh.empty());
  // An empty silhouette in one camera.
  sils[1].contours.clear();
  EXPECT_EQ(ComputeVisualHull(cams, sils).status, HullStatus::kEmpty);
}

TEST(VisualHull, TwoSpheresGiveTwoParts) {
  // Cameras high above so that the two spheres never overlap in any view.
  const auto sc = hull_test::TwoSpheresScene();
  const auto& cams = sc.cameras;
  const auto& sils = sc.silhouettes;
  const HullResult r = ComputeVisualHull(cams, sils);
  EXPECT_EQ(r.status, HullStatus::kSplit) << r.Report();
  EXPECT_EQ(r.num_parts, 2);
  EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  for (size_t k = 0; k < cams.size(); ++k)
    EXPECT_GE(hull_test::ProjectionIoU(r.mesh, cams[k], sils[k]), 0.998);
}

TEST(VisualHull, SilhouetteWithHoleGivesATunnel) {
  // A square ring seen along its axis by a camera (which also sees the hole),
  // and from the side by two others: the hull is a box with a square tunnel
  // (genus 1).
  std::vector<Camera> cams;
  std::vector<Silhouette> sils;
  hull_test::TunnelScene(&cams, &sils);
  const HullResult r = ComputeVisualHull(cams, sils);
  ASSERT_TRUE(r.ok()) << r.Report();
  EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  // Euler characteristic V - E + F = 2 - 2g = 0 for a torus (faces with
  // holes are already triangulated in the mesh).
  std::set<std::pair<int, int>> edges;
  for (const auto& f : r.mesh.faces)
    for (size_t k = 0; k < f.size(); ++k) edges.insert(std::minmax(f[k], f[(k + 1) % f.size()]));
  EXPECT_EQ(static_cast<long>(r.mesh.vertices.size()) - static_cast<long>(edges.size()) +
                static_cast<long>(r.mesh.faces.size()),
            0);
  for (size_t k = 0; k < cams.size(); ++k)
    EXPECT_GE(hull_test::ProjectionIoU(r.mesh, cams[k], sils[k]), 0.999) << k;
}

// The closed/2-manifold check on hand-made meshes: a cube passes (one
// part); two cubes count two parts; a missing face, a flipped face and two
// cubes sharing one corner are each reported.
HullMesh UnitCube(const Vec3& at, int first) {
  HullMesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(at + Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  // Outward (counter-clockwise seen from outside).
  const std::vector<std::vector<int>> faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                               {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto f : faces) {
    for (int& v : f) v += first;
    m.faces.push_back(f);
  }
  return m;
}
HullMesh Join(const HullMesh& a, const HullMesh& b, bool shift_b) {
  HullMesh m = a;
  const int off = shift_b ? static_cast<int>(a.vertices.size()) : 0;
  if (shift_b) m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) {
    for (int& v : f) v += off;
    m.faces.push_back(f);
  }
  return m;
}

TEST(CheckClosedManifold, CubesPassAndBrokenMeshesAreReported) {
  int parts = 0;
  EXPECT_EQ(CheckClosedManifold(UnitCube(Vec3::Zero(), 0), &parts), "");
  EXPECT_EQ(parts, 1);
  EXPECT_EQ(CheckClosedManifold(Join(UnitCube(Vec3::Zero(), 0), UnitCube(Vec3(3, 0, 0), 0), true),
                                &parts),
            "");
  EXPECT_EQ(parts, 2);
  HullMesh missing = UnitCube(Vec3::Zero(), 0);
  missing.faces.pop_back();
  EXPECT_NE(CheckClosedManifold(missing).find("no opposite edge"), std::string::npos);
  HullMesh flipped = UnitCube(Vec3::Zero(), 0);
  std::reverse(flipped.faces[2].begin(), flipped.faces[2].end());
  EXPECT_NE(CheckClosedManifold(flipped).find("twice in the same direction"), std::string::npos);
  // Second cube at (1, 1, 1): its vertex 0 is the first cube's vertex 7.
  HullMesh corner = UnitCube(Vec3::Zero(), 0);
  HullMesh second = UnitCube(Vec3(1, 1, 1), 0);
  for (int k = 1; k < 8; ++k) corner.vertices.push_back(second.vertices[k]);
  for (auto f : second.faces) {
    for (int& v : f) v = v == 0 ? 7 : v + 7;
    corner.faces.push_back(f);
  }
  EXPECT_NE(CheckClosedManifold(corner).find("separate fans"), std::string::npos);
  HullMesh degenerate = UnitCube(Vec3::Zero(), 0);
  degenerate.faces[0] = {0, 2};
  EXPECT_NE(CheckClosedManifold(degenerate).find("has 2 vertices"), std::string::npos);
}

}  // namespace
}  // namespace skelcap
