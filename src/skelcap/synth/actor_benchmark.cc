// Speed of the synthetic actor: posing the MakeHuman body (retargeting +
// linear blend skinning) per frame, and loading it. The whole capture
// (synth_benchmark) needs 400 poses, so a pose must cost well under a
// millisecond. Run: build-*/bench/actor_benchmark
#include <benchmark/benchmark.h>

#include <filesystem>

#include "skelcap/io/bvh.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/makehuman.h"
#include "skelcap/synth/retarget.h"
#include "skelcap/synth/skinning.h"

namespace skelcap {
namespace {

const std::filesystem::path kData = SKELCAP_TEST_DATA_DIR;

const SyntheticActor& Walk() {
  static const SyntheticActor actor(ActorOptions{}, kData);
  return actor;
}

// One full pose: posed vertices (13380) and the 15 truth joints.
void BM_ActorPose(benchmark::State& state) {
  const SyntheticActor& a = Walk();
  std::vector<Vec3> v;
  JointPositions j;
  int f = 0;
  for (auto _ : state) {
    a.Pose(f, &v, &j);
    benchmark::DoNotOptimize(v.data());
    f = (f + 1) % a.NumFrames();
  }
  state.counters["vertices"] = a.NumVertices();
}
BENCHMARK(BM_ActorPose)->Unit(benchmark::kMicrosecond);

// Truth joints only (no skinning).
void BM_ActorJoints(benchmark::State& state) {
  const SyntheticActor& a = Walk();
  JointPositions j;
  int f = 0;
  for (auto _ : state) {
    a.Pose(f, nullptr, &j);
    benchmark::DoNotOptimize(j.data());
    f = (f + 1) % a.NumFrames();
  }
}
BENCHMARK(BM_ActorJoints)->Unit(benchmark::kMicrosecond);

// Linear blend skinning alone, for a fixed set of bone motions.
void BM_SkinLinearBlend(benchmark::State& state) {
  const MakeHumanBody body = LoadMakeHuman(kData / "makehuman");
  const BvhMotion motion = ReadBvh(kData / "motions/cmu/104_22.bvh");
  const Retargeter rt(motion, body.bones, CmuToMakeHumanTable());
  std::vector<Rigid3> m;
  rt.Pose(300, &m);
  std::vector<Vec3> v;
  for (auto _ : state) {
    SkinLinearBlend(body.rest_vertices, body.weights, m, &v);
    benchmark::DoNotOptimize(v.data());
  }
  state.counters["influences"] = static_cast<double>(body.weights.bone.size());
}
BENCHMARK(BM_SkinLinearBlend)->Unit(benchmark::kMicrosecond);

// Loading: MakeHuman mesh, rig and weights, the BVH, retargeting setup, the
// floor and centring pass over all 414 frames.
void BM_ActorLoad(benchmark::State& state) {
  for (auto _ : state) {
    const SyntheticActor a(ActorOptions{}, kData);
    benchmark::DoNotOptimize(a.NumFrames());
  }
}
BENCHMARK(BM_ActorLoad)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
