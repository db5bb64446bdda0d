// Speed of the viewer data writer: BuildViewerData + JSON text for a track
// folder of N frames with a hull mesh (a subdivided octahedron of 2048
// triangles, about the size of the walk's hulls) and 600 medial points per
// frame. Run: build/bench/viewer_data_benchmark.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/viewer/viewer_data.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

// Octahedron subdivided `levels` times (8 * 4^levels triangles) on a sphere.
HullMesh Sphere(int levels, const Vec3& centre, double r) {
  HullMesh m;
  m.vertices = {Vec3(1, 0, 0),  Vec3(-1, 0, 0), Vec3(0, 1, 0),
                Vec3(0, -1, 0), Vec3(0, 0, 1),  Vec3(0, 0, -1)};
  std::vector<std::array<int, 3>> tris = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                          {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      return mid[key] = static_cast<int>(m.vertices.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& t : tris) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    tris = std::move(next);
  }
  for (Vec3& v : m.vertices) v = centre + r * v;
  for (const auto& t : tris) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

fs::path MakeTrack(int frames) {
  const fs::path dir =
      fs::temp_directory_path() / ("skelcap_viewer_bench_" + std::to_string(frames));
  if (fs::exists(dir / "joints3d.csv")) return dir;
  JointTable t;
  for (int f = 0; f < frames; ++f) {
    JointPositions p;
    for (int j = 0; j < kNumJoints; ++j)
      p[j] = Vec3(0.01 * f + 0.05 * j, std::sin(0.1 * f), 0.1 * j);
    t.rows.push_back({f, p});
  }
  WriteJointTable(dir / "joints3d.csv", t);
  fs::create_directories(dir / "hulls");
  char name[32];
  for (int f = 0; f < frames; ++f) {
    std::snprintf(name, sizeof name, "%06d.ply", f);
    WritePly(dir / "hulls" / name, Sphere(4, Vec3(0.01 * f, 0, 1), 0.5));
    MedialPoints m;
    for (int k = 0; k < 600; ++k) {
      m.points.push_back(Vec3(0.001 * k, 0.01 * f, 1.0 + 0.0005 * k));
      m.radius_m.push_back(0.05);
      m.bisector_angle_rad.push_back(1.0);
    }
    WriteMedialPly(dir / "medial" / name, m);
  }
  return dir;
}

void BM_BuildViewerData(benchmark::State& state) {
  const fs::path dir = MakeTrack(static_cast<int>(state.range(0)));
  size_t bytes = 0;
  for (auto _ : state) {
    const ViewerData d = BuildViewerData(dir);
    const std::string text = d.json.dump();
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["data_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(state.range(0) * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BuildViewerData)->Arg(50)->Arg(200)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
