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
//  1. Every plane that can carry a hull face gets an id and its coefficients
//     are computed once: one per contour edge (cone face), one near plane per
//     camera, six box planes. The wedge of a cone face (between the viewing
//     rays of its two contour vertices) is the part of its plane inside the
//     neighbouring face's solid at a convex contour vertex, outside it at a
//     reflex one; W(face) = wedge ∩ box ∩ every near half-space.
//  2. Every face gathers candidate partner planes: its wedge sides, the box
//     and near planes that can carry faces, and the other cameras' contour
//     edges in the angular sector of W around the epipole (polar bins).
//     A float pre-test keeps the edges whose wedge can meet W (conservative:
//     a pair whose exact interval is not empty is a partner of both faces)
//     and records the range of each along W's axis. Per other camera, the
//     merged ranges leave gaps: slabs of W that no wedge of that camera
//     meets, so each lies entirely inside or entirely outside its cone (one
//     float even-odd test far from every edge says which, computed lazily).
//     A line whose range lies in an outside gap of some camera is culled
//     before it is computed (it cannot carry output); a camera whose inside
//     gap holds a line's interval needs no crossing search or inside test.
//  3. Every line A ∩ B (a plane pair) is computed once, by its lower face,
//     and its kept segments are handed to both faces A and B: the interval
//     of the line inside W(A) ∩ W(B) (wedge sides first; the box and near
//     planes only when they may bind); the crossings of that interval with
//     the other cameras' wedges (only the candidates whose axis range
//     overlaps the interval's), sorted along the line; the inside status of
//     every other camera at the interval's start, then flipped at each
//     crossing (a crossing that disagrees with the status is reported). A
//     camera that holds the whole interval outside ends the line. Segments
//     inside every other cone are kept.
//  4. Every decision of step 3 is the sign of a determinant of the stored
//     plane coefficients (plane_predicates.h: floating-point filter, here
//     mostly the cheap per-line one of LinePredicates, exact fallback,
//     simulation of simplicity by plane id for exact zeros); the
//     only floating-point decision, the even-odd count of the inside status,
//     is used only when the vertex projects farther than
//     on_edge_tolerance_px from every contour edge, else the planes of the
//     nearby edges decide. So all faces agree on every shared edge and
//     vertex, and every vertex is named by its three planes and computed
//     once from them.
//  5. Per face, the edges are linked into loops (one edge in and one out at
//     every vertex, else kFailed), faces with holes are triangulated, and the
//     mesh is checked closed and 2-manifold. A failure is reported as kFailed,
//     never returned as kOk.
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

// How the hull is computed. Both ask the same exact predicates of the same
// planes and give byte-identical meshes, except that kEpvh omits the parts
// of the hull that hold no viewing edge (hull/epvh.h; 147 of the 414 walk
// frames have such parts, mm to cm convex slivers). Tested on the synthetic
// scenes and the walk. kFaceByFace is the default here (`skelcap hull`,
// `skelcap medial`); TrackOptions' is kEpvh (pipeline/track.h).
enum class HullMethod {
  kFaceByFace,  // every cone face clipped by the others (this header's algorithm; complete)
  kEpvh,        // viewing edges, walked cone-cone edges, faces (hull/epvh.h; ~2x faster)
};
const char* HullMethodName(HullMethod method);

struct HullOptions {
  // The algorithm (HullMethod).
  HullMethod method = HullMethod::kFaceByFace;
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
  // The inside test of a hull vertex in another camera counts crossings in
  // floating point when the vertex projects farther than this from every
  // contour edge (projections are accurate to ~1e-12 px), and otherwise asks
  // the planes of the nearby edges exactly. Pixels, [1e-11, 1e-2]; keep it
  // below half the 1e-7 px by which touching contour vertices are separated.
  double on_edge_tolerance_px = 1e-8;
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
  int num_coincident_pieces = 0; // exact zeros resolved by the symbolic perturbation
  int num_holed_faces = 0;       // faces with holes (triangulated)
  int num_sliver_faces = 0;      // loops of ~zero area whose float orientation is unreliable
  Box3 box;                      // the bounding box used
  // Work counters (speed diagnostics): plane pairs whose line was computed,
  // lines with a non-empty interval inside both wedges, kept segments,
  // det4 signs asked, and predicates the float filter could not decide
  // (evaluated exactly).
  long long num_lines = 0;
  long long num_lines_culled = 0;  // plane pairs skipped: outside a camera's cone (no line computed)
  long long num_line_intervals = 0;
  long long num_segments = 0;
  long long num_det4 = 0;
  long long num_exact_predicates = 0;
  // EPVH only (HullMethod::kEpvh): viewing edges (stage 1), walked edges
  // (stage 2: cone-cone edges and edges on the box and near planes), and the
  // candidate contour edges its crossing searches looked at.
  long long num_viewing_edges = 0;
  long long num_walked_edges = 0;
  long long num_walk_candidates = 0;

  HullMethod method = HullMethod::kFaceByFace;  // the method that ran
  // Timings (seconds).
  double time_setup_s = 0.0;  // contours, planes, bins
  double time_faces_s = 0.0;  // face by face: per-plane clipping; EPVH: viewing and walked edges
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
