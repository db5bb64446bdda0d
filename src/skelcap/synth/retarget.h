// Retargeting a BVH motion onto the MakeHuman rig by bone directions.
//
// The MakeHuman body keeps its own proportions (bone lengths); it takes from
// the motion the directions of its limbs and the root trajectory:
//  - A kDirection row maps a BVH bone (bvh_joint -> bvh_end, their zero-pose
//    positions) onto a MakeHuman segment (mh_start -> mh_end, rest points).
//    Its bones get the world rotation  G(t) = W R_j(t) W^T Q,  where R_j(t) is
//    the BVH joint's global rotation, W = world_from_bvh (y up -> z up) and Q
//    the smallest rotation taking the rest MakeHuman segment direction onto
//    the BVH zero-pose bone direction. So the segment points exactly along
//    the BVH bone in every frame (when bvh_end is a child of bvh_joint; else
//    along the zero-pose direction carried by R_j), and the twist about the
//    bone follows the BVH joint with the rest twist of the smallest rotation.
//  - A kFollowParent row (the root, hips, clavicles) copies the BVH joint's
//    rotation relative to its parent: Q is that of the row driving the
//    MakeHuman parent (identity for the root), so a zero BVH local rotation
//    leaves the bone at rest relative to its parent.
//  - Bones in no row (fingers, face, breast, ...) stay at rest relative to
//    their parent.
//  - Root trajectory: the root bone is translated so that the rest midpoint
//    of the two MakeHuman hip joints lands on  s * W * (BVH hip midpoint),
//    with s = MakeHuman leg length / BVH leg length (hip-knee-ankle, rest and
//    zero pose). The caller adds its own constant offset (floor, centring).
//
// Names in a table are '|'-separated alternatives, tried in order, so one
// table covers the CMU conversions' naming schemes (cgspeed "LeftUpLeg ...
// LeftArm" and the older "LeftHip ... LeftCollar LeftShoulder").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/io/bvh.h"
#include "skelcap/synth/makehuman.h"

namespace skelcap {

// A point of the rest MakeHuman rig: a bone's head or tail.
struct RigPoint {
  std::string bone;
  bool tail = false;  // false: head
};

enum class RetargetMode : uint8_t { kDirection, kFollowParent };

struct RetargetRow {
  RetargetMode mode = RetargetMode::kDirection;
  std::string bvh_joint;              // drives the rotation
  std::string bvh_end;                // kDirection: the joint the BVH bone points to
  RigPoint mh_start, mh_end;          // kDirection: the MakeHuman segment
  std::vector<std::string> mh_bones;  // the bones that take G(t)
};

struct RetargetTable {
  // In MakeHuman hierarchy order: the row driving a bone's parent comes first.
  std::vector<RetargetRow> rows;
  std::array<std::string, 2> bvh_hips;  // left, right hip joints (BVH)
  std::array<std::string, 2> mh_hips;   // bones whose heads are the hip joints
  std::array<std::string, 3> bvh_leg;   // hip, knee, ankle joints (BVH)
  std::array<std::string, 3> mh_leg;    // bones whose heads are hip, knee, ankle
};

// CMU (cgspeed BVH conversions) -> MakeHuman default rig.
const RetargetTable& CmuToMakeHumanTable();

class Retargeter {
 public:
  // Copies `motion` and `rig`; `rig` is the rest rig in
  // world axes (any scale: the trajectory scale adapts). Throws
  // skelcap::Error naming the joint or bone of the table that is missing.
  Retargeter(const BvhMotion& motion, const std::vector<MakeHumanBone>& rig,
             const RetargetTable& table);

  int NumSourceFrames() const { return num_frames_; }
  double SourceFrameTime() const { return frame_time_s_; }
  // s, the root trajectory scale (MakeHuman leg / BVH leg).
  double TrajectoryScale() const { return trajectory_scale_; }
  // Rigid motion of every bone, rest -> posed world (#B), at the fractional
  // source frame `source_frame` in [0, NumSourceFrames()-1]: the BVH pose is
  // interpolated (slerp of local rotations, lerp of local translations).
  void Pose(double source_frame, std::vector<Rigid3>* posed_from_rest) const;
  // BVH joint positions at `source_frame` in the skelcap world axes, scaled
  // by TrajectoryScale() (#BVH joints), as used by Pose().
  void BvhPositions(double source_frame, std::vector<Vec3>* positions) const;

  // Resolved rows, for tests: BVH joint indices and rest segment points.
  struct ResolvedRow {
    RetargetMode mode;
    int bvh_joint = -1, bvh_end = -1;
    int mh_start_bone = -1, mh_end_bone = -1;
    bool mh_start_tail = false, mh_end_tail = false;
    std::vector<int> mh_bones;
    Mat3 q = Mat3::Identity();
  };
  const std::vector<ResolvedRow>& Rows() const { return rows_; }

 private:
  void BvhGlobal(double source_frame, std::vector<Rigid3>* world_from_joint) const;

  BvhMotion motion_;
  std::vector<MakeHumanBone> rig_;
  std::vector<ResolvedRow> rows_;
  std::vector<int> row_of_bone_;  // #B, -1 = follows the parent at rest
  std::array<int, 2> bvh_hips_{}, mh_hips_{};
  int num_frames_ = 0;
  double frame_time_s_ = 0;
  double trajectory_scale_ = 1;
};

}  // namespace skelcap
