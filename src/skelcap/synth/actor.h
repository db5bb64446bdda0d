// SyntheticActor: the MakeHuman body (data/makehuman) moved by a BVH motion,
// retargeted by bone directions and deformed by linear blend skinning. The
// ground truth of every synthetic capture (issue 3).
//
// World frame: metres, z up, floor z = 0 (types.h).
//
// Pipeline (files): makehuman.h loads the body group of base.obj (13380
// vertices, 26756 triangles), the default rig (163 bones) and skin weights;
// the rest body is reshaped by ActorOptions::segment_scale, then scaled
// uniformly to height_m; retarget.h turns each BVH frame into rigid bone
// motions (CMU -> MakeHuman table); skinning.h deforms the mesh.
//
// Frames: output frame i is at time (first_frame + i) / fps after the first
// used BVH frame (frame 1 when skip_bvh_first_frame, else 0); the BVH pose is
// interpolated there (slerp of joint rotations). The motion gives
// floor(duration * fps) + 1 frames; 104_22 (1838 frames at 120 Hz after the
// T-pose) gives 414 frames at 27 fps.
//
// Placement: one constant offset for all frames: the pelvis trajectory's xy
// bounding box (over the output frames) is centred on the origin, and the
// lowest vertex of output frame 0 is put on z = 0 (later frames may dip a few
// centimetres below, as the mocap feet do on other leg proportions). The
// body faces -y in its rest pose; the 104_22 figure-8 spans about 4.5 x 2 m.
//
// Truth joints (core/joints.h) on the rig, carried by the bone motions:
//   pelvis = midpoint of the hip joints (heads of upperleg01.L/R);
//   neck = head of neck01 (base of the neck, between the shoulders);
//   head = mean rest position of the vertices whose dominant bone is "head"
//          or a descendant (the centre of the head), moving with "head";
//   shoulders, elbows, wrists = heads of upperarm01, lowerarm01, wrist;
//   hips, knees, ankles = heads of upperleg01, lowerleg01, foot.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "skelcap/core/joints.h"
#include "skelcap/core/types.h"

namespace skelcap {

// Material of a body triangle, for the renderer's clothing colours.
enum class BodyMaterial : uint8_t { kSkin = 0, kHair, kShirt, kTrousers, kShoes, kNumMaterials };

// The 12 model segments measured on the rig are core/joints.h's
// kModelSegmentNames / kModelSegmentJoints.

// Measured on the final rest rig (after segment scaling and height scaling).
struct BodyDimensions {
  double height_m = 0.0;                      // standing height, floor to crown
  std::array<double, 12> segment_length_m{};  // in kModelSegmentNames order
};

struct ActorOptions {
  // Any BVH file whose joints the CMU -> MakeHuman table names (retarget.h);
  // empty = data_dir/motions/cmu/104_22.bvh, the standard walk.
  std::filesystem::path motion_bvh;
  double height_m = 1.75;  // standing height (floor to crown) of the body; (0.5, 2.5)
  // Per-segment length factors (kModelSegmentNames order), 1 = MakeHuman's
  // proportions; each in (0.3, 3). Applied to the rest body before the
  // uniform scaling to height_m, so they set proportions: e.g. thighs 1.2
  // makes the thigh/shin ratio 1.2 times MakeHuman's at the same height.
  // Widths (shoulders, hips) scale both halves about their midpoint; "head"
  // stretches the neck and moves the head.
  std::array<double, 12> segment_scale{1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  double fps = 27.0;                 // output frame rate; the BVH is resampled
  int first_frame = 0;               // first output frame (after resampling)
  int num_frames = -1;               // -1 = to the end of the motion
  bool skip_bvh_first_frame = true;  // CMU conversions start with a T-pose
  // Throws skelcap::Error naming the option that is out of range.
  void Check() const;
};

class SyntheticActor {
 public:
  // Loads the body from data_dir/makehuman and the motion; throws
  // skelcap::Error naming the file on bad input.
  SyntheticActor(const ActorOptions& options, const std::filesystem::path& data_dir);
  ~SyntheticActor();
  SyntheticActor(const SyntheticActor&) = delete;
  SyntheticActor& operator=(const SyntheticActor&) = delete;

  int NumFrames() const;
  double Fps() const;
  // Triangles of the body mesh (#T x 3, counter-clockwise seen from outside),
  // and the material of each: by the bone with the largest weight on the
  // triangle (feet: shoes; legs and the torso below the waist: trousers;
  // torso above it, clavicles, upper arms: shirt; head crown and back: hair;
  // neck, face, forearms, hands: skin).
  const std::vector<std::array<int, 3>>& Triangles() const;
  const std::vector<BodyMaterial>& TriangleMaterials() const;
  int NumVertices() const;
  // Posed mesh vertices (world, #V) and the 15 truth joints at output frame
  // `frame` in [0, NumFrames()); either pointer may be null. Throws
  // skelcap::Error for a frame out of range. Safe to call concurrently; about
  // 0.2 ms per frame (actor_benchmark).
  void Pose(int frame, std::vector<Vec3>* vertices_in_world, JointPositions* joints) const;
  // Height and the 12 model segment lengths measured on the scaled rig.
  BodyDimensions Dimensions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skelcap
