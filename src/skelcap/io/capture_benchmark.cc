// Speed of the capture reader on the bundled real capture (data/real/uu-4cam,
// 4 cameras, 644x486 XVID AVI): opening it (calibration + exact frame counts
// by decoding every video), reading frames in order (one decode per frame)
// and the cost of going back (reopen + decode forward). Run:
// build-*/bench/capture_benchmark
#include <benchmark/benchmark.h>

#include <filesystem>

#include "skelcap/io/capture.h"

namespace skelcap {
namespace {

const std::filesystem::path kUu = std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "real" / "uu-4cam";

void BM_OpenUuCapture(benchmark::State& state) {
  CaptureOptions options;
  options.count_video_frames = state.range(0) != 0;
  for (auto _ : state) {
    Capture cap = Capture::Open(kUu, options);
    benchmark::DoNotOptimize(cap.num_frames());
  }
}
BENCHMARK(BM_OpenUuCapture)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// One colour frame of every camera, frames in increasing order.
void BM_ReadFramesInOrder(benchmark::State& state) {
  Capture cap = Capture::Open(kUu);
  int f = 0;
  for (auto _ : state) {
    for (int c = 0; c < cap.num_cameras(); ++c) benchmark::DoNotOptimize(cap.Image(f, c).data);
    f = (f + 1) % cap.num_frames();
  }
  state.counters["cameras"] = cap.num_cameras();
}
BENCHMARK(BM_ReadFramesInOrder)->Unit(benchmark::kMillisecond);

// Frame 100 then frame 0 of one camera: every read of 100 decodes from the
// start.
void BM_ReadBackward(benchmark::State& state) {
  Capture cap = Capture::Open(kUu);
  for (auto _ : state) {
    benchmark::DoNotOptimize(cap.Image(100, 0).data);
    benchmark::DoNotOptimize(cap.Image(0, 0).data);
  }
}
BENCHMARK(BM_ReadBackward)->Unit(benchmark::kMillisecond);

// All background plates of one camera.
void BM_BackgroundPlates(benchmark::State& state) {
  Capture cap = Capture::Open(kUu);
  for (auto _ : state)
    benchmark::DoNotOptimize(cap.Background(0, static_cast<int>(state.range(0))));
}
BENCHMARK(BM_BackgroundPlates)->Arg(0)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
