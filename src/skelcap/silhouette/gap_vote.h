// Cross-view restoration of what one view's mask lost in a small gap (a hole
// or a thin cut), by a vote of the other views, before the visual hull
// (paper Sec. 3.1; issue 8's strong-noise experiment).
//
// Why across views: the hull is the intersection of all the views' cones, so
// a hole of radius 3-9 px punched across an 8 px wide forearm in ONE view
// removes the forearm beyond the cut from the hull, although every other view
// still sees it. A closing of that one mask alone would re-join the cut but
// also the true narrow gaps (between an arm and the torso, between the legs),
// which it cannot tell from a cut. The other views can: a true gap of view i
// is seen through by at least one other view (the one on the opposite side
// sees the same gap), a cut is not.
//
// Rule, per view i:
//  1. the gap regions: the 8-connected components of the pixels that a
//     closing of view i's mask by a disc of radius close_radius_px adds
//     (holes of radius up to close_radius_px, cuts up to twice as wide);
//     only those that would change the mask's topology are looked at: a hole
//     that the closing fills whole, or a bridge touching two or more of the
//     mask's outer components (a cut limb; looked for within 2 r + 2 px of
//     each component but the largest). A notch of one component (the
//     crotch, between a hand and the hip) is left alone: on the exact walk
//     the vote below passed ~45 % of all gap pixels, nearly all in such
//     notches, where the 5-view hull is fatter than the 6-view one in thin
//     wedges along view i's outline;
//  2. the vote: a gap pixel passes when its viewing ray (through its
//     centre, world frame) has a sample point, every step_m along it, that
//     projects into the foreground of all the other views but at most
//     max_dissenting_views of them (a point behind a camera or outside its
//     image counts as background there);
//  3. a hole is restored (its passing pixels set to 255) when at least
//     min_hole_fill_fraction of it passed and it is compact
//     (min_hole_aspect); a bridge, the 8-connected pieces of its passing
//     pixels that join two of the mask's outer components which the other
//     views see (at least half of 32 of their pixels, evenly spread, pass the
//     vote: a blob of noise next to the body, seen by view i alone, is not
//     joined to it).
//     Around a true gap the other views agree only along its rim (the
//     wedges again), which neither fills a hole nor joins two components.
// All votes read the masks as they came in, so the result does not depend on
// the order of the views.
//
// The search along a ray is limited to where it projects inside the
// foreground box of every other view (exact for views without distortion,
// a box enlarged by 5 % for the others); a point must also lie at least
// min_depth_m in front of view i.
//
// Masks are CV_8U of each camera's size, nonzero = foreground, in distorted
// pixels as Camera::Project gives them (pixel (u, v) covers [u, u+1) x
// [v, v+1)).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"

namespace skelcap {

struct GapVoteOptions {
  // Off keeps the masks as they are; so do fewer than 3 views. Off by
  // default (docs/results/silhouette.md, session 11): on the strong-noise
  // walk it took 66.1 mm / 88 frames > 100 mm to 59.7 / 64, but on the
  // moderate-noise walk the better masks of frame 0 flipped the automatic
  // start to the mirrored pose (36.9 -> 217.5 mm), and it costs ~3.5 ms CPU
  // per exact-walk frame, 6-13 ms on noisy masks.
  bool enabled = false;
  // Radius of the closing that defines a small gap, pixels; >= 1. The strong
  // noise of `skelcap synth` punches holes of radius 3-9 px.
  int close_radius_px = 9;
  // Other views that may see background at the restoring point; >= 0 and
  // less than the number of views minus 2 (at least two views must agree).
  // 0 (all other views agree) keeps true gaps that the opposite view also
  // sees through.
  int max_dissenting_views = 0;
  // A hole is restored only when at least this fraction of its pixels pass
  // the vote; (0, 1]. Around a true hole (an arm against the torso) the
  // other views agree only along its rim (thin wedges of the 5-view hull).
  double min_hole_fill_fraction = 0.9;
  // A hole is restored only when it is compact: the minor over the major
  // axis of its pixels' second moments at least this, [0, 1] (a disc 1,
  // a 3 x 30 px sliver 0.1). A true gap that only view i sees through (an
  // arm close to the torso) is a sliver between two limbs; what noise or
  // a missed patch of colour takes out of a body part is a blob.
  double min_hole_aspect = 0.4;
  // Step between the sample points along a ray, m; > 0. A forearm 5-8 cm
  // thick is crossed by 5-8 samples at 1 cm.
  double step_m = 0.01;
  // Nearest sample in front of the restoring view's camera, m; > 0.
  double min_depth_m = 0.1;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct GapVoteStats {
  bool ran = false;                // enabled and the masks were examined
  std::vector<int> candidate_px;   // per view, background pixels in a small gap (rule 1)
  std::vector<int> restored_px;    // per view, pixels restored (rules 1 and 2)
  int64_t samples = 0;             // sample points visited over all rays
  double total_ms = 0.0;
  int64_t TotalRestoredPx() const;
};

// Restores the voted gap pixels in `masks` (one per camera, see above).
// Throws skelcap::Error naming the camera on a mask of the wrong size or
// type, and on bad options.
GapVoteStats RestoreVotedGaps(const std::vector<Camera>& cameras, const GapVoteOptions& options,
                              std::vector<cv::Mat>* masks);

}  // namespace skelcap
