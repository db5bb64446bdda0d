// Silhouette contours on the pixel boundary (paper Sec. 3.1: the silhouette
// polygons whose viewing cones the exact visual hull intersects).
//
// A binary mask is turned into closed polygons that follow the *crack
// boundary*: the edges between foreground and background pixels. With pixel
// (c, r) covering [c-0.5, c+0.5] x [r-0.5, r+0.5] (core/types.h), every vertex
// of a traced contour lies at half-integer coordinates (c - 0.5, r - 0.5), so
//  - the signed area of all traced contours equals the foreground pixel count
//    exactly, and
//  - the even-odd point-in-polygon test (core/polygon.h Contains) at a pixel
//    centre gives exactly the mask value (a centre is never on a crack).
// Douglas-Peucker simplification then moves the boundary by at most the
// tolerance, so the area changes by at most tolerance * perimeter and only
// pixel centres within the tolerance of the boundary can change side.
//
// Connectivity: foreground is 8-connected, background (and so holes)
// 4-connected, the same convention as cv::findContours. Two foreground pixels
// that touch only at a corner belong to one component; its outer contour then
// passes twice through that corner (touching, never crossing).
//
// Orientation (core/polygon.h): outer boundaries have positive shoelace area
// in pixel coordinates, holes negative; the foreground is always on the side
// (-dy, dx) of an edge direction (dx, dy) (y down).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/polygon.h"

namespace skelcap {

// One traced contour before simplification, in integer corner coordinates:
// corner (i, j) is the pixel-coordinate point (i - 0.5, j - 0.5). Only the
// corners where the boundary turns are stored.
struct CrackContour {
  std::vector<cv::Point> corners;
  int64_t twice_area = 0;  // 2 x signed area in pixels^2 (> 0 outer, < 0 hole)
  bool is_hole() const { return twice_area < 0; }
  // Converts to pixel coordinates (no simplification).
  Contour ToContour() const;
};

// Reusable buffers of TraceCrackContours (no allocation per frame once warm).
struct CrackTraceWorkspace {
  cv::Mat padded;   // CV_8U, (H+2) x (W+2): mask with a zero border
  cv::Mat visited;  // CV_8U, same size: "top edge already traced" flags
};

// Traces every outer boundary and hole of `mask` (CV_8U, any nonzero value is
// foreground; size W x H >= 1 x 1). Contours are appended to *contours (which
// is cleared first) in raster order of their first top edge. `workspace` may
// be null (a temporary one is used).
void TraceCrackContours(const cv::Mat& mask, std::vector<CrackContour>* contours,
                        CrackTraceWorkspace* workspace = nullptr);

// As above for a mask already stored with a one-pixel zero border:
// `padded` is (H+2) x (W+2) CV_8U with zero first/last rows and columns; the
// image pixel (c, r) is padded(r + 1, c + 1). `visited` is resized as needed.
void TraceCrackContoursPadded(const cv::Mat& padded, cv::Mat* visited,
                              std::vector<CrackContour>* contours);

// Sets the pixels inside `contour` (even-odd scanline rule on its crack
// edges, exact: a pixel is set iff its centre is inside) to `value` in
// `mask` (CV_8U). `mask` may be a padded buffer: `offset` is added to the
// pixel coordinates (1 for a one-pixel border).
void FillCrackContour(const CrackContour& contour, uint8_t value, cv::Mat* mask, int offset = 0);

// Douglas-Peucker simplification of a closed polygon: every dropped vertex is
// within `tolerance_px` (> 0) of the segment that replaces it. The result
// keeps at least 3 vertices; a polygon that would collapse below 3 is
// returned unchanged. `scratch` (optional) is reused between calls.
std::vector<Vec2> SimplifyClosedPolygon(const std::vector<Vec2>& polygon, double tolerance_px,
                                        std::vector<int>* scratch = nullptr);

// The two building blocks of SimplifyClosedPolygon, shared with
// SimplifyCrackContours (contour_simplify.h) so that both give the same
// vertices. `ring` has n vertices; chain index n stands for vertex 0 again.
// DouglasPeuckerChain sets keep[i] = 1 for the vertices a < i < b that
// Douglas-Peucker keeps on the chain a..b (a < b <= n) at `tolerance_px`;
// `stack` is scratch (left as it was found). FarthestRingVertex is the
// vertex farthest from vertex 0 (the first one on ties), where the ring is
// split into two chains. FarthestFromChord is the vertex a < i < b farthest
// from the segment between chain vertices a and b (the first one on ties;
// b - a >= 2), its squared distance in *d2: the split point of
// Douglas-Peucker.
void DouglasPeuckerChain(const Vec2* ring, int n, int a, int b, double tolerance_px, char* keep,
                         std::vector<int>* stack);
int FarthestRingVertex(const Vec2* ring, int n);
int FarthestFromChord(const Vec2* ring, int n, int a, int b, double* d2);

// Perimeter of a closed polygon (pixels).
double Perimeter(const std::vector<Vec2>& polygon);

}  // namespace skelcap
