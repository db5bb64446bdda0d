// Animation exports of a tracked sequence (issue 8): BVH for Blender and
// other animation tools, OpenSim TRC markers, and the way back from a BVH to
// the 15-joint table (to check an export against joints3d.csv).
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/joints.h"
#include "skelcap/io/bvh.h"

namespace skelcap {

// The skeleton as a BVH hierarchy with per-frame rotations.
//
// World: BVH files are y up, so the export maps the skelcap world (z up)
// through bvh_from_world = (x, y, z) -> (x, z, -y), a rotation; units are
// metres (Blender imports 1 BVH unit as 1 m). Hierarchy (joint = where the
// BVH joint sits, its frame = the model segment's frame):
//   Hips (pelvis; 6 channels: root translation and rotation)
//     Chest (neck; rigid to the root: rotations stay 0)
//       Neck (neck; head segment) -> End Site at the head centre
//       LeftArm (l_shoulder; l_upper_arm) -> LeftForeArm (l_elbow; l_forearm)
//         -> End Site at l_wrist;  RightArm ... likewise
//     LeftUpLeg (l_hip; l_thigh) -> LeftLeg (l_knee; l_shin) -> End Site at
//       l_ankle;  RightUpLeg ... likewise
// Offsets are the rest-pose (all angles 0, root at the origin) joint
// positions of `model`. Rotation channels are Zrotation Xrotation Yrotation
// (R = Rz Rx Ry, degrees), unwrapped frame to frame so that the curves are
// continuous. A frame without a pose (nullopt) repeats the nearest earlier
// pose (or the first pose, for leading frames); the frame's status is in
// poses.jsonl. Throws skelcap::Error if no frame has a pose or fps <= 0.
BvhMotion MotionFromPoses(const BodyModel& model, const std::vector<std::optional<Pose>>& poses,
                          double fps);

// The 15 joints of every frame of a BVH written by MotionFromPoses, in the
// skelcap world (z up). Throws skelcap::Error naming the missing BVH joint if
// the hierarchy is not one of ours.
JointTable JointsFromExportedBvh(const BvhMotion& motion);

// OpenSim TRC marker file (as Pose2Sim writes it): tab-separated, one marker
// per joint (core/joints.h names), Y up (the same bvh_from_world map as
// above), metres; frames numbered from 1, times from first_frame / fps. A row
// without an estimate has empty marker fields. Written atomically. Throws
// skelcap::Error naming the file when it cannot be written or fps <= 0.
void WriteTrc(const std::filesystem::path& path, const JointTable& joints, double fps);

// bvh_from_world: (x, y, z) -> (x, z, -y).
Mat3 YUpFromZUp();

}  // namespace skelcap
