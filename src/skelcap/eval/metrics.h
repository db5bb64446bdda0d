// Pose error metrics against ground truth (issue 8, `skelcap eval`).
//
// Frames are matched by frame number. A truth frame whose prediction is
// missing or has no estimate counts as "missing"; it is also mistracked
// (a frame without a pose is not a tracked frame). Truth frames without an
// estimate are skipped.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "skelcap/core/joints.h"

namespace skelcap {

struct EvalOptions {
  // A frame is mistracked when any joint is farther than this from the
  // truth, metres; > 0.
  double mistrack_threshold_m = 0.100;
  // PCK thresholds, metres, each > 0 (percentage of joints closer than t).
  std::vector<double> pck_thresholds_m = {0.050, 0.100, 0.150};
  // How many of the worst frames to list; >= 0.
  int num_worst_frames = 10;
  void Check() const;
};

struct FrameError {
  int frame = 0;
  double mean_m = 0.0;  // mean joint error in this frame
  double max_m = 0.0;   // largest joint error
  int worst_joint = -1;  // Joint index of max_m
};

struct EvalResult {
  int truth_frames = 0;     // truth frames with an estimate
  int compared_frames = 0;  // of those, frames with a prediction
  int missing_frames = 0;   // truth frames without a prediction
  double mpjpe_m = 0.0;     // mean per-joint position error over compared frames
  double median_m = 0.0;    // median joint error
  double max_m = 0.0;       // largest joint error
  std::array<double, kNumJoints> per_joint_mpjpe_m{};
  std::vector<double> pck;  // fraction in [0, 1] per EvalOptions::pck_thresholds_m
  std::vector<double> pck_thresholds_m;
  int mistracked_frames = 0;            // includes missing frames
  std::vector<int> mistracked_frame_ids;  // ascending
  std::vector<FrameError> worst_frames;   // by mean error, worst first
  std::vector<FrameError> per_frame;      // every compared frame, in frame order

  // Human-readable table (mm).
  std::string Report() const;
  // Machine-readable form, lengths in mm (format "skelcap-eval", version 1).
  nlohmann::json ToJson() const;
};

// Compares predicted joints with the truth. Throws skelcap::Error when the
// options are invalid or the truth has no frame with an estimate.
EvalResult EvaluateJoints(const JointTable& predicted, const JointTable& truth,
                          const EvalOptions& options = {});

}  // namespace skelcap
