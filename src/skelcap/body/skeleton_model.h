// The skeletal articulated model of Ménier, Boyer, Raffin (3DPVT 2006, §2):
// 12 line segments, 9 two-DOF joints and a 6-DOF root, 24 degrees of freedom.
// The figure and the per-joint choices are in docs/MODEL.md.
//
// Frames.
//  - world: metres, z up, floor z = 0 (core/types.h).
//  - body (the root frame): origin at the pelvis (midpoint of the two hip
//    joint centres), x forward (the way the person faces), y to the person's
//    left, z up. world_from_body is the root transform.
//  - At rest (all joint angles 0) every segment frame coincides with the body
//    frame, so the model file gives rest directions and singular axes in the
//    body frame.
//
// Segments (kSegmentNames order; the same as synth/actor.h kModelSegmentNames):
//   0 spine        pelvis -> neck, rigid to the root
//   1 shoulders    l_shoulder -> r_shoulder, a bar centred on the neck, rigid
//   2 hips         l_hip -> r_hip, a bar centred on the pelvis, rigid
//   3 head         neck -> head centre                  joint "neck"
//   4 l_upper_arm  l_shoulder -> l_elbow                joint "l_shoulder"
//   5 l_forearm    l_elbow -> l_wrist (+ hand extension) joint "l_elbow"
//   6 r_upper_arm, 7 r_forearm                           joints "r_shoulder", "r_elbow"
//   8 l_thigh      l_hip -> l_knee                      joint "l_hip"
//   9 l_shin       l_knee -> l_ankle (+ extension)       joint "l_knee"
//  10 r_thigh, 11 r_shin                                 joints "r_hip", "r_knee"
//
// Two-DOF joints (paper §2, Euler pair). Each joint has a rest direction d0
// and a singular axis a (unit, a ⟂ d0), both in the body frame at rest; with
// b = d0 × a and C = [a b d0] (columns), the child frame is
//   world_from_child = world_from_parent * C * Rx(alpha) * Ry(beta) * C^T
// so the segment direction is C Rx(alpha) Ry(beta) e_z: beta tilts the segment
// from d0 towards a, alpha turns it about a. The pair is singular only where
// the segment points along ±a (beta = ±90°), so a is put where the joint
// rarely goes (chosen per joint in docs/MODEL.md).
//
// Parameters (kNumPoseParams = 24, the output of a fit):
//   [0..2]  root translation t (world, m) = the pelvis in world
//   [3..5]  root rotation vector r (rad), world_from_body = Exp(r)
//   [6+2k, 7+2k]  (alpha_k, beta_k) of joint k (rad), k in kJointNames order
// Jacobians are taken with respect to the tangent parameters, which differ
// from the 24 parameters only in the rotation: the root is perturbed as
// R * Exp(delta) (a right, body-frame increment), which has no singularity;
// TangentToParamsJacobian converts when the rotation vector itself is needed.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "skelcap/core/joints.h"
#include "skelcap/core/types.h"

namespace skelcap {

inline constexpr int kNumSegments = 12;
inline constexpr int kNumModelJoints = 9;  // two-DOF joints
inline constexpr int kNumPoseParams = 24;
inline constexpr int kNumJointAngles = 2 * kNumModelJoints;

// The body heights (floor to crown, metres) a model can be scaled to: the
// open interval (kMinBodyHeightM, kMaxBodyHeightM). Every height skelcap is
// given or estimates is checked against it.
inline constexpr double kMinBodyHeightM = 0.5;
inline constexpr double kMaxBodyHeightM = 2.5;
inline bool IsPlausibleBodyHeight(double height_m) {
  return height_m > kMinBodyHeightM && height_m < kMaxBodyHeightM;
}

enum Segment : int {
  kSpine = 0,
  kShoulders,
  kHips,
  kHeadSegment,
  kLUpperArm,
  kLForearm,
  kRUpperArm,
  kRForearm,
  kLThigh,
  kLShin,
  kRThigh,
  kRShin,
};

static_assert(kNumSegments == kNumModelSegments);
inline constexpr const auto& kSegmentNames = kModelSegmentNames;  // core/joints.h

// Names of the two-DOF joints in parameter order; joint k drives segment
// kJointSegment[k].
inline constexpr std::array<const char*, kNumModelJoints> kModelJointNames = {
    "neck", "l_shoulder", "l_elbow", "r_shoulder", "r_elbow", "l_hip", "l_knee", "r_hip", "r_knee"};
inline constexpr std::array<int, kNumModelJoints> kJointSegment = {
    kHeadSegment, kLUpperArm, kLForearm, kRUpperArm, kRForearm, kLThigh, kLShin, kRThigh, kRShin};

using PoseParams = Eigen::Matrix<double, kNumPoseParams, 1>;
using JointAngles = Eigen::Matrix<double, kNumJointAngles, 1>;

// A pose: root transform plus the 18 joint angles (alpha_0, beta_0, ...).
struct Pose {
  Rigid3 world_from_body;
  JointAngles angles = JointAngles::Zero();

