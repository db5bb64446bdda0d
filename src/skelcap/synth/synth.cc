#include "skelcap/synth/synth.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/calibration.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/core/cpu_timer.h"
#include "skelcap/synth/png_writer.h"

namespace skelcap {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string FrameName(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06d.png", frame);
  return buf;
}

// Frames are written atomically (temporary name from io/atomic_file.h, then
// rename) but, unlike WriteFileAtomic, without fsync: a capture is thousands
// of regenerable files, and two fsyncs per file cost ~20 ms here, 4x the
// whole render budget. An interrupted run still never leaves a partial PNG.
void WritePng(const fs::path& path, const cv::Mat& image, int compression, int strategy) {
  std::vector<uint8_t> bytes;
  PngOptions png;
  png.compression = compression;
  png.strategy = strategy;
  EncodePng(image, png, &bytes);
  const fs::path tmp = AtomicTempPath(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      SKELCAP_THROW(path.string() << ": cannot write the file (temporary " << tmp.string() << ")");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    SKELCAP_THROW(path.string() << ": cannot rename " << tmp.string()
                                << " over it: " << ec.message());
  }
}

void CreateFolder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  SKELCAP_REQUIRE(!ec, dir.string() << ": cannot create the folder: " << ec.message());
}

bool TouchesBorder(const cv::Mat1b& mask) {
  const int w = mask.cols, h = mask.rows;
  for (int c = 0; c < w; ++c)
    if (mask(0, c) || mask(h - 1, c)) return true;
  for (int r = 0; r < h; ++r)
    if (mask(r, 0) || mask(r, w - 1)) return true;
  return false;
}

// Per-thread state of the frame loop.
struct Worker {
  std::vector<Vec3> vertices, normals;
  SceneWorkspace scene;
  RasterBuffers mask_only;
  RasterWorkspace raster_ws;
  cv::Mat3b image;
  cv::Mat1b mask;
  SynthSummary partial;  // counters and stage times of this thread
};

void WriteBodyJson(const fs::path& path, const BodyDimensions& d, const MeshSequence& body) {
  nlohmann::ordered_json j;
  j["format"] = kBodyJsonFormat;
  j["version"] = kBodyJsonVersion;
  j["height_m"] = d.height_m;
  nlohmann::ordered_json seg;
  for (size_t i = 0; i < kModelSegmentNames.size(); ++i)
    seg[kModelSegmentNames[i]] = d.segment_length_m[i];
  j["segment_length_m"] = seg;
  j["frames"] = body.NumFrames();
  j["fps"] = body.Fps();
  WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace

void SynthOptions::Check() const {
  rig.Check();
  scene.Check();
  silhouette_noise.Check();
  calibration_noise.Check();
  SKELCAP_REQUIRE(std::isfinite(volume_margin_m) && volume_margin_m >= 0.0,
                  "synth: volume_margin_m = " << volume_margin_m << " must be >= 0");
  if (use_fixed_volume) fixed_volume.Check();
  SKELCAP_REQUIRE(threads >= 0, "synth: threads = " << threads << " must be >= 0 (0 = all)");
  SKELCAP_REQUIRE(png_compression >= 0 && png_compression <= 9,
                  "synth: png_compression = " << png_compression << " outside [0, 9]");
  SKELCAP_REQUIRE(png_strategy >= -1 && png_strategy <= 4,
                  "synth: png_strategy = " << png_strategy << " outside [-1, 4]");
}

const char* SynthStatusName(SynthStatus status) {
  switch (status) {
    case SynthStatus::kNotRun:
      return "not run";
    case SynthStatus::kSuccess:
      return "success";
  }
  return "?";
}

std::string SynthSummary::Report() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "synth: %s, %d frames x %d cameras (%d images, %d masks, %d touching the border, "
                "%d empty); %.2f s total (setup %.2f, pose %.2f, raster %.2f, shade %.2f, noise "
                "%.2f, encode+write %.2f s CPU)",
                SynthStatusName(status), frames, cameras, images_written, masks_written,
                masks_touching_border, masks_empty, total_s, setup_s, pose_s, raster_s, shade_s,
                noise_s, encode_s);
  return buf;
}

