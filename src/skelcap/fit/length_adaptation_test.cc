#include "skelcap/fit/length_adaptation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "skelcap/body/model_perturbation.h"
#include "skelcap/core/error.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/fit/tracker.h"

namespace skelcap {
namespace {

// Eight frames of fit/synthetic_points' walk of `truth`, one every 4 (a gait
// cycle is 30 frames), and the truth poses.
void WalkFrames(const BodyModel& truth, std::vector<std::vector<Vec3>>* frames,
                std::vector<Pose>* poses, int count = 8, int stride = 4) {
  WalkOptions walk;
  walk.start_heading_rad = 0.7;
  std::mt19937 rng(21);
  for (int k = 0; k < count; ++k) {
    const Pose p = SyntheticWalkPose(truth, walk, stride * k);
    frames->push_back(SampleMedialPoints(truth, p, PointSamplingOptions(), &rng));
    poses->push_back(p);
  }
}

// The estimator on every segment, every estimate applied (the defaults
// adapt the spine alone beyond its bias).
LengthAdaptOptions AllSegments() {
  LengthAdaptOptions o;
  o.segments = "all";
  o.min_change = 0.0;
  return o;
}

// Largest relative error of a model's segment lengths against the truth's.
double WorstLengthError(const BodyModel& model, const BodyModel& truth, int* worst = nullptr) {
  double e = 0.0;
  for (int s = 0; s < kNumSegments; ++s) {
    const double es = std::abs(model.length_m(s) / truth.length_m(s) - 1.0);
    if (es > e) {
      e = es;
      if (worst) *worst = s;
    }
  }
  return e;
}

// The paper's size experiment in small (body/model_perturbation.h, the
// bench's 20 %: every segment 20 % too long or too short, signs of seed 5,
// which folded the walk's head for 85 frames in session 8): from the truth
// poses on the wrong model, the lengths come back within a few per cent.
TEST(LengthAdaptationTest, AModelTwentyPercentOffRecoversItsLengths) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses);
  for (uint64_t seed : {2u, 5u}) {
    const BodyModel wrong(PerturbSegmentLengths(ModelSpec::Default(), 0.2, seed), 1.75);
    std::vector<Pose> start = poses;
    const LengthAdaptResult r =
        AdaptSegmentLengths(wrong, frames, TrackerOptions().fit, AllSegments(), &start);
    const BodyModel adapted(r.spec, 1.75);
    int worst = -1;
    const double after = WorstLengthError(adapted, truth, &worst);
    double mean = 0.0;
    for (int s = 0; s < kNumSegments; ++s) {
      mean += std::abs(adapted.length_m(s) / truth.length_m(s) - 1.0) / kNumSegments;
    }
    std::printf("seed %d: %s; worst %s %.1f %%, mean %.1f %%, cost %.1f -> %.1f per frame\n",
                static_cast<int>(seed), r.Brief().c_str(), kSegmentNames[worst], 100.0 * after,
                100.0 * mean, r.cost_before, r.cost_after);
    EXPECT_NEAR(WorstLengthError(wrong, truth), 0.2, 1e-9);
    // Measured (session 9): worst 10.6 % (seed 2, l_shin) / 6.7 % (seed 5,
    // l_upper_arm), mean 3-4 %.
    EXPECT_LT(after, 0.12) << "seed " << seed << ": " << kSegmentNames[worst];
    EXPECT_LT(mean, 0.05) << "seed " << seed;
    EXPECT_LT(r.cost_after, r.cost_before);
  }
}

