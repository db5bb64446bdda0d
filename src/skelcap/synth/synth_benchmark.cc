// Speed of whole synthetic captures (issue 3 target: a 400-frame, 6-camera
// capture with masks and colour images in under 60 s on one core), and of
// its parts. Run: build-*/bench/synth_benchmark [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/synth/png_writer.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_meshes.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

fs::path BenchDir(const char* name) {
  const fs::path dir = fs::temp_directory_path() / "skelcap_synth_benchmark" / name;
  fs::remove_all(dir);
  return dir;
}

// The standard capture: the MakeHuman actor on the bundled walk, 6 cameras,
// 780x580, masks + images, one thread. range(0) = frames.
void BM_StandardCapture(benchmark::State& state) {
  SynthOptions o;
  o.threads = 1;
  o.actor.motion_bvh = fs::path(SKELCAP_TEST_DATA_DIR) / "motions" / "cmu" / "104_22.bvh";
  o.actor.num_frames = static_cast<int>(state.range(0));
  const SyntheticActor actor(o.actor, SKELCAP_TEST_DATA_DIR);
  const ActorSequence body(&actor);
  SynthSummary s;
  for (auto _ : state) {
    s = WriteSyntheticCapture(body, o, BenchDir("standard"));
  }
  state.counters["frames"] = s.frames;
  state.counters["triangles"] = static_cast<double>(body.Triangles().size());
  state.counters["setup_s"] = s.setup_s;
  state.counters["pose_s"] = s.pose_s;
  state.counters["raster_s"] = s.raster_s;
  state.counters["shade_s"] = s.shade_s;
  state.counters["encode_write_s"] = s.encode_s;
  // CPU seconds (thread CPU clock) of the whole capture scaled to 400
  // frames: the one-core figure of the issue, unaffected by other load.
  const double frame_cpu = s.pose_s + s.raster_s + s.shade_s + s.noise_s + s.encode_s;
  state.counters["cpu_s_per_400_frames"] = frame_cpu / s.frames * 400 + s.setup_s;
}
BENCHMARK(BM_StandardCapture)->Arg(40)->Arg(400)->Unit(benchmark::kSecond)->Iterations(1);

// Rasterizing the MakeHuman body into one 780x580 view with the z-buffer.
void BM_RasterizeBody(benchmark::State& state) {
  ActorOptions ao;
  ao.motion_bvh = fs::path(SKELCAP_TEST_DATA_DIR) / "motions" / "cmu" / "104_22.bvh";
  ao.num_frames = 1;
  const SyntheticActor actor(ao, SKELCAP_TEST_DATA_DIR);
  std::vector<Vec3> v;
  JointPositions j;
  actor.Pose(0, &v, &j);
  const ActorSequence body(&actor);
  const std::vector<Camera> cams = MakeCameraRing(CameraRigOptions{}, SweptVolume(body, 0.25));
  RasterBuffers b;
  RasterWorkspace ws;
  RasterOptions ro;
  ro.z_buffer = state.range(0) != 0;
  for (auto _ : state) {
    b.Reset(cams[0].width, cams[0].height, ro.z_buffer);
    RasterizeMesh(cams[0], v, actor.Triangles(), ro, &b, &ws);
    benchmark::DoNotOptimize(b.mask.data);
  }
  state.counters["triangles"] = static_cast<double>(actor.Triangles().size());
}
BENCHMARK(BM_RasterizeBody)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// PNG encoding of a rendered 780x580 colour frame (textured room, body,
// sensor noise) and of its mask. Args: zlib level, colour (1) or mask (0),
// zlib strategy (cv::IMWRITE_PNG_STRATEGY_*: 0 default, 2 Huffman only,
// 3 RLE).
void BM_EncodePng(benchmark::State& state) {
  static const auto frame = [] {
    CapsuleWalkerOptions wo;
    wo.num_frames = 1;
    const CapsuleWalker walker(wo);
    const std::vector<Camera> cams = MakeCameraRing(CameraRigOptions{}, CaptureVolume{});
    const SceneRenderer scene(SceneOptions{}, {cams[0]}, Vec2(0, 0), 1);
    std::vector<Vec3> v, n;
    walker.Pose(0, &v, nullptr);
    VertexNormals(v, walker.Triangles(), &n);
    SceneWorkspace ws;
    cv::Mat1b coverage;
    cv::Mat3b image;
    scene.RenderImage(0, v, n, walker.Triangles(), walker.TriangleMaterials(),
                      scene.MakeShadow(v, walker.Triangles(), &coverage), 0.0, 7, &image, &ws);
    return std::make_pair(image, ws.raster.mask.clone());
  }();
  const cv::Mat img = state.range(1) ? cv::Mat(frame.first) : cv::Mat(frame.second);
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, static_cast<int>(state.range(0)),
                                   cv::IMWRITE_PNG_STRATEGY, static_cast<int>(state.range(2))};
  std::vector<uchar> bytes;
  std::vector<uint8_t> own;
  PngOptions po;
  po.compression = static_cast<int>(state.range(0));
  po.strategy = static_cast<int>(state.range(2));
  const bool opencv = state.range(3) != 0;
  for (auto _ : state) {
    if (opencv) {
      cv::imencode(".png", img, bytes, params);
    } else {
      EncodePng(img, po, &own);
    }
  }
  state.counters["bytes"] = static_cast<double>(opencv ? bytes.size() : own.size());
}
// Args: level, colour, strategy, encoder (1 = cv::imencode, 0 = EncodePng).
BENCHMARK(BM_EncodePng)
    ->Args({1, 1, 0, 1})
    ->Args({1, 1, 2, 1})
    ->Args({1, 1, 3, 1})
    ->Args({1, 0, 3, 1})
    ->Args({1, 1, 0, 0})
    ->Args({1, 1, 2, 0})
    ->Args({1, 1, 3, 0})
    ->Args({1, 0, 3, 0})
    ->Args({1, 0, 2, 0})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skelcap

BENCHMARK_MAIN();
