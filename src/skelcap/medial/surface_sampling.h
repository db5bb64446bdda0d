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
#include <utility>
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
  // Thickness-aware budget (metres; 0 = off: the budget above is
  // area-uniform; otherwise in [0.01, 1]; used only with max_points > 0, on
  // a hull over the budget). The hull's thin parts (the limbs, medial radius
  // 2-8 cm) need their full sampling density for Voronoi centres near their
  // axes, its thick parts (the torso, and the phantom volume of a capture
  // with few cameras, which can be most of the area) do not. Each face's
  // thickness is measured (FaceThickness: from its centroid along its inward
  // normal to the first surface crossed); a face thinner than this is thin,
  // a vertex is thin when one of its faces is, an edge when both its ends
  // are. Then:
  //  1. the thin faces and edges are resampled at spacing_m and their points
  //     and the thin vertices are kept (min_separation_m still applies);
  //  2. the thick part takes the rest of the budget, max_points - (thin
  //     points), with the steps above on its own area: its spacing raised to
  //     0.7 sqrt(thick area / rest) when that is above spacing_m, then
  //     thinned evenly to the rest;
  //  3. if the thin points alone would take more than 3/4 of the budget
  //     (estimated before resampling, or counted after), the whole hull gets
  //     the area-uniform budget instead (summary.uniform_fallback).
  // Output order in this mode: the thin points (vertices, edges, faces), then
  // the kept thick ones (same order). Deterministic.
  double keep_thinner_than_m = 0.0;
  // Throws skelcap::Error naming the option that is out of range, or when
  // both sources are disabled.
  void Check() const;
};

// What one Sample call did (defaults: not run).
struct SurfaceSamplingSummary {
  int candidates = 0;         // points before the budget (after min_separation_m)
  int points = 0;             // points output
  bool budget_applied = false;  // the budget cut the count (or changed the sampling)
  double spacing_m = 0.0;     // the resampling spacing used (metres)
  double separation_m = 0.0;  // the budget's thinning separation (metres; 0 = none)
  int thinnings = 0;          // thinning passes the budget ran
  bool strided = false;       // step 3 was needed
  // keep_thinner_than_m (all 0 / false when it did not run):
  int thin_faces = 0;         // faces measured thinner than keep_thinner_than_m
  int thin_points = 0;        // points output from the thin part
  double thick_spacing_m = 0.0;  // resampling spacing of the thick faces (metres)
  bool uniform_fallback = false;  // step 3: the area-uniform budget was used
};

// Thickness of a closed polygonal hull at each face: the distance from the
// face's centroid (the mean of its vertices) along its inward normal (the
// mesh is counter-clockwise seen from outside) to the first other face the
// ray crosses. On a tube of radius r the side faces measure ~2r, on a box
// the distance to the opposite face. Faces are binned in a uniform grid of
// cells ~max_m / 4 (coarser when the bounding box would need more than
// 2^21 cells) and the ray walks only the cells it crosses, up to max_m.
// Reusable: keeps its buffers between calls.
class FaceThickness {
 public:
  // Replaces *thickness_m with #F values: the distance (metres), or +infinity
  // when no face is crossed within max_m (> 0) and for faces with fewer than 3
  // vertices or zero area. `mesh` faces must index valid vertices.
  void Compute(const HullMesh& mesh, double max_m, std::vector<double>* thickness_m);

 private:
  struct FacePlane {
    Vec3 normal;    // outward, unit
    Vec3 centroid;  // mean of the vertices
    int drop_axis;  // the normal's largest component (the polygon test drops it)
  };
  std::vector<FacePlane> planes_;
  std::vector<std::pair<int, int>> pairs_;  // (cell, face) before sorting
  std::vector<int> cell_start_, cell_faces_, stamp_;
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
  // Thickness scratch: per face / vertex thin flags, per point flags.
  FaceThickness thickness_;
  std::vector<double> face_thickness_;
  std::vector<uint8_t> face_thin_, vertex_thin_, point_thin_;
  std::vector<Vec3> thick_points_;
  std::vector<std::vector<Vec3>> level_points_;
  // Edge and face samples at spacing_m; with face_thin (#F) non-null, thin
  // faces at spacing_m and the others at thick_spacing_m, and *point_thin
  // gets one flag per point appended.
  void Resample(const HullMesh& mesh, double spacing_m, std::vector<Vec3>* points,
                const std::vector<uint8_t>* face_thin = nullptr, double thick_spacing_m = 0.0,
                std::vector<uint8_t>* point_thin = nullptr);
  // Keeps a subsequence; `flags`, when non-null, is compacted alongside.
  void Thin(double min_separation_m, std::vector<Vec3>* points,
            std::vector<uint8_t>* flags = nullptr);
  // Vertices + resampling at spacing_m, roughly.
  static double EstimatedCount(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                               double area_m2);
  // Vertices, resampling, min_separation_m, and (apply_budget) the
  // area-uniform budget.
  void SampleUniform(const HullMesh& mesh, const SurfaceSamplingOptions& options, double area_m2,
                     bool apply_budget, std::vector<Vec3>* points,
                     SurfaceSamplingSummary* summary);
  // The thickness-aware budget (keep_thinner_than_m), steps 1-3.
  void SampleKeepingThinParts(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                              double area_m2, std::vector<Vec3>* points,
                              SurfaceSamplingSummary* summary);
  void ApplyBudget(double area_m2, int max_points, std::vector<Vec3>* points,
                   SurfaceSamplingSummary* summary);
};

}  // namespace skelcap
