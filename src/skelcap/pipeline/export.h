// Animation exports of a tracked sequence (issue 8): BVH for Blender and
// other animation tools, OpenSim TRC markers, and the way back from a BVH to
// the 15-joint table (to check an export against joints3d.csv).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/joints.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/bvh.h"

namespace skelcap {

class BvhExportRows;  // export.cc: the hierarchy and the per-frame channel values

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

// FormatBvh(MotionFromPoses(model, poses, fps)) written to `path` frame by
// frame, in constant memory (a long `skelcap track`): Add() once per frame
// (num_frames of them, >= 1), then Commit() renames the file into place
// (atomic). Leading frames without a pose are counted and written when the
// first pose arrives, so the bytes are those of the in-memory export.
// Commit() throws skelcap::Error naming the file if fewer or more than
// num_frames frames were added or no frame has a pose; a writer destroyed
// without Commit() leaves nothing behind.
class BvhExportWriter {
 public:
  BvhExportWriter(const std::filesystem::path& path, const BodyModel& model, double fps,
                  int num_frames);
  ~BvhExportWriter();
  void Add(const std::optional<Pose>& pose);
  void Commit();
  int frames_with_pose() const { return frames_with_pose_; }

 private:
  std::unique_ptr<BvhExportRows> rows_;
  AtomicFileWriter out_;
  int num_frames_;
  int added_ = 0;
  int frames_with_pose_ = 0;
  int leading_without_pose_ = 0;
  std::optional<Pose> held_;
};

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

// WriteTrc row by row, in constant memory: the header announces num_frames
// rows (>= 0) starting at frame number first_frame; Add() each row in
// order, then Commit() (atomic). WriteTrc is this writer over the table, so
// both give the same bytes. Commit() throws skelcap::Error naming the file
// when the number of rows differs from num_frames.
class TrcWriter {
 public:
  TrcWriter(const std::filesystem::path& path, double fps, int num_frames, int first_frame);
  void Add(const JointTable::Row& row);
  void Commit();

 private:
  std::filesystem::path path_;
  AtomicFileWriter out_;
  double fps_;
  int num_frames_;
  int added_ = 0;
  std::string line_;
};

// bvh_from_world: (x, y, z) -> (x, z, -y).
Mat3 YUpFromZUp();

}  // namespace skelcap
