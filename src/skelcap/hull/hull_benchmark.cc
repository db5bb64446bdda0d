// Speed of the exact visual hull on one core (issue 5): the 6-camera 780x580
// synthetic capture (CapsuleWalker stick figure of synth, rendered, traced and
// simplified as the silhouette stage does) against the contour tolerance.
// Run: build-*/bench/hull_benchmark --benchmark_repetitions=5
//        --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

// Argument: contour tolerance in hundredths of a pixel.
void BM_HumanHull(benchmark::State& state) {
  const double tol = state.range(0) / 100.0;
  std::vector<hull_test::HumanScene> frames;
  for (int f = 0; f < 40; f += 8) frames.push_back(hull_test::MakeHumanScene(f, tol));
  size_t i = 0;
  double verts = 0, faces = 0, contour = 0, n = 0, failed = 0;
  for (auto _ : state) {
    const auto& sc = frames[i++ % frames.size()];
    const HullResult r = ComputeVisualHull(sc.cameras, sc.silhouettes);
    failed += !r.ok();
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
}
BENCHMARK(BM_HumanHull)->Arg(35)->Arg(70)->Arg(100)->Arg(150)->Arg(200)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
