// The body model adapts to the person: segment lengths estimated from the
// medial points of a few tracked frames (docs/results/size.md, session 9).
//
// The built-in model's lengths are a height times fixed ratios; a person of
// other proportions (or the paper's size experiment, body/model_
// perturbation.h) is tracked with segments that are too long or too short.
// AdaptSegmentLengths alternates, over K frames whose poses are known
// roughly (the tracker's first K frames):
//   1. each frame's pose is fitted by EM (PoseFitter) on the current model;
//   2. the E-step's attachments are taken at those poses, and the 12 length
//      factors (log scale, one per segment) are moved by a few Gauss-Newton
//      steps on
//        sum_frames sum_pairs w_ij d(X_i, s_j(pose, lengths))^2 / sigma_j^2
//        + sum_j (log factor_j / prior_sigma)^2
//        + sum_frames,end segments ((primitive length - the points' reach) / tip_sigma_m)^2
//      with the poses held (d is the fit's point-to-primitive distance).
// The distance alone does not see a segment that reaches past its points
// (an end segment too long costs nothing), hence the tip term: for the
// head, forearms and shins, the reach of their points along the primitive
// (the tip_quantile of the attached points' projections, divided by
// tip_reach_fraction, the share of the primitive the points cover on a
// model of the right size). The floor contact of the fit options (if any)
// is a residual too: the lower ankle at the model's ankle height.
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
  void Check() const;
};

struct LengthAdaptResult {
  // New length / starting length, per segment (kSegmentNames order).
  std::array<double, kNumSegments> factors{};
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
