// Accuracy of medial-axis points against true bone segments (issue 6: at
// least 95 % of the kept points within 3 cm of the bones, per body part).
//
// The bones are the 12 segments of the skeletal model (paper §2) drawn
// between the 15 truth joints of core/joints.h: spine (pelvis-neck),
// shoulders, hips, head (neck-head centre), upper arms, forearms, thighs,
// shins. Each point is assigned to its nearest segment. Hands and feet have no
// segment, so their points count against the forearms and shins.
#pragma once

#include <array>
#include <string>

#include "skelcap/core/joints.h"
#include "skelcap/medial/medial_axis.h"

namespace skelcap {

// The bones are the model segments (core/joints.h).
inline constexpr int kNumBones = kNumModelSegments;
inline constexpr const auto& kBoneNames = kModelSegmentNames;
inline constexpr const auto& kBoneJoints = kModelSegmentJoints;

struct BoneDistanceStats {
  double tolerance_m = 0.03;
  int num_points = 0;
  int num_within = 0;                   // points within tolerance of their bone
  std::array<int, kNumBones> points{};  // points assigned to each bone
  std::array<int, kNumBones> within{};  // ... of which within tolerance
  double FractionWithin() const { return num_points ? double(num_within) / num_points : 0.0; }
  // Multi-line table: one line per bone, then the total.
  std::string Report() const;
};

// tolerance_m > 0 (metres).
BoneDistanceStats MedialDistanceToBones(const MedialPoints& medial, const JointPositions& joints,
                                        double tolerance_m = 0.03);

}  // namespace skelcap
