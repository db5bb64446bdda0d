#include "skelcap/medial/hull_medial.h"

#include "skelcap/core/error.h"
#include "skelcap/medial/silhouette_inside.h"

namespace skelcap {

HullMedialResult ExtractHullMedial(const HullResult& hull, const std::vector<Camera>& cameras,
                                   const std::vector<Silhouette>& silhouettes,
                                   MedialAxisExtractor* extractor, SurfaceSampler* sampler,
                                   std::vector<Vec3>* surface_points, MedialPoints* out) {
  SKELCAP_CHECK(extractor != nullptr && sampler != nullptr && surface_points != nullptr &&
                out != nullptr);
  HullMedialResult r;
  out->clear();
  if (hull.ok()) {
    r.source = HullMedialSource::kMesh;
    r.summary = extractor->Extract(hull.mesh, out);
  } else if (hull.status == HullStatus::kFailed && !hull.mesh.vertices.empty()) {
    r.source = HullMedialSource::kSilhouettes;
    const SurfaceSamplingSummary sampling =
        sampler->Sample(hull.mesh, extractor->options().sampling, surface_points);
    const SilhouetteInsideTest inside(cameras, silhouettes);
    r.summary = extractor->Extract(*surface_points, inside, out);
    r.summary.sampling = sampling;
  }
  return r;
}

HullMedialResult ExtractHullMedial(const HullResult& hull, const std::vector<Camera>& cameras,
                                   const std::vector<Silhouette>& silhouettes,
                                   MedialAxisExtractor* extractor, MedialPoints* out) {
  SurfaceSampler sampler;
  std::vector<Vec3> surface_points;
  return ExtractHullMedial(hull, cameras, silhouettes, extractor, &sampler, &surface_points, out);
}

}  // namespace skelcap
