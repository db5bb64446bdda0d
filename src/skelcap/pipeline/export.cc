#include "skelcap/pipeline/export.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"

namespace skelcap {
namespace {

// One BVH joint of the export. `segment` gives the joint frame (the model
// segment's rotation); -1 = rigid to the root. `position` selects where the
// joint sits in the 15-joint table.
struct ExportJoint {
  const char* name;
  int parent;    // index in kExportJoints, -1 = root
  int segment;   // model segment whose frame the joint carries; -1 = root frame
  int position;  // core/joints.h index of the joint's position
  int end_site;  // core/joints.h index of an End Site child, or -1
};

constexpr std::array<ExportJoint, 11> kExportJoints = {{
    {"Hips", -1, -1, kPelvis, -1},
    {"Chest", 0, -1, kNeck, -1},
    {"Neck", 1, kHeadSegment, kNeck, kHead},
    {"LeftArm", 1, kLUpperArm, kLShoulder, -1},
    {"LeftForeArm", 3, kLForearm, kLElbow, kLWrist},
    {"RightArm", 1, kRUpperArm, kRShoulder, -1},
    {"RightForeArm", 5, kRForearm, kRElbow, kRWrist},
    {"LeftUpLeg", 0, kLThigh, kLHip, -1},
    {"LeftLeg", 7, kLShin, kLKnee, kLAnkle},
    {"RightUpLeg", 0, kRThigh, kRHip, -1},
    {"RightLeg", 9, kRShin, kRKnee, kRAnkle},
}};

constexpr double kDeg = 180.0 / std::numbers::pi;

// R = Rz(a) Rx(b) Ry(c); angles in radians.
Vec3 EulerZXY(const Mat3& R) {
  const double b = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  const double a = std::atan2(-R(0, 1), R(1, 1));
  const double c = std::atan2(-R(2, 0), R(2, 2));
  return Vec3(a, b, c);
}

// Adds multiples of 2*pi to `angle` so that it is nearest to `previous`.
double Unwrap(double angle, double previous) {
  const double two_pi = 2.0 * std::numbers::pi;
  return angle + two_pi * std::round((previous - angle) / two_pi);
}

Mat3 JointRotation(const Kinematics& kin, int segment) {
  return segment < 0 ? kin.root_rotation : kin.rotation[segment];
}

}  // namespace

Mat3 YUpFromZUp() {
  Mat3 c;
  c << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return c;
}

// The export's hierarchy (a BvhMotion without frames) and the channel values
// of one frame after another (the rotations unwrapped against the frame before).
class BvhExportRows {
 public:
  explicit BvhExportRows(const BodyModel& body, double fps) : model(body) {
    const Mat3 C = YUpFromZUp();
    Kinematics rest;
    model.Forward(Pose{}, &rest);
    const JointPositions rest_joints = model.Joints(rest);
    motion.frame_time_s = 1.0 / fps;
    int channel = 0;
    for (size_t k = 0; k < kExportJoints.size(); ++k) {
      const ExportJoint& ej = kExportJoints[k];
      BvhJoint j;
      j.name = ej.name;
      j.parent = ej.parent < 0 ? -1 : bvh_index[ej.parent];
      const Vec3 parent_pos =
          ej.parent < 0 ? Vec3::Zero() : rest_joints[kExportJoints[ej.parent].position];
      j.offset = ej.parent < 0 ? Vec3::Zero() : Vec3(C * (rest_joints[ej.position] - parent_pos));
      if (ej.parent < 0)
        j.channels = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition};
      for (BvhChannel c : {BvhChannel::kZrotation, BvhChannel::kXrotation, BvhChannel::kYrotation})
        j.channels.push_back(c);
      j.first_channel = channel;
      channel += static_cast<int>(j.channels.size());
      bvh_index[k] = static_cast<int>(motion.joints.size());
      motion.joints.push_back(j);
      if (ej.end_site >= 0) {
        BvhJoint e;
        e.name = std::string(ej.name) + "_End";
        e.parent = bvh_index[k];
        e.offset = C * (rest_joints[ej.end_site] - rest_joints[ej.position]);
        e.end_site = true;
        e.first_channel = channel;
        motion.joints.push_back(e);
      }
    }
    motion.num_channels = channel;
    previous.assign(kExportJoints.size(), Vec3::Zero());
    row.resize(static_cast<size_t>(channel));
  }

