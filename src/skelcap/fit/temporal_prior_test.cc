// The tracking fit's temporal prior (FitOptions::angle_prior_sigma_rad in
// TrackerOptions::fit, config key fit.angle_prior_sigma_rad): the joint
// angles pulled towards the predicted pose. On by default since session 11
// (0.05 rad; 0 = the paper's fit); measured on the rendered captures in
// docs/results/fit.md (sessions 10 and 11), here on the fit's own synthetic
// medial points, drawn afresh every frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "skelcap/fit/pose_fitter.h"
#include "skelcap/fit/skeleton_problem.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/fit/tracker.h"

namespace skelcap {
namespace {

struct TrackError {
  double mean_m = 0.0;   // mean joint error over the tracked frames
  double worst_m = 0.0;  // worst joint of any tracked frame
};

TrackError TrackSequence(const BodyModel& model, const TrackerOptions& options,
                         const std::vector<Pose>& truth,
                         const std::vector<std::vector<Vec3>>& points) {
  Tracker tracker(model, options);
  TrackError e;
  int n = 0;
  for (size_t f = 0; f < points.size(); ++f) {
    const TrackResult r = tracker.Step(points[f]);
    EXPECT_TRUE(r.has_pose) << "frame " << f;
    if (!r.has_pose || f == 0) continue;  // frame 0 is the automatic start
    Kinematics kin;
    model.Forward(truth[f], &kin);
    const JointPositions t = model.Joints(kin);
    for (int j = 0; j < kNumJoints; ++j) {
      const double d = (r.joints[j] - t[j]).norm();
      e.mean_m += d;
      e.worst_m = std::max(e.worst_m, d);
      ++n;
    }
  }
  e.mean_m /= std::max(n, 1);
  return e;
}

// A walk whose points carry the usual noise plus two phantom blobs and 4 %
// outliers per frame, the same points for both trackers: with the prior the
// track is closer to the truth than without it, and no joint strays.
TEST(TemporalPriorTest, LowersTheErrorOnANoisySyntheticWalk) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  WalkOptions walk;
  walk.start_heading_rad = 0.7;
  PointSamplingOptions sampling;
  sampling.num_points = 700;
  sampling.num_phantom_blobs = 2;
  sampling.outlier_fraction = 0.04;
  std::mt19937 rng(11);
  std::vector<Pose> truth;
  std::vector<std::vector<Vec3>> points;
  for (int f = 0; f < 40; ++f) {
    truth.push_back(SyntheticWalkPose(model, walk, f));
    points.push_back(SampleMedialPoints(model, truth.back(), sampling, &rng));
  }
  TrackerOptions with_prior;
  ASSERT_EQ(with_prior.angle_prior_rad_per_s, 1.35);  // the tracking default
  with_prior.fps = 27.0;                                // sigma 0.05 rad
  TrackerOptions without = with_prior;
  without.angle_prior_rad_per_s = 0.0;  // the paper's fit
  const TrackError a = TrackSequence(model, with_prior, truth, points);
  const TrackError b = TrackSequence(model, without, truth, points);
  std::printf("mean joint error: with the prior %.2f mm (worst %.1f), without %.2f mm (worst %.1f)\n",
              1e3 * a.mean_m, 1e3 * a.worst_m, 1e3 * b.mean_m, 1e3 * b.worst_m);
  EXPECT_LT(a.mean_m, b.mean_m);
  EXPECT_LT(a.worst_m, 0.10);
}

// The truth pose with the left elbow bent and the right shoulder raised,
// fitted from a start 0.35 rad off on those four angles.
struct PriorScene {
  BodyModel model{ModelSpec::Default(), 1.75};
  Pose truth;
  Pose start;
  std::vector<Vec3> points;
  int elbow = 0;     // joint index of the left forearm
  int shoulder = 0;  // joint index of the right upper arm
  PriorScene() {
    WalkOptions walk;
    truth = SyntheticWalkPose(model, walk, 5);
    elbow = model.segment_joint(kLForearm);
    shoulder = model.segment_joint(kRUpperArm);
    start = truth;
    start.angles[2 * elbow] += 0.35;
    start.angles[2 * shoulder + 1] -= 0.35;
    PointSamplingOptions sampling;
    sampling.num_points = 1500;
    sampling.num_phantom_blobs = 0;
    sampling.outlier_fraction = 0.0;
    std::mt19937 rng(5);
    points = SampleMedialPoints(model, truth, sampling, &rng);
  }
  double AngleError(const Pose& pose, int joint) const {
    return std::hypot(pose.angles[2 * joint] - truth.angles[2 * joint],
                      pose.angles[2 * joint + 1] - truth.angles[2 * joint + 1]);
  }
};

// PoseFitter::SetAnglePriorMean: the prior pulls towards the given mean, not
// towards the fit's start (the tracker passes its prediction, so that a
// re-seed's guess is not held; docs/results/fit.md, session 11).
TEST(TemporalPriorTest, ThePriorPullsTowardsTheGivenMeanNotTheStart) {
  const PriorScene scene;
  FitOptions options;
  options.angle_prior_sigma_rad = 0.002;  // tight: the prior decides
  PoseFitter fitter(&scene.model);
  Pose held = scene.start;
  fitter.Fit(scene.points, options, &held);  // mean = its own start
  Pose pulled = scene.start;
  fitter.SetAnglePriorMean(&scene.truth.angles);
  fitter.Fit(scene.points, options, &pulled);
  fitter.SetAnglePriorMean(nullptr);
  EXPECT_GT(scene.AngleError(held, scene.elbow), 0.25);
  EXPECT_GT(scene.AngleError(held, scene.shoulder), 0.25);
  EXPECT_LT(scene.AngleError(pulled, scene.elbow), 0.02);
  EXPECT_LT(scene.AngleError(pulled, scene.shoulder), 0.02);
}

// PoseFitter::SetAnglePriorFree: the free joint follows its points while the
// prior holds the others at the mean (the tracker frees a limb lost for
// TrackerOptions::prior_free_after_failures frames).
TEST(TemporalPriorTest, AFreeJointFollowsItsPointsUnderATightPrior) {
  const PriorScene scene;
  FitOptions options;
  options.angle_prior_sigma_rad = 0.002;
  PoseFitter fitter(&scene.model);
  std::array<bool, kNumJointAngles> free{};
  free[2 * scene.elbow] = free[2 * scene.elbow + 1] = true;
  fitter.SetAnglePriorMean(&scene.start.angles);
  fitter.SetAnglePriorFree(free);
  Pose pose = scene.start;
  fitter.Fit(scene.points, options, &pose);
  fitter.SetAnglePriorFree({});
  fitter.SetAnglePriorMean(nullptr);
  EXPECT_LT(scene.AngleError(pose, scene.elbow), 0.05);     // freed: back on its points
  EXPECT_GT(scene.AngleError(pose, scene.shoulder), 0.25);  // held at the start
}

// SkeletonProblem's per-angle sigmas: a free angle has no prior residual,
// the others (angle - mean) / sigma, with their Jacobian entries.
TEST(TemporalPriorTest, PerAngleSigmasGiveThePriorResiduals) {
  const PriorScene scene;
  const std::vector<PointSegmentPair> pairs;
  SkeletonProblem problem(&scene.model, &scene.points, &pairs, 0.0);
  const JointAngles mean = JointAngles::Constant(0.1);
  JointAngles sigma = JointAngles::Constant(0.05);
  sigma[3] = 0.0;  // free
  sigma[7] = 0.25;
  problem.SetAnglePrior(mean, sigma);
  problem.SetAnchor(scene.start);
  const Eigen::VectorXd y = problem.AnchorVector();
  const int m = problem.NumResiduals();
  Eigen::VectorXd r(m);
  Eigen::Matrix<double, Eigen::Dynamic, kNumPoseParams, Eigen::RowMajor> J(m, kNumPoseParams);
  J.setZero();
  problem.Evaluate(y.data(), r.data(), J.data());
  for (int i = 0; i < kNumJointAngles; ++i) {
    const int row = kNumJointAngles + i;  // after the 18 limit rows (no data pairs)
    const double want = sigma[i] > 0 ? (scene.start.angles[i] - 0.1) / sigma[i] : 0.0;
    EXPECT_NEAR(r[row], want, 1e-12) << "angle " << i;
    EXPECT_NEAR(J(row, 6 + i), sigma[i] > 0 ? 1.0 / sigma[i] : 0.0, 1e-12) << "angle " << i;
  }
  double cost = 0.0;
  Eigen::MatrixXd jtj;
  Eigen::VectorXd jtr;
  ASSERT_TRUE(problem.Linearize(y, &cost, &jtj, &jtr));
  EXPECT_NEAR(cost, 0.5 * r.squaredNorm(), 1e-9 * (1.0 + cost));
  EXPECT_NEAR(jtj(6 + 3, 6 + 3), 0.0, 1e-12);
  EXPECT_NEAR(jtj(6 + 7, 6 + 7), 16.0, 1e-9);
}

// The limb rescue outside the prior (FitOptions::limb_rescue_free_margin_nats,
// docs/results/fit.md, session 12). The points are those of a walking pose;
// the prediction (the prior's mean, 0.05 rad as when tracking at 27 fps)
// holds the right forearm turned 1.2 rad away from them, as on frames 9-47 of
// the moderate-noise capture. The prior is tighter than the tracking default
// (0.02 rad, 0.05 at 27 fps): on these clean points the forearm's support
// outweighs a 0.05 rad prior, on the noisy capture's it did not.
struct HeldForearmScene {
  BodyModel model{ModelSpec::Default(), 1.75};
  Pose truth;
  Pose held;
  std::vector<Vec3> points;
  std::vector<double> radii;
  int elbow = 0;
  HeldForearmScene() {
    WalkOptions walk;
    truth = SyntheticWalkPose(model, walk, 5);
    elbow = model.segment_joint(kRForearm);
    held = truth;
    held.angles[2 * elbow] += 1.2;
    PointSamplingOptions sampling;
    sampling.num_points = 1500;
    sampling.num_phantom_blobs = 0;
    sampling.outlier_fraction = 0.0;
    std::mt19937 rng(3);
    points = SampleMedialPoints(model, truth, sampling, &rng);
    radii.assign(points.size(), 0.03);  // thin: any point may be a rescue's target
  }
  double WristError(const Pose& pose) const {
    Kinematics a, b;
    model.Forward(pose, &a);
    model.Forward(truth, &b);
    return (model.Joints(a)[kRWrist] - model.Joints(b)[kRWrist]).norm();
  }
};

TEST(TemporalPriorTest, ARescueOutsideThePriorFlipsAForearmTheOtherWayHeld) {
  const HeldForearmScene scene;
  ASSERT_GT(scene.WristError(scene.held), 0.2);
  FitOptions options;
  options.angle_prior_sigma_rad = 0.02;
  ASSERT_EQ(options.limb_rescue_free_margin_nats, 0.02);  // on by default
  PoseFitter fitter(&scene.model);
  fitter.SetPointRadii(&scene.radii);
  fitter.SetAnglePriorMean(&scene.held.angles);
  FitOptions off = options;
  off.limb_rescue_free_margin_nats = 0.0;  // the rescue under the prior alone
  Pose a = scene.held;
  const FitSummary fa = fitter.Fit(scene.points, off, &a);
  Pose b = scene.held;
  const FitSummary fb = fitter.Fit(scene.points, options, &b);
  std::printf("right wrist: rescue under the prior %.0f mm (%.4f, %d tried), outside %.0f mm "
              "(%.4f, %d tried, %d kept)\n",
              1e3 * scene.WristError(a), fa.log_likelihood, fa.rescues_tried,
              1e3 * scene.WristError(b), fb.log_likelihood, fb.rescues_tried, fb.rescues_accepted);
  EXPECT_GE(fa.rescues_tried, 1);
  EXPECT_GT(scene.WristError(a), 0.1);  // pulled back to the prediction
  EXPECT_LT(scene.WristError(b), 0.05);
  EXPECT_GE(fb.rescues_accepted, 1);
  EXPECT_GT(fb.log_likelihood, fa.log_likelihood + options.limb_rescue_free_margin_nats);
}

// The forearm is where the prediction says and a line of thin phantom points
// (a hull's ghost limb, fewer points than the forearm and hand explain) leaves the elbow
// sideways: the rescue tries it outside the
// prior, and the points' verdict keeps the forearm.
TEST(TemporalPriorTest, ARescueOutsideThePriorDoesNotFollowAPhantomLimb) {
  HeldForearmScene scene;
  Kinematics kin;
  scene.model.Forward(scene.truth, &kin);
  const Vec3 elbow = kin.start[kRForearm];
  // Out to the person's right and a little down, clear of the torso.
  const Vec3 dir = (scene.truth.world_from_body.rotation * Vec3(0.0, -1.0, -0.3)).normalized();
  const double reach = (kin.end[kRForearm] - kin.start[kRForearm]).norm();
  FitOptions options;
  options.angle_prior_sigma_rad = 0.02;
  PoseFitter fitter(&scene.model);
  fitter.SetAnglePriorMean(&scene.truth.angles);
  Pose fitted = scene.truth;  // no radii yet: no rescue
  const double support = fitter.Fit(scene.points, options, &fitted).segment_support[kRForearm];
  // Enough for a rescue to be tried (limb_rescue_support_ratio 0.75), fewer
  // than the forearm and hand explain.
  const int phantom = static_cast<int>(std::ceil(0.85 * support));
  ASSERT_GE(phantom, 20);
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 0.01);
  for (int i = 0; i < phantom; ++i) {
    const double t = reach * (0.3 + 0.7 * i / phantom);
    scene.points.push_back(elbow + t * dir + Vec3(g(rng), g(rng), g(rng)));
    scene.radii.push_back(0.03);
  }
  fitter.SetPointRadii(&scene.radii);
  Pose pose = scene.truth;
  const FitSummary f = fitter.Fit(scene.points, options, &pose);
  std::printf("forearm support %.1f, %d phantom points: right wrist %.0f mm, %d rescues tried, "
              "%d kept\n",
              support, phantom, 1e3 * scene.WristError(pose), f.rescues_tried,
              f.rescues_accepted);
  EXPECT_GE(f.rescues_tried, 2);  // under the prior and outside it
  EXPECT_EQ(f.rescues_accepted, 0);
  EXPECT_LT(scene.WristError(pose), 0.05);
}

