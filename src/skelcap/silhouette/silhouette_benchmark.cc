// Speed of the silhouette stage on one core for a 780x580 frame of the toy
// scene (toy_scene.h). Target: classification + clean-up + contours
// (BM_Extract) <= 1.5 ms. Run:
//   build-*/bench/silhouette_benchmark --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <unistd.h>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/io/mask_file.h"
#include "skelcap/silhouette/contour_simplify.h"
#include "skelcap/silhouette/silhouette_extractor.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap {
namespace {

const ToyScene& Scene() {
  static const ToyScene scene = [] {
    cv::setNumThreads(1);  // one core, also for OpenCV's own parallel loops
    ToySceneOptions o;     // 780 x 580
    return MakeToyScene(o);
  }();
  return scene;
}

void BM_ClassifyHorprasert(benchmark::State& state) {
  const ToyScene& s = Scene();
  const SilhouetteOptions o;
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, o.background);
  cv::Mat mask;
  for (auto _ : state) {
    ClassifyHorprasert(model, s.image, o.foreground, &mask);
    benchmark::DoNotOptimize(mask.data);
  }
}
BENCHMARK(BM_ClassifyHorprasert)->Unit(benchmark::kMillisecond);

void BM_ClassifyOpencv(benchmark::State& state) {
  const ToyScene& s = Scene();
  SilhouetteOptions o;
  o.foreground.method = state.range(0) == 0 ? ForegroundMethod::kMog2 : ForegroundMethod::kKnn;
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, o.background);
  ForegroundClassifier classifier(model, s.plates, o.foreground);
  cv::Mat mask;
  for (auto _ : state) {
    classifier.Classify(s.image, &mask);
    benchmark::DoNotOptimize(mask.data);
  }
  state.SetLabel(ForegroundMethodName(o.foreground.method));
}
BENCHMARK(BM_ClassifyOpencv)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Cleanup(benchmark::State& state) {
  const ToyScene& s = Scene();
  const SilhouetteOptions o;
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, o.background);
  cv::Mat raw;
  ClassifyHorprasert(model, s.image, o.foreground, &raw);
  CleanupWorkspace ws;
  std::vector<CrackContour> contours;
  for (auto _ : state) {
    const CleanupStats st = CleanupMask(raw, o.cleanup, &ws, &contours);
    benchmark::DoNotOptimize(st.foreground_px);
  }
}
BENCHMARK(BM_Cleanup)->Unit(benchmark::kMillisecond);

// Crack tracing alone on the exact mask, against OpenCV's pixel-centre
// tracer on the same mask (for reference: it gives chains of pixel centres,
// not the crack boundary).
void BM_TraceCrack(benchmark::State& state) {
  const ToyScene& s = Scene();
  CrackTraceWorkspace ws;
  std::vector<CrackContour> contours;
  for (auto _ : state) {
    TraceCrackContours(s.mask, &contours, &ws);
    benchmark::DoNotOptimize(contours.data());
  }
}
BENCHMARK(BM_TraceCrack)->Unit(benchmark::kMillisecond);

