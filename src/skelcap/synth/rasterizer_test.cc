#include "skelcap/synth/rasterizer.h"

#include <gtest/gtest.h>

#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "skelcap/core/error.h"
#include "skelcap/synth/test_meshes.h"

namespace skelcap {
namespace {

Camera IdealCamera(const Vec3& centre, const Vec3& target, double focal) {
  Camera cam;
  cam.name = "test";
  cam.width = 780;
  cam.height = 580;
  cam.fx = cam.fy = focal;
  cam.cx = 389.5;
  cam.cy = 289.5;
  const Vec3 forward = (target - centre).normalized();
  const Vec3 right = forward.cross(Vec3::UnitZ()).normalized();
  const Vec3 down = forward.cross(right);
  Mat3 r;
  r.row(0) = right.transpose();
  r.row(1) = down.transpose();
  r.row(2) = forward.transpose();
  cam.cam_from_world = Rigid3(r, -r * centre);
  return cam;
}

int CountNonZero(const RasterBuffers& b) { return cv::countNonZero(b.mask); }

// Area (pixels^2) of the image of a sphere under an ideal camera: the
// outline is the conic C = K^-T (c c^T - (|c|^2 - r^2) I) K^-1 of the cone
// tangent to the sphere (c = centre in camera coordinates); an ellipse with
// area pi |det C| / det(C_2x2)^(3/2).
double SphereImageArea(const Camera& cam, const Vec3& centre_in_world, double radius) {
  const Vec3 c = cam.cam_from_world * centre_in_world;
  const Mat3 q = c * c.transpose() - (c.squaredNorm() - radius * radius) * Mat3::Identity();
  const Mat3 k_inv = cam.K().inverse();
  const Mat3 conic = k_inv.transpose() * q * k_inv;
  const double det2 = conic.topLeftCorner<2, 2>().determinant();
  return std::numbers::pi * std::abs(conic.determinant()) / std::pow(det2, 1.5);
}

TEST(RasterizerTest, SphereCoversItsAnalyticEllipse) {
  const TestMesh sphere = MakeIcosphere(5);  // unit sphere, 20480 faces
  struct Case {
    Vec3 centre;
    double radius;
  };
  // Off-axis spheres make a real ellipse (elongated towards the image edge).
  const std::vector<Case> cases = {{Vec3(0, 0, 1), 0.5},
                                   {Vec3(0.8, 1.5, 0.3), 0.4},
                                   {Vec3(-1.2, -1.0, 1.8), 0.3},
                                   {Vec3(0.2, -0.4, 1.1), 0.15}};
  const Camera cam = IdealCamera(Vec3(5, 0.5, 1.6), Vec3(0, 0, 1), 600);
  RasterBuffers buffers;
  for (const Case& c : cases) {
    std::vector<Vec3> v;
    for (const Vec3& p : sphere.vertices) v.push_back(c.centre + c.radius * p);
    buffers.Reset(cam.width, cam.height);
    const RasterSummary s = RasterizeMesh(cam, v, sphere.triangles, RasterOptions{}, &buffers);
    const double expected = SphereImageArea(cam, c.centre, c.radius);
    const double got = CountNonZero(buffers);
    EXPECT_EQ(s.foreground_pixels, got);
    EXPECT_NEAR(got / expected, 1.0, 0.005)
        << "sphere at " << c.centre.transpose() << " r " << c.radius << ": " << got << " px vs "
        << expected << " px";
    // A closed surface is covered twice (front and back) per pixel.
    EXPECT_NEAR(static_cast<double>(s.fragments) / got, 2.0, 0.01);
  }
}

TEST(RasterizerTest, CubeCoversTheHullOfItsCorners) {
  const TestMesh cube = MakeCube();  // [-1, 1]^3, 12 triangles
  const Camera cam = IdealCamera(Vec3(4, 2.5, 2.2), Vec3(0, 0, 0.8), 500);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  RasterBuffers buffers;
  for (int trial = 0; trial < 8; ++trial) {
    const Mat3 r = RotationFromRodrigues(Vec3(u(rng), u(rng), u(rng)));
    const Vec3 t(0.3 * u(rng), 0.3 * u(rng), 0.8 + 0.2 * u(rng));
    const double half = 0.3 + 0.1 * u(rng);
    std::vector<Vec3> v;
    std::vector<cv::Point2f> corners;
    for (const Vec3& p : cube.vertices) {
      v.push_back(r * (half * p) + t);
      const Vec2 px = cam.ProjectIdeal(v.back());
      corners.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
    }
    std::vector<cv::Point2f> hull;
    cv::convexHull(corners, hull);
    const double expected = cv::contourArea(hull);
    buffers.Reset(cam.width, cam.height);
    RasterizeMesh(cam, v, cube.triangles, RasterOptions{}, &buffers);
    const double got = CountNonZero(buffers);
    EXPECT_NEAR(got / expected, 1.0, 0.005) << "trial " << trial;
  }
}

// A rectangle tiled by triangles whose vertices sit exactly on pixel centres
// (the hard case for a fill rule): every centre inside the rectangle is
// covered exactly once, whatever the triangle orientation.
TEST(RasterizerTest, SharedEdgesCoverEachPixelOnce) {
  const int w = 64, h = 48;
  // Outer corners off the pixel grid so that the rectangle boundary itself
  // never passes through a centre; inner vertices on integer centres, some
  // on half-integers, some random.
  std::vector<double> xs = {3.3, 7.0, 12.0, 12.5, 20.0, 31.0, 40.77};
  std::vector<double> ys = {2.6, 5.0, 9.5, 14.0, 22.0, 33.41};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.4, 0.4);
  std::vector<std::vector<Vec2>> grid(ys.size(), std::vector<Vec2>(xs.size()));
  for (size_t j = 0; j < ys.size(); ++j) {
    for (size_t i = 0; i < xs.size(); ++i) {
      grid[j][i] = Vec2(xs[i], ys[j]);
      const bool inner = i > 0 && j > 0 && i + 1 < xs.size() && j + 1 < ys.size();
      if (inner && (i + j) % 3 == 0) grid[j][i] += Vec2(jitter(rng), jitter(rng));
    }
  }
  cv::Mat1i count(h, w, 0);
  auto add = [&](const Vec2& a, const Vec2& b, const Vec2& c) {
    EXPECT_TRUE(
        RasterizeTriangle(a, b, c, w, h, [&](int col, int row, double w0, double w1, double w2) {
          ++count(row, col);
          EXPECT_NEAR(w0 + w1 + w2, 1.0, 1e-12);
          EXPECT_GE(std::min({w0, w1, w2}), -1e-12);
        }));
  };
  for (size_t j = 0; j + 1 < ys.size(); ++j) {
    for (size_t i = 0; i + 1 < xs.size(); ++i) {
      const Vec2 &a = grid[j][i], &b = grid[j][i + 1], &c = grid[j + 1][i + 1], &d = grid[j + 1][i];
      if ((i + j) % 2) {  // alternate diagonals and orientations
        add(a, b, c);
        add(d, c, a);
      } else {
        add(a, d, b);
        add(b, d, c);
      }
    }
  }
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const bool inside = col > 3.3 && col < 40.77 && row > 2.6 && row < 33.41;
      ASSERT_EQ(count(row, col), inside ? 1 : 0) << "pixel (" << col << ", " << row << ")";
    }
  }
}

