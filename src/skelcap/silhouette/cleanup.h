// Clean-up of a raw foreground mask and its crack contours (paper Sec. 3.1:
// the hull needs silhouettes without speckle, and one spurious blob or hole in
// one view carves or keeps a whole cone).
//
// Steps, in order:
//  1. morphological opening (removes speckle thinner than 2 r + 1 pixels) and
//     closing (bridges cracks narrower than 2 r + 1 pixels), square kernels;
//  2. crack contours of the result (contour.h), which give every component's
//     and every hole's filled area exactly;
//  3. removal of small components: an outer boundary whose filled area is
//     below min_component_fraction x the largest one is erased. All larger
//     components are kept, so a hand separated from the body stays;
//  4. filling of small holes: a hole smaller than max_hole_fraction x the
//     largest component is filled. Larger holes (the gap between an arm and
//     the torso, between the legs) are kept;
//  5. contours traced again when 3 or 4 changed anything.
// Foreground is 8-connected, holes 4-connected (contour.h).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/silhouette/contour.h"

namespace skelcap {

struct CleanupOptions {
  // Radius of the square opening / closing kernels, pixels (>= 0, 0 = off).
  // No opening by default: a 3x3 opening erases everything thinner than 3 px
  // (fingers, the edges of the shoes), and a part missing in one view is
  // missing from the visual hull; isolated speckle is removed by step 3, and
  // speckle stuck to the body only adds a pixel here and there, which the
  // other views carve away. On the walk from colour images (frames 0-99) the
  // opening cost recall 0.9962 -> 0.9999 (docs/results/silhouette.md).
  int open_radius_px = 0;
  // No closing by default either: a 3x3 closing also bridges the 1-2 px
  // gaps between an arm and the torso or between the legs, which the
  // visual hull needs to carve them apart (walk frame 76 from colour
  // images: precision 0.973 in cam00 with it, 0.998 without). Tracked from
  // colour images (docs/results/silhouette.md, session 5), closing 1 -> 0:
  // standard walk 52.9 -> 34.9 mm (414 frames), a second walk (synth seed 7,
  // 200 frames) 51.0 -> 36.9 mm, the kick 50.1 -> 47.1 mm; IoU against the
  // exact masks 0.9906 -> 0.9982 on the kick's 774 camera frames.
  int close_radius_px = 0;
  // Components with filled area < this fraction of the largest are removed
  // (in [0, 1); 0 keeps every component). A hand seen from the front is
  // about 2% of the body's silhouette, so it stays.
  double min_component_fraction = 0.005;
  // Holes with area < this fraction of the largest component are filled
  // (in [0, 1); 0 fills nothing).
  double max_hole_fraction = 0.002;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct CleanupStats {
  int raw_foreground_px = 0;  // before step 1
  int components = 0;         // kept outer boundaries
  int holes = 0;              // kept holes
  int removed_components = 0;
  int filled_holes = 0;
  int64_t foreground_px = 0;  // after step 5 (= area of the contours)
};

// Buffers reused between frames.
struct CleanupWorkspace {
  cv::Mat morph;    // CV_8U, H x W
  cv::Mat padded;   // CV_8U, (H+2) x (W+2): the cleaned mask with a zero border
  cv::Mat visited;  // tracer flags
  cv::Mat kernel_open, kernel_close;
  int kernel_open_radius = -1, kernel_close_radius = -1;
  // The cleaned mask (H x W view into `padded`, values 0 / 255).
  cv::Mat Mask() const { return padded(cv::Rect(1, 1, padded.cols - 2, padded.rows - 2)); }
};

// Cleans `raw` (CV_8U, nonzero = foreground) into workspace->Mask() and
// writes the crack contours of the cleaned mask into *contours.
CleanupStats CleanupMask(const cv::Mat& raw, const CleanupOptions& options,
                         CleanupWorkspace* workspace, std::vector<CrackContour>* contours);

}  // namespace skelcap