// The right model stays the right model.
TEST(LengthAdaptationTest, TheRightModelKeepsItsLengths) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses);
  std::vector<Pose> start = poses;
  const LengthAdaptResult r =
      AdaptSegmentLengths(truth, frames, TrackerOptions().fit, AllSegments(), &start);
  std::printf("right model: %s\n", r.Brief().c_str());
  // Measured (session 9): within 0.94-1.06 (l_forearm 1.06, l_upper_arm 0.957).
  for (int s = 0; s < kNumSegments; ++s) EXPECT_NEAR(r.factors[s], 1.0, 0.075) << kSegmentNames[s];
  // The defaults (the spine alone, estimates within 7 % not applied): the
  // model stays exactly as it is, the estimate is reported.
  const LengthAdaptResult d =
      AdaptSegmentLengths(truth, frames, TrackerOptions().fit, LengthAdaptOptions(), &poses);
  std::printf("right model, defaults: estimate spine %.4f\n", d.estimate[kSpine]);
  EXPECT_FALSE(d.changed);
  for (int s = 0; s < kNumSegments; ++s) EXPECT_EQ(d.factors[s], 1.0) << kSegmentNames[s];
  EXPECT_NE(d.estimate[kSpine], 1.0);
  EXPECT_NEAR(d.estimate[kSpine], 1.0, 0.07);
  for (int s = 1; s < kNumSegments; ++s) EXPECT_EQ(d.estimate[s], 1.0) << kSegmentNames[s];
}

// Through the tracker (TrackerOptions::adapt_lengths): the frame that
// completes the collection reports the factors and tracks on the adapted
// model, the later frames keep it, and a checkpoint taken while the frames
// are being collected resumes to the same results. (How good the lengths
// are from the tracker's own poses is measured on the size bench,
// docs/results/size.md: on this synthetic walk, from poses tracked on the
// wrong model, they were not better than the wrong model's.)
TEST(LengthAdaptationTest, TheTrackerAdaptsItsModelAndCheckpointsTheCollection) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  const BodyModel wrong(PerturbSegmentLengths(ModelSpec::Default(), 0.2, 5), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses, 6, 2);
  TrackerOptions options;
  options.adapt_lengths = true;
  options.adapt_lengths_frames = 3;
  options.adapt.rounds = 2;
  options.adapt.gauss_newton_steps = 2;
  options.adapt.segments = "all";
  options.adapt.min_change = 0.0;
  Tracker tracker(wrong, options);
  std::vector<TrackResult> results;
  TrackerState mid;
  int adapted_at = -1;
  for (size_t f = 0; f < frames.size(); ++f) {
    if (f == 1) mid = tracker.state();
    results.push_back(tracker.Step(frames[f]));
    ASSERT_TRUE(results.back().has_pose) << f;
    if (results.back().lengths_adapted) {
      EXPECT_EQ(adapted_at, -1) << "adapted twice";
      adapted_at = static_cast<int>(f);
    }
  }
  ASSERT_GE(adapted_at, 2);
  ASSERT_LT(adapted_at, 5);
  const TrackResult& at = results[static_cast<size_t>(adapted_at)];
  EXPECT_NE(at.message.find("segment lengths adapted on 3 frames"), std::string::npos)
      << at.message;
  double moved = 0.0;
  for (int s = 0; s < kNumSegments; ++s) {
    EXPECT_EQ(results[static_cast<size_t>(adapted_at - 1)].length_factors[s], 1.0);
    moved = std::max(moved, std::abs(at.length_factors[s] - 1.0));
    EXPECT_NEAR(tracker.model().length_m(s), wrong.length_m(s) * at.length_factors[s], 1e-12);
  }
  EXPECT_GT(moved, 0.01);
  EXPECT_EQ(results.back().length_factors, at.length_factors);
  Tracker resumed(wrong, options);
  resumed.Restore(mid);
  for (size_t f = 1; f < frames.size(); ++f) {
    const TrackResult r = resumed.Step(frames[f]);
    EXPECT_EQ(r.params, results[f].params) << f;
    EXPECT_EQ(r.length_factors, results[f].length_factors) << f;
  }
  // Reset goes back to the starting model.
  tracker.Reset();
  EXPECT_EQ(tracker.model().length_m(kSpine), wrong.length_m(kSpine));
}