  // The next frame's values (into `row`) for `pose`.
  void Next(const Pose& pose) {
    const Mat3 C = YUpFromZUp();
    model.Forward(pose, &kin);
    for (size_t k = 0; k < kExportJoints.size(); ++k) {
      const ExportJoint& ej = kExportJoints[k];
      const BvhJoint& j = motion.joints[bvh_index[k]];
      // Joint frame in BVH world: C R C^T; local = parent^T * joint.
      const Mat3 R = JointRotation(kin, ej.segment);
      const Mat3 parent_R = ej.parent < 0 ? Mat3::Identity()
                                          : Mat3(C * JointRotation(kin, kExportJoints[ej.parent].segment) *
                                                 C.transpose());
      const Mat3 local = parent_R.transpose() * (C * R * C.transpose());
      Vec3 e = EulerZXY(local);
      if (frames > 0)
        for (int a = 0; a < 3; ++a) e[a] = Unwrap(e[a], previous[k][a]);
      previous[k] = e;
      int c = j.first_channel;
      if (ej.parent < 0) {
        const Vec3 p = C * kin.root_translation;
        row[c++] = p.x();
        row[c++] = p.y();
        row[c++] = p.z();
      }
      row[c++] = e[0] * kDeg;
      row[c++] = e[1] * kDeg;
      row[c++] = e[2] * kDeg;
    }
    ++frames;
  }

  const BodyModel& model;
  BvhMotion motion;  // hierarchy only
  std::array<int, kExportJoints.size()> bvh_index{};
  std::vector<Vec3> previous;
  std::vector<double> row;
  Kinematics kin;
  int frames = 0;  // Next() calls so far
};

BvhMotion MotionFromPoses(const BodyModel& model, const std::vector<std::optional<Pose>>& poses,
                          double fps) {
  SKELCAP_REQUIRE(fps > 0.0 && std::isfinite(fps), "BVH export: frame rate must be > 0, got " << fps);
  int first = -1;
  for (size_t i = 0; i < poses.size(); ++i)
    if (poses[i]) {
      first = static_cast<int>(i);
      break;
    }
  SKELCAP_REQUIRE(first >= 0, "BVH export: no frame has a pose");
  BvhExportRows rows(model, fps);
  BvhMotion motion = rows.motion;
  const int n = static_cast<int>(poses.size());
  const int channels = motion.num_channels;
  motion.values.resize(static_cast<size_t>(n) * channels);
  const Pose* held = &*poses[first];
  for (int f = 0; f < n; ++f) {
    if (poses[f]) held = &*poses[f];
    rows.Next(*held);
    std::copy(rows.row.begin(), rows.row.end(), motion.values.begin() + static_cast<ptrdiff_t>(f) * channels);
  }
  return motion;
}

BvhExportWriter::BvhExportWriter(const std::filesystem::path& path, const BodyModel& model, double fps,
                                 int num_frames)
    : out_(path), num_frames_(num_frames) {
  SKELCAP_REQUIRE(fps > 0.0 && std::isfinite(fps),
                  path.string() << ": BVH frame rate must be > 0, got " << fps);
  SKELCAP_REQUIRE(num_frames >= 1, path.string() << ": a BVH export needs >= 1 frame, got " << num_frames);
  rows_ = std::make_unique<BvhExportRows>(model, fps);
  out_.Append(FormatBvhHeader(rows_->motion, num_frames));
}

BvhExportWriter::~BvhExportWriter() = default;

void BvhExportWriter::Add(const std::optional<Pose>& pose) {
  SKELCAP_REQUIRE(added_ < num_frames_, out_.path().string() << ": more than the announced " << num_frames_
                                                             << " BVH frames");
  ++added_;
  if (pose) {
    ++frames_with_pose_;
    held_ = pose;
  }
  if (!held_) {
    ++leading_without_pose_;  // written as copies of the first pose once it arrives
    return;
  }
  for (; leading_without_pose_ > 0; --leading_without_pose_) {
    rows_->Next(*held_);
    out_.Append(FormatBvhFrame(rows_->row.data(), rows_->motion.num_channels));
  }
  rows_->Next(*held_);
  out_.Append(FormatBvhFrame(rows_->row.data(), rows_->motion.num_channels));
}