TEST(RasterizerTest, FanAroundAPixelCentreCoversItOnce) {
  // Eight triangles meeting at the pixel centre (10, 10).
  const Vec2 centre(10, 10);
  cv::Mat1i count(20, 20, 0);
  for (int k = 0; k < 8; ++k) {
    const double a0 = k * std::numbers::pi / 4, a1 = (k + 1) * std::numbers::pi / 4;
    const Vec2 p0 = centre + 5.0 * Vec2(std::cos(a0), std::sin(a0));
    const Vec2 p1 = centre + 5.0 * Vec2(std::cos(a1), std::sin(a1));
    RasterizeTriangle(centre, p0, p1, 20, 20,
                      [&](int col, int row, double, double, double) { ++count(row, col); });
  }
  EXPECT_EQ(count(10, 10), 1);
  double max_count = 0;
  cv::minMaxLoc(count, nullptr, &max_count);
  EXPECT_EQ(max_count, 1);
}

TEST(RasterizerTest, ZBufferKeepsTheNearestSurface) {
  const Camera cam = IdealCamera(Vec3(0, -5, 1), Vec3(0, 0, 1), 500);
  // Two squares facing the camera (normal -y): far at y = 1, near at y = 0.
  auto square = [](double y, double half, double x0, std::vector<Vec3>* v,
                   std::vector<std::array<int, 3>>* t) {
    const int b = static_cast<int>(v->size());
    v->emplace_back(x0 - half, y, 1 - half);
    v->emplace_back(x0 + half, y, 1 - half);
    v->emplace_back(x0 + half, y, 1 + half);
    v->emplace_back(x0 - half, y, 1 + half);
    t->push_back({b, b + 1, b + 2});
    t->push_back({b, b + 2, b + 3});
  };
  for (int order = 0; order < 2; ++order) {
    std::vector<Vec3> v;
    std::vector<std::array<int, 3>> t;
    if (order == 0) {
      square(1.0, 0.5, 0.0, &v, &t);   // far, triangles 0-1
      square(0.0, 0.3, 0.25, &v, &t);  // near, triangles 2-3
    } else {
      square(0.0, 0.3, 0.25, &v, &t);  // near, triangles 0-1
      square(1.0, 0.5, 0.0, &v, &t);   // far, triangles 2-3
    }
    const int near_first = order == 0 ? 2 : 0;
    RasterBuffers b;
    b.Reset(cam.width, cam.height);
    RasterizeMesh(cam, v, t, RasterOptions{}, &b);
    const Vec2 both = cam.ProjectIdeal(Vec3(0.2, 0.0, 1.1));       // inside both
    const Vec2 far_only = cam.ProjectIdeal(Vec3(-0.4, 1.0, 0.7));  // only the far one
    const int r = static_cast<int>(std::lround(both.y())),
              c = static_cast<int>(std::lround(both.x()));
    EXPECT_TRUE(b.triangle(r, c) == near_first || b.triangle(r, c) == near_first + 1);
    // Depth of a point on the plane y = 0 seen through pixel (c, r).
    const Vec3 ray = cam.RayDirectionIdeal(Vec2(c, r));
    const double lambda = (0.0 - cam.Centre().y()) / ray.y();
    EXPECT_NEAR(b.depth(r, c), cam.Depth(cam.Centre() + lambda * ray), 1e-5);
    const int rf = static_cast<int>(std::lround(far_only.y())),
              cf = static_cast<int>(std::lround(far_only.x()));
    EXPECT_GE(b.triangle(rf, cf), 0);
    EXPECT_FALSE(b.triangle(rf, cf) == near_first || b.triangle(rf, cf) == near_first + 1);
    // Barycentrics reproduce the 3D point of the nearest triangle.
    const int id = b.triangle(r, c);
    const cv::Vec2f bc = b.barycentric(r, c);
    const Vec3 p = (1.0 - bc[0] - bc[1]) * v[t[id][0]] + bc[0] * v[t[id][1]] + bc[1] * v[t[id][2]];
    EXPECT_NEAR(cam.Depth(p), b.depth(r, c), 1e-5);
    EXPECT_LT((cam.ProjectIdeal(p) - Vec2(c, r)).norm(), 1e-3);
  }
}

