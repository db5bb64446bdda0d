#include "skelcap/pipeline/export.h"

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
  const Mat3 C = YUpFromZUp();

  Kinematics rest;
  model.Forward(Pose{}, &rest);
  const JointPositions rest_joints = model.Joints(rest);

  BvhMotion motion;
  motion.frame_time_s = 1.0 / fps;
  std::array<int, kExportJoints.size()> bvh_index{};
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

  const int n = static_cast<int>(poses.size());
  motion.values.resize(static_cast<size_t>(n) * channel);
  std::vector<Vec3> previous(kExportJoints.size(), Vec3::Zero());
  const Pose* held = &*poses[first];
  Kinematics kin;
  for (int f = 0; f < n; ++f) {
    if (poses[f]) held = &*poses[f];
    model.Forward(*held, &kin);
    double* row = &motion.values[static_cast<size_t>(f) * channel];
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
      if (f > 0)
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
  }
  return motion;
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
  SKELCAP_REQUIRE(fps > 0.0 && std::isfinite(fps),
                  path.string() << ": TRC frame rate must be > 0, got " << fps);
  const Mat3 C = YUpFromZUp();
  std::string out;
  char buf[128];
  const int n = static_cast<int>(joints.rows.size());
  out += "PathFileType\t4\t(X/Y/Z)\t" + path.filename().string() + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  const int start = n > 0 ? joints.rows.front().frame + 1 : 1;
  std::snprintf(buf, sizeof buf, "%g\t%g\t%d\t%d\tm\t%g\t%d\t%d\n", fps, fps, n,
                static_cast<int>(kNumJoints), fps, start, n);
  out += buf;
  out += "Frame#\tTime";
  for (const char* name : kJointNames) out += std::string("\t") + name + "\t\t";
  out += "\n\t";
  for (int k = 0; k < kNumJoints; ++k) {
    std::snprintf(buf, sizeof buf, "\tX%d\tY%d\tZ%d", k + 1, k + 1, k + 1);
    out += buf;
  }
  out += "\n\n";
  for (const auto& row : joints.rows) {
    std::snprintf(buf, sizeof buf, "%d\t%.6f", row.frame + 1, row.frame / fps);
    out += buf;
    for (int k = 0; k < kNumJoints; ++k) {
      if (row.joints) {
        const Vec3 p = C * (*row.joints)[k];
        std::snprintf(buf, sizeof buf, "\t%.6f\t%.6f\t%.6f", p.x(), p.y(), p.z());
        out += buf;
      } else {
        out += "\t\t\t";
      }
    }
    out += "\n";
  }
  WriteFileAtomic(path, out);
}

}  // namespace skelcap
