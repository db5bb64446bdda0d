// Speed of one tracked frame of the bundled real capture (data/real/uu-4cam:
// 4 cameras, a person seated on a chair, 4 400-5 800 medial points per
// frame, most of them phantom volume), with and without the tracker's point
// budget (TrackerOptions::max_fit_points). Setup (once, not timed): `track`
// on frames 0-9 with the medial points saved, then a tracker is run over
// frames 0-8 and its state kept; each iteration restores that state and
// steps frame 9 (fit, checks, re-seeds as the tracker does them). Run on one
// core:
//   taskset -c 1 build-*/bench/track_benchmark
// Counters: points = points the fit used, em = EM rounds, tried = extra fits
// (limb re-seeds, re-initialization).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "skelcap/medial/medial_ply.h"
#include "skelcap/pipeline/track.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 10;
constexpr double kHeightM = 1.766;  // what `skelcap track` estimates for this capture

const std::vector<MedialPoints>& RealFrames() {
  static const std::vector<MedialPoints> frames = [] {
    const fs::path out = fs::temp_directory_path() / "skelcap_track_benchmark";
    fs::remove_all(out);
    TrackOptions options;
    options.height_m = kHeightM;
    options.num_frames = kFrames;
    options.save_medial = true;
    TrackCapture(fs::path(SKELCAP_TEST_DATA_DIR) / "real/uu-4cam", out, options);
    std::vector<MedialPoints> f;
    for (int i = 0; i < kFrames; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.ply", i);
      f.push_back(ReadMedialPly(out / "medial" / name));
    }
    fs::remove_all(out);
    return f;
  }();
  return frames;
}

void BM_TrackRealFrame(benchmark::State& state) {
  const std::vector<MedialPoints>& frames = RealFrames();
  const BodyModel model(ModelSpec::Default(), kHeightM);
  TrackerOptions options;
  options.max_fit_points = static_cast<int>(state.range(0));
  Tracker tracker(model, options);
  for (int i = 0; i + 1 < kFrames; ++i) tracker.Step(frames[i].points, frames[i].radius_m);
  const TrackerState before = tracker.state();
  const MedialPoints& last = frames[kFrames - 1];
  double points = 0, em = 0, tried = 0, n = 0;
  for (auto _ : state) {
    tracker.Restore(before);
    const TrackResult r = tracker.Step(last.points, last.radius_m);
    benchmark::DoNotOptimize(r.params);
    points += r.fit.num_points;
    em += r.fit.em_iterations;
    tried += r.candidates_tried;
    n += 1;
  }
  state.counters["points"] = points / n;
  state.counters["em"] = em / n;
  state.counters["tried"] = tried / n;
}
BENCHMARK(BM_TrackRealFrame)
    ->ArgName("max_fit_points")
    ->Arg(0)
    ->Arg(2000)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