CaptureVolume SweptVolume(const MeshSequence& body, double margin_m, int max_samples) {
  SKELCAP_REQUIRE(body.NumFrames() > 0, "synth: the motion has no frames");
  const int n = body.NumFrames();
  const int step = std::max(1, (n + max_samples - 1) / std::max(1, max_samples));
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  std::vector<Vec3> v;
  JointPositions joints;
  // The last frame always counts: a walk's end point is an extreme.
  for (int f = 0;; f = std::min(n - 1, f + step)) {
    body.Pose(f, &v, &joints);
    for (const Vec3& p : v) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (f == n - 1) break;
  }
  CaptureVolume volume;
  volume.min_in_world = lo.array() - margin_m;
  volume.max_in_world = hi.array() + margin_m;
  volume.min_in_world.z() = std::min(0.0, lo.z());
  return volume;
}

SynthSummary WriteSyntheticCapture(const MeshSequence& body, const SynthOptions& options,
                                   const fs::path& out_dir) {
  options.Check();
  const auto t_start = Clock::now();
  const double cpu_start = ThreadCpuSeconds();
  SynthSummary summary;
  const int num_frames = body.NumFrames();
  SKELCAP_REQUIRE(num_frames > 0, "synth: the motion has no frames");
  const auto& triangles = body.Triangles();
  const auto& materials = body.TriangleMaterials();
  SKELCAP_REQUIRE(materials.size() == triangles.size(), "synth: the body has "
                                                            << triangles.size() << " triangles but "
                                                            << materials.size() << " materials");

  std::optional<tbb::global_control> limit;
  if (options.threads > 0) {
    limit.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  }

  // Cameras and volume.
  summary.volume =
      options.use_fixed_volume ? options.fixed_volume : SweptVolume(body, options.volume_margin_m);
  std::vector<Camera> cameras;
  if (!options.calibration.empty()) {
    cameras = ReadCalibration(options.calibration);
  } else {
    cameras = MakeCameraRing(options.rig, summary.volume);
  }
  SKELCAP_REQUIRE(!cameras.empty(), "synth: " << options.calibration.string() << ": no cameras");
  const int num_cams = static_cast<int>(cameras.size());
  summary.frames = num_frames;
  summary.cameras = num_cams;

  CreateFolder(out_dir);
  for (const Camera& cam : cameras) {
    if (options.write_masks) CreateFolder(out_dir / "mask" / cam.name);
    if (options.write_images) CreateFolder(out_dir / "images" / cam.name);
  }
  if (options.write_background) CreateFolder(out_dir / "background");
  const std::vector<Camera> written =
      PerturbCalibration(cameras, options.calibration_noise, MixSeed(options.seed, 0xCA11B));
  WriteEasyMocap(out_dir, written);
  if (options.calibration_noise.Enabled() && options.write_truth) {
    WriteEasyMocap(out_dir / "gt" / "calibration", cameras);
  }

  std::unique_ptr<SceneRenderer> scene;
  if (options.write_images || options.write_background) {
    scene = std::make_unique<SceneRenderer>(
        options.scene, cameras, summary.volume.Centre().head<2>(), MixSeed(options.seed, 0x5E45));
    if (options.write_background) {
      for (int c = 0; c < num_cams; ++c) {
        WritePng(out_dir / "background" / (cameras[c].name + ".png"), scene->Background(c),
                 options.png_compression, options.png_strategy);
      }
    }
  }
  summary.setup_s = ThreadCpuSeconds() - cpu_start;

  JointTable truth;
  truth.rows.resize(num_frames);
  tbb::enumerable_thread_specific<Worker> workers;
  const double fps = body.Fps();
  tbb::parallel_for(
      tbb::blocked_range<int>(0, num_frames, 1), [&](const tbb::blocked_range<int>& range) {
        Worker& w = workers.local();
        for (int frame = range.begin(); frame != range.end(); ++frame) {
          double t0 = ThreadCpuSeconds();
          JointPositions joints;
          body.Pose(frame, &w.vertices, &joints);
          truth.rows[frame].frame = frame;
          truth.rows[frame].joints = joints;
          FloorShadow shadow;
          if (options.write_images) {
            VertexNormals(w.vertices, triangles, &w.normals);
          }
          double t1 = ThreadCpuSeconds();
          w.partial.pose_s += t1 - t0;
          if (options.write_images) {
            shadow = scene->MakeShadow(w.vertices, triangles, &w.scene.shadow_coverage);
            w.partial.shade_s += ThreadCpuSeconds() - t1;
          }
          const double time_s = frame / fps;
          for (int c = 0; c < num_cams; ++c) {
            const Camera& cam = cameras[c];
            const cv::Mat1b* exact = nullptr;
            if (options.write_images) {
              RenderTimings timings;
              scene->RenderImage(c, w.vertices, w.normals, triangles, materials, shadow, time_s,
                                 MixSeed(options.seed, frame + 1, c + 1), &w.image, &w.scene,
                                 &timings);
              w.partial.raster_s += timings.raster_s;
              w.partial.shade_s += timings.shade_s;
              exact = &w.scene.raster.mask;
              const double te = ThreadCpuSeconds();
              WritePng(out_dir / "images" / cam.name / FrameName(frame), w.image,
                       options.png_compression, options.png_strategy);
              w.partial.encode_s += ThreadCpuSeconds() - te;
              ++w.partial.images_written;
            } else if (options.write_masks) {
              const double tr = ThreadCpuSeconds();
              RasterOptions ro;
              ro.z_buffer = false;
              w.mask_only.Reset(cam.width, cam.height, false);
              RasterizeMesh(cam, w.vertices, triangles, ro, &w.mask_only, &w.raster_ws);
              w.partial.raster_s += ThreadCpuSeconds() - tr;
              exact = &w.mask_only.mask;
            }
            if (!options.write_masks) continue;
            const int fg = cv::countNonZero(*exact);
            w.partial.foreground_pixels += fg;
            w.partial.masks_empty += fg == 0;
            w.partial.masks_touching_border += TouchesBorder(*exact);
            const cv::Mat1b* out_mask = exact;
            if (options.silhouette_noise.Enabled()) {
              const double tn = ThreadCpuSeconds();
              exact->copyTo(w.mask);
              const SilhouetteNoiseSummary ns = AddSilhouetteNoise(
                  options.silhouette_noise, cam, joints,
                  MixSeed(options.seed ^ 0x6E015EULL, frame + 1, c + 1), &w.mask);
              w.partial.noise_pixels_changed += ns.pixels_added + ns.pixels_removed;
              out_mask = &w.mask;
              w.partial.noise_s += ThreadCpuSeconds() - tn;
            }
            const double te = ThreadCpuSeconds();
            WritePng(out_dir / "mask" / cam.name / FrameName(frame), *out_mask,
                     options.png_compression, options.png_strategy);
            w.partial.encode_s += ThreadCpuSeconds() - te;
            ++w.partial.masks_written;
          }
        }
      });

  for (const Worker& w : workers) {
    const SynthSummary& p = w.partial;
    summary.images_written += p.images_written;
    summary.masks_written += p.masks_written;
    summary.masks_touching_border += p.masks_touching_border;
    summary.masks_empty += p.masks_empty;
    summary.foreground_pixels += p.foreground_pixels;
    summary.noise_pixels_changed += p.noise_pixels_changed;
    summary.pose_s += p.pose_s;
    summary.raster_s += p.raster_s;
    summary.shade_s += p.shade_s;
    summary.noise_s += p.noise_s;
    summary.encode_s += p.encode_s;
  }
  if (options.write_truth) {
    WriteJointTable(out_dir / "gt" / "joints3d.csv", truth);
    WriteBodyJson(out_dir / "gt" / "body.json", body.Dimensions(), body);
  }
  summary.total_s = Seconds(t_start, Clock::now());
  summary.status = SynthStatus::kSuccess;
  summary.message = "wrote " + out_dir.string();
  return summary;
}

SynthSummary WriteSyntheticCapture(const SynthOptions& options, const fs::path& data_dir,
                                   const fs::path& out_dir) {
  options.Check();
  const SyntheticActor actor(options.actor, data_dir);
  const ActorSequence body(&actor);
  return WriteSyntheticCapture(body, options, out_dir);
}

}  // namespace skelcap