// The default tracker shortens a spine 20 % too long on its 4th frame
// (session 12: the frames before the adaptation are tracked on the wrong
// model; with the session-10 default of 8 frames nothing has changed by
// then), and the frames after it keep the adapted model.
TEST(LengthAdaptationTest, TheDefaultTrackerShortensALongSpineByTheFourthFrame) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::array<double, kNumSegments> off{};
  off.fill(1.0);
  off[kSpine] = 1.2;
  const BodyModel wrong(ScaleSegmentLengths(ModelSpec::Default(), off), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses, 6, 1);
  Tracker tracker(wrong, TrackerOptions());
  int adapted_at = -1;
  std::array<double, kNumSegments> factors{};
  for (size_t f = 0; f < frames.size(); ++f) {
    const TrackResult r = tracker.Step(frames[f]);
    ASSERT_TRUE(r.has_pose) << f;
    if (r.lengths_adapted) {
      EXPECT_EQ(adapted_at, -1) << "adapted twice";
      adapted_at = static_cast<int>(f);
      factors = r.length_factors;
      std::printf("adapted at frame %d: %s\n", adapted_at, r.message.c_str());
    }
    if (adapted_at >= 0) {
      EXPECT_EQ(r.length_factors, factors) << f;
    }
  }
  ASSERT_EQ(adapted_at, 3);
  // Wanted 1 / 1.2 = 0.833; the band (min_change) leaves [0.935, 1.07] at 1.
  EXPECT_LT(factors[kSpine], 0.93);
  EXPECT_GT(factors[kSpine], 0.75);
  for (int s = 0; s < kNumSegments; ++s) {
    if (s != kSpine) {
      EXPECT_EQ(factors[s], 1.0) << kSegmentNames[s];
    }
  }
}

// TrackerOptions::revise_start (on by default): once the lengths are
// adapted (frame 3), the next frame fits the earlier ones again on the
// adapted model, backwards from its pose, and carries them; until then every
// result is revisable. On the same walk with the spine 20 % long, the frames
// fitted again are nearer the truth than the ones tracked on the wrong
// model; the track itself is the one without the revision.
TEST(LengthAdaptationTest, TheFramesBeforeTheAdaptationAreFittedAgainOnTheAdaptedModel) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::array<double, kNumSegments> off{};
  off.fill(1.0);
  off[kSpine] = 1.2;
  const BodyModel wrong(ScaleSegmentLengths(ModelSpec::Default(), off), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses, 6, 1);
  const auto joint_error = [&](const TrackResult& r, int f) {
    Kinematics kin;
    truth.Forward(poses[f], &kin);
    const JointPositions want = truth.Joints(kin);
    double sum = 0;
    for (int k = 0; k < kNumJoints; ++k) sum += (r.joints[k] - want[k]).norm();
    return sum / static_cast<double>(kNumJoints);
  };
  Tracker tracker(wrong, TrackerOptions());
  std::vector<TrackResult> results;
  for (size_t f = 0; f < frames.size(); ++f) results.push_back(tracker.Step(frames[f]));
  ASSERT_TRUE(results[3].lengths_adapted);
  for (int f = 0; f < 4; ++f) {
    EXPECT_TRUE(results[f].revisable) << f;
    EXPECT_TRUE(results[f].revised.empty()) << f;
  }
  EXPECT_FALSE(results[4].revisable);
  EXPECT_FALSE(results[5].revisable);
  EXPECT_TRUE(results[5].revised.empty());
  ASSERT_EQ(results[4].revised.size(), 4u);
  double before = 0, after = 0;
  for (int f = 0; f < 4; ++f) {
    const TrackResult::Revision& rev = results[4].revised[f];
    EXPECT_EQ(rev.frame, f);
    EXPECT_EQ(rev.pose.length_factors, results[4].length_factors);
    TrackResult revised = results[f];
    ReviseResult(rev, 4, &revised);
    EXPECT_EQ(revised.status, results[f].status);
    EXPECT_FALSE(revised.revisable);
    std::printf("frame %d: mean joint error %.1f mm tracked, %.1f mm fitted again\n", f,
                1000 * joint_error(results[f], f), 1000 * joint_error(revised, f));
    if (f < 3) {  // frame 3 was fitted on the adapted model already
      before += joint_error(results[f], f);
      after += joint_error(revised, f);
    }
  }
  EXPECT_LT(after, 0.8 * before);
  // Off: nothing held back, nothing fitted again, the same track.
  TrackerOptions no_revision;
  no_revision.revise_start = false;
  Tracker plain(wrong, no_revision);
  for (size_t f = 0; f < frames.size(); ++f) {
    const TrackResult r = plain.Step(frames[f]);
    EXPECT_FALSE(r.revisable);
    EXPECT_TRUE(r.revised.empty());
    EXPECT_EQ(r.params, results[f].params) << f;
  }
  EXPECT_THROW(ReviseResult(results[4].revised[0], 4, &results[1]), Error);
}

