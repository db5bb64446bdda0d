#include "skelcap/body/skeleton_model.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <string>

#include "skelcap/core/error.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/makehuman.h"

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
  const Vec3 fore_dir = (kin.end[kLForearm] - kin.start[kLForearm]).normalized();
  EXPECT_NEAR((kin.tip[kLForearm] - kin.base[kLForearm]).dot(fore_dir), 1.35 * 0.136 * 1.80,
              1e-12);
  // Segment names agree with the synthetic actor's.
  for (int s = 0; s < kNumSegments; ++s) {
    EXPECT_STREQ(kSegmentNames[s], kModelSegmentNames[s]);
  }
}

// A model whose legs differ stands on the shorter one: at rest that leg's
// ankle is at the ankle height, the longer one reaches below the floor.
TEST(SkeletonModelTest, RestPelvisHeightIsTheShorterLegs) {
  ModelSpec spec = ModelSpec::Default();
  spec.segments[kLThigh].length_fraction *= 1.3;
  spec.segments[kLShin].length_fraction *= 1.3;
  spec.segments[kRThigh].length_fraction *= 0.7;
  const BodyModel model(spec, 1.80);
  const double ankle = spec.ankle_height_fraction * 1.80;
  EXPECT_NEAR(model.rest_pelvis_height_m(),
              model.length_m(kRThigh) + model.length_m(kRShin) + ankle, 1e-12);
  Pose pose;
  pose.world_from_body.translation = Vec3(0.0, 0.0, model.rest_pelvis_height_m());
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions j = model.Joints(kin);
  EXPECT_NEAR(j[kRAnkle].z(), ankle, 1e-9);
  EXPECT_LT(j[kLAnkle].z(), ankle - 0.1);
}

