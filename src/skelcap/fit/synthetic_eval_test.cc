#include "skelcap/fit/synthetic_eval.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace skelcap {
namespace {

// The report judges each frame as `skelcap track` writes it: with the
// frames a later one fitted again (TrackerOptions::revise_start) replaced.
// The same walk is tracked here by hand, the same random draws in the same
// order as EvaluateSyntheticWalk's.
TEST(SyntheticEvalTest, FramesFittedAgainAreJudgedByTheirRevisedPose) {
  SyntheticEvalOptions o;
  o.num_frames = 7;
  o.length_error = 0.2;
  o.seed = 3;
  ASSERT_TRUE(o.tracker.revise_start);
  const SyntheticEvalReport rep = EvaluateSyntheticWalk(o);

  std::mt19937 rng(o.seed);
  const ModelSpec truth_spec = PerturbLengths(ModelSpec::Default(), o.length_error, &rng);
  const BodyModel truth_model(truth_spec, o.truth_height_m);
  Tracker tracker(BodyModel(ModelSpec::Default(), o.model_height_m), o.tracker);
  std::vector<TrackResult> results;
  std::vector<JointPositions> truth;
  int revised = 0;
  for (int f = 0; f < o.num_frames; ++f) {
    const Pose pose = SyntheticWalkPose(truth_model, o.walk, f);
    Kinematics kin;
    truth_model.Forward(pose, &kin);
    truth.push_back(truth_model.Joints(kin));
    TrackResult r = tracker.Step(SampleMedialPoints(truth_model, pose, o.sampling, &rng));
    for (const TrackResult::Revision& rev : r.revised) {
      ReviseResult(rev, f, &results[rev.frame]);
      ++revised;
    }
    results.push_back(r);
  }
  ASSERT_GT(revised, 0) << "this walk's start is not fitted again: the test says nothing";
  double first_fit = 0, final_fit = 0;
  for (int f = 0; f < o.num_frames; ++f) {
    ASSERT_TRUE(results[f].has_pose) << f;
    for (int j = 0; j < kNumJoints; ++j) final_fit += (results[f].joints[j] - truth[f][j]).norm();
  }
  final_fit /= o.num_frames * kNumJoints;
  // Without revisions the report would be the first fits': not the same.
  TrackerOptions plain = o.tracker;
  plain.revise_start = false;
  SyntheticEvalOptions o_plain = o;
  o_plain.tracker = plain;
  first_fit = EvaluateSyntheticWalk(o_plain).mpjpe_m;
  EXPECT_NE(first_fit, final_fit);
  EXPECT_NEAR(rep.mpjpe_m, final_fit, 1e-12);
  EXPECT_EQ(rep.frames_with_pose, o.num_frames);
  int counted = 0;
  for (const int c : rep.status_counts) counted += c;
  EXPECT_EQ(counted, o.num_frames);
}

}  // namespace
}  // namespace skelcap
