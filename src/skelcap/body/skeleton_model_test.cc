#include "skelcap/body/skeleton_model.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include "skelcap/core/error.h"
#include "skelcap/synth/actor.h"

namespace skelcap {
namespace {

PoseParams RandomParams(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PoseParams p;
  for (int i = 0; i < kNumPoseParams; ++i) p[i] = u(*rng);
  p.segment<3>(3) *= 2.5;  // rotation vectors up to ~2.5 rad per axis
  return p;
}

// Applies a tangent increment: t + dt, R Exp(delta), angles + d.
Pose PlusTangent(const Pose& pose, int i, double eps) {
  Pose out = pose;
  if (i < 3) {
    out.world_from_body.translation[i] += eps;
  } else if (i < 6) {
    Vec3 d = Vec3::Zero();
    d[i - 3] = eps;
    out.world_from_body.rotation = pose.world_from_body.rotation * ExpSO3(d);
  } else {
    out.angles[i - 6] += eps;
  }
  return out;
}

TEST(SkeletonModelTest, DefaultModelStandsAtRestWithDocumentedProportions) {
  const BodyModel model(ModelSpec::Default(), 1.80);
  Pose pose;
  pose.world_from_body.translation = Vec3(1.0, 2.0, model.rest_pelvis_height_m());
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions j = model.Joints(kin);
  // Pelvis at thigh + shin + ankle = (0.253 + 0.229 + 0.044) H; the neck
  // 0.324 H above; the shoulder joint centres 0.039 H below the neck base.
  EXPECT_NEAR(j[kPelvis].z(), 0.526 * 1.80, 1e-9);
  EXPECT_NEAR(j[kLAnkle].z(), 0.044 * 1.80, 1e-9);
  EXPECT_NEAR(j[kNeck].z(), (0.526 + 0.324) * 1.80, 1e-9);
  EXPECT_NEAR(0.5 * (j[kLShoulder].z() + j[kRShoulder].z()), (0.526 + 0.324 - 0.039) * 1.80,
              1e-9);
  // Left is +y in the body frame, the bars are centred below the neck and on
  // the pelvis.
  EXPECT_GT(j[kLShoulder].y(), j[kRShoulder].y());
  EXPECT_GT(j[kLHip].y(), j[kRHip].y());
  EXPECT_NEAR(0.5 * (j[kLShoulder].y() + j[kRShoulder].y()), j[kNeck].y(), 1e-12);
  EXPECT_NEAR((j[kPelvis] - pose.world_from_body.translation).norm(), 0.0, 1e-12);
  EXPECT_NEAR((j[kLWrist] - j[kLElbow]).norm(), 0.136 * 1.80, 1e-12);
  // The head centre leans forward of the neck (the face).
  EXPECT_GT(j[kHead].x(), j[kNeck].x() + 0.02);
  // The forearm's distance primitive extends past the wrist towards the hand.
  EXPECT_NEAR((kin.tip[kLForearm] - kin.end[kLForearm]).norm(), 0.35 * 0.136 * 1.80, 1e-12);
  // Segment names agree with the synthetic actor's.
  for (int s = 0; s < kNumSegments; ++s) {
    EXPECT_STREQ(kSegmentNames[s], kModelSegmentNames[s]);
  }
}

TEST(SkeletonModelTest, ParamsRoundTripAndHeading) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const PoseParams p = RandomParams(&rng);
    const Pose pose = Pose::FromParams(p);
    const Pose back = Pose::FromParams(pose.ToParams());
    EXPECT_LT((back.world_from_body.rotation - pose.world_from_body.rotation).norm(), 1e-9);
    EXPECT_LT((back.angles - pose.angles).norm(), 1e-12);
  }
  Pose pose;
  pose.world_from_body.rotation = ExpSO3(Vec3(0, 0, 2.0));
  EXPECT_NEAR(pose.Heading(), 2.0, 1e-12);
}

TEST(SkeletonModelTest, PointJacobianMatchesFiniteDifferences) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(7);
  const double eps = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Pose pose = Pose::FromParams(RandomParams(&rng));
    Kinematics kin;
    model.Forward(pose, &kin);
    for (int s = 0; s < kNumSegments; ++s) {
      // start, end and tip: all rigidly attached to segment s.
      for (int which = 0; which < 3; ++which) {
        const Vec3 p = which == 0 ? kin.start[s] : which == 1 ? kin.end[s] : kin.tip[s];
        PointJacobian J;
        model.PointJacobianTangent(kin, s, p, &J);
        for (int i = 0; i < kNumPoseParams; ++i) {
          Kinematics kp, km;
          model.Forward(PlusTangent(pose, i, eps), &kp);
          model.Forward(PlusTangent(pose, i, -eps), &km);
          const Vec3 pp = which == 0 ? kp.start[s] : which == 1 ? kp.end[s] : kp.tip[s];
          const Vec3 pm = which == 0 ? km.start[s] : which == 1 ? km.end[s] : km.tip[s];
          const Vec3 fd = (pp - pm) / (2 * eps);
          EXPECT_LT((fd - J.col(i)).norm(), 1e-7)
              << "segment " << kSegmentNames[s] << " point " << which << " param " << i;
        }
      }
    }
  }
}