// The flesh offsets move the fit's primitive, never the joints: base =
// start + R o0, tip = start + (1 + e) (end - start) + R (-e o0 + (1 + e) o1).
TEST(SkeletonModelTest, PrimitiveFollowsTheFleshOffsetsAndJointsStayOnTheBone) {
  ModelSpec bare = ModelSpec::Default();
  for (SegmentSpec& seg : bare.segments) seg.flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  ModelSpec spec = bare;
  spec.segments[kLShin].flesh_offset_fraction = {Vec3(-0.02, 0.003, 0.0), Vec3(-0.006, 0.0, 0.001)};
  spec.segments[kSpine].flesh_offset_fraction = {Vec3(0.03, 0.0, 0.0), Vec3(0.02, 0.0, 0.0)};
  const BodyModel with(spec, 1.7), without(bare, 1.7);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const Pose pose = Pose::FromParams(RandomParams(&rng));
    Kinematics a, b;
    with.Forward(pose, &a);
    without.Forward(pose, &b);
    const JointPositions ja = with.Joints(a), jb = without.Joints(b);
    for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR((ja[j] - jb[j]).norm(), 0.0, 1e-12);
    for (int s : {kLShin, kSpine}) {
      const auto& off = spec.segments[s].flesh_offset_fraction;
      const Vec3 o0 = a.rotation[s] * off[0] * 1.7, o1 = a.rotation[s] * off[1] * 1.7;
      const double e = spec.segments[s].extension_fraction;
      EXPECT_NEAR((a.base[s] - (a.start[s] + o0)).norm(), 0.0, 1e-12) << kSegmentNames[s];
      const Vec3 tip = a.start[s] + (1 + e) * (a.end[s] - a.start[s]) - e * o0 + (1 + e) * o1;
      EXPECT_NEAR((a.tip[s] - tip).norm(), 0.0, 1e-12) << kSegmentNames[s];
      EXPECT_GT((a.base[s] - b.base[s]).norm(), 0.02 * 1.7);
    }
    EXPECT_NEAR((a.base[kRShin] - a.start[kRShin]).norm(), 0.0, 1e-15);  // no offset
    EXPECT_NEAR((a.tip[kRShin] - b.tip[kRShin]).norm(), 0.0, 1e-15);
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
  ExpectErrorContains(Replace(base, "flesh_offset_start_fraction = [0.0059, -0.0107, 0.0]",
                              "flesh_offset_start_fraction = [-0.3, 0.0, 0.0]"),
                      "segment 'l_thigh': flesh_offset_start_fraction components must be in");
  ExpectErrorContains(Replace(base, "length_fraction = 0.229\n",
                              "length_fraction = 0.229\nflesh_offset_end_fraction = [0.0041, 0.0078]\n"),
                      "segment 'l_shin': flesh_offset_end_fraction must be an array of 3");
  {
    const ModelSpec with = ModelSpec::FromTomlString(
        Replace(base, "flesh_offset_end_fraction = [0.0041, -0.0078, 0.0]",
                "flesh_offset_end_fraction = [0.004, -0.008, 0.001]"),
        "model.toml");
    EXPECT_EQ(with.segments[kLThigh].flesh_offset_fraction[1], Vec3(0.004, -0.008, 0.001));
    EXPECT_EQ(with.segments[kLThigh].flesh_offset_fraction[0], Vec3(0.0059, -0.0107, 0.0));
    EXPECT_EQ(with.segments[kLShin].flesh_offset_fraction[0], Vec3::Zero());
  }
  ExpectErrorContains("format = [", "model.toml: invalid TOML");
  EXPECT_THROW(BodyModel(ModelSpec::Default(), 3.0), Error);
  // The plausible heights are an open interval, the same one the tracker's
  // checks use.
  EXPECT_NO_THROW(BodyModel(ModelSpec::Default(), kMinBodyHeightM + 1e-6));
  EXPECT_NO_THROW(BodyModel(ModelSpec::Default(), kMaxBodyHeightM - 1e-6));
  EXPECT_THROW(BodyModel(ModelSpec::Default(), kMinBodyHeightM), Error);
  EXPECT_THROW(BodyModel(ModelSpec::Default(), kMaxBodyHeightM), Error);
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

namespace skelcap {
namespace {

// The medial line of a segment's flesh on the MakeHuman rest body: the
// vertices `take` keeps, cut into 12 slices across the bone p0 -> p1 between
// 20 % and 80 % of its length (away from the joints' folds), the centre of
// each slice's bounding box in the two directions across the bone (a convex
// section's medial point, unlike the vertex mean, does not depend on where
// the mesh is dense), and the least-squares line through the centres,
// evaluated at the bone's two ends. Returns the offsets flesh - bone at the
// start and the end (across the bone, same frame as the vertices).
// docs/MODEL.md's table (left side; the right side mirrors y): segment ->
// {start, end} offsets, fractions of H, in the segment's frame.
const std::map<int, std::array<Vec3, 2>> kQuotedFleshOffsets = {
    {kSpine, {Vec3(0.0325, 0, 0.0003), Vec3(0.0239, 0, 0.0002)}},
    {kShoulders, {Vec3(0.0114, 0, 0), Vec3(0.0113, 0, 0)}},
    {kHips, {Vec3(-0.0011, 0, 0), Vec3(0.0029, 0, 0)}},
    {kLUpperArm, {Vec3(-0.0033, -0.0022, 0), Vec3(0.0033, -0.0003, 0)}},
    {kLForearm, {Vec3(0.0038, 0.0092, 0), Vec3(-0.0021, -0.0099, 0)}},
    {kRUpperArm, {Vec3(-0.0033, 0.0022, 0), Vec3(0.0033, 0.0003, 0)}},
    {kRForearm, {Vec3(0.0038, -0.0092, 0), Vec3(-0.0021, 0.0099, 0)}},
    {kLThigh, {Vec3(0.0059, -0.0107, 0), Vec3(0.0041, -0.0078, 0)}},
    {kLShin, {Vec3(-0.0212, 0.0018, 0), Vec3(-0.0067, 0.0001, 0)}},
    {kRThigh, {Vec3(0.0059, 0.0107, 0), Vec3(0.0041, 0.0078, 0)}},
    {kRShin, {Vec3(-0.0212, -0.0018, 0), Vec3(-0.0067, -0.0001, 0)}},
};

std::array<Vec3, 2> MeasureFleshOffsets(const std::vector<Vec3>& vertices, const Vec3& p0,
                                        const Vec3& p1, const std::function<bool(int)>& take) {
  const Vec3 axis = (p1 - p0).normalized();
  const double len = (p1 - p0).norm();
  Vec3 e1 = axis.cross(std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
  const Vec3 e2 = axis.cross(e1);
  constexpr int kBins = 12;
  std::array<Vec2, kBins> lo, hi;
  std::array<int, kBins> count{};
  lo.fill(Vec2::Constant(1e9));
  hi.fill(Vec2::Constant(-1e9));
  for (int v = 0; v < static_cast<int>(vertices.size()); ++v) {
    const Vec3 d = vertices[v] - p0;
    const double u = d.dot(axis) / len;
    if (u < 0.2 || u >= 0.8 || !take(v)) continue;
    const int bin = std::min(kBins - 1, static_cast<int>((u - 0.2) / 0.6 * kBins));
    const Vec2 q(d.dot(e1), d.dot(e2));
    lo[bin] = lo[bin].cwiseMin(q);
    hi[bin] = hi[bin].cwiseMax(q);
    ++count[bin];
  }
  double s1 = 0, su = 0, suu = 0;
  Vec2 sc = Vec2::Zero(), suc = Vec2::Zero();
  for (int b = 0; b < kBins; ++b) {
    if (count[b] < 3) continue;
    const double u = 0.2 + 0.6 * (b + 0.5) / kBins;
    const Vec2 c = 0.5 * (lo[b] + hi[b]);
    s1 += 1;
    su += u;
    suu += u * u;
    sc += c;
    suc += u * c;
  }
  SKELCAP_REQUIRE(s1 >= 6, "flesh line: only " << s1 << " slices with vertices");
  const Vec2 slope = (s1 * suc - su * sc) / (s1 * suu - su * su);
  const Vec2 c0 = (sc - slope * su) / s1;
  const Vec2 c1 = c0 + slope;
  return {c0.x() * e1 + c0.y() * e2, c1.x() * e1 + c1.y() * e2};
}

// The derivation of the built-in flesh offsets (docs/MODEL.md): measured on
// the MakeHuman rest body (A-pose; the body of every synthetic capture, not a
// tracked motion), in each segment's own frame as the model's Euler pairs
// define it at that pose, as fractions of the rest height. Prints the values
// as model-file lines (the lines of docs/MODEL.md's table, pasted into a
// model file to use them). Fails when the measurement moves by more than
// 0.0015 H (2.6 mm at 1.75 m) from the values docs/MODEL.md quotes and the
// tracked walk and kick were measured with (docs/results/fit.md, session 7).
TEST(SkeletonModelTest, FleshOffsetsMeasuredOnTheMakeHumanBody) {
  const MakeHumanBody mh =
      LoadMakeHuman(std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "makehuman");
  // MakeHuman world axes (body faces -y, left +x) -> body frame (x forward, y left).
  Mat3 body_from_mh;
  body_from_mh << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  std::vector<Vec3> vertices;
  double zmin = 1e9, zmax = -1e9;
  for (const Vec3& v : mh.rest_vertices) {
    vertices.push_back(body_from_mh * v);
    zmin = std::min(zmin, v.z());
    zmax = std::max(zmax, v.z());
  }
  const double height = zmax - zmin;
  const auto joint = [&](const char* bone) { return Vec3(body_from_mh * mh.bones[mh.Bone(bone)].head); };
  std::vector<int> dominant(vertices.size());
  for (int v = 0; v < static_cast<int>(vertices.size()); ++v) dominant[v] = DominantBone(mh.weights, v);
  const auto in = [&](int v, const char* bone) { return mh.IsInSubtree(dominant[v], mh.Bone(bone)); };
  // Torso: neither legs, arms (from the shoulder blades) nor neck and head.
  const auto torso = [&](int v) {
    return !in(v, "upperleg01.L") && !in(v, "upperleg01.R") && !in(v, "shoulder01.L") &&
           !in(v, "shoulder01.R") && !in(v, "neck01");
  };
  const auto limb = [&](const char* bone, const char* child) {
    return [&, bone, child](int v) { return in(v, bone) && !in(v, child); };
  };
  const Vec3 pelvis = 0.5 * (joint("upperleg01.L") + joint("upperleg01.R"));
  struct Bone {
    int segment;
    Vec3 p0, p1;
    std::function<bool(int)> take;
  };
  const double band = 0.04 * height;  // the bars: the flesh within 4 % H of their height
  const std::vector<Bone> bones = {
      {kSpine, pelvis, joint("neck01"), torso},
      {kShoulders, joint("upperarm01.L"), joint("upperarm01.R"),
       [&](int v) {
         return !in(v, "upperarm01.L") && !in(v, "upperarm01.R") && !in(v, "neck01") &&
                std::abs(vertices[v].z() - joint("upperarm01.L").z()) < band;
       }},
      {kHips, joint("upperleg01.L"), joint("upperleg01.R"),
       [&](int v) { return std::abs(vertices[v].z() - pelvis.z()) < band; }},
      {kLUpperArm, joint("upperarm01.L"), joint("lowerarm01.L"), limb("upperarm01.L", "lowerarm01.L")},
      {kLForearm, joint("lowerarm01.L"), joint("wrist.L"), limb("lowerarm01.L", "wrist.L")},
      {kRUpperArm, joint("upperarm01.R"), joint("lowerarm01.R"), limb("upperarm01.R", "lowerarm01.R")},
      {kRForearm, joint("lowerarm01.R"), joint("wrist.R"), limb("lowerarm01.R", "wrist.R")},
      {kLThigh, joint("upperleg01.L"), joint("lowerleg01.L"), limb("upperleg01.L", "lowerleg01.L")},
      {kLShin, joint("lowerleg01.L"), joint("foot.L"), limb("lowerleg01.L", "foot.L")},
      {kRThigh, joint("upperleg01.R"), joint("lowerleg01.R"), limb("upperleg01.R", "lowerleg01.R")},
      {kRShin, joint("lowerleg01.R"), joint("foot.R"), limb("lowerleg01.R", "foot.R")},
  };
  // The model at the rest body's pose (root = identity): each joint's Euler
  // pair pointed along the rig's bone, parents first; its segment frames.
  const BodyModel model(ModelSpec::Default(), height);
  Pose pose;
  Kinematics kin;
  for (const Bone& b : bones) {
    if (model.segment_joint(b.segment) < 0) continue;
    model.Forward(pose, &kin);
    const int parent = model.spec().segments[b.segment].parent;
    const Vec3 dir = kin.rotation[parent].transpose() * (b.p1 - b.p0).normalized();
    const auto ab = model.AnglesForDirection(b.segment, dir);
    const int k = model.segment_joint(b.segment);
    pose.angles[2 * k] = ab[0];
    pose.angles[2 * k + 1] = ab[1];
  }
  model.Forward(pose, &kin);
  for (const Bone& b : bones) {
    std::array<Vec3, 2> off = MeasureFleshOffsets(vertices, b.p0, b.p1, b.take);
    if (b.segment == kShoulders || b.segment == kHips) {
      // A bar's flesh is a slab of the trunk: only its depth (forward) is a
      // medial offset; the band fixes the height.
      for (Vec3& o : off) o = Vec3(o.x(), 0.0, 0.0);
    }
    const SegmentSpec& seg = model.spec().segments[b.segment];
    for (int e = 0; e < 2; ++e) {
      const Vec3 f = kin.rotation[b.segment].transpose() * off[e] / height;
      std::printf("%-12s flesh_offset_%s_fraction = [%.4f, %.4f, %.4f]\n", seg.name.c_str(),
                  e == 0 ? "start" : "end", f.x(), f.y(), f.z());
      const Vec3 quoted = kQuotedFleshOffsets.at(b.segment)[e];
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(f[i], quoted[i], 0.0015)
            << seg.name << (e == 0 ? " start" : " end") << " component " << i;
      }
      // Built in: the thighs' (the quoted values), no other segment's.
      const bool thigh = b.segment == kLThigh || b.segment == kRThigh;
      EXPECT_EQ(seg.flesh_offset_fraction[e], thigh ? quoted : Vec3::Zero()) << seg.name;
    }
  }
}

// The shipped model file without flesh offsets (body/models/, docs/MODEL.md:
// the model of sessions 1-7, the fit's lines on the bones) is the built-in
// model minus the thighs' offsets, nothing else.
TEST(SkeletonModelTest, BonesModelFileIsTheDefaultWithoutTheThighsFlesh) {
  const ModelSpec with = ModelSpec::FromTomlFile(std::filesystem::path(SKELCAP_TEST_DATA_DIR) /
                                                 "../src/skelcap/body/models/menier2006_bones.toml");
  ModelSpec expected = ModelSpec::Default();
  EXPECT_EQ(expected.segments[kLThigh].flesh_offset_fraction, kQuotedFleshOffsets.at(kLThigh));
  EXPECT_EQ(expected.segments[kRThigh].flesh_offset_fraction, kQuotedFleshOffsets.at(kRThigh));
  expected.segments[kLThigh].flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  expected.segments[kRThigh].flesh_offset_fraction = {Vec3::Zero(), Vec3::Zero()};
  EXPECT_EQ(with.head_joint_fraction, expected.head_joint_fraction);
  EXPECT_EQ(with.ankle_height_fraction, expected.ankle_height_fraction);
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentSpec& a = with.segments[s];
    const SegmentSpec& b = expected.segments[s];
    EXPECT_EQ(a.parent, b.parent) << a.name;
    EXPECT_EQ(a.attach_offset_fraction, b.attach_offset_fraction) << a.name;
    EXPECT_EQ(a.rest_direction, b.rest_direction) << a.name;
    EXPECT_EQ(a.length_fraction, b.length_fraction) << a.name;
    EXPECT_EQ(a.extension_fraction, b.extension_fraction) << a.name;
    EXPECT_EQ(a.sigma_m, b.sigma_m) << a.name;
    EXPECT_EQ(a.singular_axis, b.singular_axis) << a.name;
    EXPECT_EQ(a.alpha_limits, b.alpha_limits) << a.name;
    EXPECT_EQ(a.beta_limits, b.beta_limits) << a.name;
    for (int e = 0; e < 2; ++e) EXPECT_EQ(a.flesh_offset_fraction[e], b.flesh_offset_fraction[e]) << a.name;
  }
}

}  // namespace
}  // namespace skelcap
