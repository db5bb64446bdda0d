#include "skelcap/fit/pose_from_joints.h"

#include <gtest/gtest.h>

#include <random>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

JointPositions JointsOf(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  return model.Joints(kin);
}

// A model pose's own joints give that pose back (every joint to 1e-6 m),
// from an analytic start that is off by tens of centimetres for bent limbs.
TEST(PoseFromJointsTest, RecoversModelPosesFromTheirJoints) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int trial = 0; trial < 20; ++trial) {
    Pose truth;
    truth.world_from_body.translation = Vec3(u(rng), u(rng), 0.95 + 0.1 * u(rng));
    truth.world_from_body.rotation =
        RotationFromRodrigues(Vec3(0.2 * u(rng), 0.2 * u(rng), 5 * u(rng)));
    for (int a = 0; a < kNumJointAngles; ++a) truth.angles[a] = u(rng);
    const JointPositions joints = JointsOf(model, truth);
    const PoseFromJointsResult start = PoseFromJoints(model, joints, {.max_iterations = 0});
    const PoseFromJointsResult r = PoseFromJoints(model, joints);
    EXPECT_LT(r.worst_error_m, 1e-6) << "trial " << trial << ", " << kJointNames[r.worst_joint]
                                     << ", start rms " << start.rms_error_m;
    const JointPositions back = JointsOf(model, r.pose);
    for (int k = 0; k < kNumJoints; ++k) EXPECT_LT((back[k] - joints[k]).norm(), 1e-6);
  }
}

// Joints of another body (longer arms) cannot be reached: the result is the
// least-squares compromise, better than the analytic start.
TEST(PoseFromJointsTest, OtherProportionsGiveTheLeastSquaresPose) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  Pose truth;
  truth.world_from_body.translation = Vec3(0.3, -0.2, 0.95);
  truth.angles[2] = 0.4;
  truth.angles[6] = -0.3;
  JointPositions joints = JointsOf(model, truth);
  joints[kLWrist] += 0.05 * (joints[kLWrist] - joints[kLElbow]).normalized();
  const PoseFromJointsResult start = PoseFromJoints(model, joints, {.max_iterations = 0});
  const PoseFromJointsResult r = PoseFromJoints(model, joints);
  EXPECT_LE(r.rms_error_m, start.rms_error_m);
  EXPECT_LT(r.worst_error_m, 0.05);
  EXPECT_GT(r.worst_error_m, 0.01);
}

TEST(PoseFromJointsTest, RejectsNonFiniteJoints) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  JointPositions joints{};
  joints[kLKnee] = Vec3(0.0, std::nan(""), 0.0);
  EXPECT_THROW(PoseFromJoints(model, joints), Error);
  EXPECT_THROW(PoseFromJoints(model, JointPositions{}, {.max_iterations = -1}), Error);
}

}  // namespace
}  // namespace skelcap