// TrackerOptions::revise_start_facing: a start tracked turned round (the
// body's heading 180 degrees off: the walk's 10 % seed 14 on the size bench)
// is initialized again on the revising frame (4) and faces forward from
// there; the frames before it are fitted again from that pose. Frame 0 is
// tracked, then the tracker's state is turned round about the vertical
// through the pelvis, as if the start had chosen the mirrored heading, and
// frames 1-3 are tracked so.
TEST(LengthAdaptationTest, AStartTurnedRoundIsTurnedBackOnTheRevisingFrame) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(model, &frames, &poses, 6, 1);
  const auto heading_error = [&](const TrackResult& r, int f) {
    return std::abs(std::remainder(Pose::FromParams(r.params).Heading() - poses[f].Heading(),
                                   2.0 * M_PI));
  };
  const auto turned = [&](bool revise_facing, std::vector<TrackResult>* results) {
    TrackerOptions options;
    options.revise_start_facing = revise_facing;
    Tracker first(model, options);
    results->push_back(first.Step(frames[0]));
    TrackerState st = first.state();
    const Mat3 half_turn = Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix();
    st.last.world_from_body.rotation = half_turn * st.last.world_from_body.rotation;
    for (Pose& p : st.adapt_poses) p = st.last;
    st.have_before_last = false;
    Kinematics kin;
    model.Forward(st.last, &kin);
    st.last_joints = model.Joints(kin);
    st.travel.clear();
    Tracker tracker(model, options);
    tracker.Restore(st);
    for (size_t f = 1; f < frames.size(); ++f) results->push_back(tracker.Step(frames[f]));
  };
  std::vector<TrackResult> off, on;
  turned(false, &off);
  turned(true, &on);
  EXPECT_LT(heading_error(on[0], 0), 0.2);
  for (int f = 1; f < 4; ++f) {  // tracked turned round, "tracked"
    EXPECT_GT(heading_error(on[f], f), 0.5 * M_PI) << f;
    EXPECT_EQ(on[f].status, FrameStatus::kTracked) << f;
  }
  // Without the check the turned body is tracked on.
  EXPECT_EQ(off[4].status, FrameStatus::kTracked);
  EXPECT_GT(heading_error(off[4], 4), 0.5 * M_PI);
  EXPECT_GT(heading_error(off[5], 5), 0.5 * M_PI);
  // With it frame 4 is re-initialized facing forward, and so is frame 5.
  std::printf("frame 4 heading error: %.0f deg held, %.0f deg with the check (%s)\n",
              heading_error(off[4], 4) * 180.0 / M_PI, heading_error(on[4], 4) * 180.0 / M_PI,
              on[4].message.c_str());
  EXPECT_EQ(on[4].status, FrameStatus::kReinitialized);
  EXPECT_LT(heading_error(on[4], 4), 0.2);
  EXPECT_LT(heading_error(on[5], 5), 0.2);
  EXPECT_GT(on[4].fit.log_likelihood, off[4].fit.log_likelihood);
  // The start is fitted again from the re-initialized pose: forward.
  ASSERT_EQ(on[4].revised.size(), 4u);
  for (int f = 0; f < 4; ++f) {
    TrackResult revised = on[f];
    ReviseResult(on[4].revised[f], 4, &revised);
    EXPECT_LT(heading_error(revised, f), 0.2) << f;
  }
}

