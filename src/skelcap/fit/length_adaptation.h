// The body model adapts to the person: segment lengths estimated from the
// medial points of a few tracked frames (docs/results/size.md, session 9).
//
// The built-in model's lengths are a height times fixed ratios; a person of
// other proportions (or the paper's size experiment, body/model_
// perturbation.h) is tracked with segments that are too long or too short.
// AdaptSegmentLengths alternates, over K frames whose poses are known
// roughly (the tracker's first K frames):
//   1. each frame's pose is fitted by EM (PoseFitter) on the current model;
//   2. the E-step's attachments are taken at those poses, and the log length
//      factors and the K poses are moved together by a few damped
//      Gauss-Newton steps on
//        sum_frames sum_pairs w_ij d(X_i, s_j(pose, lengths))^2 / sigma_j^2
//        + coverage_weight sum_frames sum_j support_j log factor_j
//        + sum_j (log factor_j / prior_sigma)^2
//      (d is the fit's point-to-primitive distance; the floor contact and
//      joint limits of the fit options are residuals too).
// The distance alone does not see a segment that reaches past its points
// (an end segment too long costs nothing), hence the coverage term: the
// 1 / length of a density uniform along the primitive.
// A descent that leaves the head without points is run again from two other
// starts (LengthAdaptOptions::restart_change); the more likely result is kept.
// Only the segments named in LengthAdaptOptions::segments move, and with
// `symmetric` a left/right pair moves as one (docs/results/size.md, session
// 10: on a model of the right size the estimate is biased for the head,
// hips, upper arms and shins on every motion measured).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/pose_fitter.h"

namespace skelcap {

struct LengthAdaptOptions {
  int rounds = 12;              // pose fits + length steps; >= 1
  int gauss_newton_steps = 4;   // joint steps per round (attachments fixed); >= 1
  double prior_sigma = 0.05;    // of each log length factor, towards the start; > 0
  double max_step = 0.05;       // largest change of a log factor per step; > 0
  // Factors are kept within [1 / (1 + max_change), 1 + max_change]; > 0.
  double max_change = 0.5;
  // Weight of the coverage term (see above); >= 0.
  double coverage_weight = 0.25;
  // The segments whose length is estimated, as a comma-separated list of
  // kSegmentNames ("all" = every one); names joined by '+' share one factor
  // ("spine+head": the neck-to-head chain scaled as one). The others keep
  // their starting length (factor 1). Unknown or repeated names are an
  // error.
  //
  // The default is the spine alone: on a model of the right size (first 8
  // frames of the walk, kick, 131_01, 01_01) its estimate is 0.95-1.02,
  // where the head's is 1.08-1.30, the hips' 1.05-1.11, the upper arms'
  // 0.80-0.93, the shins' 0.75-1.12, and the thighs' 1.08 on the walk once
  // the hips are held (docs/results/size.md, session 10).
  std::string segments = "spine";
  // Left and right segments of a pair (upper arms, forearms, thighs, shins)
  // share one factor (both must then be in `segments`, or neither).
  bool symmetric = false;
  // A factor estimated within [1 / (1 + min_change), 1 + min_change] is
  // not applied (taken as 1): the estimator's bias on a model of the right
  // size (the spine's 0.95 on the kick) is not evidence of a wrong length.
  // >= 0 (0 = every estimate applied).
  double min_change = 0.07;
  // The objective has local minima in the lengths: a spine too long that
  // reaches into the skull takes the head's points, and the head, hung above
  // them with none, gives the spine no reason to shorten (the walk, 20 %
  // seed 13: spine +20 %, legs +20 %, head -20 %; the descent from the
  // starting model keeps 0.999 with the head's support 0.9 points per frame
  // of ~960, where the other runs of the size bench's seeds 1-15 at 10-20 %
  // and the right model give it 11-53). When the head's support at the end
  // of that descent is below restart_head_share of the points (mean per
  // frame), the descent is also started with every free factor at
  // 1 - restart_change and at 1 + restart_change, and the result whose
  // model (min_change applied) explains the frames better is kept: each
  // frame fitted on it from either descent's pose with the angle prior off,
  // the more likely fit taken, the mean log-likelihood per point compared.
  // A result with the same applied factors as the one kept is not compared.
  // Not for every run: on a head that has its points the likelihood
  // prefers a spine shortened for a head too long (20 % seeds 2 and 7: 0.74
  // for 0.83 wanted, 0 -> 9 frames off); docs/results/size.md, session 15.
  // A restart whose result still leaves the head below restart_head_share
  // of the points is the same minimum and is not kept, however likely
  // (restart_feed_head; the size bench's 30 % seed 4: 1.15 ends at 0.867
  // with the head at 1.7 points, "more likely" than 0.872 with 1.8).
  // Session 15 had the restarts off (0.15 with the share 0.01: 20 % over
  // seeds 1-15 10.5 -> 5.0 frames off per 100, but 30 % seeds 1-5 27.4 ->
  // 34.4, seed 3 7 -> 41, seed 4 31 -> 32). The share is 0.007 (about 7
  // points of ~960; session 16): the first descents' heads on the size
  // bench's walk, seeds 1-15, have 11-53 points at 10-20 % but seeds 13 and
  // 15 at 20 % (0.9 and 3.6), 10-54 at 30 % but seeds 4, 7, 13 (1.8, 4.8,
  // 2.7) and seeds 3 and 15 (9.2 each), where a restart's spine shortened
  // nearer the truth (seed 3: 0.816 for 0.769) loses the right forearm (7 ->
  // 41 frames off). A value set between those runs; docs/results/size.md,
  // session 16. restart_change in [0, 0.5) (0 = one descent),
  // restart_head_share in [0, 1].
  double restart_change = 0.15;
  double restart_head_share = 0.007;
  bool restart_feed_head = true;
  void Check() const;
  // `segments` and `symmetric` parsed: per segment the index of its factor
  // (0, 1, ... in segment order of first appearance), -1 when it keeps its
  // length. Throws skelcap::Error naming an unknown segment.
  std::array<int, kNumSegments> SegmentGroups() const;
};

struct LengthAdaptResult {
  // New length / starting length, per segment (kSegmentNames order).
  std::array<double, kNumSegments> factors{};
  // The estimate before min_change (equal to factors where applied).
  std::array<double, kNumSegments> estimate{};
  bool changed = false;        // some factor is not 1
  ModelSpec spec;              // the starting spec with the lengths multiplied
  double cost_before = 0.0;    // objective at the start (mean per frame)
  double cost_after = 0.0;     // at the end, poses refitted
  int rounds = 0;
  std::string Brief() const;   // "spine 0.83, shoulders 1.02, ..."
};

// Adapts the lengths of `model` to the frames (points per frame, world m);
// *poses (one per frame, in: their poses on `model`, out: their poses on the
// adapted model). `fit` is the per-frame fit (its floor contact is used).
// Throws skelcap::Error on bad options or mismatched sizes.
LengthAdaptResult AdaptSegmentLengths(const BodyModel& model,
                                      const std::vector<std::vector<Vec3>>& frames,
                                      const FitOptions& fit, const LengthAdaptOptions& options,
                                      std::vector<Pose>* poses);

// `spec` with segment s's length_fraction multiplied by factors[s].
ModelSpec ScaleSegmentLengths(const ModelSpec& spec, const std::array<double, kNumSegments>& factors);

}  // namespace skelcap
