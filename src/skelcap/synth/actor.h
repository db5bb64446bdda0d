// SyntheticActor: the MakeHuman body (data/makehuman) moved by a BVH motion,
// retargeted by bone directions and deformed by linear blend skinning. The
// ground truth of every synthetic capture (issue 3).
//
// World frame: metres, z up, floor z = 0 (types.h).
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

// The 12 segments of the skeletal model (paper §2), as measured on the rig:
// spine (pelvis-neck), shoulders (l_shoulder-r_shoulder), hips (l_hip-r_hip),
// head (neck-head centre), upper arms (shoulder-elbow), forearms
// (elbow-wrist), thighs (hip-knee), shins (knee-ankle).
inline constexpr std::array<const char*, 12> kModelSegmentNames = {
    "spine",      "shoulders",  "hips",    "head",    "l_upper_arm", "l_forearm",
    "r_upper_arm", "r_forearm", "l_thigh", "l_shin",  "r_thigh",     "r_shin"};

struct BodyDimensions {
  double height_m = 0.0;                    // standing height, floor to crown
  std::array<double, 12> segment_length_m{};  // in kModelSegmentNames order
};

struct ActorOptions {
  std::filesystem::path motion_bvh;  // any BVH file
  double height_m = 1.75;            // body height; (0.5, 2.5)
  // Per-segment length factors (kModelSegmentNames order), 1 = MakeHuman's
  // proportions; each in (0.3, 3).
  std::array<double, 12> segment_scale{1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  double fps = 27.0;       // output frame rate; the BVH is resampled
  int first_frame = 0;     // first output frame (after resampling)
  int num_frames = -1;     // -1 = to the end of the motion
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
  // Triangles of the body mesh (#T x 3), and the material of each.
  const std::vector<std::array<int, 3>>& Triangles() const;
  const std::vector<BodyMaterial>& TriangleMaterials() const;
  int NumVertices() const;
  // Posed mesh vertices (world) and the 15 truth joints at output frame
  // `frame` in [0, NumFrames()).
  void Pose(int frame, std::vector<Vec3>* vertices_in_world, JointPositions* joints) const;
  // Height and the 12 model segment lengths measured on the scaled rig.
  BodyDimensions Dimensions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skelcap
