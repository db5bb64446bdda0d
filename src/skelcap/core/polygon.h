// Silhouette polygons: the interface between the silhouette stage and the
// hull. Coordinates are pixels (types.h convention); the silhouette stage
// produces them in distorted pixels and UndistortSilhouette maps them to
// ideal pixels for the hull.
//
// Orientation: an outer boundary has positive signed (shoelace) area in pixel
// coordinates, a hole negative. (With y down, positive shoelace area is
// clockwise as seen on screen.) Contours are closed implicitly: the last point
// connects to the first; no point is repeated.
#pragma once

#include <vector>

#include "skelcap/core/types.h"

namespace skelcap {

struct Camera;

struct Contour {
  std::vector<Vec2> points;
  bool is_hole = false;
};

// All contours of one camera at one frame. Holes lie inside outer boundaries.
struct Silhouette {
  std::vector<Contour> contours;
  bool empty() const { return contours.empty(); }
};

// Shoelace signed area (pixels^2).
double SignedArea(const std::vector<Vec2>& polygon);
// Sum of signed areas of all contours (outer positive, holes negative).
double Area(const Silhouette& silhouette);
// Even-odd rule over all contours; points exactly on an edge are undefined.
bool Contains(const Silhouette& silhouette, const Vec2& point);
// The x coordinates, sorted, where the contours' edges cross the horizontal
// line at height y (an edge counts when exactly one end lies below or on y, as
// in Contains), written to *xs (cleared first). Between xs[2k] and xs[2k+1]
// the line is inside the silhouette by the even-odd rule: the scanline fill
// of a mask.
void RowCrossings(const Silhouette& silhouette, double y, std::vector<double>* xs);
// Reverses contours whose orientation disagrees with is_hole.
void FixOrientation(Silhouette* silhouette);
// Maps every vertex from distorted to ideal pixels of `camera`.
Silhouette UndistortSilhouette(const Silhouette& silhouette, const Camera& camera);

}  // namespace skelcap
