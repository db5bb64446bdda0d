// Medial-axis points of the visual hull: the "skeleton data" the skeletal
// model is fitted to (paper §3, after Attali et al.; Fig. 3(b)-(d)).
//
// Algorithm, per frame:
//  1. Surface points: hull vertices plus a uniform resampling of the faces
//     (surface_sampling.h).
//  2. The 3D Delaunay triangulation of the surface points (skelcap's own,
//     delaunay3.h, or CGAL's: both exact, MedialOptions::delaunay); the Voronoi centre C of every
//     finite tetrahedron (P1, P2, P3, P4) is its circumcentre, with
//       radius          rho(C)   = |C - P1|                         (metres)
//       bisector angle  theta(C) = max_{i != j} angle(P_i, C, P_j)   (radians)
//  3. Pruning: keep C when rho > min_radius_m and theta > min_bisector_angle_rad
//     (paper: 4 cm and 160 degrees; skelcap: 2 cm and 160 degrees), and C is inside the hull (exact
//     ray-parity test, point_in_solid.h).
// The order of the three filters does not change the result; the cheap
// radius and angle filters run first so that the inside test only sees their
// survivors. Degenerate (flat) tetrahedra, whose circumcentre is undefined or
// numerically meaningless, are dropped and counted.
//
// A body sampled with ~2000 surface points gives ~13000 tetrahedra, of which a
// few hundred centres survive the default pruning.
#pragma once

#include <chrono>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"
#include "skelcap/medial/delaunay3.h"
#include "skelcap/medial/point_in_solid.h"
#include "skelcap/medial/small_parts.h"
#include "skelcap/medial/surface_sampling.h"

