// Removal of floor-level foreground that every view agrees on (a cast shadow
// classified as foreground, a mat, a floor marking) from the silhouettes of
// one frame, before the visual hull (paper Sec. 3.1).
//
// Why per frame and across views: a shadow on the floor is consistent between
// the views, so the hull keeps it as a lens-shaped sheet around the feet (on
// the strong-noise walk, 814 of frame 0's 2043 medial points, radius up to
// 9 cm) and no single-view clean-up can tell it from the body. What tells
// it is the floor (z = floor_z_m, z up): the cones of a body standing on the
// floor are carved away below it by the views that see the feet's contact
// (the exact walk's hull reaches 0.5 mm below z = 0), while the cones of
// anything lying on the floor cross it and meet again below it, in a sheet
// that is close to the mirror image of the one above (to first order in
// the height, for views on opposite sides).
//
// Steps (all in world coordinates, metres):
//  1. the below-floor hull: per column of a grid of side cell_m, the run of
//     cells from min_depth_m below the floor down (to max_depth_m at most)
//     inside the masks of all views (a cell outside a view's image counts as
//     outside); the grid covers the intersection of the views' foreground
//     boxes on those planes;
//  2. the sheet above the floor: in each column with below-floor cells, the
//     cells from the floor up to the column's deepest below-floor depth
//     (its mirror image), inside all masks; the columns within
//     3 min_depth_m of those (the sheet's rim) up to min_depth_m;
//  3. the body above the sheet: the cells above the sheet's highest cell
//     (up to body_clearance_m higher), over its columns and body_clearance_m
//     around them, inside all masks;
//  4. in each view, the pixels covered by a projected sheet cell and by no
//     projected body cell are erased from the mask.
// A pixel that sees the sheet only through a body part stays, so a shin in
// front of the shadow keeps its pixels; what stands inside the sheet (the
// feet) is lost with it: nothing in the masks tells a foot from the shadow it
// stands on.
//
// The feet of a body standing on the floor also have cones that meet below
// it (min_depth_m), but in a small volume: below min_sheet_volume_m3 the
// masks are left unchanged, pixel for pixel (the exact and the
// moderate-noise walks, every frame). With a sheet, what stands in it loses
// its lowest layer with it (the views cannot tell that from the floor).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"

namespace skelcap {

struct FloorSheetOptions {
  // Off keeps the masks as they are; so do fewer than 3 views (the hull of
  // two is too fat to say what lies below the floor).
  bool enabled = true;
  // Height of the floor plane in the world frame (z up), m; any finite value.
  // The tracker's floor contact assumes 0 too (fit/pose_fitter.h).
  double floor_z_m = 0.0;
  // A hull that reaches less than this below the floor is the body's own,
  // m; > 0. The cones of anything standing on the floor meet below it too,
  // about H r / D deep under a footprint of radius r seen from a camera at
  // height H and distance D (1.2 m and 3.5 m on the default rig: 1.4 cm for
  // a foot 8 cm wide, 10 cm for a 0.3 m shadow disc).
  double min_depth_m = 0.02;
  // Deepest level examined, m; > min_depth_m. A shadow disc of radius R seen
  // from cameras at elevation e gives a sheet about R tan(e) deep at most.
  double max_depth_m = 0.3;
  // Grid cell side, m; > 0. A box of more than max_cells_per_axis cells
  // along x or y is not looked at (nothing removed): coarser cells took a
  // seated person's feet for a sheet on the real capture.
  double cell_m = 0.01;
  int max_cells_per_axis = 300;  // >= 8
  // Height above the sheet searched for body cells that keep the pixels in
  // front of the sheet, m; >= 0.
  double body_clearance_m = 0.6;
  // Below this volume of below-floor cells nothing is removed, m^3; > 0.
  // The feet of a body standing on the floor have a below-floor part too
  // (min_depth_m): on the exact walk's 414 frames at most 132 cells of 1 cm
  // (1.3e-4 m^3; some on 55 of them), on the moderate-noise walk 52, while
  // the strong-noise walk's 0.3 m shadow disc gave 11 800-12 400 on every
  // frame. 2 litres = a disc of about 0.15 m radius.
  double min_sheet_volume_m3 = 0.002;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct FloorSheetStats {
  bool ran = false;          // enabled and the masks were examined
  int below_floor_cells = 0;  // step 1
  int sheet_cells = 0;        // step 2
  int body_cells = 0;         // step 3
  std::vector<int> removed_px;  // per view, pixels erased (step 4)
  double total_ms = 0.0;
  int64_t TotalRemovedPx() const;
};

// Erases the floor sheet from `masks` (one per camera, CV_8U of that
// camera's size, nonzero = foreground; distorted pixels, as Camera::Project
// gives them). Throws skelcap::Error naming the camera on a size mismatch.
FloorSheetStats RemoveFloorSheet(const std::vector<Camera>& cameras,
                                 const FloorSheetOptions& options, std::vector<cv::Mat>* masks);

}  // namespace skelcap
