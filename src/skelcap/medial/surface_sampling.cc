#include "skelcap/medial/surface_sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skelcap/core/error.h"

namespace skelcap {

void SurfaceSamplingOptions::Check() const {
  SKELCAP_REQUIRE(
      std::isfinite(spacing_m) && (spacing_m == 0.0 || (spacing_m >= 1e-3 && spacing_m <= 1.0)),
      "SurfaceSamplingOptions.spacing_m = " << spacing_m << " must be 0 (off) or in [0.001, 1] m");
  SKELCAP_REQUIRE(include_vertices || spacing_m > 0.0,
                  "SurfaceSamplingOptions: include_vertices is false and spacing_m is 0, so no "
                  "surface point would be produced");
}

namespace {

// Even-odd test of a point against a simple polygon.
bool InsidePolygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool inside = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = poly[j];
    const Vec2& b = poly[i];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double SquaredDistanceToPolygonBoundary(const std::vector<Vec2>& poly, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 ab = poly[i] - poly[j];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - poly[j]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (poly[j] + t * ab - p).squaredNorm());
  }
  return best;
}

}  // namespace

void SurfaceSampler::Sample(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                            std::vector<Vec3>* points) {
  options.Check();
  SKELCAP_CHECK(points != nullptr);
  points->clear();
  if (options.include_vertices)
    points->insert(points->end(), mesh.vertices.begin(), mesh.vertices.end());
  const double h = options.spacing_m;
  if (h <= 0.0) return;

  // Edges: each undirected edge of a closed oriented mesh appears once in each
  // direction, so sampling only a < b visits it once. (An open boundary edge
  // traversed b -> a only is skipped; hull meshes are closed.)
  for (const auto& face : mesh.faces) {
    const size_t n = face.size();
    for (size_t i = 0; i < n; ++i) {
      const int a = face[i];
      const int b = face[(i + 1) % n];
      if (a >= b) continue;
      const Vec3& pa = mesh.vertices[a];
      const Vec3& pb = mesh.vertices[b];
      const int steps = static_cast<int>(std::ceil((pb - pa).norm() / h));
      for (int k = 1; k < steps; ++k) points->push_back(pa + (pb - pa) * (double(k) / steps));
    }
  }

  // Interiors: a square grid in the face plane, aligned with the longest edge
  // so that strip-like cone faces are covered with few rejected nodes.
  const double min_d2 = 0.25 * h * h;
  for (const auto& face : mesh.faces) {
    const size_t n = face.size();
    if (n < 3) continue;
    Vec3 normal = Vec3::Zero();  // Newell's method: robust for any planar polygon
    int longest = 0;
    double longest2 = -1.0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3& p = mesh.vertices[face[i]];
      const Vec3& q = mesh.vertices[face[(i + 1) % n]];
      normal += p.cross(q);
      const double l2 = (q - p).squaredNorm();
      if (l2 > longest2) {
        longest2 = l2;
        longest = static_cast<int>(i);
      }
    }
    const double twice_area = normal.norm();
    if (twice_area <= 0.0 || longest2 <= 0.0) continue;
    // Faces smaller than one grid cell get no interior node at h/2 from the
    // boundary anyway.
    if (0.5 * twice_area < min_d2) continue;
    normal /= twice_area;
    const Vec3& origin = mesh.vertices[face[longest]];
    const Vec3 e1 = (mesh.vertices[face[(longest + 1) % n]] - origin).normalized();
    const Vec3 e2 = normal.cross(e1);
    face_2d_.resize(n);
    Vec2 lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
    Vec2 hi = -lo;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 d = mesh.vertices[face[i]] - origin;
      face_2d_[i] = Vec2(d.dot(e1), d.dot(e2));
      lo = lo.cwiseMin(face_2d_[i]);
      hi = hi.cwiseMax(face_2d_[i]);
    }
    // Grid nodes centred on the bounding box.
    const Vec2 centre = 0.5 * (lo + hi);
    const int ku = static_cast<int>(std::floor(0.5 * (hi.x() - lo.x()) / h));
    const int kv = static_cast<int>(std::floor(0.5 * (hi.y() - lo.y()) / h));
    for (int j = -kv; j <= kv; ++j) {
      for (int i = -ku; i <= ku; ++i) {
        const Vec2 q = centre + Vec2(i * h, j * h);
        if (!InsidePolygon(face_2d_, q)) continue;
        if (SquaredDistanceToPolygonBoundary(face_2d_, q) < min_d2) continue;
        points->push_back(origin + q.x() * e1 + q.y() * e2);
      }
    }
  }
}

}  // namespace skelcap
