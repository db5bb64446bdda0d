// Test scenes for the hull stage (header only; used by the hull tests and the
// benchmark, not by the library): cameras around a target, exact polygonal
// silhouettes of convex solids (cube, octahedron, polygonized sphere), the
// CapsuleWalker stick figure rendered and traced into silhouettes, and the
// checks every hull must pass (vertex on planes, projection IoU).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"
#include "skelcap/synth/rasterizer.h"

namespace skelcap::hull_test {

// A pinhole camera at `centre` looking at `target` (world z up; image y down).
inline Camera LookAt(const Vec3& centre, const Vec3& target, int width = 780, int height = 580,
                     double f = 700.0, double roll = 0.0) {
  Camera cam;
  cam.name = "cam";
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = f;
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  const Vec3 z = (target - centre).normalized();
  Vec3 up = Vec3::UnitZ();
  if (std::abs(z.dot(up)) > 0.99) up = Vec3::UnitX();
  Vec3 x = z.cross(up).normalized();  // right
  Vec3 y = z.cross(x);                // down
  const Vec3 xr = std::cos(roll) * x + std::sin(roll) * y;
  const Vec3 yr = z.cross(xr);
  Mat3 r;
  r.row(0) = xr;
  r.row(1) = yr;
  r.row(2) = z;
  cam.cam_from_world = Rigid3(r, -r * centre);
  return cam;
}

// n cameras in general position on a sphere of `radius` around `target`
// (deterministic: seed), heights in [-0.6, 0.8] radius, random roll.
inline std::vector<Camera> GeneralCameras(int n, const Vec3& target, double radius,
                                          unsigned seed = 1, double f = 700.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * M_PI * (i + 0.35 * u(rng)) / n;
    const double el = -0.5 + 1.2 * u(rng);
    const Vec3 c = target + radius * Vec3(std::cos(az) * std::cos(el),
                                          std::sin(az) * std::cos(el), std::sin(el));
    cams.push_back(LookAt(c, target + 0.05 * radius * Vec3(u(rng) - 0.5, u(rng) - 0.5, 0), 780,
                          580, f, 0.4 * (u(rng) - 0.5)));
    cams.back().name = "cam" + std::to_string(i);
  }
  return cams;
}

// Convex hull (Andrew's monotone chain) with positive shoelace area.
inline std::vector<Vec2> ConvexHull2(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Vec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  if (SignedArea(h) < 0) std::reverse(h.begin(), h.end());
  return h;
}

// Silhouette of the convex hull of `points` (exact projection of a convex solid).
inline Silhouette ConvexSilhouette(const Camera& cam, const std::vector<Vec3>& points) {
  std::vector<Vec2> px;
  for (const Vec3& x : points) px.push_back(cam.ProjectIdeal(x));
  Silhouette s;
  s.contours.push_back({ConvexHull2(px), false});
  return s;
}

inline std::vector<Vec3> CubeVertices(const Vec3& centre, double half) {
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i)
    v.push_back(centre + half * Vec3(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1));
  return v;
}
inline std::vector<Vec3> OctahedronVertices(const Vec3& centre, double r) {
  std::vector<Vec3> v;
  for (int a = 0; a < 3; ++a)
    for (int s = -1; s <= 1; s += 2) {
      Vec3 d = Vec3::Zero();
      d[a] = s * r;
      v.push_back(centre + d);
    }
  return v;
}

// The exact outline of a sphere in `cam`, polygonized with n vertices on it.
inline Silhouette SphereSilhouette(const Camera& cam, const Vec3& centre, double r, int n) {
  const Vec3 C = cam.Centre();
  const Vec3 w = (centre - C).normalized();
  const double dist = (centre - C).norm();
  const double sa = r / dist, ca = std::sqrt(1 - sa * sa);
  Vec3 u = w.cross(Vec3::UnitZ());
  if (u.norm() < 1e-6) u = w.cross(Vec3::UnitX());
  u.normalize();
  const Vec3 v = w.cross(u);
  std::vector<Vec2> px;
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * M_PI * k / n;
    const Vec3 d = ca * w + sa * (std::cos(phi) * u + std::sin(phi) * v);
    px.push_back(cam.ProjectIdeal(C + dist * d));
  }
  if (SignedArea(px) < 0) std::reverse(px.begin(), px.end());
  Silhouette s;
  s.contours.push_back({px, false});
  return s;
}

// Largest distance of a hull vertex to the planes of its three generating cone
// faces (metres); box and near-plane generators are skipped.
inline double MaxVertexPlaneDistance(const HullMesh& mesh, const std::vector<Camera>& cams,
                                     const std::vector<Silhouette>& sils) {
  double worst = 0;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (const ConeFaceLabel& l : mesh.vertex_generators[v]) {
      if (l.camera < 0 || l.contour < 0) continue;
      const auto& pts = sils[l.camera].contours[l.contour].points;
      const Vec3 dp = cams[l.camera].RayDirectionIdeal(pts[l.edge]);
      const Vec3 dq = cams[l.camera].RayDirectionIdeal(pts[(l.edge + 1) % pts.size()]);
      const Vec3 n = dp.cross(dq).normalized();
      worst = std::max(worst, std::abs(n.dot(mesh.vertices[v] - cams[l.camera].Centre())));
    }
  }
  return worst;
}

// Pixel-centre rasterization of the hull's projection and of the silhouette in
// `cam`; returns intersection over union.
inline double ProjectionIoU(const HullMesh& mesh, const Camera& cam, const Silhouette& sil) {
  cv::Mat1b a(cam.height, cam.width, uchar(0)), b(cam.height, cam.width, uchar(0));
  std::vector<Vec2> px(mesh.vertices.size());
  for (size_t i = 0; i < px.size(); ++i) px[i] = cam.ProjectIdeal(mesh.vertices[i]);
  for (const auto& t : mesh.Triangles())
    RasterizeTriangle(px[t[0]], px[t[1]], px[t[2]], cam.width, cam.height,
                      [&](int c, int r, double, double, double) { a(r, c) = 255; });
  // The silhouette by the exact even-odd rule at pixel centres, row by row.
  for (int r = 0; r < cam.height; ++r) {
    std::vector<double> xs;
    for (const Contour& c : sil.contours) {
      const size_t n = c.points.size();
      for (size_t i = 0, j = n - 1; i < n; j = i++) {
        const Vec2& p = c.points[j];
        const Vec2& q = c.points[i];
        if ((p.y() > r) != (q.y() > r))
          xs.push_back(p.x() + (r - p.y()) * (q.x() - p.x()) / (q.y() - p.y()));
      }
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k])));
      const int c1 = std::min(cam.width - 1, static_cast<int>(std::floor(xs[k + 1])));
      for (int c = c0; c <= c1; ++c)
        if (c > xs[k] && c < xs[k + 1]) b(r, c) = 255;
    }
  }
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

}  // namespace skelcap::hull_test