// ... but only when the frames before it agree: a revising frame whose
// points alone say the body is turned round (here frame 4's points turned
// half round about the vertical through the pelvis, one frame of bad masks)
// leaves the track facing as frames 0-3 did (noise_strong's frame 4 on the
// bench: +0.09 nats/point on the frame, -0.10 on the frames before it).
TEST(LengthAdaptationTest, OneFrameTurnedRoundDoesNotTurnTheStart) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(model, &frames, &poses, 6, 1);
  const Vec3 pelvis = poses[4].world_from_body.translation;
  const Mat3 half_turn = Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix();
  for (Vec3& x : frames[4]) x = pelvis + half_turn * (x - pelvis);
  Tracker tracker(model, TrackerOptions());
  std::vector<TrackResult> results;
  for (size_t f = 0; f < frames.size(); ++f) results.push_back(tracker.Step(frames[f]));
  std::printf("frame 4: %s\n", results[4].message.c_str());
  EXPECT_NE(results[4].message.find("a body turned round was more likely"), std::string::npos);
  EXPECT_NE(results[4].status, FrameStatus::kReinitialized);
  const double turned = std::abs(std::remainder(
      Pose::FromParams(results[4].params).Heading() - poses[4].Heading(), 2.0 * M_PI));
  EXPECT_LT(turned, 0.5 * M_PI);  // still facing as frames 0-3 did
}

// The default restarts on a head left without points (seed 13's signs in
// small again, the spine a further 8 % long: 1.296 of the truth's, the head
// 0.8): the descent from that model keeps the spine, its head hung above the
// skull's points with none; started again at 0.85 it shortens the spine
// towards the truth and gives the head its points, and that result is kept
// (the default restart_change; with 0 the first descent's is).
TEST(LengthAdaptationTest, ARestartThatFeedsAStarvedHeadIsKept) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::array<double, kNumSegments> longer{};
  longer.fill(1.0);
  longer[kSpine] = 1.08;
  const BodyModel wrong(
      ScaleSegmentLengths(PerturbSegmentLengths(ModelSpec::Default(), 0.2, 13), longer), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> truth_poses;
  WalkFrames(truth, &frames, &truth_poses, 4);
  auto adapt = [&](double change) {
    LengthAdaptOptions o;
    o.restart_change = change;
    std::vector<Pose> poses = truth_poses;
    return AdaptSegmentLengths(wrong, frames, TrackerOptions().fit, o, &poses);
  };
  const LengthAdaptResult once = adapt(0.0), restarted = adapt(LengthAdaptOptions().restart_change);
  std::printf("spine: one descent %.3f, with the restarts %.3f; wanted %.3f\n",
              once.estimate[kSpine], restarted.factors[kSpine], 1.0 / 1.296);
  // Measured: 0.947 (not applied, the head at 0.3 points of ~1000), 0.704
  // with the restarts (the head at 30; the spine 0.91 of the truth's).
  EXPECT_EQ(once.factors[kSpine], 1.0);
  EXPECT_LT(restarted.factors[kSpine], 0.85);
  EXPECT_LT(std::abs(1.296 * restarted.factors[kSpine] - 1.0), 0.5 * 0.296);
}

