// EPVH viewing edges (Franco and Boyer 2003; the first stage of the exact
// polyhedral visual hull, paper §3): for every contour vertex of every
// camera, the parts of its viewing ray that lie inside every other camera's
// viewing cone. They are exactly the hull's edges on the viewing rays, i.e.
// the hull's 1D skeleton of rays; their end points are hull vertices where a
// ray meets another camera's cone face (or the box, or a near plane).
//
// Algorithm (the cones of visual_hull.h: the same cleaned contours, stored
// planes, box, near planes and polar bins, cone_set.h):
//  1. The ray of the contour vertex between cone faces a and b of camera i is
//     the line a ∩ b. Its interval inside the box and every near half-space
//     is found by exact predicates on the stored planes (plane_predicates.h).
//  2. The other cameras cut the ray one by one: the parts kept so far (at
//     first the interval) are intersected with the parts inside camera j's
//     cone, and camera j is searched only over their span (first start to
//     last end). The span projects onto a segment of the epipolar line of
//     the vertex in camera j (all of it in front of camera j, by j's near
//     plane). Its crossings with j's contour edges are looked up in the
//     polar bin of its direction around the epipole (the bins of the
//     face-by-face builder, edges binned by their angular arc): a 2D
//     pre-test with a 1e-6 px margin, then the exact tests: the vertex
//     (a, b, q) strictly inside the span and inside q's wedge.
//  3. The status of the ray in camera j at the span's start is the same
//     inside test the face-by-face builder asks at a line's start
//     (ConeSet::VertexInCone: even-odd count along the epipolar line when
//     the start projects farther than on_edge_tolerance_px from every edge,
//     else the planes of the nearby edges decide exactly; the count is made
//     in the crossing scan when its edges are that count's bin); it is
//     flipped at each crossing, in the exact order along the ray. A crossing
//     that disagrees with the status is reported (kFailed). The cut of the
//     kept parts is an exact merge (order of two vertices along the ray).
//  4. The parts left after every camera are the viewing edges.
// Every combinatorial decision is the sign of a determinant of the stored
// plane coefficients, the same ones the face-by-face hull asks, so the
// viewing edges equal the face-by-face hull's edges on the rays exactly
// (viewing_edges_test.cc checks it on convex scenes and walk frames).
#pragma once

#include <string>
#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/hull/hull_mesh.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {

// One viewing edge: a segment of the viewing ray of a contour vertex inside
// every cone (and the box and near half-spaces).
struct ViewingEdge {
  // The ray: camera, the caller's contour index in that camera's Silhouette
  // and the index of the contour vertex there.
  int camera = -1;
  int contour = -1;
  int vertex = -1;
  // The two cone faces of the camera that meet along the ray (the contour
  // edges into and out of the vertex, in the caller's numbering; "into" in
  // the orientation the hull gives the contour: inside on the left, a
  // contour whose orientation disagrees with its nesting is reversed).
  ConeFaceLabel face_in, face_out;
  // The third plane at each end (ConeFaceLabel as in HullMesh: another
  // camera's cone face, a box side or a near plane), and the end points
  // (world, metres; computed from the three planes as HullMesh's vertices
  // are, bit for bit). start is the end nearer the camera.
  ConeFaceLabel start_label, end_label;
  Vec3 start = Vec3::Zero(), end = Vec3::Zero();
};

struct ViewingEdgesResult {
  // kOk: computed (edges may be empty when the ray misses every other cone);
  // kEmpty: the silhouettes have no common volume (a camera without contour,
  // an empty box); kFailed: a crossing disagreed with its inside test or an
  // inside test was undecidable (message says where). kSplit is not used.
  HullStatus status = HullStatus::kNotRun;
  std::string message = "not run";
  std::vector<ViewingEdge> edges;

  // Counters.
  int num_cameras = 0;
  int num_rays = 0;                    // contour vertices after cleaning
  int num_rays_with_edges = 0;         // rays that carry at least one edge
  long long num_candidates = 0;        // contour edges looked at in the bins
  long long num_crossing_tests = 0;    // candidates passed to the exact tests
  long long num_crossings = 0;         // crossings found in the searched spans
  long long num_inside_tests = 0;      // start statuses (ConeSet::VertexInCone)
  long long num_fused_inside_tests = 0;  // of which counted in the crossing scan
  long long num_det4 = 0;
  int num_coincident_pieces = 0;       // exact zeros resolved symbolically
  long long num_exact_predicates = 0;  // float filter undecided: exact Mpzf

  // Timings (seconds).
  double time_setup_s = 0.0;  // contours, planes, box, bins (as the hull's setup)
  double time_rays_s = 0.0;   // the rays
  double time_total_s = 0.0;

  bool ok() const { return status == HullStatus::kOk; }
  // One line: status, counts, timings.
  std::string Report() const;
};

// The viewing edges of the visual hull of `silhouettes[i]` seen by
// `cameras[i]`, with the same options (and the same errors) as
// ComputeVisualHull: throws skelcap::Error when there are fewer than two
// cameras, the sizes differ, a camera fails Camera::Check(), a contour has a
// non-finite point or the options are invalid. Edges are grouped by ray
// (cameras in order, then the contours and their vertices in the order the
// hull cleans them), each ray's edges from the camera outwards.
ViewingEdgesResult ComputeViewingEdges(const std::vector<Camera>& cameras,
                                       const std::vector<Silhouette>& silhouettes,
                                       const HullOptions& options = {});

}  // namespace skelcap
