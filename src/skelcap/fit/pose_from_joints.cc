#include "skelcap/fit/pose_from_joints.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// The segment end each of the 15 joints is (BodyModel::Joints); the pelvis
// (the midpoint of the hips bar) and the head (a point of the head segment's
// frame, ModelSpec::head_joint_fraction) are handled apart.
struct JointEnd {
  int joint;
  int segment;
  bool at_end;
};
constexpr JointEnd kJointEnds[] = {
    {kNeck, kSpine, true},          {kLShoulder, kShoulders, false},
    {kRShoulder, kShoulders, true}, {kLElbow, kLUpperArm, true}, {kLWrist, kLForearm, true},
    {kRElbow, kRUpperArm, true},    {kRWrist, kRForearm, true},  {kLHip, kHips, false},
    {kRHip, kHips, true},           {kLKnee, kLThigh, true},     {kLAnkle, kLShin, true},
    {kRKnee, kRThigh, true},        {kRAnkle, kRShin, true},
};

// The joint a limb segment points at (its child joint in the table).
struct LimbTarget {
  int segment;
  int from_joint;
  int to_joint;
};
constexpr LimbTarget kLimbTargets[] = {
    {kHeadSegment, kNeck, kHead},  {kLUpperArm, kLShoulder, kLElbow},
    {kLForearm, kLElbow, kLWrist}, {kRUpperArm, kRShoulder, kRElbow},
    {kRForearm, kRElbow, kRWrist}, {kLThigh, kLHip, kLKnee},
    {kLShin, kLKnee, kLAnkle},     {kRThigh, kRHip, kRKnee},
    {kRShin, kRKnee, kRAnkle},
};

Pose AnalyticStart(const BodyModel& model, const JointPositions& j) {
  Pose pose;
  pose.world_from_body.translation = j[kPelvis];
  Vec3 y = j[kLHip] - j[kRHip];
  Vec3 z = j[kNeck] - j[kPelvis];
  if (y.norm() < 1e-9 || z.norm() < 1e-9 || y.cross(z).norm() < 1e-9) {
    y = Vec3::UnitY();
    z = Vec3::UnitZ();
  }
  y.normalize();
  z = (z - z.dot(y) * y).normalized();
  Mat3 r;
  r.col(0) = y.cross(z);
  r.col(1) = y;
  r.col(2) = z;
  pose.world_from_body.rotation = r;
  // Parents come before children in kLimbTargets.
  for (const LimbTarget& t : kLimbTargets) {
    const Vec3 d = j[t.to_joint] - j[t.from_joint];
    if (d.norm() < 1e-9) continue;
    Kinematics kin;
    model.Forward(pose, &kin);
    const int parent = model.spec().segments[t.segment].parent;
    const Mat3 world_from_parent = parent < 0 ? kin.root_rotation : kin.rotation[parent];
    const auto ab =
        model.AnglesForDirection(t.segment, world_from_parent.transpose() * d.normalized());
    const int k = model.segment_joint(t.segment);
    pose.angles[2 * k] = ab[0];
    pose.angles[2 * k + 1] = ab[1];
  }
  return pose;
}

// Residuals (model - truth, 45) and, if J != nullptr, their Jacobian.
Eigen::Matrix<double, 3 * kNumJoints, 1> Residuals(
    const BodyModel& model, const JointPositions& truth, const Pose& pose,
    Eigen::Matrix<double, 3 * kNumJoints, kNumPoseParams>* J) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions m = model.Joints(kin);
  Eigen::Matrix<double, 3 * kNumJoints, 1> r;
  for (int k = 0; k < kNumJoints; ++k) r.segment<3>(3 * k) = m[k] - truth[k];
  if (J != nullptr) {
    std::array<PointJacobian, kNumSegments> js, je;
    for (int s = 0; s < kNumSegments; ++s) model.SegmentEndJacobians(kin, s, &js[s], &je[s]);
    J->block<3, kNumPoseParams>(3 * kPelvis, 0) = 0.5 * (js[kHips] + je[kHips]);
    PointJacobian jh;
    model.PointJacobianTangent(kin, kHeadSegment, m[kHead], &jh);
    J->block<3, kNumPoseParams>(3 * kHead, 0) = jh;
    for (const JointEnd& e : kJointEnds) {
      J->block<3, kNumPoseParams>(3 * e.joint, 0) = e.at_end ? je[e.segment] : js[e.segment];
    }
  }
  return r;
}

}  // namespace

void PoseFromJointsOptions::Check() const {
  SKELCAP_REQUIRE(max_iterations >= 0, "PoseFromJointsOptions.max_iterations must be >= 0");
  SKELCAP_REQUIRE(damping >= 0, "PoseFromJointsOptions.damping must be >= 0");
  SKELCAP_REQUIRE(tolerance_m >= 0, "PoseFromJointsOptions.tolerance_m must be >= 0");
}

PoseFromJointsResult PoseFromJoints(const BodyModel& model, const JointPositions& joints,
                                    const PoseFromJointsOptions& options) {
  options.Check();
  for (int k = 0; k < kNumJoints; ++k) {
    SKELCAP_REQUIRE(joints[k].allFinite(),
                    "PoseFromJoints: joint " << kJointNames[k] << " is not finite");
  }
  PoseFromJointsResult out;
  out.pose = AnalyticStart(model, joints);
  Eigen::Matrix<double, 3 * kNumJoints, kNumPoseParams> J;
  auto r = Residuals(model, joints, out.pose, &J);
  double rms = std::sqrt(r.squaredNorm() / double(kNumJoints));
  for (int it = 0; it < options.max_iterations; ++it) {
    Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> h = J.transpose() * J;
    h.diagonal().array() += options.damping;
    const Eigen::Matrix<double, kNumPoseParams, 1> step = -h.ldlt().solve(J.transpose() * r);
    Pose next = out.pose;
    next.world_from_body.translation += step.segment<3>(0);
    next.world_from_body.rotation =
        out.pose.world_from_body.rotation * RotationFromRodrigues(step.segment<3>(3));
    next.angles += step.segment<kNumJointAngles>(6);
    Eigen::Matrix<double, 3 * kNumJoints, kNumPoseParams> Jn;
    const auto rn = Residuals(model, joints, next, &Jn);
    const double rms_next = std::sqrt(rn.squaredNorm() / double(kNumJoints));
    if (!std::isfinite(rms_next) || rms_next > rms) break;  // no progress
    ++out.iterations;
    const bool done = rms - rms_next < options.tolerance_m;
    out.pose = next;
    r = rn;
    J = Jn;
    rms = rms_next;
    if (done) break;
  }
  out.rms_error_m = rms;
  for (int k = 0; k < kNumJoints; ++k) {
    const double e = r.segment<3>(3 * k).norm();
    if (e > out.worst_error_m) {
      out.worst_error_m = e;
      out.worst_joint = k;
    }
  }
  return out;
}

}  // namespace skelcap
