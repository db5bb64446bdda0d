// Speed of the medial-axis stage on one core (issue 6: <= 4 ms for 2000
// surface points, and <= 1.5x the bare CGAL Delaunay of the same points).
//
// Input: a body-like closed mesh, the 12 capsules of the stick figure
// (test_shapes.h) shortened so that they are disjoint (then their union is a
// closed mesh and the exact mesh inside test applies), tessellated at ~3.5 cm:
// ~2000 vertices (jittered into general position), used as the surface points (resampling off), as
// the paper's ~2000 hull vertices.
//
// Allocation check: a counting global operator new; each benchmark reports
// allocs_per_frame (heap allocations per warm frame).
//
// Benchmarks taking an argument `spacing_mm`: 0 = the ~2060 mesh vertices,
// 30 = the pipeline default (vertices + 3 cm face resampling, ~5900 points).
// Those taking `backend`: 0 = skelcap's own Delaunay3, 1 = CGAL.
// The counting operator new below is malloc-based and its delete calls free:
// GCC cannot see that through inlined CGAL allocators.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <benchmark/benchmark.h>

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/spatial_sort.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/test_shapes.h"

namespace {
std::atomic<long long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace skelcap {
namespace {

HullMesh BodyLikeMesh(double spacing) {
  HullMesh body;
  for (const auto& c : testing::StickFigureCapsules()) {
    // Shorten each capsule so that neighbours at a joint do not touch: the
    // end spheres pull back by their radius plus 1 cm.
    const Vec3 dir = (c.b - c.a).normalized();
    const double len = (c.b - c.a).norm();
    const double cut = std::min(0.45 * len, c.radius_m + 0.01);
    testing::AppendHull(
        testing::MakeCapsuleHull(c.a + cut * dir, c.b - cut * dir, c.radius_m, spacing), &body);
  }
  // A tessellated capsule is maximally degenerate for Delaunay (every two
  // adjacent rings are cospherical), which sends CGAL to exact arithmetic on
  // most insertions; a real hull's vertices are in general position. Move
  // every vertex by up to +-1.5 mm (fixed seed): the fan triangles still
  // form a closed surface.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.0015, 0.0015);
  for (Vec3& v : body.vertices) v += Vec3(u(rng), u(rng), u(rng));
  return body;
}

std::vector<Vec3> Sampled(const HullMesh& mesh, double spacing) {
  SurfaceSampler sampler;
  std::vector<Vec3> points;
  sampler.Sample(mesh, SurfaceSamplingOptions{.spacing_m = spacing}, &points);
  return points;
}

struct Fixture {
  HullMesh body = BodyLikeMesh(0.035);
  MeshInsideTest inside{body};
  std::vector<Vec3> resampled = Sampled(body, 0.030);
  const std::vector<Vec3>& Points(int64_t spacing_mm) const {
    return spacing_mm == 0 ? body.vertices : resampled;
  }
};
const Fixture& GetFixture() {
  static const Fixture f;
  return f;
}

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

// CGAL's range insert (spatial sort + hinted insertion), a fresh
// triangulation per frame: the baseline.
void BM_BareCgalDelaunay(benchmark::State& state) {
  const std::vector<Vec3>& p = GetFixture().Points(state.range(0));
  long long tets = 0;
  DelaunayTetrahedronCount(p);
  const long long a0 = g_allocations.load();
  for (auto _ : state) {
    tets = DelaunayTetrahedronCount(p);
    benchmark::DoNotOptimize(tets);
  }
  state.counters["allocs_per_frame"] =
      (g_allocations.load() - a0) / static_cast<double>(state.iterations());
  state.counters["surface_points"] = static_cast<double>(p.size());
  state.counters["tets"] = static_cast<double>(tets);
}
BENCHMARK(BM_BareCgalDelaunay)
    ->ArgName("spacing_mm")
    ->Arg(0)
    ->Arg(30)
    ->Unit(benchmark::kMillisecond);

// CGAL variants, to use CGAL at its best before replacing it:
//  0: range insert with Fast_location (a Delaunay hierarchy),
//  1: points spatially sorted once outside the loop, hinted insertion into a
//     fresh triangulation per frame (no sort cost, no range copy),
//  2: as 1, but one triangulation kept and clear()ed per frame (what the
//     extractor's CGAL path does, plus its sort).
void BM_CgalVariant(benchmark::State& state) {
  const std::vector<Vec3>& p = GetFixture().Points(state.range(1));
  std::vector<K::Point_3> pts;
  for (const Vec3& q : p) pts.emplace_back(q.x(), q.y(), q.z());
  const int variant = static_cast<int>(state.range(0));
  using Dt = CGAL::Delaunay_triangulation_3<K>;
  using DtFast = CGAL::Delaunay_triangulation_3<K, CGAL::Default, CGAL::Fast_location>;
  std::vector<K::Point_3> sorted = pts;
  CGAL::spatial_sort(sorted.begin(), sorted.end(), K());
  Dt kept;
  long long tets = 0, a0 = 0;
  auto run = [&] {
    if (variant == 0) {
      DtFast dt(pts.begin(), pts.end());
      tets = static_cast<long long>(dt.number_of_finite_cells());
    } else if (variant == 1) {
      Dt dt;
      Dt::Vertex_handle hint;
      for (const K::Point_3& q : sorted) hint = dt.insert(q, hint);
      tets = static_cast<long long>(dt.number_of_finite_cells());
    } else {
      kept.clear();
      Dt::Vertex_handle hint;
      for (const K::Point_3& q : sorted) hint = kept.insert(q, hint);
      tets = static_cast<long long>(kept.number_of_finite_cells());
    }
  };
  run();
  a0 = g_allocations.load();
  for (auto _ : state) {
    run();
    benchmark::DoNotOptimize(tets);
  }
  state.counters["allocs_per_frame"] =
      (g_allocations.load() - a0) / static_cast<double>(state.iterations());
  state.counters["surface_points"] = static_cast<double>(p.size());
  state.counters["tets"] = static_cast<double>(tets);
}
BENCHMARK(BM_CgalVariant)
    ->ArgNames({"variant", "spacing_mm"})
    ->ArgsProduct({{0, 1, 2}, {0, 30}})
    ->Unit(benchmark::kMillisecond);

// skelcap's own Delaunay3, warm (buffers kept between frames), with the
// insertion kernel chosen at run time (avx2 = 1: the AVX2 + BMI copy ran).
void RunOwnDelaunay(benchmark::State& state, const Delaunay3Options& options) {
  const std::vector<Vec3>& p = GetFixture().Points(state.range(0));
  Delaunay3 dt(options);
  Delaunay3Summary s;
  for (int i = 0; i < 3; ++i) s = dt.Build(p);
  const long long a0 = g_allocations.load();
  for (auto _ : state) {
    s = dt.Build(p);
    benchmark::DoNotOptimize(s.num_tetrahedra);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["allocs_per_frame"] = (g_allocations.load() - a0) / n;
  state.counters["surface_points"] = static_cast<double>(p.size());
  state.counters["tets"] = s.num_tetrahedra;
  state.counters["walk_steps"] = static_cast<double>(s.num_walk_steps);
  state.counters["exact_orient"] = static_cast<double>(s.num_orient_exact);
  state.counters["exact_insphere"] = static_cast<double>(s.num_insphere_exact);
  state.counters["perturbed"] = static_cast<double>(s.num_perturbed);
  state.counters["cells_created"] = static_cast<double>(s.num_cells_created);
  state.counters["conflict_tests"] = static_cast<double>(s.num_conflict_tests);
  state.counters["avx2"] = s.avx2 ? 1 : 0;
}
void BM_OwnDelaunay(benchmark::State& state) { RunOwnDelaunay(state, {}); }
BENCHMARK(BM_OwnDelaunay)->ArgName("spacing_mm")->Arg(0)->Arg(30)->Unit(benchmark::kMillisecond);

// The same with the baseline x86-64 kernel forced (use_avx2 = false): the
// path of CPUs without AVX2, and the kernel choice's A/B in one process
// (identical tetrahedra and counters).
void BM_OwnDelaunayBaselineKernel(benchmark::State& state) {
  RunOwnDelaunay(state, Delaunay3Options{.use_avx2 = false});
}
BENCHMARK(BM_OwnDelaunayBaselineKernel)
    ->ArgName("spacing_mm")
    ->Arg(0)
    ->Arg(30)
    ->Unit(benchmark::kMillisecond);

// Triangulation + centres + pruning + inside test (the 4 ms budget).
void BM_MedialFromSurfacePoints(benchmark::State& state) {
  const Fixture& f = GetFixture();
  const std::vector<Vec3>& p = f.Points(state.range(1));
  MedialOptions options;
  options.delaunay = state.range(0) == 0 ? DelaunayBackend::kOwn : DelaunayBackend::kCgal;
  MedialAxisExtractor extractor(options);
  MedialPoints out;
  MedialSummary s;
  for (int i = 0; i < 3; ++i) s = extractor.Extract(p, f.inside, &out);  // warm up
  const long long a0 = g_allocations.load();
  double delaunay = 0, centres = 0, inside = 0;
  for (auto _ : state) {
    s = extractor.Extract(p, f.inside, &out);
    delaunay += s.delaunay_s;
    centres += s.centres_s;
    inside += s.inside_s;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["allocs_per_frame"] = (g_allocations.load() - a0) / n;
  state.counters["surface_points"] = s.num_surface_points;
  state.counters["tets"] = s.num_tetrahedra;
  state.counters["after_rho"] = s.num_after_radius;
  state.counters["after_theta"] = s.num_after_angle;
  state.counters["kept"] = s.num_kept;
  state.counters["delaunay_ms"] = 1e3 * delaunay / n;
  state.counters["centres_ms"] = 1e3 * centres / n;
  state.counters["inside_ms"] = 1e3 * inside / n;
}
BENCHMARK(BM_MedialFromSurfacePoints)
    ->ArgNames({"backend", "spacing_mm"})
    ->ArgsProduct({{0, 1}, {0, 30}})
    ->Unit(benchmark::kMillisecond);

// The whole stage from the mesh: sampling (vertices only here), inside-test
// build, then the above.
void BM_MedialFromHull(benchmark::State& state) {
  const Fixture& f = GetFixture();
  MedialOptions options;
  options.delaunay = state.range(0) == 0 ? DelaunayBackend::kOwn : DelaunayBackend::kCgal;
  options.sampling.spacing_m = state.range(1) / 1000.0;
  MedialAxisExtractor extractor(options);
  MedialPoints out;
  MedialSummary s;
  for (int i = 0; i < 3; ++i) s = extractor.Extract(f.body, &out);
  const long long a0 = g_allocations.load();
  double sampling = 0, build = 0;
  for (auto _ : state) {
    s = extractor.Extract(f.body, &out);
    sampling += s.sampling_s;
    build += s.inside_build_s;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["allocs_per_frame"] = (g_allocations.load() - a0) / n;
  state.counters["surface_points"] = s.num_surface_points;
  state.counters["kept"] = s.num_kept;
  state.counters["sampling_ms"] = 1e3 * sampling / n;
  state.counters["inside_build_ms"] = 1e3 * build / n;
}
BENCHMARK(BM_MedialFromHull)
    ->ArgNames({"backend", "spacing_mm"})
    ->ArgsProduct({{0, 1}, {0, 30}})
    ->Unit(benchmark::kMillisecond);

// The exact inside test alone, per query, over the benchmark body's bounding box.
void BM_MeshInsideQuery(benchmark::State& state) {
  const Fixture& f = GetFixture();
  std::vector<Vec3> queries;
  for (int i = 0; i < 4096; ++i) {
    const double a = (i * 0.6180339887) - std::floor(i * 0.6180339887);
    const double b = (i * 0.7548776662) - std::floor(i * 0.7548776662);
    const double c = (i * 0.5698402910) - std::floor(i * 0.5698402910);
    queries.emplace_back(-0.4 + 0.8 * a, -0.4 + 0.8 * b, 0.05 + 1.7 * c);
  }
  std::vector<uint8_t> flags(queries.size());
  for (auto _ : state) {
    f.inside.Classify(queries, flags);
    benchmark::DoNotOptimize(flags.data());
  }
  state.SetItemsProcessed(state.iterations() * queries.size());
  state.counters["triangles"] = f.inside.num_triangles();
}
BENCHMARK(BM_MeshInsideQuery)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
