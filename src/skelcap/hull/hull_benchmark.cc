// Speed of the exact visual hull on one core (issue 5): frames of the
// standard synthetic walk (the MakeHuman body of `skelcap synth`, default
// 6-camera 780x580 ring, exact masks, silhouettes by the silhouette stage)
// against the contour tolerance.
// Run: build-*/bench/hull_benchmark --benchmark_repetitions=5
//        --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/viewing_edges.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

const hull_test::WalkScenes& Walk() {
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  return walk;
}

// Argument: contour tolerance in hundredths of a pixel. Ten frames spread
// over the walk, cycled. Counters per frame: hull size, lines computed
// (plane pairs) and culled before any computation, det4 signs asked and exact (Mpzf) fallbacks.
void WalkHull(benchmark::State& state, HullMethod method) {
  const double tol = state.range(0) / 100.0;
  HullOptions opt;
  opt.method = method;
  std::vector<hull_test::HumanScene> frames;
  for (int f = 0; f < Walk().NumFrames(); f += Walk().NumFrames() / 10)
    frames.push_back(Walk().Frame(f, tol));
  size_t i = 0;
  double verts = 0, faces = 0, contour = 0, n = 0, failed = 0;
  double lines = 0, culled = 0, intervals = 0, det4 = 0, exact = 0;
  double setup_ms = 0, faces_ms = 0, weld_ms = 0, walked = 0, candidates = 0;
  for (auto _ : state) {
    const auto& sc = frames[i++ % frames.size()];
    const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes, opt);
    failed += !r.ok();
    walked += r.num_walked_edges;
    candidates += r.num_walk_candidates;
    lines += r.num_lines;
    culled += r.num_lines_culled;
    intervals += r.num_line_intervals;
    det4 += r.num_det4;
    exact += r.num_exact_predicates;
    setup_ms += 1e3 * r.time_setup_s;
    faces_ms += 1e3 * r.time_faces_s;
    weld_ms += 1e3 * r.time_weld_s;
    verts += r.mesh.vertices.size();
    faces += r.mesh.faces.size();
    contour += sc.contour_vertices;
    ++n;
    benchmark::DoNotOptimize(r.mesh.vertices.data());
  }
  state.counters["hull_vertices"] = verts / n;
  state.counters["hull_faces"] = faces / n;
  state.counters["contour_vertices"] = contour / n;
  state.counters["failed_fraction"] = failed / n;
  state.counters["lines"] = lines / n;
  state.counters["culled"] = culled / n;
  state.counters["line_intervals"] = intervals / n;
  state.counters["det4"] = det4 / n;
  state.counters["exact"] = exact / n;
  // Wall-clock phases of HullResult (setup: contours, planes, bins; faces:
  // candidates and lines; weld: loops, triangulation, check).
  state.counters["setup_ms"] = setup_ms / n;
  state.counters["faces_ms"] = faces_ms / n;
  state.counters["weld_ms"] = weld_ms / n;
  if (method == HullMethod::kEpvh) {
    state.counters["walked_edges"] = walked / n;
    state.counters["walk_candidates"] = candidates / n;
  }
}
void BM_WalkHull(benchmark::State& state) { WalkHull(state, HullMethod::kFaceByFace); }
// The same frames by EPVH (HullMethod::kEpvh; lines = walked lines).
void BM_WalkEpvh(benchmark::State& state) { WalkHull(state, HullMethod::kEpvh); }
// 30 iterations: every one of the ten frames three times, so that every run
// (and every repetition) averages the same frames.
BENCHMARK(BM_WalkHull)
    ->Arg(35)
    ->Arg(70)
    ->Arg(80)
    ->Arg(100)
    ->Arg(150)
    ->Arg(200)
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond);

// The EPVH viewing edges alone (viewing_edges.h; setup included: contours,
// planes, box, bins, as the hull's), on the same ten frames as BM_WalkHull,
// to compare with the whole face-by-face hull. Counters per frame.
void BM_WalkViewingEdges(benchmark::State& state) {
  const double tol = state.range(0) / 100.0;
  std::vector<hull_test::HumanScene> frames;
  for (int f = 0; f < Walk().NumFrames(); f += Walk().NumFrames() / 10)
    frames.push_back(Walk().Frame(f, tol));
  size_t i = 0;
  double n = 0, failed = 0, rays = 0, edges = 0, candidates = 0, tests = 0, crossings = 0;
  double det4 = 0, exact = 0, setup_ms = 0, rays_ms = 0;
  for (auto _ : state) {
    const auto& sc = frames[i++ % frames.size()];
    const ViewingEdgesResult r = ComputeViewingEdges(sc.cameras, sc.silhouettes);
    failed += !r.ok();
    rays += r.num_rays;
    edges += r.edges.size();
    candidates += r.num_candidates;
    tests += r.num_crossing_tests;
    crossings += r.num_crossings;
    det4 += r.num_det4;
    exact += r.num_exact_predicates;
    setup_ms += 1e3 * r.time_setup_s;
    rays_ms += 1e3 * r.time_rays_s;
    ++n;
    benchmark::DoNotOptimize(r.edges.data());
  }
  state.counters["rays"] = rays / n;
  state.counters["viewing_edges"] = edges / n;
  state.counters["candidates"] = candidates / n;
  state.counters["crossing_tests"] = tests / n;
  state.counters["crossings"] = crossings / n;
  state.counters["det4"] = det4 / n;
  state.counters["exact"] = exact / n;
  state.counters["failed_fraction"] = failed / n;
  state.counters["setup_ms"] = setup_ms / n;
  state.counters["rays_ms"] = rays_ms / n;
}
BENCHMARK(BM_WalkEpvh)->Arg(35)->Arg(70)->Arg(80)->Arg(100)->Iterations(30)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WalkViewingEdges)->Arg(35)->Arg(70)->Arg(80)->Arg(100)->Iterations(30)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
