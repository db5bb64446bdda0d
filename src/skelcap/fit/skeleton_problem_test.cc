#include "skelcap/fit/skeleton_problem.h"

#include <gtest/gtest.h>

#include <random>

namespace skelcap {
namespace {

// The default model with flesh offsets on every segment (the built-in one
// has them on the thighs only), so that the data rows' primitives are off
// their bones everywhere.
ModelSpec SpecWithFleshOffsets() {
  ModelSpec spec = ModelSpec::Default();
  for (int s = 0; s < kNumSegments; ++s) {
    spec.segments[s].flesh_offset_fraction = {Vec3(0.02, -0.01 * (s % 3), 0.005),
                                              Vec3(-0.01, 0.015, -0.004 * (s % 2))};
  }
  return spec;
}

struct Fixture {
  BodyModel model{SpecWithFleshOffsets(), 1.75};
  std::vector<Vec3> points;
  std::vector<PointSegmentPair> pairs;
  Pose pose;
};

// Random pose; points near every segment, some beyond the ends (clamped foot
// points), each attached to its own segment and to a random other one.
void MakeFixture(std::mt19937* rng, Fixture* f) {
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::normal_distribution<double> g(0.0, 0.05);
  PoseParams p;
  for (int i = 0; i < kNumPoseParams; ++i) p[i] = u(*rng);
  p.segment<3>(3) *= 4.0;
  f->pose = Pose::FromParams(p);
  // Drive some angles outside the limits so the penalty rows are active.
  f->pose.angles[2 * 6] = -0.5;  // l_knee alpha below -5 deg
  f->pose.angles[1] = 1.3;       // neck beta above 60 deg
  Kinematics kin;
  f->model.Forward(f->pose, &kin);
  std::uniform_real_distribution<double> t(-0.3, 1.3);
  std::uniform_int_distribution<int> seg(0, kNumSegments - 1);
  for (int s = 0; s < kNumSegments; ++s) {
    for (int i = 0; i < 6; ++i) {
      const double at = t(*rng);
      const Vec3 x =
          kin.base[s] + at * (kin.tip[s] - kin.base[s]) + Vec3(g(*rng), g(*rng), g(*rng));
      const int idx = static_cast<int>(f->points.size());
      f->points.push_back(x);
      f->pairs.push_back({idx, s, 3.0 + i});
      f->pairs.push_back({idx, seg(*rng), 0.5});
    }
  }
}

TEST(SkeletonProblemTest, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    Fixture f;
    MakeFixture(&rng, &f);
    SkeletonProblem problem(&f.model, &f.points, &f.pairs, 0.05);
    problem.SetAnglePrior(JointAngles::Constant(0.1), 0.3);
    problem.SetFloorContact(0.08, 0.02);  // the last but one residual: the lower ankle's height
    Kinematics kin;
    f.model.Forward(f.pose, &kin);
    problem.SetHeadTop(kin.tip[kHeadSegment].z() + 0.8, 0.03);  // the last: the head tip, below
    problem.SetAnchor(f.pose);
    Eigen::VectorXd y = problem.AnchorVector();
    y.segment<3>(3) = Vec3(0.2, -0.3, 0.1);  // away from the anchor: Jr(delta) != I
    const int m = problem.NumResiduals();
    Eigen::VectorXd r(m), rp(m), rm(m);
    Eigen::Matrix<double, Eigen::Dynamic, kNumPoseParams, Eigen::RowMajor> J(m, kNumPoseParams);
    problem.Evaluate(y.data(), r.data(), J.data());
    ASSERT_LT(r[m - 1], -1.0);                          // the head-top row is active
    ASSERT_GT(J.row(m - 1).tail(kNumJointAngles).norm(), 0.0);  // and moves with the angles
    const double eps = 1e-7;
    for (int i = 0; i < kNumPoseParams; ++i) {
      Eigen::VectorXd yp = y, ym = y;
      yp[i] += eps;
      ym[i] -= eps;
      problem.Evaluate(yp.data(), rp.data(), nullptr);
      problem.Evaluate(ym.data(), rm.data(), nullptr);
      const Eigen::VectorXd fd = (rp - rm) / (2 * eps);
      for (int row = 0; row < m; ++row) {
        EXPECT_NEAR(fd[row], J(row, i), 2e-5 * (1.0 + std::abs(fd[row])))
            << "trial " << trial << " residual " << row << " param " << i;
      }
    }
  }
}

TEST(SkeletonProblemTest, NormalEquationsAgreeWithTheDenseJacobian) {
  std::mt19937 rng(2);
  Fixture f;
  MakeFixture(&rng, &f);
  SkeletonProblem problem(&f.model, &f.points, &f.pairs, 0.05);
  problem.SetAnglePrior(JointAngles::Constant(-0.2), 0.5);
  problem.SetFloorContact(0.07, 0.01);
  problem.SetHeadTop(3.0, 0.05);
  problem.SetAnchor(f.pose);
  Eigen::VectorXd y = problem.AnchorVector();
  y.segment<3>(3) = Vec3(-0.1, 0.05, 0.3);
  const int m = problem.NumResiduals();
  Eigen::VectorXd r(m);
  Eigen::Matrix<double, Eigen::Dynamic, kNumPoseParams, Eigen::RowMajor> J(m, kNumPoseParams);
  problem.Evaluate(y.data(), r.data(), J.data());
  double cost = 0, cost2 = 0;
  Eigen::MatrixXd jtj;
  Eigen::VectorXd jtr;
  ASSERT_TRUE(problem.Linearize(y, &cost, &jtj, &jtr));
  ASSERT_TRUE(problem.Cost(y, &cost2));
  EXPECT_NEAR(cost, 0.5 * r.squaredNorm(), 1e-9 * cost);
  EXPECT_NEAR(cost2, cost, 1e-12 * cost);
  const Eigen::MatrixXd dense_jtj = J.transpose() * J;
  const Eigen::VectorXd dense_jtr = J.transpose() * r;
  EXPECT_LT((jtj - dense_jtj).norm(), 1e-9 * dense_jtj.norm());
  EXPECT_LT((jtr - dense_jtr).norm(), 1e-9 * dense_jtr.norm());
}

TEST(SkeletonProblemTest, PoseAtTheAnchorIsTheAnchor) {
  std::mt19937 rng(3);
  Fixture f;
  MakeFixture(&rng, &f);
  SkeletonProblem problem(&f.model, &f.points, &f.pairs, 0.0);
  problem.SetAnchor(f.pose);
  const Pose back = problem.PoseAt(problem.AnchorVector());
  EXPECT_LT((back.world_from_body.rotation - f.pose.world_from_body.rotation).norm(), 1e-15);
  EXPECT_EQ(back.angles, f.pose.angles);
  // Limits, prior, floor and head top off: only data residuals contribute.
  Eigen::VectorXd r(problem.NumResiduals());
  problem.Evaluate(problem.AnchorVector().data(), r.data(), nullptr);
  EXPECT_EQ(r.tail(2 * kNumJointAngles + 2).norm(), 0.0);
}

// The floor residual is the LOWER ankle's height over the ankle height, in
// units of its sigma.
TEST(SkeletonProblemTest, FloorContactPullsTheLowerAnkle) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const std::vector<Vec3> points;
  const std::vector<PointSegmentPair> pairs;
  SkeletonProblem problem(&model, &points, &pairs, 0.0);
  Pose pose;
  pose.world_from_body.translation = Vec3(0.3, -0.2, model.rest_pelvis_height_m() - 0.05);
  pose.angles[2 * 6] = 0.8;  // l_knee flexed: the left ankle rises
  problem.SetAnchor(pose);
  problem.SetFloorContact(0.044 * 1.75, 0.01);
  Kinematics kin;
  model.Forward(pose, &kin);
  ASSERT_LT(kin.end[kRShin].z(), kin.end[kLShin].z());
  Eigen::VectorXd r(problem.NumResiduals());
  problem.Evaluate(problem.AnchorVector().data(), r.data(), nullptr);
  EXPECT_NEAR(r[problem.NumResiduals() - 2], -5.0, 1e-9);  // the body 5 cm low
}