TEST(RasterizerTest, DistortedSphereMatchesRayCasting) {
  Camera cam = IdealCamera(Vec3(4, 0.5, 1.6), Vec3(0, 0, 1), 550);
  cam.model = DistortionModel::kRadTan;
  cam.dist = {-0.25, 0.08, 0.001, -0.0015, 0, 0, 0, 0};
  const TestMesh sphere = MakeIcosphere(4);
  const Vec3 centre(0.6, 1.4, 0.9);  // off-axis, where distortion is strong
  const double radius = 0.45;
  std::vector<Vec3> v;
  for (const Vec3& p : sphere.vertices) v.push_back(centre + radius * p);
  RasterBuffers b;
  b.Reset(cam.width, cam.height);
  RasterizeMesh(cam, v, sphere.triangles, RasterOptions{}, &b);
  // Exact silhouette: the ray through the pixel passes within r of the
  // centre (shrunk by the inscribed mesh's deficit at level 4).
  int mismatches = 0, area = 0;
  const Vec3 o = cam.Centre();
  for (int row = 0; row < cam.height; ++row) {
    for (int col = 0; col < cam.width; ++col) {
      const Vec3 d = cam.RayDirection(Vec2(col, row));
      const double dist = (centre - o - d * d.dot(centre - o)).norm();
      const bool inside = dist < radius;
      area += inside;
      mismatches += inside != (b.mask(row, col) != 0);
    }
  }
  ASSERT_GT(area, 5000);
  EXPECT_LT(static_cast<double>(mismatches) / area, 0.005) << mismatches << " of " << area;
}

TEST(RasterizerTest, SkipsNearDegenerateAndOutsideTriangles) {
  const Camera cam = IdealCamera(Vec3(0, -5, 1), Vec3(0, 0, 1), 500);
  std::vector<Vec3> v = {{0, 0, 1},  {0.1, 0, 1},    {0, 0, 1.1},     // normal
                         {0, -5, 1}, {0.1, -4.9, 1}, {0, -4.9, 1.1},  // through the camera
                         {0, 0, 1},  {0.1, 0, 1},    {0.2, 0, 1}};    // degenerate (collinear)
  std::vector<std::array<int, 3>> t = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  RasterBuffers b;
  b.Reset(cam.width, cam.height);
  const RasterSummary s = RasterizeMesh(cam, v, t, RasterOptions{}, &b);
  EXPECT_EQ(s.triangles, 3);
  EXPECT_EQ(s.triangles_near, 1);
  EXPECT_EQ(s.triangles_drawn, 1);
  EXPECT_GT(s.foreground_pixels, 0);
  // A vertex beyond the guard band: nothing drawn, reported.
  EXPECT_FALSE(RasterizeTriangle(Vec2(0, 0), Vec2(1e7, 0), Vec2(0, 5), 10, 10,
                                 [](int, int, double, double, double) {}));
  t.push_back({0, 1, 99});
  EXPECT_THROW(RasterizeMesh(cam, v, t, RasterOptions{}, &b), Error);
  RasterBuffers small;
  small.Reset(10, 10);
  EXPECT_THROW(RasterizeMesh(cam, v, {}, RasterOptions{}, &small), Error);
  RasterOptions bad;
  bad.near_m = 0;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace skelcap
