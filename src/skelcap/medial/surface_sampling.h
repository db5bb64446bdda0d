// Surface points of a hull for the medial-axis stage (paper §3, step 1): the
// hull's vertices, plus an optional uniform resampling of its faces so that
// long cone faces (a few vertices, many centimetres apart) are sampled densely
// enough for their Voronoi centres to approximate the medial axis. The paper
// used about 2000 surface points per frame for a whole body; a body surface
// is about 1.8 m^2, so a 3 cm spacing gives about that count.
//
// Sampling is deterministic (a grid in each face plane, no random numbers):
// the same hull always gives the same points in the same order.
#pragma once

#include <cstdint>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

struct SurfaceSamplingOptions {
  // Output every hull vertex.
  bool include_vertices = true;
  // Resampling spacing (metres): each undirected edge gets points every
  // <= spacing_m, and each face the nodes of a square grid of this pitch in
  // its plane that lie inside the face and at least spacing_m / 2 from its
  // boundary. 0 disables resampling; otherwise in [1e-3, 1].
  double spacing_m = 0.03;
  // Thinning (metres): a point closer than min_separation_m to a point
  // already output is dropped, visiting the points in output order (so hull
  // vertices are kept before edge and face samples). The visual hull's
  // vertices come in clusters where cone faces meet (on the walk, ~17 % of
  // them within 2 mm of another, ~40 % within 5 mm), which cost the
  // triangulation as much as any other point. 0 disables; otherwise in
  // [1e-4, 0.05].
  double min_separation_m = 0.0;
  // Throws skelcap::Error naming the option that is out of range, or when
  // both sources are disabled.
  void Check() const;
};

// Reusable sampler: keeps its scratch buffers between calls, so sampling
// hulls of similar size allocates nothing once warm.
class SurfaceSampler {
 public:
  // Replaces *points with the surface points of `mesh` (world, metres):
  // vertices first (in mesh order) when enabled, then edge points, then face
  // interior points. Faces with fewer than 3 vertices or zero area are
  // skipped. Calls options.Check(). `mesh` faces must index valid vertices.
  void Sample(const HullMesh& mesh, const SurfaceSamplingOptions& options,
              std::vector<Vec3>* points);

 private:
  std::vector<Vec2> face_2d_;  // scratch: one face in its plane frame
  // Thinning scratch: an open-addressing table of grid cells (key, first
  // kept point), the kept points' chain through their cell.
  std::vector<uint64_t> cell_key_;
  std::vector<int> cell_head_;
  std::vector<int> next_in_cell_;
  void Resample(const HullMesh& mesh, double spacing_m, std::vector<Vec3>* points);
  void Thin(double min_separation_m, std::vector<Vec3>* points);
};

}  // namespace skelcap
