// Issue #5's projection criterion on view-consistent silhouettes: when every
// silhouette is the exact projection of one solid, the exact visual hull
// projects exactly onto every silhouette (the solid lies inside the hull, and
// the hull inside every cone), so the rasterized projection of the hull must
// equal the rasterized silhouette polygon (IoU >= 0.999) in every camera.
//
// The solid: the CapsuleWalker stick figure (synth/test_meshes.h), 16 convex
// tessellated capsules walking, seen by the default 6-camera 780x580 ring. A
// camera's silhouette is the union of the convex hulls of each capsule's
// projected vertices, computed exactly (CGAL Boolean set operations on an
// exact kernel), then rounded to doubles (~1e-13 px). Pixel-traced masks of a
// mesh are not projections of one solid (each view rounds its outline to its
// own pixels), which is why the MakeHuman walk test accepts 0.98
// (visual_hull_test.cc).
#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_set_2.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Polygon = CGAL::Polygon_2<K>;
using PolygonSet = CGAL::Polygon_set_2<K>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<K>;

// Vertex sets of the connected parts of a triangle mesh (union-find).
std::vector<std::vector<int>> Parts(int num_vertices,
                                    const std::vector<std::array<int, 3>>& triangles) {
  std::vector<int> parent(static_cast<size_t>(num_vertices));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::vector<int> id(static_cast<size_t>(num_vertices), -1);
  std::vector<std::vector<int>> parts;
  for (int v = 0; v < num_vertices; ++v) {
    const int r = find(v);
    if (id[r] < 0) {
      id[r] = static_cast<int>(parts.size());
      parts.emplace_back();
    }
    parts[id[r]].push_back(v);
  }
  return parts;
}

Contour ToContour(const Polygon& p) {
  Contour c;
  for (auto it = p.vertices_begin(); it != p.vertices_end(); ++it)
    c.points.emplace_back(CGAL::to_double(it->x()), CGAL::to_double(it->y()));
  return c;
}

// The exact outline of the union of the parts' convex projections, with the
// core/polygon.h orientation (outer boundaries positive shoelace area).
Silhouette UnionSilhouette(const Camera& cam, const std::vector<Vec3>& verts,
                           const std::vector<std::vector<int>>& parts) {
  PolygonSet set;
  for (const auto& part : parts) {
    std::vector<Vec2> px;
    for (int v : part) px.push_back(cam.ProjectIdeal(verts[static_cast<size_t>(v)]));
    Polygon poly;
    for (const Vec2& p : hull_test::ConvexHull2(px)) poly.push_back(K::Point_2(p.x(), p.y()));
    if (poly.orientation() != CGAL::COUNTERCLOCKWISE) poly.reverse_orientation();
    set.join(poly);
  }
  std::vector<PolygonWithHoles> pieces;
  set.polygons_with_holes(std::back_inserter(pieces));
  Silhouette s;
  for (const PolygonWithHoles& pwh : pieces) {
    Contour outer = ToContour(pwh.outer_boundary());
    if (SignedArea(outer.points) < 0) std::reverse(outer.points.begin(), outer.points.end());
    s.contours.push_back(std::move(outer));
    for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) {
      Contour hole = ToContour(*h);
      hole.is_hole = true;
      if (SignedArea(hole.points) > 0) std::reverse(hole.points.begin(), hole.points.end());
      s.contours.push_back(std::move(hole));
    }
  }
  return s;
}

TEST(ConsistentSilhouettes, HullProjectsOntoEverySilhouetteOfAWalkingFigure) {
  CapsuleWalkerOptions wo;
  const CapsuleWalker walker(wo);
  CameraRigOptions ro;
  const std::vector<Camera> cameras = MakeCameraRing(ro, CaptureVolume());
  ASSERT_EQ(cameras.size(), 6u);
  int holes = 0;
  for (const int frame : {0, 13, 27, 41}) {
    std::vector<Vec3> verts;
    JointPositions joints;
    walker.Pose(frame % walker.NumFrames(), &verts, &joints);
    const auto parts = Parts(static_cast<int>(verts.size()), walker.Triangles());
    ASSERT_GE(parts.size(), 12u);
    std::vector<Silhouette> sils;
    int contour_vertices = 0;
    for (const Camera& cam : cameras) {
      sils.push_back(UnionSilhouette(cam, verts, parts));
      for (const Contour& c : sils.back().contours) {
        contour_vertices += static_cast<int>(c.points.size());
        holes += c.is_hole ? 1 : 0;
      }
    }
    const HullResult r = ComputeVisualHull(cameras, sils);
    SCOPED_TRACE("frame " + std::to_string(frame) + ": " + r.Report());
    if (getenv("HULL_VERBOSE"))
      printf("frame %d: %d contour vertices, %s\n", frame, contour_vertices, r.Report().c_str());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(CheckClosedManifold(r.mesh), "");
    EXPECT_LT(hull_test::MaxVertexPlaneDistance(r.mesh, cameras, sils), 1e-9);
    for (size_t k = 0; k < cameras.size(); ++k) {
      const double iou = hull_test::ProjectionIoU(r.mesh, cameras[k], sils[k]);
      if (getenv("HULL_VERBOSE")) printf("  camera %zu: IoU %.6f\n", k, iou);
      EXPECT_GE(iou, 0.999) << "camera " << k;
    }
  }
  // Arms and legs cross in some views: the union must have produced holes
  // (gaps between a limb and the body), which the hull has to reproduce.
  EXPECT_GT(holes, 0);
}

}  // namespace
}  // namespace skelcap
