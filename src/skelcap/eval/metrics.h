// Pose error metrics against ground truth (issue 8, `skelcap eval`).
//
// Frames are matched by frame number. A truth frame whose prediction is
// missing or has no estimate counts as "missing"; it is also mistracked
// (a frame without a pose is not a tracked frame). Truth frames without an
// estimate are skipped.
//
// Two mistracking counts: by position (a joint farther than a distance from
// the truth) and by direction (a bone pointing farther than an angle from the
// truth's). The second does not depend on the bones' lengths: with a model
// whose segments are 20 % too short every joint is off by centimetres even
// when the pose is right, so the model-size experiment (paper §5) is judged
// by direction, the closest to the paper's by-eye "partially mistracked".
//
// Systematic offsets: the mean of (predicted - truth) per joint in the
// truth's body frame (x forward, y left, z up; left = the horizontal
// direction from the right hip to the left hip, forward = left x up), and
// the MPJPE that is left once each joint's constant offset is removed. A
// model whose joints sit at other places in the flesh than the truth's (a
// spine through the torso's middle, the truth's along the back) gives a
// constant offset in the body frame that no tracking can remove; the rest
// is the pose error proper.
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
  // A frame is mistracked by direction when any of the kEvalBoneSegments points
  // farther than this from the truth's bone, radians; in (0, pi].
  double bone_threshold_rad = 30.0 * 3.14159265358979323846 / 180.0;
  // How many of the worst frames to list; >= 0.
  int num_worst_frames = 10;
  void Check() const;
};

// The bones compared by direction: the model's segments that a joint drives
// and the spine (core/joints.h kModelSegmentJoints: spine, head, upper arms,
// forearms, thighs, shins); not the shoulder and hip bars fixed to the root.
inline constexpr int kNumEvalBones = 10;
inline constexpr std::array<int, kNumEvalBones> kEvalBoneSegments = {0, 3, 4, 5, 6, 7, 8, 9, 10, 11};
inline const char* EvalBoneName(int b) { return kModelSegmentNames[kEvalBoneSegments[b]]; }

// Angle between two bone vectors, radians in [0, pi]; 0 when either is zero.
double BoneAngle(const Vec3& a, const Vec3& b);

struct FrameError {
  int frame = 0;
  double mean_m = 0.0;  // mean joint error in this frame
  double max_m = 0.0;   // largest joint error
  int worst_joint = -1;  // Joint index of max_m
  double max_bone_rad = 0.0;  // largest bone direction error
  int worst_bone = -1;        // kEvalBoneSegments index of max_bone_rad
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
  double mistrack_threshold_m = 0.0;
  int mistracked_frames = 0;            // includes missing frames
  std::vector<int> mistracked_frame_ids;  // ascending
  // By direction: frames with a bone farther than bone_threshold_rad from the
  // truth's, including missing frames; mean angle per bone over compared frames.
  double bone_threshold_rad = 0.0;
  int bone_off_frames = 0;
  std::vector<int> bone_off_frame_ids;  // ascending
  double mean_bone_rad = 0.0;           // over every bone of every compared frame
  std::array<double, kNumEvalBones> per_bone_mean_rad{};
  // Mean (predicted - truth) per joint in the truth's body frame (x forward,
  // y left, z up), over the compared frames whose truth hips are apart
  // horizontally (offset_frames); and the MPJPE over those frames with each
  // joint's mean offset removed (<= their MPJPE up to the frames excluded).
  int offset_frames = 0;
  std::array<Vec3, kNumJoints> per_joint_offset_m = [] {
    std::array<Vec3, kNumJoints> zero;  // Eigen does not zero on {}
    for (Vec3& v : zero) v.setZero();
    return zero;
  }();
  double debiased_mpjpe_m = 0.0;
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
