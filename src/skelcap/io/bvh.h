// BVH (Biovision Hierarchy) motion files: a general reader and a writer that
// round-trips.
//
// Supported: one ROOT hierarchy, any channel order and any subset of the six channels per joint
// (Xposition Yposition Zposition Xrotation Yrotation Zrotation), End Sites, Windows or Unix line
// endings, any length unit (BvhReadOptions::scale multiplies every offset and
// position channel, e.g. 0.01 for centimetres -> metres).
//
// Semantics (the de-facto standard used by MotionBuilder, Blender and the CMU
// cgspeed conversion):
//  - Each joint's local transform, parent_from_joint, is
//      T(offset + p) * R(c_1) * R(c_2) * ... * R(c_k)
//    where p collects the joint's position channels (missing components 0) and
//    c_1..c_k are its rotation channels in the order listed in the file; a
//    rotation channel "Zrotation" of value a (degrees in the file) is the
//    rotation by a about the local z axis.
//  - Global (BVH-world) transforms are products of local transforms from the
//    root. The BVH world frame is the file's own (often y up); converting it
//    to the skelcap world (z up, metres) is the caller's business.
//
// Joints are stored in a flat array in file order (a parent always precedes
// its children); an End Site is a joint with end_site = true, no channels and
// the name "<parent>_End".
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "skelcap/core/types.h"

namespace skelcap {

enum class BvhChannel : uint8_t {
  kXposition = 0,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation
};

// "Xposition" ... "Zrotation".
const char* BvhChannelName(BvhChannel channel);
inline bool IsRotation(BvhChannel c) { return c >= BvhChannel::kXrotation; }
// Axis index 0, 1, 2 of a channel.
inline int ChannelAxis(BvhChannel c) { return static_cast<int>(c) % 3; }

struct BvhJoint {
  std::string name;                  // joint name; End Sites are "<parent name>_End"
  int parent = -1;                   // index into BvhMotion::joints, -1 for the root
  Vec3 offset = Vec3::Zero();        // position in the parent's frame, scaled units
  std::vector<BvhChannel> channels;  // in file order (empty for End Sites)
  int first_channel = 0;             // column of channels[0] in a frame row
  bool end_site = false;
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  // file order: parents before children
  int num_channels = 0;          // values per frame (sum of channel counts)
  double frame_time_s = 0.0;     // seconds between frames (> 0)
  // #frames x num_channels, row-major. Rotation channels in degrees (as in the
  // file), position channels in scaled units.
  std::vector<double> values;

  int NumFrames() const {
    return num_channels > 0 ? static_cast<int>(values.size()) / num_channels : 0;
  }
  // Index of the joint called `name`, or -1.
  int FindJoint(std::string_view name) const;
  // The channel values of frame `frame` (num_channels doubles).
  const double* Frame(int frame) const;
  // parent_from_joint of `joint` for the channel row `row` (num_channels values).
  Rigid3 LocalTransform(const double* row, int joint) const;
  // world_from_joint (BVH world) of every joint at `frame`; resizes *out.
  void GlobalTransforms(int frame, std::vector<Rigid3>* world_from_joint) const;
  // Global positions of every joint (BVH world) at `frame`.
  std::vector<Vec3> GlobalPositions(int frame) const;
  // Joint positions with every channel zero (the "rest" or zero pose).
  std::vector<Vec3> ZeroPosePositions() const;
};

struct BvhReadOptions {
  // Multiplies offsets and position channels (file unit -> wanted unit); > 0.
  double scale = 1.0;
  // Throws skelcap::Error when an option is out of range.
  void Check() const;
};

// Reads a BVH file. Throws skelcap::Error naming the file and line on a
// syntax error, an unknown channel name, a frame line with the wrong number of
// values, or a file truncated before the announced number of frames.
BvhMotion ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options = {});
// Same, from text; `source_name` is used in error messages.
BvhMotion ParseBvh(std::string_view text, const std::string& source_name,
                   const BvhReadOptions& options = {});

// BVH text of `motion` (tabs, one frame per line, `precision` significant
// digits). ParseBvh(FormatBvh(m)) reproduces m up to that precision.
std::string FormatBvh(const BvhMotion& motion, int precision = 9);
// The two parts of FormatBvh, for writing a long motion frame by frame:
// FormatBvh(m) == FormatBvhHeader(m, m.NumFrames()) + FormatBvhFrame(
// m.Frame(0), m.num_channels) + ... (one per frame, in order). The header is the hierarchy
// and the MOTION lines announcing `num_frames` frames (>= 0); a frame line
// holds `values` (motion.num_channels of them), without the frames of
// `motion` being needed.
std::string FormatBvhHeader(const BvhMotion& motion, int num_frames, int precision = 9);
std::string FormatBvhFrame(const double* values, int num_channels, int precision = 9);
// Writes FormatBvh(motion) to `path`; throws skelcap::Error when it cannot.
void WriteBvh(const BvhMotion& motion, const std::filesystem::path& path, int precision = 9);

}  // namespace skelcap