// A negative sigma is refused by the fit's check (and so by the track config).
TEST(TemporalPriorTest, ANegativeSigmaIsRejected) {
  TrackerOptions options;
  options.fit.angle_prior_sigma_rad = -0.1;
  EXPECT_ANY_THROW(options.fit.Check());
  options = TrackerOptions();
  options.angle_prior_rad_per_s = -1.0;
  EXPECT_ANY_THROW(options.Check());
  options = TrackerOptions();
  options.fit.limb_rescue_free_margin_nats = -0.01;  // the rescue's margin too
  EXPECT_ANY_THROW(options.fit.Check());
}

// The prior's sigma follows the frame rate: the tracker's fit gets
// angle_prior_rad_per_s / fps (kick at 13.5 fps: 0.1 rad, docs/results/fit.md).
TEST(TemporalPriorTest, TheSigmaIsTheRateOverTheFrameRate) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  TrackerOptions options;
  options.fps = 13.5;
  EXPECT_NEAR(Tracker(model, options).options().fit.angle_prior_sigma_rad, 0.1, 1e-12);
  options.fps = 27.0;
  EXPECT_NEAR(Tracker(model, options).options().fit.angle_prior_sigma_rad, 0.05, 1e-12);
  options.angle_prior_rad_per_s = 0.0;
  options.fit.angle_prior_sigma_rad = 0.0;
  EXPECT_EQ(Tracker(model, options).options().fit.angle_prior_sigma_rad, 0.0);
}

}  // namespace
}  // namespace skelcap
