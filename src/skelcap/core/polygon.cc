#include "skelcap/core/polygon.h"

#include <algorithm>

#include "skelcap/core/camera.h"

namespace skelcap {

double SignedArea(const std::vector<Vec2>& polygon) {
  const size_t n = polygon.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    twice += polygon[j].x() * polygon[i].y() - polygon[i].x() * polygon[j].y();
  }
  return 0.5 * twice;
}

double Area(const Silhouette& silhouette) {
  double a = 0.0;
  for (const Contour& c : silhouette.contours) a += SignedArea(c.points);
  return a;
}

namespace {

// Calls f(x) for every edge of the silhouette's contours that crosses the
// horizontal line at height y (exactly one end above y), x where it crosses.
template <typename F>
void ForEachCrossing(const Silhouette& silhouette, double y, F&& f) {
  for (const Contour& c : silhouette.contours) {
    const auto& pts = c.points;
    const size_t n = pts.size();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const Vec2& a = pts[j];
      const Vec2& b = pts[i];
      if ((a.y() > y) != (b.y() > y)) f(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
  }
}

}  // namespace

bool Contains(const Silhouette& silhouette, const Vec2& p) {
  bool inside = false;
  ForEachCrossing(silhouette, p.y(), [&](double x) {
    if (p.x() < x) inside = !inside;
  });
  return inside;
}

void RowCrossings(const Silhouette& silhouette, double y, std::vector<double>* xs) {
  xs->clear();
  ForEachCrossing(silhouette, y, [xs](double x) { xs->push_back(x); });
  std::sort(xs->begin(), xs->end());
}

void FixOrientation(Silhouette* silhouette) {
  for (Contour& c : silhouette->contours) {
    const double a = SignedArea(c.points);
    if ((a < 0.0) != c.is_hole) std::reverse(c.points.begin(), c.points.end());
  }
}

Silhouette UndistortSilhouette(const Silhouette& silhouette, const Camera& camera) {
  Silhouette out = silhouette;
  if (!camera.HasDistortion()) return out;
  for (Contour& c : out.contours)
    for (Vec2& p : c.points) p = camera.Undistort(p);
  return out;
}

}  // namespace skelcap
