// Simplification of all the contours of one camera at once, such that the
// simplified polygons stay simple and mutually disjoint (issue 5: the exact
// hull reports kFailed when the contours it is given cross; paper Sec. 3.1).
//
// Plain Douglas-Peucker (SimplifyClosedPolygon, contour.h) simplifies each
// contour on its own: at coarse tolerances (>= 1 px) a shortcut of an outer
// boundary can pass through a nearby hole or another outer boundary, or the
// two sides of a thin sliver can cross. SimplifyCrackContours starts from the
// same Douglas-Peucker result and then repairs it: every segment is checked
// against every other current segment of the camera (a uniform grid of
// segments; exact integer orientation predicates on the crack corners), and a
// segment that crosses or touches another one is rejected: its chain is split
// at its farthest vertex (the next Douglas-Peucker split point, now kept even
// though it is within the tolerance) and both halves are simplified again
// with the tolerance. The larger of the two conflicting chains is split
// first; this repeats until no conflict is left, which always happens
// because the traced crack contours themselves are simple and disjoint.
//
// Guarantees of the output:
//  - every vertex is a traced crack corner (half-integer pixel coordinates),
//    every dropped corner is within tolerance_px of the segment that replaces
//    it (as plain Douglas-Peucker);
//  - no two segments of one camera's contours intersect, except adjacent
//    segments of a polygon at their shared vertex, and at the pixel corners
//    where the traced boundary itself touches (two 8-connected pixels
//    meeting diagonally: two boundary passes share the corner). At such a
//    shared corner the two passes touch but never cross (checked with the
//    cyclic order of their four edges);
//  - when plain Douglas-Peucker already satisfies this, the output is
//    exactly its output (same vertices, bit for bit).
#pragma once

#include <cstdint>
#include <vector>

#include "skelcap/core/polygon.h"
#include "skelcap/silhouette/contour.h"

namespace skelcap {

struct ContourSimplifyOptions {
  // Douglas-Peucker tolerance, pixels (> 0, finite).
  double tolerance_px = 0.7;
  // Repair crossings and touchings between the simplified contours (false =
  // plain per-contour Douglas-Peucker, the behaviour before session 5).
  bool keep_disjoint = true;
  // Side of a cell of the segment grid, pixels (in [2, 1024]).
  int grid_cell_px = 16;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct ContourSimplifyStats {
  int vertices = 0;            // vertices of the output polygons
  int rejected_shortcuts = 0;  // segments split because they met another one
  int added_vertices = 0;      // vertices kept beyond plain Douglas-Peucker
  int shared_corners = 0;      // passes through corners shared with a shortcut's pass (checked)
  int unresolved = 0;          // conflicts between unsplittable (traced) edges: 0 for
                               // crack contours; > 0 only for inconsistent input
};

// Reusable buffers (no allocation per frame once warm).
struct ContourSimplifyWorkspace {
  struct Segment {
    int contour;
    int a, b;  // chain indices in [0, n] of that contour (n = vertex 0 again)
    bool alive;
    cv::Point p, q;  // the corners at a and b
  };
  std::vector<Vec2> points;         // pixel coordinates of the current contour
  std::vector<int> first;           // per contour: offset of its keep flags
  std::vector<char> keep;           // keep flags, n + 1 per contour
  std::vector<int> stack;           // Douglas-Peucker ranges
  std::vector<Segment> segments;    // every segment ever made (dead ones flagged)
  std::vector<int> worklist;        // segments to check
  std::vector<std::vector<int>> grid;
  std::vector<int> stamp;           // per segment: last query that saw it
  std::vector<int> conflicts;
  struct CornerPass {
    int64_t key;  // the corner's coordinates
    int contour, index;
    bool operator<(const CornerPass& o) const {
      return key != o.key ? key < o.key : contour != o.contour ? contour < o.contour : index < o.index;
    }
    bool operator==(const CornerPass& o) const {
      return key == o.key && contour == o.contour && index == o.index;
    }
  };
  std::vector<CornerPass> corner_passes;  // kept corners met by a non-adjacent segment
};

// Simplifies every contour of `contours` (the traced crack contours of one
// mask) into `out` (cleared first; one Contour per input contour, same order,
// is_hole from the sign of its area). Returns the counters.
ContourSimplifyStats SimplifyCrackContours(const std::vector<CrackContour>& contours,
                                           const ContourSimplifyOptions& options,
                                           std::vector<Contour>* out,
                                           ContourSimplifyWorkspace* workspace = nullptr);

}  // namespace skelcap
