// The medial points of one frame's visual hull, the way `skelcap track`,
// `skelcap medial` and the tests compute them (paper §3):
//  - a closed hull (HullResult::ok()): MedialAxisExtractor::Extract on the
//    mesh, with the exact mesh inside test;
//  - a mesh that failed its closed/manifold check but has vertices: a ray
//    parity test on it cannot be trusted, but its vertices are still exact
//    surface points, so its surface samples are triangulated and the Voronoi
//    centres are tested against the silhouettes (silhouette_inside.h);
//  - otherwise (no mesh): nothing; the caller decides (track carves voxels).
#pragma once

#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/surface_sampling.h"

namespace skelcap {

enum class HullMedialSource {
  kNone,         // no usable mesh: *out cleared, summary default
  kMesh,         // closed hull, mesh inside test
  kSilhouettes,  // failed mesh's surface points, silhouette inside test
};

struct HullMedialResult {
  HullMedialSource source = HullMedialSource::kNone;
  MedialSummary summary;
};

// cameras[i] sees silhouettes[i] (ideal pixels, the ones the hull was
// computed from). `sampler` and `surface_points` are reused buffers (the
// extractor's options.sampling is used). Replaces *out.
HullMedialResult ExtractHullMedial(const HullResult& hull, const std::vector<Camera>& cameras,
                                   const std::vector<Silhouette>& silhouettes,
                                   MedialAxisExtractor* extractor, SurfaceSampler* sampler,
                                   std::vector<Vec3>* surface_points, MedialPoints* out);

// The same with buffers of its own (tests, one-off tools).
HullMedialResult ExtractHullMedial(const HullResult& hull, const std::vector<Camera>& cameras,
                                   const std::vector<Silhouette>& silhouettes,
                                   MedialAxisExtractor* extractor, MedialPoints* out);

}  // namespace skelcap