// LengthAdaptOptions::segments and ::symmetric: the segments not named keep
// their length exactly, a left/right pair shares one factor, and the named
// ones come back towards the truth (a model with the spine 20 % too long,
// the left thigh 20 % and the right 10 % too short, the rest right).
// The restarts of the descent (LengthAdaptOptions::restart_change) run only
// when the first descent leaves the head without points (the size bench's
// 20 % seed 13: 0.9 points per frame). The signs of seed 13 in small (spine
// and legs 20 % long, head 20 % short) on fit/synthetic_points' walk from the
// truth poses: the head keeps its points, so the result is the one descent's
// bit for bit (spine 0.897); the restarts forced on every run
// (restart_head_share 1) change it, and for the worse (0.756 for 0.833
// wanted: the likelihood shortens the spine for the short head, as on the
// bench's seeds 2 and 7), which is why they are gated (the test sets the
// gate, 0.01, and restart_change). With restart_feed_head (the default) a
// restart is kept only when its head has that share of the points: forced
// with the share 1 (no head has every point) none is kept, the one
// descent's result bit for bit again.
TEST(LengthAdaptationTest, TheDescentIsStartedAgainOnlyForAHeadWithoutPoints) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::array<double, kNumSegments> perturbed{};
  const BodyModel wrong(PerturbSegmentLengths(ModelSpec::Default(), 0.2, 13, &perturbed), 1.75);
  ASSERT_EQ(perturbed[kSpine], 1.2);
  ASSERT_EQ(perturbed[kHeadSegment], 0.8);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> truth_poses;
  WalkFrames(truth, &frames, &truth_poses, 4);
  auto adapt = [&](double change, double head_share, bool feed_head, std::vector<Pose>* poses) {
    LengthAdaptOptions o;
    o.restart_change = change;
    o.restart_head_share = head_share;
    o.restart_feed_head = feed_head;
    *poses = truth_poses;
    return AdaptSegmentLengths(wrong, frames, TrackerOptions().fit, o, poses);
  };
  std::vector<Pose> once_poses, gated_poses, always_poses, unfed_poses;
  const LengthAdaptResult once = adapt(0.0, 0.01, true, &once_poses);
  const LengthAdaptResult gated = adapt(0.15, 0.01, true, &gated_poses);
  const LengthAdaptResult always = adapt(0.15, 1.0, false, &always_poses);
  const LengthAdaptResult unfed = adapt(0.15, 1.0, true, &unfed_poses);
  std::printf("spine: one descent %.3f, gated restarts %.3f, restarts always %.3f; wanted %.3f\n",
              once.factors[kSpine], gated.factors[kSpine], always.factors[kSpine], 1.0 / 1.2);
  EXPECT_LT(once.factors[kSpine], 0.93);  // adapted (outside min_change)
  EXPECT_EQ(gated.factors, once.factors);
  for (size_t f = 0; f < frames.size(); ++f)
    EXPECT_EQ(gated_poses[f].angles, once_poses[f].angles) << "frame " << f;
  EXPECT_NE(always.factors[kSpine], once.factors[kSpine]);
  EXPECT_EQ(unfed.factors, once.factors);
  for (size_t f = 0; f < frames.size(); ++f)
    EXPECT_EQ(unfed_poses[f].angles, once_poses[f].angles) << "frame " << f;
  LengthAdaptOptions bad;
  bad.restart_change = 0.5;
  EXPECT_THROW(bad.Check(), Error);
  bad = LengthAdaptOptions();
  bad.restart_head_share = -0.1;
  EXPECT_THROW(bad.Check(), Error);
}

