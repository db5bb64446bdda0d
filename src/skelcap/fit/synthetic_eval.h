// Tracking accuracy on a synthetic walk with exact truth (fit/synthetic_points.h):
// MPJPE per joint, frames with any joint more than 100 mm off, iterations and
// time per frame. Used by `skelcap fit --synthetic` and docs/results/fit.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/fit/tracker.h"

namespace skelcap {

struct SyntheticEvalOptions {
  int num_frames = 270;  // 10 s at 27 fps; >= 1
  WalkOptions walk;
  PointSamplingOptions sampling;
  TrackerOptions tracker;
  double truth_height_m = 1.75;  // the walking body
  double model_height_m = 1.75;  // the fitted model (paper §5.3: model errors)
  double length_error = 0.0;     // truth segment lengths scaled by U[1-e, 1+e]; [0, 0.9)
  uint32_t seed = 1;
  double mistrack_threshold_m = 0.1;  // a frame is mistracked if any joint is further off
  void Check() const;
};

struct SyntheticEvalReport {
  int num_frames = 0;
  int frames_with_pose = 0;
  std::array<double, kNumJoints> mpjpe_per_joint_m{};
  double mpjpe_m = 0.0;
  int mistracked_frames = 0;
  // Frames where a left limb's joint is nearer the right truth joint than
  // its own (and > 5 cm from it): left/right swaps.
  int left_right_swaps = 0;
  double mean_em_iterations = 0.0;
  double mean_lm_iterations = 0.0;
  double mean_points = 0.0;
  double mean_ms = 0.0;                // per frame, tracking only (excluding the first frame)
  double first_frame_ms = 0.0;         // automatic initialization
  std::array<int, 7> status_counts{};  // by FrameStatus
  std::string Report() const;          // multi-line table
};

// Fits ModelSpec::Default() (or `spec`) at model_height_m to points sampled
// from the walk of the truth body.
SyntheticEvalReport EvaluateSyntheticWalk(const SyntheticEvalOptions& options,
                                          const ModelSpec& spec = ModelSpec::Default());

}  // namespace skelcap
