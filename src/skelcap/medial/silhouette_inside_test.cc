#include "skelcap/medial/silhouette_inside.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// A camera at `centre` looking at the origin (z up world).
Camera LookAt(const Vec3& centre) {
  Camera c;
  c.name = "cam";
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 500;
  c.cx = 320;
  c.cy = 240;
  const Vec3 z = (-centre).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R << x.transpose(), y.transpose(), z.transpose();
  c.cam_from_world = Rigid3(R, -R * centre);
  return c;
}

// The exact silhouette of an axis-aligned cube of half size h: the convex
// hull of its projected corners.
Silhouette CubeSilhouette(const Camera& c, double h) {
  std::vector<Vec2> pts;
  for (int i = 0; i < 8; ++i)
    pts.push_back(c.ProjectIdeal(Vec3(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h)));
  // Gift wrapping, kept positive-area (core/polygon.h).
  std::vector<Vec2> hull;
  size_t start = 0;
  for (size_t i = 1; i < pts.size(); ++i)
    if (pts[i].x() < pts[start].x()) start = i;
  size_t p = start;
  do {
    hull.push_back(pts[p]);
    size_t q = (p + 1) % pts.size();
    for (size_t r = 0; r < pts.size(); ++r) {
      const Vec2 a = pts[q] - pts[p], b = pts[r] - pts[p];
      if (a.x() * b.y() - a.y() * b.x() < 0) q = r;
    }
    p = q;
  } while (p != start && hull.size() <= pts.size());
  Silhouette s;
  s.contours.push_back({hull, false});
  FixOrientation(&s);
  return s;
}

TEST(SilhouetteInsideTest, PointsInsideACubeSeenByThreeCameras) {
  const std::vector<Camera> cams = {LookAt(Vec3(4, 0.5, 1)), LookAt(Vec3(-1, 4, 2)), LookAt(Vec3(0.3, -0.2, 5))};
  std::vector<Silhouette> sils;
  for (const Camera& c : cams) sils.push_back(CubeSilhouette(c, 0.5));
  const SilhouetteInsideTest test(cams, sils);
  const std::vector<Vec3> pts = {Vec3(0, 0, 0), Vec3(0.45, -0.45, 0.45), Vec3(0.6, 0, 0),
                                 Vec3(0, 0, 1.2), Vec3(3, 3, 3), Vec3(-40, 0, 0)};
  std::vector<uint8_t> in(pts.size());
  test.Classify(pts, in);
  EXPECT_EQ(in, (std::vector<uint8_t>{1, 1, 0, 0, 0, 0}));
}

TEST(SilhouetteInsideTest, PointsBehindACameraAreOutside) {
  const Camera c = LookAt(Vec3(0, -5, 0));
  Silhouette everything;
  everything.contours.push_back({{Vec2(-1e4, -1e4), Vec2(1e4, -1e4), Vec2(1e4, 1e4), Vec2(-1e4, 1e4)}, false});
  FixOrientation(&everything);
  const SilhouetteInsideTest test({c}, {everything});
  std::vector<Vec3> pts = {Vec3(0, 0, 0), Vec3(0, -6, 0)};
  std::vector<uint8_t> in(2);
  test.Classify(pts, in);
  EXPECT_EQ(in[0], 1);
  EXPECT_EQ(in[1], 0);
  EXPECT_THROW(SilhouetteInsideTest({c, c}, {everything}), Error);
}

}  // namespace
}  // namespace skelcap
