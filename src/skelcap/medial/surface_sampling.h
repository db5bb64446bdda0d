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
  // Surface-point budget: at most this many points per hull; 0 = off,
  // otherwise in [64, 10^7]. A hull whose vertices plus resampling stay
  // within it gets exactly the points it gets without a budget. A larger one
  // (the real capture's phantom-heavy hull: 20 m^2, ~28 000 points at 3 cm)
  // is sampled coarser and thinned evenly over its whole surface:
  //  1. the resampling spacing is raised to 0.7 sqrt(area / max_points)
  //     when that is above spacing_m (about twice the budget in face points);
  //  2. the points are thinned (as min_separation_m, vertices first) at the
  //     separation d that keeps at most max_points: d starts at
  //     sqrt(0.7 area / max_points) (random sequential packing on a surface)
  //     and is corrected by sqrt(kept / max_points), at most 4 thinnings; the
  //     largest count within the budget is kept;
  //  3. if no thinning met it, every (n / max_points)-th point of the last
  //     (smallest) one, indices floor(k n / max_points).
  // Deterministic: the same hull gives the same points in the same order.
  int max_points = 0;
  // Throws skelcap::Error naming the option that is out of range, or when
  // both sources are disabled.
  void Check() const;
};

// What one Sample call did (defaults: not run).
struct SurfaceSamplingSummary {
  int candidates = 0;         // points before the budget (after min_separation_m)
  int points = 0;             // points output
  bool budget_applied = false;  // the budget cut the count
  double spacing_m = 0.0;     // the resampling spacing used (metres)
  double separation_m = 0.0;  // the budget's thinning separation (metres; 0 = none)
  int thinnings = 0;          // thinning passes the budget ran
  bool strided = false;       // step 3 was needed
};

// Reusable sampler: keeps its scratch buffers between calls, so sampling
// hulls of similar size allocates nothing once warm.
class SurfaceSampler {
 public:
  // Replaces *points with the surface points of `mesh` (world, metres):
  // vertices first (in mesh order) when enabled, then edge points, then face
  // interior points (then the budget, see SurfaceSamplingOptions). Faces with
  // fewer than 3 vertices or zero area are skipped. Calls options.Check().
  // `mesh` faces must index valid vertices.
  SurfaceSamplingSummary Sample(const HullMesh& mesh, const SurfaceSamplingOptions& options,
              std::vector<Vec3>* points);

 private:
  std::vector<Vec2> face_2d_;  // scratch: one face in its plane frame
  // Thinning scratch: an open-addressing table of grid cells (key, first
  // kept point), the kept points' chain through their cell.
  std::vector<uint64_t> cell_key_;
  std::vector<int> cell_head_;
  std::vector<int> next_in_cell_;
  std::vector<Vec3> candidates_, best_;  // budget scratch
  void Resample(const HullMesh& mesh, double spacing_m, std::vector<Vec3>* points);
  void Thin(double min_separation_m, std::vector<Vec3>* points);
  void ApplyBudget(double area_m2, int max_points, std::vector<Vec3>* points,
                   SurfaceSamplingSummary* summary);
};

}  // namespace skelcap
