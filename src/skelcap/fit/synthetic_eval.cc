#include "skelcap/fit/synthetic_eval.h"

#include <cstdio>
#include <sstream>
#include <vector>

#include "skelcap/core/error.h"

namespace skelcap {

void SyntheticEvalOptions::Check() const {
  SKELCAP_REQUIRE(num_frames >= 1, "SyntheticEvalOptions.num_frames must be >= 1");
  SKELCAP_REQUIRE(length_error >= 0 && length_error < 0.9,
                  "SyntheticEvalOptions.length_error must be in [0, 0.9)");
  SKELCAP_REQUIRE(mistrack_threshold_m > 0,
                  "SyntheticEvalOptions.mistrack_threshold_m must be > 0");
  walk.Check();
  sampling.Check();
  tracker.Check();
}

SyntheticEvalReport EvaluateSyntheticWalk(const SyntheticEvalOptions& o, const ModelSpec& spec) {
  o.Check();
  std::mt19937 rng(o.seed);
  const ModelSpec truth_spec =
      o.length_error > 0 ? PerturbLengths(spec, o.length_error, &rng) : spec;
  const BodyModel truth_model(truth_spec, o.truth_height_m);
  const BodyModel model(spec, o.model_height_m);
  Tracker tracker(model, o.tracker);
  SyntheticEvalReport rep;
  rep.num_frames = o.num_frames;
  double em = 0, lm = 0, ms = 0, npts = 0;
  int tracked = 0;
  // The results are judged once the track is done: a later frame may fit
  // earlier ones again (TrackerOptions::revise_start), as `skelcap track`
  // writes them.
  std::vector<TrackResult> results;
  std::vector<JointPositions> truth_joints;
  results.reserve(o.num_frames);
  truth_joints.reserve(o.num_frames);
  for (int f = 0; f < o.num_frames; ++f) {
    const Pose truth = SyntheticWalkPose(truth_model, o.walk, f);
    Kinematics kin;
    truth_model.Forward(truth, &kin);
    truth_joints.push_back(truth_model.Joints(kin));
    const std::vector<Vec3> points = SampleMedialPoints(truth_model, truth, o.sampling, &rng);
    TrackResult r = tracker.Step(points);
    for (const TrackResult::Revision& rev : r.revised) ReviseResult(rev, f, &results[rev.frame]);
    r.revised.clear();
    rep.status_counts[static_cast<int>(r.status)]++;
    npts += points.size();
    if (f == 0) {
      rep.first_frame_ms = r.total_ms;
    } else {
      ms += r.total_ms;
      em += r.fit.em_iterations;
      lm += r.fit.lm_iterations;
      ++tracked;
    }
    results.push_back(std::move(r));
  }
  for (int f = 0; f < o.num_frames; ++f) {
    const TrackResult& r = results[f];
    const JointPositions& tj = truth_joints[f];
    if (!r.has_pose) {
      ++rep.mistracked_frames;
      continue;
    }
    ++rep.frames_with_pose;
    double worst = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      const double e = (r.joints[j] - tj[j]).norm();
      rep.mpjpe_per_joint_m[j] += e;
      worst = std::max(worst, e);
    }
    if (worst > o.mistrack_threshold_m) ++rep.mistracked_frames;
    bool swap = false;
    const std::array<std::array<int, 2>, 6> lr = {{{kLElbow, kRElbow},
                                                   {kLWrist, kRWrist},
                                                   {kLKnee, kRKnee},
                                                   {kLAnkle, kRAnkle},
                                                   {kLShoulder, kRShoulder},
                                                   {kLHip, kRHip}}};
    for (const auto& p : lr) {
      const double own = (r.joints[p[0]] - tj[p[0]]).norm();
      const double other = (r.joints[p[0]] - tj[p[1]]).norm();
      if (own > 0.05 && other < own) swap = true;
    }
    if (swap) ++rep.left_right_swaps;
  }
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    rep.mpjpe_per_joint_m[j] /= std::max(1, rep.frames_with_pose);
    sum += rep.mpjpe_per_joint_m[j];
  }
  rep.mpjpe_m = sum / static_cast<double>(kNumJoints);
  rep.mean_em_iterations = em / std::max(1, tracked);
  rep.mean_lm_iterations = lm / std::max(1, tracked);
  rep.mean_ms = ms / std::max(1, tracked);
  rep.mean_points = npts / o.num_frames;
  return rep;
}

std::string SyntheticEvalReport::Report() const {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line,
                "frames %d (with pose %d), points/frame %.0f\n"
                "MPJPE %.1f mm, mistracked frames (>100 mm) %d, left/right swaps %d\n"
                "EM iterations/frame %.2f, LM iterations/frame %.2f, %.2f ms/frame, first "
                "frame (auto init) %.1f ms\n",
                num_frames, frames_with_pose, mean_points, mpjpe_m * 1000, mistracked_frames,
                left_right_swaps, mean_em_iterations, mean_lm_iterations, mean_ms, first_frame_ms);
  os << line << "per joint (mm):";
  for (int j = 0; j < kNumJoints; ++j) {
    std::snprintf(line, sizeof line, " %s %.1f", kJointNames[j], mpjpe_per_joint_m[j] * 1000);
    os << line;
  }
  os << "\nstatus:";
  for (int s = 0; s < 7; ++s) {
    if (status_counts[s] > 0)
      os << " " << FrameStatusName(static_cast<FrameStatus>(s)) << " " << status_counts[s];
  }
  os << "\n";
  return os.str();
}

}  // namespace skelcap
