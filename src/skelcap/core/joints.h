// The 15-joint table shared by ground truth and tracking output
// (docs/FORMATS.md, "joints3d.csv"). Metres, world frame.
//  pelvis  = midpoint of the two hip joint centres
//  neck    = base of the neck, between the shoulders
//  head    = centre of the head
//  others  = joint rotation centres
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "skelcap/core/types.h"

namespace skelcap {

enum Joint : int {
  kPelvis = 0,
  kNeck,
  kHead,
  kLShoulder,
  kLElbow,
  kLWrist,
  kRShoulder,
  kRElbow,
  kRWrist,
  kLHip,
  kLKnee,
  kLAnkle,
  kRHip,
  kRKnee,
  kRAnkle,
  kNumJoints
};

inline constexpr std::array<const char*, kNumJoints> kJointNames = {
    "pelvis",  "neck",  "head",  "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow",
    "r_wrist", "l_hip", "l_knee", "l_ankle",   "r_hip",   "r_knee",  "r_ankle"};

using JointPositions = std::array<Vec3, kNumJoints>;

// One row per frame; a frame without an estimate has joints == nullopt
// (written as empty fields).
struct JointTable {
  struct Row {
    int frame = 0;
    std::optional<JointPositions> joints;
  };
  std::vector<Row> rows;
};

}  // namespace skelcap
