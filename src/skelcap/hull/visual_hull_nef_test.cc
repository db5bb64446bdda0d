// Exactness of the visual hull against CGAL's exact cone intersection
// (Nef_polyhedron_3 with an exact kernel) on small convex scenes. The only
// CGAL Nef file of the project: Nef is slow to compile and to run.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>
#include <CGAL/convex_hull_3.h>
#include <gtest/gtest.h>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Nef = CGAL::Nef_polyhedron_3<K>;
using Polyhedron = CGAL::Polyhedron_3<K>;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;

// Exact convex polytope {x : a.x + d <= 0 for every plane} as a Nef polyhedron.
// Its vertices are the exact intersections of plane triples.
Nef ExactPolytope(const std::vector<K::Plane_3>& planes) {
  std::vector<K::Point_3> pts;
  const size_t m = planes.size();
  for (size_t a = 0; a < m; ++a)
    for (size_t b = a + 1; b < m; ++b)
      for (size_t c = b + 1; c < m; ++c) {
        const auto x = CGAL::intersection(planes[a], planes[b], planes[c]);
        if (!x) continue;
        const K::Point_3* p = boost::get<K::Point_3>(&*x);
        if (!p) continue;
        bool inside = true;
        for (size_t j = 0; j < m && inside; ++j)
          inside = planes[j].oriented_side(*p) != CGAL::ON_POSITIVE_SIDE;
        if (inside) pts.push_back(*p);
      }
  Polyhedron poly;
  CGAL::convex_hull_3(pts.begin(), pts.end(), poly);
  return Nef(poly);
}

// The same cone planes as the hull builds them (same doubles, exact here).
std::vector<K::Plane_3> ConePlanes(const Camera& cam, const Silhouette& sil) {
  std::vector<K::Plane_3> out;
  const Vec3 C = cam.Centre();
  for (const Contour& c : sil.contours) {
    const size_t n = c.points.size();
    for (size_t e = 0; e < n; ++e) {
      const Vec3 dp = cam.RayDirectionIdeal(c.points[e]);
      const Vec3 dq = cam.RayDirectionIdeal(c.points[(e + 1) % n]);
      const Vec3 nrm = dq.cross(dp).normalized();
      out.emplace_back(nrm.x(), nrm.y(), nrm.z(), -nrm.dot(C));
    }
  }
  return out;
}

double NefVolume(const Nef& nef) {
  SurfaceMesh sm;
  CGAL::convert_nef_polyhedron_to_polygon_mesh(nef, sm, /*triangulate_all_faces=*/true);
  K::FT six(0);
  const K::Point_3 o(0, 0, 0);
  for (auto f : sm.faces()) {
    std::vector<K::Point_3> p;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) p.push_back(sm.point(v));
    if (p.size() != 3) continue;
    six += CGAL::determinant(p[0] - o, p[1] - o, p[2] - o);
  }
  return CGAL::to_double(six) / 6.0;
}

double ExactHullVolume(const std::vector<Camera>& cams, const std::vector<Silhouette>& sils,
                       const Box3& box) {
  std::vector<K::Plane_3> box_planes;
  for (int a = 0; a < 3; ++a) {
    Vec3 n = Vec3::Zero();
    n[a] = -1;
    box_planes.emplace_back(n.x(), n.y(), n.z(), box.min[a]);
    n[a] = 1;
    box_planes.emplace_back(n.x(), n.y(), n.z(), -box.max[a]);
  }
  Nef hull = ExactPolytope(box_planes);
  for (size_t k = 0; k < cams.size(); ++k) {
    std::vector<K::Plane_3> planes = ConePlanes(cams[k], sils[k]);
    planes.insert(planes.end(), box_planes.begin(), box_planes.end());
    hull = hull * ExactPolytope(planes);
  }
  return NefVolume(hull);
}

struct Scene {
  const char* name;
  int cameras;
  unsigned seed;
  int shape;  // 0 cube, 1 octahedron, 2 sphere
};

class NefExactness : public ::testing::TestWithParam<Scene> {};

TEST_P(NefExactness, VolumeEqualsExactConeIntersection) {
  const Scene sc = GetParam();
  const Vec3 centre(0.05, 0.1, 1.0);
  const auto cams = hull_test::GeneralCameras(sc.cameras, centre, 3.0, sc.seed);
  std::vector<Silhouette> sils;
  for (const Camera& c : cams) {
    if (sc.shape == 0) sils.push_back(hull_test::ConvexSilhouette(c, hull_test::CubeVertices(centre, 0.4)));
    if (sc.shape == 1)
      sils.push_back(hull_test::ConvexSilhouette(c, hull_test::OctahedronVertices(centre, 0.5)));
    if (sc.shape == 2) sils.push_back(hull_test::SphereSilhouette(c, centre, 0.45, 16));
  }
  // Both methods (HullOptions::method).
  double exact = -1;
  for (HullMethod method : {HullMethod::kFaceByFace, HullMethod::kEpvh}) {
    SCOPED_TRACE(HullMethodName(method));
    HullOptions opt;
    opt.method = method;
    const HullResult r = ComputeVisualHull(cams, sils, opt);
    ASSERT_TRUE(r.ok()) << r.Report();
    if (exact < 0) exact = ExactHullVolume(cams, sils, r.box);
    EXPECT_NEAR(r.mesh.Volume(), exact, 1e-9 * exact) << sc.name << ": " << r.Report();
    EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, cams, sils), 1e-9);
    EXPECT_EQ(CheckClosedManifold(r.mesh), "");
  }
}

INSTANTIATE_TEST_SUITE_P(
    ConvexScenes, NefExactness,
    ::testing::Values(Scene{"cube3", 3, 21, 0}, Scene{"cube5", 5, 22, 0}, Scene{"cube8", 8, 23, 0},
                      Scene{"octahedron4", 4, 31, 1}, Scene{"octahedron6", 6, 32, 1},
                      Scene{"sphere3", 3, 41, 2}, Scene{"sphere6", 6, 42, 2}),
    [](const ::testing::TestParamInfo<Scene>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace skelcap
