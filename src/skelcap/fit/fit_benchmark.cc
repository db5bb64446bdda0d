// Speed of one tracking fit (~1000 medial points, synthetic walk, previous
// frame as the initial guess) for the two M-step backends, the number of
// segments kept per point, and the three prediction modes. Run on one core:
//   taskset -c 0 build-*/bench/fit_benchmark
// Counters: em = EM rounds per frame, lm = LM iterations per frame.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <vector>

#include "skelcap/fit/pose_fitter.h"
#include "skelcap/fit/pose_from_joints.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/fit/synthetic_points.h"
#include "skelcap/fit/tracker.h"

namespace skelcap {
namespace {

struct Frames {
  std::vector<std::vector<Vec3>> points;
  std::vector<Pose> truth;
};

const Frames& WalkFrames(const BodyModel& model) {
  static const Frames frames = [&] {
    Frames f;
    std::mt19937 rng(1);
    for (int i = 0; i < 28; ++i) {
      f.truth.push_back(SyntheticWalkPose(model, WalkOptions(), i));
      f.points.push_back(SampleMedialPoints(model, f.truth.back(), PointSamplingOptions(), &rng));
    }
    return f;
  }();
  return frames;
}

// One frame fitted from the previous frame's truth.
void BM_FitFrame(benchmark::State& state) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const Frames& frames = WalkFrames(model);
  PoseFitter fitter(&model);
  FitOptions options;
  options.backend = state.range(0) == 0 ? LmBackend::kDenseLm : LmBackend::kCeres;
  options.nearest_segments = static_cast<int>(state.range(1));
  double em = 0, lm = 0, n = 0;
  int i = 1;
  for (auto _ : state) {
    Pose pose = frames.truth[i - 1];
    const FitSummary s = fitter.Fit(frames.points[i], options, &pose);
    benchmark::DoNotOptimize(pose);
    em += s.em_iterations;
    lm += s.lm_iterations;
    n += 1;
    i = i + 1 < static_cast<int>(frames.points.size()) ? i + 1 : 1;
  }
  state.counters["em"] = em / n;
  state.counters["lm"] = lm / n;
  state.SetLabel(options.backend == LmBackend::kDenseLm ? "dense_lm" : "ceres");
}
BENCHMARK(BM_FitFrame)
    ->ArgNames({"ceres", "nearest"})
    ->Args({0, 3})
    ->Args({0, 2})
    ->Args({0, 12})
    ->Args({1, 3})
    ->Unit(benchmark::kMillisecond);

// The E-step alone (likelihood of one pose), the particle filter's unit cost.
void BM_EStep(benchmark::State& state) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const Frames& frames = WalkFrames(model);
  const FitOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(PoseLogLikelihood(model, frames.points[1], options, frames.truth[1]));
  }
}
BENCHMARK(BM_EStep)->Unit(benchmark::kMicrosecond);

// A tracked frame (prediction + fit + checks) per prediction mode.
void BM_TrackerStep(benchmark::State& state) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const Frames& frames = WalkFrames(model);
  TrackerOptions options;
  options.prediction = static_cast<Prediction>(state.range(0));
  options.reinitialize = false;
  Tracker tracker(model, options);
  tracker.Step(frames.points[0]);  // automatic initialization, not timed
  int i = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker.Step(frames.points[i]));
    if (++i == static_cast<int>(frames.points.size())) {
      state.PauseTiming();
      tracker.Reset();
      tracker.Step(frames.points[0]);
      i = 1;
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_TrackerStep)
    ->ArgName("prediction")
    ->Arg(static_cast<int>(Prediction::kPrevious))
    ->Arg(static_cast<int>(Prediction::kConstantVelocity))
    ->Arg(static_cast<int>(Prediction::kParticleFilter))
    ->Unit(benchmark::kMillisecond);

// Automatic initialization (the candidate fits and the re-seeds); flexed:
// InitOptions::try_flexed_arms (the 12 flexed-arm re-seeds of the winner).
void BM_InitializePose(benchmark::State& state) {
  const BodyModel model(ModelSpec::Default(), 1.75);
  const Frames& frames = WalkFrames(model);
  InitOptions options;
  options.try_flexed_arms = state.range(0) != 0;
  int candidates = 0;
  for (auto _ : state) {
    const InitResult init = InitializePose(model, frames.points[0], options);
    candidates = init.num_candidates;
    benchmark::DoNotOptimize(init);
  }
  state.counters["candidates"] = candidates;
}
BENCHMARK(BM_InitializePose)->ArgName("flexed")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

// The limb rescue (FitOptions::limb_rescue_min_points) on the walk's frame
// 288 as track saw it (fit/testdata/, 1428 medial points with radii).
// start 0: from the tracked pose with the right forearm astray (the rescue
// runs and is kept); start 1: from the fitted pose (the rescue's search runs,
// nothing to rescue); rescue 0: off, same starts.
void BM_FitFrameRescue(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(__FILE__).parent_path() / "testdata";
  const MedialPoints medial = ReadMedialPly(dir / "walk_track_frame288_medial.ply");
  const BodyModel model(ModelSpec::Default(), 1.735);
  const JointPositions tracked =
      *ReadJointTable(dir / "walk_frame288_tracked_joints3d.csv").rows.at(0).joints;
  Pose start = PoseFromJoints(model, tracked).pose;
  PoseFitter fitter(&model);
  fitter.SetPointRadii(&medial.radius_m);
  FitOptions options;
  if (state.range(0) == 1) fitter.Fit(medial.points, options, &start);
  if (state.range(1) == 0) options.limb_rescue_min_points = 0;
  int tried = 0, runs = 0;
  for (auto _ : state) {
    Pose pose = start;
    const FitSummary s = fitter.Fit(medial.points, options, &pose);
    tried += s.rescues_tried;
    ++runs;
    benchmark::DoNotOptimize(pose);
  }
  state.counters["rescues"] = static_cast<double>(tried) / runs;
}
BENCHMARK(BM_FitFrameRescue)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"start", "rescue"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