  static Pose FromParams(const PoseParams& params);
  PoseParams ToParams() const;
  // Heading: angle of the body x axis projected on the floor, from world x
  // towards world y (rad, (-pi, pi]).
  double Heading() const;
};

// One segment of the model file.
struct SegmentSpec {
  std::string name;
  int parent = -1;            // parent segment index; -1 = the root (pelvis origin)
  bool attach_at_end = true;  // starts at the parent's end (else its start); ignored for the root
  bool centred = false;       // the segment is centred on its attach point (the bars)
  // Offset of the attach point from the parent's start/end (or the root
  // origin), in the parent's frame at rest (= the body frame), as a fraction
  // of the body height: the shoulders bar hangs below the neck base
  // (MakeHuman: the shoulder joint centres lie 0.039 H below neck01).
  // Each component in (-1, 1).
  Vec3 attach_offset_fraction = Vec3::Zero();
  Vec3 rest_direction = Vec3::UnitZ();  // unit, body frame at rest
  double length_fraction = 0.1;         // length / body height, (0, 1)
  // The distance primitive of the fit extends past the end joint by this
  // fraction of the length (hand beyond the wrist, foot below the ankle);
  // [0, 1). Joint positions are not affected.
  double extension_fraction = 0.0;
  // Where the flesh lies around the bone: the fit's distance primitive (the
  // medial line of the segment's flesh, which the medial points follow) is
  // offset from the bone start -> end by flesh_offset_fraction[0] at the
  // start and [1] at the end, linearly in between and past the end (the
  // extension), in the segment's frame (= the body frame at rest: x forward,
  // y left, z up), as fractions of the body height. The joints (the table,
  // BVH, TRC) stay on the bone. Model file keys flesh_offset_start_fraction
  // and flesh_offset_end_fraction; default 0 (the primitive is the bone);
  // each component in (-0.2, 0.2). Measured on the MakeHuman body by
  // body/skeleton_model_test (docs/MODEL.md); the built-in model has the
  // thighs' (the other segments' did not help on the walk).
  std::array<Vec3, 2> flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  double sigma_m = 0.01;               // noise of the medial points around the segment (m), (0, 1)
  bool has_joint = false;              // a two-DOF joint at the segment's start
  Vec3 singular_axis = Vec3::UnitX();  // unit, ⟂ rest_direction, body frame at rest
  // Soft limits (rad) of alpha and beta; lo < hi. Outside, the fit adds a
  // penalty (FitOptions::limit_sigma_rad).
  std::array<double, 2> alpha_limits{-4.0, 4.0};
  std::array<double, 2> beta_limits{-1.5, 1.5};
};

// The model as data (a TOML file, format "skelcap-body-model" version 1; see
// docs/MODEL.md and docs/FORMATS.md). Segment names and order are fixed
// (kSegmentNames); parents, directions, lengths, sigmas, axes and limits are
// free.
struct ModelSpec {
  std::string name = "menier2006";
  double default_height_m = 1.75;
  // Height of the ankle joint centre above the floor when standing, as a
  // fraction of the body height, (0, 0.2): the standing pelvis height is
  // thigh + shin + this.
  double ankle_height_fraction = 0.044;
  // Where the "head" joint of the table (core/joints.h) sits in the head
  // segment's frame, as fractions of the head length: along the segment's
  // direction and perpendicular to it towards the body's front (model file
  // key head_joint_fraction = [along, forward]). [1, 0] = the segment end.
  // The head's medial points lie on the skull's axis, behind and above the
  // MakeHuman head joint: measured on the synthetic walk, [0.91, 0.36]
  // (docs/MODEL.md, docs/results/fit.md). Each in (-2, 2).
  std::array<double, 2> head_joint_fraction = {0.913, 0.362};
  std::array<SegmentSpec, kNumSegments> segments;

  // The paper's model with Drillis-Contini / Winter length ratios (built in).
  static ModelSpec Default();
  // Parses a model file; throws skelcap::Error naming the file and key.
  static ModelSpec FromTomlFile(const std::filesystem::path& path);
  static ModelSpec FromTomlString(const std::string& text, const std::string& source_name);
  // The built-in default as TOML text (what Default() parses).
  static const char* DefaultToml();
  // Throws skelcap::Error naming the segment and field that is invalid.
  void Check() const;
};

// Forward-kinematics result for one pose (world frame). Segment s spans
// start[s] -> end[s] (its joints, the bone); the distance primitive of the
// fit spans base[s] -> tip[s]: the bone moved by the flesh offsets
// (SegmentSpec::flesh_offset_fraction) and extended by extension_fraction.
// With zero offsets base = start. base and tip are points rigidly attached
// to segment s.
struct Kinematics {
  Mat3 root_rotation = Mat3::Identity();  // world_from_body
  Vec3 root_translation = Vec3::Zero();
  std::array<Mat3, kNumSegments> rotation;  // world_from_segment
  std::array<Vec3, kNumSegments> start;
  std::array<Vec3, kNumSegments> end;
  std::array<Vec3, kNumSegments> base;
  std::array<Vec3, kNumSegments> tip;
  // Per joint k: world origin (the driven segment's start) and the world
  // directions of its alpha and beta axes at this pose.
  std::array<Vec3, kNumModelJoints> joint_origin;
  std::array<Vec3, kNumModelJoints> axis_alpha;
  std::array<Vec3, kNumModelJoints> axis_beta;
};

// 3 x 24 Jacobian of a world point w.r.t. the tangent parameters.
using PointJacobian = Eigen::Matrix<double, 3, kNumPoseParams>;

// A model scaled to a body height. Immutable; const methods are thread-safe.
class BodyModel {
 public:
  // Throws skelcap::Error if the spec is invalid or height_m is not a
  // plausible body height (IsPlausibleBodyHeight).
  BodyModel(const ModelSpec& spec, double height_m);