// The head-top residual is the head tip's height below the target in units
// of its sigma, and zero once the tip reaches it: it pulls up, never down.
TEST(SkeletonProblemTest, HeadTopPullsTheHeadTipUpNeverDown) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const std::vector<Vec3> points;
  const std::vector<PointSegmentPair> pairs;
  SkeletonProblem problem(&model, &points, &pairs, 0.0);
  Pose pose;
  pose.world_from_body.translation = Vec3(0.3, -0.2, model.rest_pelvis_height_m());
  pose.angles[0] = 0.4;  // the head bent
  problem.SetAnchor(pose);
  Kinematics kin;
  model.Forward(pose, &kin);
  const double tip_z = kin.tip[kHeadSegment].z();
  ASSERT_GT(tip_z, kin.end[kHeadSegment].z());  // the tip is past the head's end
  const int last = problem.NumResiduals() - 1;
  Eigen::VectorXd r(problem.NumResiduals());
  problem.SetHeadTop(tip_z + 0.06, 0.02);  // the tip 6 cm low
  problem.Evaluate(problem.AnchorVector().data(), r.data(), nullptr);
  EXPECT_NEAR(r[last], -3.0, 1e-9);
  problem.SetHeadTop(tip_z - 0.06, 0.02);  // the tip above the target: no pull
  problem.Evaluate(problem.AnchorVector().data(), r.data(), nullptr);
  EXPECT_EQ(r[last], 0.0);
  problem.SetHeadTop(tip_z + 0.06, 0.0);  // off
  problem.Evaluate(problem.AnchorVector().data(), r.data(), nullptr);
  EXPECT_EQ(r[last], 0.0);
}

}  // namespace
}  // namespace skelcap