namespace skelcap {

inline constexpr double kPi = 3.14159265358979323846;

// Which 3D Delaunay triangulation the extractor uses. Both are exact and
// give the same tetrahedra on points in general position (tested).
enum class DelaunayBackend {
  kOwn,  // delaunay3.h: flat arrays, no allocation once warm, ~0.55x CGAL's time
  kCgal  // CGAL::Delaunay_triangulation_3 with the Epick kernel (the reference)
};
const char* DelaunayBackendName(DelaunayBackend backend);

struct MedialOptions {
  // Surface points of the hull (used by the HullMesh entry point only).
  SurfaceSamplingOptions sampling;
  // Keep C only when rho(C) > min_radius_m. Metres, [0, 10]; 0 disables.
  // 2 cm, not the paper's 4 cm: a human's forearms have medial balls of
  // ~2.7 cm, so 4 cm kept no forearm point on the synthetic walk and the arms
  // were lost (walk MPJPE 118 -> 54 mm with 2 cm; docs/results/fit.md).
  double min_radius_m = 0.02;
  // Keep C only when theta(C) > min_bisector_angle_rad. Radians, [0, pi];
  // 0 disables. Default 160 degrees.
  double min_bisector_angle_rad = 160.0 * kPi / 180.0;
  // A tetrahedron is degenerate (dropped) when its volume is below
  // degenerate_volume_ratio * |P2-P1| |P3-P1| |P4-P1| / 6; (0, 1e-3].
  double degenerate_volume_ratio = 1e-9;
  // Leave out of the surface points and of the inside test every hull part
  // (connected component) whose vertices all lie within a ball of radius
  // min_radius_m - sampling.min_separation_m (and whose volume is positive):
  // no centre that the radius filter keeps can lie inside such a part, so it
  // gives the fit no point of its own (proof in small_parts.h; it needs the
  // vertices as surface points: nothing is dropped when
  // sampling.include_vertices is false; under a surface-point budget's
  // thinning at separation d the bound is the ball's radius + d). Such parts
  // are the visual hull's mm-sized phantoms, most of them the parts without
  // viewing edges that HullMethod::kEpvh leaves out: with this on, both hull
  // methods give the same medial points whenever every part EPVH misses is
  // small. HullMesh entry point only (a failed mesh's surface points are
  // used as they are). MedialSummary::small_parts counts them.
  bool drop_small_parts = false;
  // Leave the hull's convex vertices (those with no reflex edge) out of the
  // triangulation, then drop every centre whose sphere holds one of them
  // strictly inside (HullMesh entry point; only with the plain sampling:
  // sampling.include_vertices, no min_separation_m, no budget). A centre of
  // the smaller triangulation whose sphere holds no left-out point is a
  // Delaunay centre of all the points, with the same value (the same four
  // vertices): so the kept centres are those of all the points less the ones
  // with a convex vertex (walk frames: 96-98 % of them kept, none moved), for
  // ~25 % fewer points in the triangulation; the kept points come in the
  // smaller triangulation's order. Only ~1-1.5 % of the convex vertices are a
  // vertex of a kept centre's tetrahedron (docs/results/medial.md, session
  // 15). Default off: medial CPU -22 % on the walk, but the tracking guards
  // (walk, kicks, noise, model-size seeds) are no better and partly worse
  // (docs/results/medial.md, session 16).
  bool leave_out_convex_vertices = false;
  // With leave_out_convex_vertices: drop the centres whose sphere holds a
  // left-out vertex (the exact subset above). false keeps them (their centre
  // passed the inside test; the sphere pokes through the surface near the
  // left-out vertex): the walk's kept count per frame 99.9 % of all the
  // points' (96.2 % with the drop), the same 2-4 % of all the points'
  // centres missing, replaced by as many others, median 11-19 mm from one of
  // all the points' (docs/results/medial.md, session 16). Default true.
  bool drop_centres_holding_left_out = true;
  // Triangulation used (see DelaunayBackend).
  DelaunayBackend delaunay = DelaunayBackend::kOwn;
  // With the own triangulation on x86-64: the circumcentres of 4 tetrahedra
  // at once with AVX when the CPU has it (checked at run time). false forces
  // the scalar code, the fallback of CPUs without AVX. Both give bit-identical
  // results (tested); the environment variable SKELCAP_MEDIAL_NO_AVX=1 (read
  // once per process) forces the scalar code too. The same switch selects the
  // own triangulation's AVX2 kernel (Delaunay3Options::use_avx2; identical
  // tetrahedra either way).
  bool use_avx = true;
  // Throws skelcap::Error naming the option that is out of range.
  void Check() const;
};

// The kept Voronoi centres, all arrays of length size().
struct MedialPoints {
  std::vector<Vec3> points;                // #M centres, world, metres
  std::vector<double> radius_m;            // #M rho(C), metres
  std::vector<double> bisector_angle_rad;  // #M theta(C), radians in [0, pi]

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  void clear() {
    points.clear();
    radius_m.clear();
    bisector_angle_rad.clear();
  }
};

enum class MedialStatus {
  kNotRun,              // default: Extract was not called
  kOk,                  // at least one point kept
  kNoPointsKept,        // ran, but every centre was pruned or outside
  kTooFewSurfacePoints  // fewer than 4 surface points, or all coplanar
};
const char* MedialStatusName(MedialStatus status);

struct MedialSummary {
  MedialStatus status = MedialStatus::kNotRun;
  std::string message = "not run";
  DelaunayBackend delaunay = DelaunayBackend::kOwn;  // the triangulation used
  bool centres_avx = false;  // the circumcentres went through the AVX kernel
  // Counters, in pipeline order; each is the number left after that step.
  int num_surface_points = 0;     // points given to the triangulation
  int num_delaunay_vertices = 0;  // after duplicate points were merged
  int num_tetrahedra = 0;         // finite tetrahedra = Voronoi centres
  int num_degenerate = 0;         // dropped as flat (not in the counts below)
  int num_after_radius = 0;       // rho > min_radius_m
  int num_after_angle = 0;        // ... and theta > min_bisector_angle_rad
  int num_kept = 0;               // ... and inside the hull
  // The surface sampling (HullMesh entry point, and ExtractHullMedial's
  // failed-mesh path): counts, spacing, budget.
  SurfaceSamplingSummary sampling;
  // MedialOptions::drop_small_parts (HullMesh entry point; default: not run).
  SmallPartsSummary small_parts;
  // MedialOptions::leave_out_convex_vertices: the hull vertices left out of
  // the triangulation, and the centres dropped because a left-out vertex lay
  // inside their sphere (counted in num_after_angle, not in num_kept).
  int num_left_out_vertices = 0;
  int num_dropped_by_left_out = 0;
  // Wall-clock seconds per phase.
  double sampling_s = 0.0;      // small parts + surface points (HullMesh entry point only)
  double inside_build_s = 0.0;  // MeshInsideTest::Build (HullMesh entry only)
  double delaunay_s = 0.0;      // triangulation (including spatial sort)
  double centres_s = 0.0;       // circumcentres, rho, theta, radius/angle filters
  double inside_s = 0.0;        // inside test of the survivors
  double total_s = 0.0;
  // One line: status, counts and milliseconds.
  std::string BriefReport() const;
};

// Reusable medial-axis extractor. Keeps the triangulation's buffers, the
// candidate buffers, the surface sampler and the mesh inside test between
// frames, so that extracting frames of similar size allocates nothing once
// warm with DelaunayBackend::kOwn (with kCgal, CGAL's triangulation
// reallocates its cell and vertex blocks every frame; see
// docs/results/medial.md for counts).
// Not thread-safe: use one extractor per thread.
class MedialAxisExtractor {
 public:
  // Calls options.Check().
  explicit MedialAxisExtractor(const MedialOptions& options = {});
  ~MedialAxisExtractor();
  MedialAxisExtractor(const MedialAxisExtractor&) = delete;
  MedialAxisExtractor& operator=(const MedialAxisExtractor&) = delete;

