#include "skelcap/medial/silhouette_inside.h"

#include "skelcap/core/error.h"

namespace skelcap {

SilhouetteInsideTest::SilhouetteInsideTest(const std::vector<Camera>& cameras,
                                           const std::vector<Silhouette>& silhouettes) {
  SKELCAP_REQUIRE(!cameras.empty() && cameras.size() == silhouettes.size(),
                  "silhouette inside test: " << cameras.size() << " cameras but " << silhouettes.size()
                                             << " silhouettes");
  for (size_t i = 0; i < cameras.size(); ++i) {
    View v{cameras[i], silhouettes[i], Vec2::Constant(1e300), Vec2::Constant(-1e300)};
    for (const Contour& c : v.silhouette.contours)
      for (const Vec2& p : c.points) {
        v.min = v.min.cwiseMin(p);
        v.max = v.max.cwiseMax(p);
      }
    views_.push_back(std::move(v));
  }
}

void SilhouetteInsideTest::Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const {
  SKELCAP_CHECK(points.size() == inside.size());
  for (size_t i = 0; i < points.size(); ++i) {
    uint8_t in = 1;
    for (const View& v : views_) {
      if (v.camera.Depth(points[i]) <= 0.0) {
        in = 0;
        break;
      }
      const Vec2 p = v.camera.ProjectIdeal(points[i]);
      if ((p.array() < v.min.array()).any() || (p.array() > v.max.array()).any() ||
          !Contains(v.silhouette, p)) {
        in = 0;
        break;
      }
    }
    inside[i] = in;
  }
}

}  // namespace skelcap
