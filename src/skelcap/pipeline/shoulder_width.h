// The shoulders' width measured from the visual hull (issue #8, the size
// experiment: docs/results/size.md, session 17).
//
// The length adaptation (fit/length_adaptation.h) cannot estimate the
// shoulders' bar from the first frames' medial points: the bar's ends hold ~9
// points a frame, and the arms' primitives, at their own wrong lengths, take
// the points that would place it (session 16). The bar is measured instead
// the way the height is (pipeline/track.cc, the hull tops): from the hull of a
// few frames, independently of the model. Each hull is cut by horizontal
// planes just below the shoulder joints (fractions of the body height); the
// cross-section's piece with the longest outline (the torso with the tops of
// both arms) has a breadth, its diameter on the floor plane (the largest
// distance between two of its points: the body is wider than deep there);
// the frame's breadth is the median over its planes and the measurement the
// median over the frames. The shoulder joints lie inside that breadth by
// about the upper arm's thickness on each side: the bar (joint centre to
// joint centre) is the breadth minus flesh_fraction of the height, a constant
// of the MakeHuman body (measured on the synthetic walk's first frames).
#pragma once

#include <string>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

struct ShoulderWidthOptions {
  // The cutting planes: `planes` heights evenly from low_fraction to
  // high_fraction of the body height (both in (0, 1), low <= high; planes
  // >= 1; one plane = low_fraction).
  double low_fraction = 0.76;
  double high_fraction = 0.80;
  int planes = 5;
  // Bar = breadth - flesh_fraction * height; [0, 0.5).
  double flesh_fraction = 0.062;
  void Check() const;  // throws skelcap::Error naming the field
};

// One cross-section of a hull by the plane z = z_m.
struct HullSection {
  int pieces = 0;           // connected pieces of the cross-section's outline
  double outline_m = 0.0;   // outline length of the longest piece
  double breadth_m = 0.0;   // its diameter on the floor plane (0 = no section)
  Vec3 end_a = Vec3::Zero(), end_b = Vec3::Zero();  // the two points at that distance
};

// The cross-section of a closed hull mesh by the plane z = z_m: each face's
// edges crossing the plane (one end below it, the other at or above) give
// the outline's points, a face's crossings paired in their order along the
// face's line of intersection, pieces joined through shared mesh edges.
HullSection CutHull(const HullMesh& mesh, double z_m);

struct ShoulderWidthResult {
  bool ok = false;                 // some hull had a section
  std::vector<double> breadth_m;   // per hull with a section: the median over its planes
  double breadth = 0.0;            // median over the hulls (m)
  double bar_m = 0.0;              // the shoulders' bar, joint centre to joint centre (m)
  std::string message;
};

// The bar measured on `hulls` of a person of height `height_m` standing on
// the floor (z = 0). Empty hulls are skipped; no section at all is
// ok = false with a message, never an error. Throws skelcap::Error on bad
// options or a height <= 0.
ShoulderWidthResult MeasureShoulderWidth(const std::vector<HullMesh>& hulls, double height_m,
                                         const ShoulderWidthOptions& options);

}  // namespace skelcap
