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
#include <benchmark/benchmark.h>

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

struct Fixture {
  HullMesh body = BodyLikeMesh(0.035);
  MeshInsideTest inside{body};
};
const Fixture& GetFixture() {
  static const Fixture f;
  return f;
}

void BM_BareCgalDelaunay(benchmark::State& state) {
  const Fixture& f = GetFixture();
  long long tets = 0;
  for (auto _ : state) {
    tets = DelaunayTetrahedronCount(f.body.vertices);
    benchmark::DoNotOptimize(tets);
  }
  state.counters["surface_points"] = static_cast<double>(f.body.vertices.size());
  state.counters["tets"] = static_cast<double>(tets);
}
BENCHMARK(BM_BareCgalDelaunay)->Unit(benchmark::kMillisecond);

// Triangulation + centres + pruning + inside test (the 4 ms budget).
void BM_MedialFromSurfacePoints(benchmark::State& state) {
  const Fixture& f = GetFixture();
  MedialAxisExtractor extractor;
  MedialPoints out;
  MedialSummary s;
  for (int i = 0; i < 3; ++i) s = extractor.Extract(f.body.vertices, f.inside, &out);  // warm up
  const long long a0 = g_allocations.load();
  double delaunay = 0, centres = 0, inside = 0;
  for (auto _ : state) {
    s = extractor.Extract(f.body.vertices, f.inside, &out);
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
BENCHMARK(BM_MedialFromSurfacePoints)->Unit(benchmark::kMillisecond);

// The whole stage from the mesh: sampling (vertices only here), inside-test
// build, then the above.
void BM_MedialFromHull(benchmark::State& state) {
  const Fixture& f = GetFixture();
  MedialOptions options;
  options.sampling.spacing_m = state.range(0) / 1000.0;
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
BENCHMARK(BM_MedialFromHull)->Arg(0)->Arg(30)->Unit(benchmark::kMillisecond);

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
