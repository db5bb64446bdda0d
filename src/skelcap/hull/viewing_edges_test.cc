#include "skelcap/hull/viewing_edges.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <map>
#include <set>
#include <tuple>

#include "skelcap/core/error.h"
#include "skelcap/hull/hull_test_scenes.h"

namespace skelcap {
namespace {

using hull_test::GeneralCameras;

using Label = std::tuple<int, int, int>;  // camera, contour, edge
using Key = std::array<Label, 3>;          // a vertex: its three planes, sorted
Label L(const ConeFaceLabel& l) { return {l.camera, l.contour, l.edge}; }
Key MakeKey(Label a, Label b, Label c) {
  Key k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

// The face-by-face hull's edges on viewing rays: mesh edges whose two end
// vertices share two cone faces of one camera (two faces of one cone meet
// only along a viewing ray: contours never touch, the hull separates them),
// as unordered pairs of vertex keys, with the positions of their vertices.
struct RayEdges {
  std::set<std::pair<Key, Key>> edges;
  std::map<Key, Vec3> positions;
};
RayEdges MeshRayEdges(const HullMesh& mesh) {
  RayEdges out;
  auto key = [&](int v) {
    const auto& g = mesh.vertex_generators[v];
    return MakeKey(L(g[0]), L(g[1]), L(g[2]));
  };
  for (const auto& f : mesh.faces)
    for (size_t k = 0; k < f.size(); ++k) {
      const int u = f[k], v = f[(k + 1) % f.size()];
      const Key ku = key(u), kv = key(v);
      std::vector<Label> common;
      std::set_intersection(ku.begin(), ku.end(), kv.begin(), kv.end(), std::back_inserter(common));
      bool ray = false;
      for (size_t x = 0; x < common.size(); ++x)
        for (size_t y = x + 1; y < common.size(); ++y)
          ray = ray || (std::get<0>(common[x]) >= 0 && std::get<1>(common[x]) >= 0 &&
                        std::get<0>(common[x]) == std::get<0>(common[y]) &&
                        std::get<1>(common[y]) >= 0);
      if (!ray) continue;
      out.edges.insert(std::minmax(ku, kv));
      out.positions[ku] = mesh.vertices[u];
      out.positions[kv] = mesh.vertices[v];
    }
  return out;
}

// The viewing edges equal the face-by-face hull's edges on the rays: the same
// segments (vertex labels), the same end points bit for bit, no duplicate.
void ExpectSameAsFaceByFace(const std::vector<Camera>& cams, const std::vector<Silhouette>& sils,
                            const std::string& what) {
  SCOPED_TRACE(what);
  const HullResult hull = ComputeVisualHull(cams, sils);
  ASSERT_TRUE(hull.ok()) << hull.Report();
  const ViewingEdgesResult ve = ComputeViewingEdges(cams, sils);
  SCOPED_TRACE(ve.Report());
  if (getenv("HULL_VERBOSE")) printf("%s\n  %s\n  %s\n", what.c_str(), hull.Report().c_str(), ve.Report().c_str());
  ASSERT_EQ(ve.status, HullStatus::kOk);
  const RayEdges expected = MeshRayEdges(hull.mesh);
  std::set<std::pair<Key, Key>> got;
  int wrong_positions = 0, wrong_direction = 0;
  for (const ViewingEdge& e : ve.edges) {
    const Label in = L(e.face_in), out = L(e.face_out);
    EXPECT_EQ(e.face_in.camera, e.camera);
    EXPECT_EQ(e.face_out.camera, e.camera);
    EXPECT_EQ(e.face_in.contour, e.contour);
    const Key ks = MakeKey(in, out, L(e.start_label)), ke = MakeKey(in, out, L(e.end_label));
    EXPECT_TRUE(got.insert(std::minmax(ks, ke)).second) << "a viewing edge twice";
    auto ps = expected.positions.find(ks), pe = expected.positions.find(ke);
    if (ps == expected.positions.end() || pe == expected.positions.end()) continue;
    wrong_positions += ps->second != e.start || pe->second != e.end;
    // start is the end nearer the camera (exactly; up to rounding for the
    // ~1e-16 m edges of exact sliver faces, near-coincident planes).
    const Vec3 c = cams[e.camera].Centre();
    const double dl = (e.end - c).norm() - (e.start - c).norm();
    if (dl < -1e-12) {
      ++wrong_direction;
      printf("wrong direction: %.17g m\n", dl);
    }
  }
  EXPECT_EQ(wrong_positions, 0);
  EXPECT_EQ(wrong_direction, 0);
  EXPECT_EQ(got.size(), expected.edges.size());
  int missing = 0, extra = 0;
  for (const auto& e : expected.edges) missing += !got.count(e);
  for (const auto& e : got) extra += !expected.edges.count(e);
  EXPECT_EQ(missing, 0) << "hull edges on rays that are not viewing edges";
  EXPECT_EQ(extra, 0) << "viewing edges that are not hull edges";
  EXPECT_GT(ve.edges.size(), 0u);
  EXPECT_EQ(ve.num_coincident_pieces, 0);
}

TEST(ViewingEdges, CubeSeenByThreeToEightCamerasEqualTheHullsRayEdges) {
  for (int n = 3; n <= 8; ++n) {
    const auto sc = hull_test::CubeScene(n);
    ExpectSameAsFaceByFace(sc.cameras, sc.silhouettes, "cube, " + std::to_string(n) + " cameras");
  }
}

TEST(ViewingEdges, SpheresAndOctahedraEqualTheHullsRayEdges) {
  for (int n = 2; n <= 8; ++n) {
    const auto sphere = hull_test::SphereScene(n);
    ExpectSameAsFaceByFace(sphere.cameras, sphere.silhouettes, "sphere, " + std::to_string(n) + " cameras");
    const auto octa = hull_test::SphereScene(n, true);
    ExpectSameAsFaceByFace(octa.cameras, octa.silhouettes, "octahedron, " + std::to_string(n) + " cameras");
  }
}

TEST(ViewingEdges, SilhouetteWithAHoleAndTwoParts) {
  // The tunnel scene (hull_test::TunnelScene): a ray of the hole's contour and
  // rays that leave and re-enter a cone (several edges on one ray).
  std::vector<Camera> cams;
  std::vector<Silhouette> sils;
  hull_test::TunnelScene(&cams, &sils);
  ExpectSameAsFaceByFace(cams, sils, "tunnel");
  // Two spheres seen from above: every ray of one sphere's outline in one
  // camera meets both spheres' cones in the others.
  const auto two = hull_test::TwoSpheresScene();
  ExpectSameAsFaceByFace(two.cameras, two.silhouettes, "two spheres");
}

TEST(ViewingEdges, StandardWalkFramesEqualTheHullsRayEdges) {
  // The MakeHuman walk of `skelcap synth` (exact masks, 0.7 px contours).
  // HULL_VE_STEP=1 runs all 414 frames.
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  const int step = getenv("HULL_VE_STEP") ? atoi(getenv("HULL_VE_STEP")) : 92;
  for (int frame = 0; frame < walk.NumFrames(); frame += step) {
    const auto sc = walk.Frame(frame, 0.7);
    ExpectSameAsFaceByFace(sc.cameras, sc.silhouettes, "walk frame " + std::to_string(frame));
  }
}

TEST(ViewingEdges, EndPointsLieOnTheirPlanesAndInsideEverySilhouette) {
  const Vec3 centre(0.1, -0.2, 1.0);
  const auto cams = GeneralCameras(5, centre, 3.0, 15);
  std::vector<Silhouette> sils;
  for (const Camera& c : cams) sils.push_back(hull_test::SphereSilhouette(c, centre, 0.4, 30));
  const ViewingEdgesResult ve = ComputeViewingEdges(cams, sils);
  ASSERT_TRUE(ve.ok()) << ve.Report();
  ASSERT_GT(ve.edges.size(), 30u);
  for (const ViewingEdge& e : ve.edges) {
    // On the ray of its contour vertex.
    const Vec3 c = cams[e.camera].Centre();
    const Vec3 d = cams[e.camera].RayDirectionIdeal(sils[e.camera].contours[e.contour].points[e.vertex]);
    for (const Vec3& x : {e.start, e.end}) {
      EXPECT_LT(((x - c) - (x - c).dot(d) * d).norm(), 1e-9);
      EXPECT_GT((x - c).dot(d), 0);
    }
    // The end points lie on another camera's cone face (their third plane),
    // and the edge's middle projects inside every other silhouette.
    for (const ConeFaceLabel& l : {e.start_label, e.end_label}) {
      ASSERT_GE(l.camera, 0);
      ASSERT_NE(l.camera, e.camera);
    }
    const Vec3 mid = 0.5 * (e.start + e.end);
    for (size_t k = 0; k < cams.size(); ++k) {
      if (static_cast<int>(k) == e.camera) continue;
      const Vec2 p = cams[k].ProjectIdeal(mid);
      EXPECT_TRUE(Contains(sils[k], p)) << "camera " << k;
    }
  }
}

TEST(ViewingEdges, BadInputIsAnErrorAndDisjointSilhouettesGiveNoEdge) {
  const auto cams = GeneralCameras(3, Vec3(0, 0, 1), 3.0, 5);
  const std::vector<Silhouette> one{hull_test::SphereSilhouette(cams[0], Vec3(0, 0, 1), 0.3, 12)};
  EXPECT_THROW(ComputeViewingEdges({cams[0]}, one), Error);
  EXPECT_THROW(ComputeViewingEdges(cams, one), Error);
  HullOptions bad;
  bad.polar_bins = 0;
  std::vector<Silhouette> sils;
  for (const Camera& c : cams) sils.push_back(hull_test::SphereSilhouette(c, Vec3(0, 0, 1), 0.3, 12));
  EXPECT_THROW(ComputeViewingEdges(cams, sils, bad), Error);
  // A camera with an empty silhouette: no common volume.
  std::vector<Silhouette> empty = sils;
  empty[1].contours.clear();
  EXPECT_EQ(ComputeViewingEdges(cams, empty).status, HullStatus::kEmpty);
  // Each camera sees a sphere at a different place (visual_hull_test's
  // empty hull): every ray leaves some cone, no edge.
  std::vector<Silhouette> apart;
  apart.push_back(hull_test::SphereSilhouette(cams[0], Vec3(0.8, 0, 1), 0.2, 16));
  apart.push_back(hull_test::SphereSilhouette(cams[1], Vec3(-0.8, 0.5, 1), 0.2, 16));
  apart.push_back(hull_test::SphereSilhouette(cams[2], Vec3(0, -0.9, 1.5), 0.2, 16));
  const ViewingEdgesResult r = ComputeViewingEdges(cams, apart);
  EXPECT_EQ(r.status, HullStatus::kOk) << r.Report();
  EXPECT_EQ(r.edges.size(), 0u);
  EXPECT_EQ(r.num_rays, 48);
}

}  // namespace
}  // namespace skelcap