void BM_OpencvFindContours(benchmark::State& state) {
  const ToyScene& s = Scene();
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::Mat copy;
  for (auto _ : state) {
    s.mask.copyTo(copy);  // findContours in OpenCV 4 does not modify, but older ones did
    cv::findContours(copy, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
    benchmark::DoNotOptimize(contours.data());
  }
}
BENCHMARK(BM_OpencvFindContours)->Unit(benchmark::kMillisecond);

void BM_OpencvConnectedComponents(benchmark::State& state) {
  const ToyScene& s = Scene();
  cv::Mat labels, stats, centroids;
  for (auto _ : state) {
    const int n = cv::connectedComponentsWithStats(s.mask, labels, stats, centroids, 8, CV_32S);
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_OpencvConnectedComponents)->Unit(benchmark::kMillisecond);

// The whole per-frame path: classification, clean-up, contours, simplification.
void BM_Extract(benchmark::State& state) {
  const ToyScene& s = Scene();
  SilhouetteOptions o;
  o.foreground.method = static_cast<ForegroundMethod>(state.range(0));
  const BackgroundModel model = BackgroundModel::FromFrames(s.plates, o.background);
  SilhouetteExtractor extractor(model, s.plates, o, "bench");
  SilhouetteResult r;
  double classify = 0, cleanup = 0, simplify = 0;
  for (auto _ : state) {
    extractor.Extract(s.image, 0, &r);
    benchmark::DoNotOptimize(r.foreground_px);
    classify += r.classify_ms;
    cleanup += r.cleanup_ms;
    simplify += r.simplify_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["classify_ms"] = classify / n;
  state.counters["cleanup_ms"] = cleanup / n;
  state.counters["simplify_ms"] = simplify / n;
  state.counters["vertices"] = r.vertices;
  state.counters["iou"] = MaskIoU(r.mask, s.mask);
  state.SetLabel(ForegroundMethodName(o.foreground.method));
}
BENCHMARK(BM_Extract)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The contour simplification alone on the toy frame's traced contours:
// tolerance = arg 0 / 10 px; arg 1 = 1: disjoint (SimplifyCrackContours, the
// default), 0: plain per-contour Douglas-Peucker (the same call with the
// repair off); arg 2 = grid cell, px.
void BM_Simplify(benchmark::State& state) {
  const ToyScene& s = Scene();
  std::vector<CrackContour> cracks;
  TraceCrackContours(s.mask, &cracks);
  ContourSimplifyOptions o;
  o.tolerance_px = static_cast<double>(state.range(0)) / 10.0;
  o.keep_disjoint = state.range(1) != 0;
  o.grid_cell_px = static_cast<int>(state.range(2));
  ContourSimplifyWorkspace ws;
  std::vector<Contour> out;
  ContourSimplifyStats st;
  for (auto _ : state) {
    st = SimplifyCrackContours(cracks, o, &out, &ws);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["vertices"] = st.vertices;
  state.counters["rejected"] = st.rejected_shortcuts;
  state.SetLabel(o.keep_disjoint ? "disjoint" : "plain");
}
BENCHMARK(BM_Simplify)
    ->ArgsProduct({{7, 10, 15, 20}, {0, 1}, {16}})
    ->Args({7, 1, 4})
    ->Args({7, 1, 8})
    ->Args({7, 1, 32})
    ->Unit(benchmark::kMicrosecond);

// The tracking pipeline's path from a capture's mask file (exact masks, as in
// `skelcap demo`): PNG decode (arg 1) or not (arg 0: the decoded mask given),
// then SilhouetteFromMask (crack contours, simplification) at the defaults.
// Arg 2 decodes the same mask written as a 1-bit (bilevel) PNG.
void BM_FromMask(benchmark::State& state) {
  const ToyScene& s = Scene();
  const bool decode = state.range(0) != 0;
  std::vector<uchar> png;
  if (state.range(0) == 2)
    cv::imencode(".png", s.mask, png, {cv::IMWRITE_PNG_BILEVEL, 1});
  else
    cv::imencode(".png", s.mask, png);
  const SilhouetteOptions o;
  SilhouetteResult r;
  cv::Mat mask = s.mask;
  double decode_ms = 0, trace_ms = 0, simplify_ms = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (decode) mask = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    decode_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    SilhouetteFromMask(mask, o, &r);
    benchmark::DoNotOptimize(r.vertices);
    trace_ms += r.cleanup_ms;
    simplify_ms += r.simplify_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["decode_ms"] = decode_ms / n;
  state.counters["trace_ms"] = trace_ms / n;
  state.counters["simplify_ms"] = simplify_ms / n;
  state.counters["vertices"] = r.vertices;
  state.counters["png_bytes"] = static_cast<double>(png.size());
}
BENCHMARK(BM_FromMask)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Reading the toy mask from a PNG file as tracking does (Capture::Mask):
// arg 0 = 1-bit file (what skelcap synth writes), 8 = 8-bit grey; second arg
// 0 = cv::imread(IMREAD_GRAYSCALE) + threshold (the reader before session 17),
// 1 = ReadBinaryMask (io/mask_file.h) into a reused buffer.
void BM_ReadMask(benchmark::State& state) {
  const ToyScene& s = Scene();
  const int bits = static_cast<int>(state.range(0));
  const bool fast = state.range(1) != 0;
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("skelcap_bm_mask_" + std::to_string(getpid()) + "_" +
                                      std::to_string(bits) + ".png");
  std::vector<int> params;
  if (bits == 1) params = {cv::IMWRITE_PNG_BILEVEL, 1};
  cv::imwrite(file.string(), s.mask, params);
  cv::Mat mask;
  for (auto _ : state) {
    if (fast) {
      if (!ReadBinaryMask(file, &mask)) state.SkipWithError("ReadBinaryMask failed");
    } else {
      const cv::Mat m = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
      cv::threshold(m, mask, 127, 255, cv::THRESH_BINARY);
    }
    benchmark::DoNotOptimize(mask.data);
  }
  state.counters["png_bytes"] = static_cast<double>(std::filesystem::file_size(file));
  std::filesystem::remove(file);
}
BENCHMARK(BM_ReadMask)
    ->ArgNames({"bits", "fast"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({8, 0})
    ->Args({8, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