void BvhExportWriter::Commit() {
  SKELCAP_REQUIRE(added_ == num_frames_, out_.path().string() << ": " << added_ << " BVH frames added, "
                                                              << num_frames_ << " announced");
  SKELCAP_REQUIRE(frames_with_pose_ > 0, out_.path().string() << ": BVH export: no frame has a pose");
  out_.Commit();
}

JointTable JointsFromExportedBvh(const BvhMotion& motion) {
  std::array<int, kNumJoints> source{};
  source.fill(-1);
  for (const ExportJoint& ej : kExportJoints) {
    const int idx = motion.FindJoint(ej.name);
    SKELCAP_REQUIRE(idx >= 0, "BVH: joint '" << ej.name << "' is missing: not a skelcap export");
    if (source[ej.position] < 0) source[ej.position] = idx;
    if (ej.end_site >= 0) {
      const int e = motion.FindJoint(std::string(ej.name) + "_End");
      SKELCAP_REQUIRE(e >= 0, "BVH: End Site of '" << ej.name << "' is missing: not a skelcap export");
      source[ej.end_site] = e;
    }
  }
  const Mat3 Ct = YUpFromZUp().transpose();
  JointTable table;
  std::vector<Vec3> pos;
  for (int f = 0; f < motion.NumFrames(); ++f) {
    pos = motion.GlobalPositions(f);
    JointPositions jp;
    for (int k = 0; k < kNumJoints; ++k) jp[k] = Ct * pos[source[k]];
    table.rows.push_back({f, jp});
  }
  return table;
}

void WriteTrc(const std::filesystem::path& path, const JointTable& joints, double fps) {
  const int n = static_cast<int>(joints.rows.size());
  TrcWriter writer(path, fps, n, n > 0 ? joints.rows.front().frame : 0);
  for (const auto& row : joints.rows) writer.Add(row);
  writer.Commit();
}

TrcWriter::TrcWriter(const std::filesystem::path& path, double fps, int num_frames, int first_frame)
    : path_(path), out_(path), fps_(fps), num_frames_(num_frames) {
  SKELCAP_REQUIRE(fps > 0.0 && std::isfinite(fps),
                  path.string() << ": TRC frame rate must be > 0, got " << fps);
  SKELCAP_REQUIRE(num_frames >= 0, path.string() << ": negative TRC frame count " << num_frames);
  std::string out;
  char buf[128];
  out += "PathFileType\t4\t(X/Y/Z)\t" + path.filename().string() + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  std::snprintf(buf, sizeof buf, "%g\t%g\t%d\t%d\tm\t%g\t%d\t%d\n", fps, fps, num_frames,
                static_cast<int>(kNumJoints), fps, first_frame + 1, num_frames);
  out += buf;
  out += "Frame#\tTime";
  for (const char* name : kJointNames) out += std::string("\t") + name + "\t\t";
  out += "\n\t";
  for (int k = 0; k < kNumJoints; ++k) {
    std::snprintf(buf, sizeof buf, "\tX%d\tY%d\tZ%d", k + 1, k + 1, k + 1);
    out += buf;
  }
  out += "\n\n";
  out_.Append(out);
}

void TrcWriter::Add(const JointTable::Row& row) {
  SKELCAP_REQUIRE(added_ < num_frames_, path_.string() << ": more than the announced " << num_frames_
                                                       << " TRC rows");
  ++added_;
  const Mat3 C = YUpFromZUp();
  char buf[128];
  std::snprintf(buf, sizeof buf, "%d\t%.6f", row.frame + 1, row.frame / fps_);
  line_ = buf;
  for (int k = 0; k < kNumJoints; ++k) {
    if (row.joints) {
      const Vec3 p = C * (*row.joints)[k];
      std::snprintf(buf, sizeof buf, "\t%.6f\t%.6f\t%.6f", p.x(), p.y(), p.z());
      line_ += buf;
    } else {
      line_ += "\t\t\t";
    }
  }
  line_ += "\n";
  out_.Append(line_);
}

void TrcWriter::Commit() {
  SKELCAP_REQUIRE(added_ == num_frames_, path_.string() << ": " << added_ << " TRC rows added, "
                                                        << num_frames_ << " announced");
  out_.Commit();
}

}  // namespace skelcap