  const ModelSpec& spec() const { return spec_; }
  double height_m() const { return height_m_; }
  double length_m(int segment) const { return length_m_[segment]; }
  double sigma_m(int segment) const { return spec_.segments[segment].sigma_m; }
  // Joint index driving a segment, or -1 for the rigid torso segments.
  int segment_joint(int segment) const { return segment_joint_[segment]; }
  // Joints (indices) whose angles move segment s, root side first.
  const std::vector<int>& ancestor_joints(int segment) const { return ancestor_joints_[segment]; }
  // Standing height of the pelvis above the floor at rest (m): thigh + shin
  // of the shorter leg + the ankle height (ModelSpec::ankle_height_fraction
  // of the height). The shorter leg: a model whose legs differ (the size
  // experiment's random lengths) stands on it with the other knee bent; the
  // left leg's height left a 30 %-off model's initial candidates 25 cm above
  // the person's pelvis (docs/results/size.md, session 11).
  double rest_pelvis_height_m() const;

  void Forward(const Pose& pose, Kinematics* kin) const;

  // Jacobian of a point rigidly attached to segment s (e.g. its start, end,
  // or the closest point to a datum) at world position p, w.r.t. the tangent
  // parameters (t, delta, angles).
  void PointJacobianTangent(const Kinematics& kin, int segment, const Vec3& p,
                            PointJacobian* J_point_tangent) const;
  // Jacobians of start[s] and end[s] w.r.t. the tangent parameters.
  void SegmentEndJacobians(const Kinematics& kin, int segment, PointJacobian* J_start_tangent,
                           PointJacobian* J_end_tangent) const;

  // (alpha, beta) of the joint driving `segment` that points it along
  // `direction_in_parent` (unit, in the parent segment's frame, = the body
  // frame for segments hanging from the torso). The inverse of the Euler
  // pair: beta = asin(a . d), alpha = atan2(-b . d, d0 . d).
  std::array<double, 2> AnglesForDirection(int segment, const Vec3& direction_in_parent) const;

  // The 15-joint table (core/joints.h) from the segment ends:
  //   pelvis = hips bar midpoint (= root origin), neck = spine end,
  //   head = the point head_joint_offset() of the head segment's frame
  //   (ModelSpec::head_joint_fraction), l/r_shoulder = shoulders start/end, l/r_hip = hips
  //   start/end, elbows/knees = upper arm/thigh ends, wrists/ankles =
  //   forearm/shin ends (the joint, not the extended tip).
  JointPositions Joints(const Kinematics& kin) const;
  // The head joint's offset from the head segment's start, in the body frame
  // at rest (metres); at a pose it turns with kin.rotation[kHeadSegment].
  const Vec3& head_joint_offset_m() const { return head_joint_offset_m_; }

 private:
  ModelSpec spec_;
  double height_m_;
  std::array<double, kNumSegments> length_m_{};
  std::array<int, kNumSegments> segment_joint_{};
  std::array<std::vector<int>, kNumSegments> ancestor_joints_;
  std::array<Mat3, kNumSegments> joint_frame_;  // C = [a b d0]
  std::array<Vec3, kNumSegments> attach_offset_m_{};  // parent frame at rest, metres
  std::array<std::array<Vec3, 2>, kNumSegments> flesh_offset_m_{};  // segment frame, metres
  Vec3 head_joint_offset_m_ = Vec3::Zero();
};

// Chain rule from tangent to rotation-vector parameters:
//   J_x_params = J_x_tangent * TangentToParamsJacobian(params)
// The matrix is the identity except the rotation block, Jr(r) (the right
// Jacobian of SO(3) at r), since Exp(r + dr) = Exp(r) Exp(Jr(r) dr).
Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> TangentToParamsJacobian(
    const PoseParams& params);

// Right Jacobian of SO(3): Exp(phi + dphi) ≈ Exp(phi) Exp(Jr(phi) dphi).
Mat3 RightJacobianSO3(const Vec3& phi);
// Exp and Log of SO(3) (rotation vectors).
Mat3 ExpSO3(const Vec3& phi);
Vec3 LogSO3(const Mat3& rotation);

}  // namespace skelcap
