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
  // Thickness-graded budget (metres; 0 = off: the budget above is
  // area-uniform; otherwise in [0.01, 1]; used only with max_points > 0, on
  // a hull over the budget). The limbs (medial radius 2-8 cm) need a denser
  // sampling than the torso or the phantom volume of a capture with few
  // cameras (most of the real capture's area) for Voronoi centres near their
  // axes. Each face's thickness t is measured (FaceThickness: from its
  // centroid along its inward normal to the first surface crossed, up to
  // this cap) and binned in 12 half-octave levels below the cap; a vertex
  // takes its thinnest face's level, an edge sample its thicker end's. A
  // part at or beyond the cap, and a sheet thinner than 4 cm (twice the
  // medial stage's default min_radius_m: it has no kept centre), are at the
  // cap's level. The hull is resampled at spacing_m (no coarser spacing),
  // then each level's points are thinned (as min_separation_m, in order) at
  // the separation s * sqrt(t_level / cap), s = the cap's separation, and s
  // is searched as in step 2 above (from the packing estimate of the levels'
  // areas, at most 5 thinnings, the largest count within the budget kept,
  // else an even share of the last). Output order: level by level, thickest
  // first, each in sampling order. Deterministic.
  double thickness_cap_m = 0.0;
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
  // thickness_cap_m (0 when it did not run):
  int graded_faces = 0;          // faces below the cap and not sheets (a level > 0)
  double separation_scale = 0.0; // the kept thinning's s / thickness_cap_m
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
  // Face f's area (m^2, by Newell's vector) from the last Compute; 0 for a
  // face with fewer than 3 vertices.
  double face_area_m2(size_t f) const { return planes_[f].area; }

 private:
  struct FacePlane {
    Vec3 normal;    // outward, unit
    Vec3 centroid;  // mean of the vertices
    double area;    // m^2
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
  // Thickness scratch: per face / vertex / point levels.
  FaceThickness thickness_;
  std::vector<double> face_thickness_;
  std::vector<uint8_t> face_level_, vertex_level_, point_level_;
  std::vector<Vec3> thick_points_;
  std::vector<std::vector<Vec3>> level_points_;
  // Edge and face samples at spacing_m; with face_level (#F) non-null,
  // *point_level gets each point's level appended.
  void Resample(const HullMesh& mesh, double spacing_m, std::vector<Vec3>* points,
                const std::vector<uint8_t>* face_level = nullptr,
                std::vector<uint8_t>* point_level = nullptr);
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
  // The thickness-graded budget (thickness_cap_m).
  void SampleByThickness(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                         std::vector<Vec3>* points, SurfaceSamplingSummary* summary);
  void ApplyBudget(double area_m2, int max_points, std::vector<Vec3>* points,
                   SurfaceSamplingSummary* summary);
};

}  // namespace skelcap