TEST(SkeletonModelTest, TangentToParamsJacobianMatchesFiniteDifferencesOfRotationVector) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(11);
  const double eps = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const PoseParams params = RandomParams(&rng);
    Kinematics kin;
    model.Forward(Pose::FromParams(params), &kin);
    PointJacobian J_start, J_end;
    model.SegmentEndJacobians(kin, kLForearm, &J_start, &J_end);
    const PointJacobian J_params = J_end * TangentToParamsJacobian(params);
    for (int i = 0; i < kNumPoseParams; ++i) {
      PoseParams pp = params, pm = params;
      pp[i] += eps;
      pm[i] -= eps;
      Kinematics kp, km;
      model.Forward(Pose::FromParams(pp), &kp);
      model.Forward(Pose::FromParams(pm), &km);
      const Vec3 fd = (kp.end[kLForearm] - km.end[kLForearm]) / (2 * eps);
      EXPECT_LT((fd - J_params.col(i)).norm(), 1e-6) << "param " << i;
    }
  }
}

TEST(SkeletonModelTest, EulerPairIsSingularOnlyAlongTheSingularAxis) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  for (int k = 0; k < kNumModelJoints; ++k) {
    const int s = kJointSegment[k];
    const SegmentSpec& seg = model.spec().segments[s];
    Pose pose;
    pose.angles[2 * k + 1] = 1.5707963267948966;  // beta = 90 deg
    Kinematics kin;
    model.Forward(pose, &kin);
    const Vec3 dir = (kin.end[s] - kin.start[s]).normalized();
    EXPECT_LT((dir - seg.singular_axis).norm(), 1e-9) << kModelJointNames[k];
    PointJacobian J;
    model.PointJacobianTangent(kin, s, kin.end[s], &J);
    EXPECT_LT(J.col(6 + 2 * k).norm(), 1e-9) << kModelJointNames[k];  // alpha does nothing
    // At rest both angles move the end point (full rank).
    model.Forward(Pose(), &kin);
    model.PointJacobianTangent(kin, s, kin.end[s], &J);
    EXPECT_GT(J.col(6 + 2 * k).norm(), 0.05) << kModelJointNames[k];
    EXPECT_GT(J.col(7 + 2 * k).norm(), 0.05) << kModelJointNames[k];
  }
}

TEST(SkeletonModelTest, AncestorJointsFollowTheTree) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  EXPECT_TRUE(model.ancestor_joints(kSpine).empty());
  EXPECT_TRUE(model.ancestor_joints(kShoulders).empty());
  ASSERT_EQ(model.ancestor_joints(kRShin).size(), 2u);
  EXPECT_EQ(model.ancestor_joints(kRShin)[0], 7);  // r_hip
  EXPECT_EQ(model.ancestor_joints(kRShin)[1], 8);  // r_knee
  EXPECT_EQ(model.segment_joint(kHeadSegment), 0);
}

TEST(SkeletonModelTest, DefaultTomlRoundTripsThroughTheParser) {
  const ModelSpec a = ModelSpec::Default();
  const ModelSpec b = ModelSpec::FromTomlString(ModelSpec::DefaultToml(), "copy");
  for (int s = 0; s < kNumSegments; ++s) {
    EXPECT_EQ(a.segments[s].parent, b.segments[s].parent);
    EXPECT_EQ(a.segments[s].length_fraction, b.segments[s].length_fraction);
    EXPECT_EQ(a.segments[s].alpha_limits, b.segments[s].alpha_limits);
  }
  EXPECT_EQ(a.head_joint_fraction, b.head_joint_fraction);
}

