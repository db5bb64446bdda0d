// The tracking fit's temporal prior (FitOptions::angle_prior_sigma_rad in
// TrackerOptions::fit, config key fit.angle_prior_sigma_rad): the joint
// angles pulled towards the predicted pose. Off by default (the paper's fit);
// measured on the rendered captures in docs/results/fit.md (session 10),
// here on the fit's own synthetic medial points, drawn afresh every frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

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
  const TrackerOptions without;
  ASSERT_EQ(without.fit.angle_prior_sigma_rad, 0.0);  // off by default
  TrackerOptions with_prior = without;
  with_prior.fit.angle_prior_sigma_rad = 0.05;
  const TrackError a = TrackSequence(model, with_prior, truth, points);
  const TrackError b = TrackSequence(model, without, truth, points);
  std::printf("mean joint error: with the prior %.2f mm (worst %.1f), without %.2f mm (worst %.1f)\n",
              1e3 * a.mean_m, 1e3 * a.worst_m, 1e3 * b.mean_m, 1e3 * b.worst_m);
  EXPECT_LT(a.mean_m, b.mean_m);
  EXPECT_LT(a.worst_m, 0.10);
}

// A negative sigma is refused by the fit's check (and so by the track config).
TEST(TemporalPriorTest, ANegativeSigmaIsRejected) {
  TrackerOptions options;
  options.fit.angle_prior_sigma_rad = -0.1;
  EXPECT_ANY_THROW(options.fit.Check());
}

}  // namespace
}  // namespace skelcap
