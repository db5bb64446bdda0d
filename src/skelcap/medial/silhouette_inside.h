// Inside test by the silhouettes (paper §3): a point is inside the visual
// hull when it lies in front of every camera and projects inside every
// camera's silhouette polygon. It needs no mesh, so it also serves frames
// whose exact hull mesh failed its closed/manifold check (the hull's vertices
// are still correct surface points there).
#pragma once

#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/medial/point_in_solid.h"

namespace skelcap {

class SilhouetteInsideTest final : public InsideTest {
 public:
  // cameras[i] sees silhouettes[i] (ideal pixels, core/polygon.h). Both are
  // copied. Throws skelcap::Error when the sizes differ or are empty.
  SilhouetteInsideTest(const std::vector<Camera>& cameras, const std::vector<Silhouette>& silhouettes);
  void Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const override;

 private:
  struct View {
    Camera camera;
    Silhouette silhouette;
    Vec2 min, max;  // bounding box of the silhouette
  };
  std::vector<View> views_;
};

}  // namespace skelcap