TEST(LengthAdaptationTest, OnlyTheNamedSegmentsAdaptAndPairsShareAFactor) {
  const BodyModel truth(ModelSpec::Default(), 1.75);
  std::array<double, kNumSegments> off{};
  off.fill(1.0);
  off[kSpine] = 1.2;
  off[kLThigh] = 0.8;
  off[kRThigh] = 0.9;
  const BodyModel wrong(ScaleSegmentLengths(ModelSpec::Default(), off), 1.75);
  std::vector<std::vector<Vec3>> frames;
  std::vector<Pose> poses;
  WalkFrames(truth, &frames, &poses, 4, 8);
  LengthAdaptOptions options;
  options.rounds = 4;
  options.segments = "spine, l_thigh,r_thigh";
  options.symmetric = true;
  const LengthAdaptResult r =
      AdaptSegmentLengths(wrong, frames, TrackerOptions().fit, options, &poses);
  std::printf("spine and thighs, symmetric: %s\n", r.Brief().c_str());
  for (int s = 0; s < kNumSegments; ++s) {
    if (s != kSpine && s != kLThigh && s != kRThigh) {
      EXPECT_EQ(r.factors[s], 1.0) << kSegmentNames[s];
    }
  }
  EXPECT_EQ(r.factors[kLThigh], r.factors[kRThigh]);
  const auto error = [&](int s) {
    return std::abs(wrong.length_m(s) * r.factors[s] / truth.length_m(s) - 1.0);
  };
  EXPECT_LT(error(kSpine), 0.08);                     // was 0.2
  EXPECT_LT(error(kLThigh) + error(kRThigh), 0.2);  // was 0.3
  // A pair split by `segments` cannot share a factor; unknown names are named.
  options.segments = "spine,l_thigh";
  EXPECT_THROW(options.Check(), Error);
  options.symmetric = false;
  EXPECT_NO_THROW(options.Check());
  // '+' joins segments into one factor; symmetric merges a pair's groups.
  options.segments = "spine+head, r_thigh,l_thigh";
  const std::array<int, kNumSegments> g = options.SegmentGroups();
  EXPECT_EQ(g[kSpine], 0);
  EXPECT_EQ(g[kHeadSegment], 0);
  EXPECT_EQ(g[kLThigh], 1);  // numbered by the first segment of the group
  EXPECT_EQ(g[kRThigh], 2);
  EXPECT_EQ(g[kHips], -1);
  options.symmetric = true;
  EXPECT_EQ(options.SegmentGroups()[kRThigh], 1);
  options.segments = "spine,spine+head";
  EXPECT_THROW(options.Check(), Error);
  options.symmetric = false;
  options.segments = "spine,neck";
  try {
    options.Check();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"neck\""), std::string::npos) << e.what();
  }
}

TEST(LengthAdaptationTest, ScalesOnlyTheLengths) {
  std::array<double, kNumSegments> f{};
  f.fill(1.0);
  f[kSpine] = 0.8;
  f[kRShin] = 1.25;
  const ModelSpec spec = ScaleSegmentLengths(ModelSpec::Default(), f);
  const ModelSpec d = ModelSpec::Default();
  EXPECT_DOUBLE_EQ(spec.segments[kSpine].length_fraction, 0.8 * d.segments[kSpine].length_fraction);
  EXPECT_DOUBLE_EQ(spec.segments[kRShin].length_fraction, 1.25 * d.segments[kRShin].length_fraction);
  EXPECT_DOUBLE_EQ(spec.segments[kLShin].length_fraction, d.segments[kLShin].length_fraction);
  EXPECT_DOUBLE_EQ(spec.segments[kRShin].extension_fraction, d.segments[kRShin].extension_fraction);
}

TEST(LengthAdaptationTest, BadInputThrows) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  std::vector<Pose> poses(1);
  LengthAdaptOptions bad;
  bad.rounds = 0;
  EXPECT_THROW(AdaptSegmentLengths(model, {{}}, FitOptions(), bad, &poses), Error);
  EXPECT_THROW(AdaptSegmentLengths(model, {{}, {}}, FitOptions(), LengthAdaptOptions(), &poses),
               Error);
  TrackerOptions t;
  t.adapt_lengths_frames = 0;
  EXPECT_THROW(t.Check(), Error);
}

}  // namespace
}  // namespace skelcap