void ExpectErrorContains(const std::string& text, const std::string& needle) {
  try {
    ModelSpec::FromTomlString(text, "model.toml");
    FAIL() << "no error for " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(SkeletonModelTest, BadModelFilesNameTheProblem) {
  const std::string base = ModelSpec::DefaultToml();
  ExpectErrorContains(Replace(base, "name = \"hips\"", "name = \"pelvis\""), "'hips'");
  ExpectErrorContains(Replace(base, "length_fraction = 0.324", "length_fraction = 1.5"),
                      "segment 'spine': length_fraction");
  ExpectErrorContains(
      Replace(base, "singular_axis = [0.8320502943378437, 0.0, -0.5547001962252291]",
              "singular_axis = [0.0, 0.0, 1.0]"),
      "segment 'head': singular_axis must be perpendicular");
  ExpectErrorContains(Replace(base, "version = 1", "version = 7"), "model.toml: key 'version'");
  ExpectErrorContains(Replace(base, "attach_offset_fraction = [0.0, 0.0, -0.039]",
                              "attach_offset_fraction = [0.0, 0.0, -1.5]"),
                      "segment 'shoulders': attach_offset_fraction");
  ExpectErrorContains(Replace(base, "ankle_height_fraction = 0.044", "ankle_height_fraction = 0.5"),
                      "ankle_height_fraction must be in");
  ExpectErrorContains("format = [", "model.toml: invalid TOML");
  EXPECT_THROW(BodyModel(ModelSpec::Default(), 3.0), Error);
  EXPECT_THROW(ModelSpec::FromTomlFile("/nonexistent/model.toml"), Error);
}

// The head joint of the table is a point of the head segment's frame
// (ModelSpec::head_joint_fraction = [along, forward] of the head length); a
// model file without the key keeps it at the segment's end.
TEST(SkeletonModelTest, HeadJointIsAPointOfTheHeadFrame) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const double len = model.length_m(kHeadSegment);
  const Vec3 d0 = model.spec().segments[kHeadSegment].rest_direction;
  const Vec3 front = (Vec3::UnitX() - d0.x() * d0).normalized();
  Pose pose;
  pose.angles[0] = 0.3;   // neck alpha
  pose.angles[1] = -0.2;  // neck beta
  pose.world_from_body.rotation = Eigen::AngleAxisd(0.7, Vec3(0.1, 0.2, 1.0).normalized()).toRotationMatrix();
  Kinematics kin;
  model.Forward(pose, &kin);
  const Vec3 head = model.Joints(kin)[kHead];
  const Vec3 local = kin.rotation[kHeadSegment].transpose() * (head - kin.start[kHeadSegment]);
  EXPECT_NEAR(local.dot(d0), 0.913 * len, 1e-12);
  EXPECT_NEAR(local.dot(front), 0.362 * len, 1e-12);
  EXPECT_NEAR(local.dot(d0.cross(front)), 0.0, 1e-12);
  // Without the key: the segment's end.
  const std::string no_key = Replace(ModelSpec::DefaultToml(), "head_joint_fraction = [0.913, 0.362]\n", "");
  const BodyModel old(ModelSpec::FromTomlString(no_key, "old.toml"), 1.75);
  old.Forward(pose, &kin);
  EXPECT_LT((old.Joints(kin)[kHead] - kin.end[kHeadSegment]).norm(), 1e-12);
  ExpectErrorContains(Replace(ModelSpec::DefaultToml(), "head_joint_fraction = [0.913, 0.362]",
                              "head_joint_fraction = [0.9]"),
                      "model.toml: key 'head_joint_fraction'");
}

}  // namespace
}  // namespace skelcap

namespace skelcap {
namespace {

TEST(SkeletonModelTest, AnglesForDirectionInvertsTheEulerPair) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < kNumModelJoints; ++k) {
    const int s = kJointSegment[k];
    for (int trial = 0; trial < 5; ++trial) {
      const Vec3 want = Vec3(n(rng), n(rng), n(rng)).normalized();
      Pose pose;
      const auto ab = model.AnglesForDirection(s, want);
      pose.angles[2 * k] = ab[0];
      pose.angles[2 * k + 1] = ab[1];
      Kinematics kin;
      model.Forward(pose, &kin);  // parents at rest: parent frame = body frame
      const Vec3 got = (kin.end[s] - kin.start[s]).normalized();
      EXPECT_LT((got - want).norm(), 1e-9) << kModelJointNames[k];
    }
  }
}

}  // namespace
// The default proportions are joint centres: they must agree with the rig the
// synthetic truth is measured on (MakeHuman default.mhskel, synth/actor.h),
// segment by segment. The first version (Drillis-Contini landmark heights) had
// the upper arms 36 % and the head 26 % too long and failed this.
TEST(SkeletonModelTest, DefaultProportionsMatchTheMakeHumanRigJointCentres) {
  const SyntheticActor actor(ActorOptions{}, SKELCAP_TEST_DATA_DIR);
  const BodyDimensions dim = actor.Dimensions();
  const BodyModel model(ModelSpec::Default(), dim.height_m);
  for (int s = 0; s < kNumSegments; ++s) {
    if (s == kHeadSegment) continue;  // neck01 -> head centroid moves with the neck bones
    EXPECT_NEAR(model.length_m(s) / dim.segment_length_m[s], 1.0, 0.02) << kSegmentNames[s];
  }
  // Shoulder joint centres below the neck base, and the head centre, along
  // the rig at frame 0 of the walk (body nearly upright).
  JointPositions truth;
  actor.Pose(0, nullptr, &truth);
  const Vec3 up = (truth[kNeck] - truth[kPelvis]).normalized();
  const double drop = (truth[kNeck] - 0.5 * (truth[kLShoulder] + truth[kRShoulder])).dot(up);
  EXPECT_NEAR(drop, 0.039 * dim.height_m, 0.01);
  EXPECT_NEAR((truth[kHead] - truth[kNeck]).norm(), model.length_m(kHeadSegment), 0.015);
}

}  // namespace skelcap
