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

// The 12 segments of the skeletal model (paper §2; body/skeleton_model.h) and
// the two table joints each spans: spine (pelvis-neck), shoulders
// (l_shoulder-r_shoulder), hips (l_hip-r_hip), head (neck-head centre), upper
// arms (shoulder-elbow), forearms (elbow-wrist), thighs (hip-knee), shins
// (knee-ankle). Truth segment lengths (gt/body.json) and bone distances are
// measured between these joints.
inline constexpr int kNumModelSegments = 12;
inline constexpr std::array<const char*, kNumModelSegments> kModelSegmentNames = {
    "spine",       "shoulders", "hips",    "head",   "l_upper_arm", "l_forearm",
    "r_upper_arm", "r_forearm", "l_thigh", "l_shin", "r_thigh",     "r_shin"};
inline constexpr std::array<std::array<Joint, 2>, kNumModelSegments> kModelSegmentJoints = {{
    {kPelvis, kNeck},
    {kLShoulder, kRShoulder},
    {kLHip, kRHip},
    {kNeck, kHead},
    {kLShoulder, kLElbow},
    {kLElbow, kLWrist},
    {kRShoulder, kRElbow},
    {kRElbow, kRWrist},
    {kLHip, kLKnee},
    {kLKnee, kLAnkle},
    {kRHip, kRKnee},
    {kRKnee, kRAnkle},
}};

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
