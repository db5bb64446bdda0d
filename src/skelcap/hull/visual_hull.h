// The exact polyhedral visual hull (paper §3, Fig. 3(a)), computed face by
// face (Matusik et al. 2001) and welded by generating labels.
//
// The viewing cone of camera i is the set of world points in front of the
// camera whose ideal-pixel projection lies in its Silhouette. The visual hull
// is the intersection of all cones, further clipped to a bounding box (the
// capture volume) and to a near plane in front of every camera so that it is
// always bounded. Its boundary is made of pieces of the cones' faces: the
// planar wedge through the camera centre and one contour edge.
//
// Algorithm (docs/results/hull.md has the choice against EPVH):
//  1. Every plane that can carry a hull face gets an id: one per contour edge
//     (cone face), six box planes, one near plane per camera.
//  2. For every plane, its convex region W (wedge ∩ box ∩ near half-spaces) is
//     built in 2D plane coordinates. For every other camera j, W is mapped into
//     image j by the plane-induced homography; j's contour edges (found through
//     polar bins around the epipole of the face's camera) are clipped by the
//     convex image of W and pulled back onto the plane.
//  3. All boundary pieces (W's edges and the pulled-back contour edges) are
//     split where they cross; a piece is kept when its midpoint lies inside every
//     other camera's silhouette (exact polygon test in that image; pieces that
//     coincide with another camera's boundary are resolved by a fixed symbolic
//     rule, as if every cone were shrunk by an infinitesimal amount growing with
//     its plane id).
//  4. Every end point of a kept piece is named by the sorted ids of the three
//     planes that meet there; its position is computed once from that label
//     (3-plane intersection), so faces share vertices exactly. Vertices closer
//     than a tolerance are merged (this is where rounding could change topology;
//     the merges are counted), faces are linked into loops, faces with holes are
//     triangulated, and the mesh is checked to be closed and 2-manifold. A check
//     failure is reported as kFailed, never returned as kOk.
//
// Input silhouettes are in ideal (undistorted) pixels (core/polygon.h). The
// inside of a contour is on the left of its edges in pixel coordinates with
// y down, i.e. outer boundaries have positive shoelace area and holes negative;
// the orientation of each contour decides, is_hole is not consulted.
#pragma once

#include <string>
#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

// Axis-aligned box in world coordinates (metres). Empty (min > max) by default.
struct Box3 {
  Vec3 min = Vec3::Constant(1.0);
  Vec3 max = Vec3::Constant(-1.0);
  bool IsEmpty() const { return (min.array() > max.array()).any(); }
  double Diagonal() const { return IsEmpty() ? 0.0 : (max - min).norm(); }
};

struct HullOptions {
  // Capture volume the hull is clipped to (world, metres). Empty = automatic:
  // the bounding box of the intersection of the cameras' silhouette-rectangle
  // pyramids, enlarged by 1 %. Faces on the box are labelled camera -1,
  // contour -1, edge 0..5 (-x, +x, -y, +y, -z, +z).
  Box3 bounding_box;
  // Points closer than near_plane_m to a camera (along its optical axis) are
  // cut off; faces on that plane are labelled camera j, contour -1, edge -1.
  // Range (0, 1e3]; it must be smaller than the distance to the subject.
  double near_plane_m = 1e-3;
  // Contour vertices closer than this to their neighbour, or within this
  // distance of the line through their neighbours, are dropped before the
  // cones are built (pixels, [0, 1)); keeps cone faces well defined.
  double contour_epsilon_px = 1e-9;
  // A point within this distance (pixels) of another camera's contour edge is
  // "on" that edge and classified by the symbolic rule. [0, 1e-2].
  double on_edge_tolerance_px = 1e-8;
  // Hull vertices closer than merge_tolerance * (box diagonal) are merged.
  // [0, 1e-3].
  double merge_tolerance = 1e-11;
  // Polar bins per camera pair for the contour edge search (>= 1).
  int polar_bins = 256;
  // Run the closed/2-manifold check on the result (cheap; O(#half-edges)).
  bool validate = true;
  // Throws skelcap::Error naming the field that is out of range.
  void Check() const;
};

enum class HullStatus {
  kNotRun,  // default
  kOk,      // a closed 2-manifold mesh with one connected part
  kSplit,   // a closed 2-manifold mesh with num_parts > 1 parts (normal: phantoms)
  kEmpty,   // the silhouettes have no common volume in the bounding box
  kFailed,  // the mesh failed the closed/manifold check; message says why
};
const char* HullStatusName(HullStatus status);

struct HullResult {
  HullStatus status = HullStatus::kNotRun;
  std::string message = "not run";
  HullMesh mesh;  // the hull; on kFailed the (broken) mesh is kept for inspection

  // Counters.
  int num_cameras = 0;
  int num_cone_faces = 0;        // contour edges after simplification
  int num_planes_with_faces = 0; // planes that carry at least one hull face
  int num_parts = 0;             // connected components of the mesh
  int num_box_faces = 0;         // faces on the bounding box or a near plane
  int num_merged_vertices = 0;   // label vertices merged by merge_tolerance
  int num_coincident_pieces = 0; // pieces resolved by the symbolic rule
  int num_degenerate_planes = 0; // planes through another camera's centre (skipped)
  int num_holed_faces = 0;       // faces with holes (triangulated)
  Box3 box;                      // the bounding box used

  // Timings (seconds).
  double time_setup_s = 0.0;  // contours, planes, bins
  double time_faces_s = 0.0;  // per-plane 2D clipping
  double time_weld_s = 0.0;   // vertices, loops, validation
  double time_total_s = 0.0;

  bool ok() const { return status == HullStatus::kOk || status == HullStatus::kSplit; }
  // One line: status, counts, timings.
  std::string Report() const;
};

// Computes the visual hull of `silhouettes[i]` seen by `cameras[i]`.
// Throws skelcap::Error when there are fewer than two cameras, the sizes
// differ, a camera fails Camera::Check(), a contour has a non-finite point or
// the options are invalid. Lens distortion is ignored: silhouettes must be in
// ideal pixels (UndistortSilhouette). An empty silhouette gives kEmpty.
HullResult ComputeVisualHull(const std::vector<Camera>& cameras,
                             const std::vector<Silhouette>& silhouettes,
                             const HullOptions& options = {});

// The closed/2-manifold check used by ComputeVisualHull: every directed edge
// appears once and its reverse once, and the faces around every vertex form a
// single fan. Returns an empty string when the mesh passes, else the first
// problem found. *num_parts (optional) receives the number of connected parts.
std::string CheckClosedManifold(const HullMesh& mesh, int* num_parts = nullptr);

}  // namespace skelcap