  const MedialOptions& options() const { return options_; }

  // Full pipeline on a closed hull mesh: leaves out its small parts
  // (options.drop_small_parts), samples its surface, builds the exact mesh
  // inside test, extracts. Replaces *out. An empty hull gives
  // kTooFewSurfacePoints.
  MedialSummary Extract(const HullMesh& hull, MedialPoints* out);

  // Core: Delaunay of `surface_points` (world, metres; duplicates allowed),
  // pruning, then `inside` on the survivors. Replaces *out (kept points in
  // the triangulation's cell order, which is deterministic for given input
  // and backend). Each centre is computed from its tetrahedron's vertices in
  // lexicographic (x, y, z) order, so both backends give bit-identical
  // centres for the same tetrahedron.
  MedialSummary Extract(std::span<const Vec3> surface_points, const InsideTest& inside,
                        MedialPoints* out);

  // The surface points of the last HullMesh extraction.
  const std::vector<Vec3>& surface_points() const { return surface_points_; }

  // Capacity of the internal buffers (for allocation checks in benchmarks).
  size_t BufferCapacityBytes() const;

 private:
  struct Delaunay;  // CGAL types stay in medial_axis.cc
  // The triangulation of `surface_points` and the candidates (centres passing
  // the radius and angle filters) in candidates_; the summary's counters and
  // timings up to there (status kTooFewSurfacePoints when they span no volume,
  // else left for Keep).
  MedialSummary Candidates(std::span<const Vec3> surface_points);
  // The candidates `inside` keeps, into *out (cleared by the caller); the
  // summary's inside counters, timing and status.
  void Keep(const InsideTest& inside, MedialSummary* s, MedialPoints* out);
  // MedialOptions::leave_out_convex_vertices: moves the convex vertices of
  // `mesh` out of surface_points_ (the plain sampling puts the vertices first,
  // in order) into left_out_; then drops the candidates whose sphere holds
  // one of them strictly inside.
  void LeaveOutConvexVertices(const HullMesh& mesh);
  void DropCandidatesHoldingLeftOut(MedialSummary* s);
  // Circumcentre, radius and angle filters of one tetrahedron (any order).
  void AddCandidate(const Vec3 (&q)[4], double r2_min, double cos_min, MedialSummary* s);
  MedialOptions options_;
  SmallPartFilter part_filter_;
  HullMesh without_small_parts_;
  SurfaceSampler sampler_;
  MeshInsideTest mesh_inside_;
  std::vector<Vec3> surface_points_;
  std::vector<Vec3> candidates_;
  std::vector<double> candidate_radius_;
  std::vector<double> candidate_min_cos_;
  std::vector<uint8_t> candidate_inside_;
  std::vector<uint8_t> convex_;
  std::vector<int64_t> edge_keys_;
  std::vector<int> edge_faces_;
  std::vector<Vec3> face_normals_;
  std::vector<Vec3> left_out_;
  std::vector<int> grid_start_, grid_points_, grid_fill_;
  std::unique_ptr<Delaunay> delaunay_;
  Delaunay3 own_delaunay_;
};

// One-shot convenience: MedialAxisExtractor(options).Extract(hull, out).
MedialSummary ExtractMedialPoints(const HullMesh& hull, const MedialOptions& options,
                                  MedialPoints* out);

// convex[v] = 1 when vertex v of the closed oriented mesh has at least one
// edge and none of its edges is reflex (the two faces' outward normals n_f,
// n_g across edge a -> b of face f turn convexly: (n_f x n_g) . (b - a) > 0);
// else 0. Floating-point normals: a nearly flat edge may go either way.
void ConvexVertexFlags(const HullMesh& mesh, std::vector<uint8_t>* convex,
                       std::vector<int64_t>* scratch_keys = nullptr,
                       std::vector<int>* scratch_faces = nullptr,
                       std::vector<Vec3>* scratch_normals = nullptr);

// Bare CGAL Delaunay of `points` (CGAL's range insert: spatial sort +
// insertion, Epick kernel) returning the number of finite tetrahedra. The
// baseline of medial_benchmark.cc's speed ratio.
int DelaunayTetrahedronCount(std::span<const Vec3> points);

// The finite tetrahedra of CGAL's Delaunay triangulation of `points`, as
// indices into `points` (a duplicate maps to its first copy), positively
// oriented. The reference for delaunay3_test.cc.
std::vector<std::array<int, 4>> CgalDelaunayTetrahedra(std::span<const Vec3> points);

}  // namespace skelcap
