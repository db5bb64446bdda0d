#include "skelcap/pipeline/track.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "skelcap/body/model_perturbation.h"
#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/medial/silhouette_inside.h"
#include "skelcap/pipeline/export.h"

namespace skelcap {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Everything computed for one frame before the fit.
struct FrameWork {
  int index = 0;
  std::vector<Silhouette> silhouettes;  // ideal pixels
  int empty_silhouettes = 0;
  double silhouettes_ms = 0.0;
  HullResult hull;
  MedialPoints medial;
  MedialSummary medial_summary;
  double hull_ms = 0.0;
  double medial_ms = 0.0;
  bool medial_by_silhouettes = false;  // hull mesh failed: silhouette inside test
  SurfaceSampler sampler;
  std::vector<Vec3> surface_points;
};

void ReadSilhouettes(CaptureSilhouettes* source, const std::vector<Camera>& cameras, int f,
                     FrameWork* w) {
  const auto t0 = Clock::now();
  w->index = f;
  w->silhouettes.resize(cameras.size());
  w->empty_silhouettes = 0;
  SilhouetteResult r;
  for (size_t c = 0; c < cameras.size(); ++c) {
    source->Get(f, static_cast<int>(c), &r);
    if (r.empty()) ++w->empty_silhouettes;
    w->silhouettes[c] = UndistortSilhouette(r.silhouette, cameras[c]);
  }
  w->silhouettes_ms = MsSince(t0);
}

void ComputeGeometry(const std::vector<Camera>& cameras, const TrackOptions& options,
                     MedialAxisExtractor* extractor, FrameWork* w) {
  auto t0 = Clock::now();
  w->hull = ComputeVisualHull(cameras, w->silhouettes, options.hull);
  w->hull_ms = MsSince(t0);
  t0 = Clock::now();
  w->medial.clear();
  w->medial_by_silhouettes = false;
  if (w->hull.ok()) {
    w->medial_summary = extractor->Extract(w->hull.mesh, &w->medial);
  } else if (w->hull.status == HullStatus::kFailed && !w->hull.mesh.vertices.empty()) {
    // The mesh failed its closed/manifold check, so a ray-parity test on it
    // cannot be trusted; its vertices are still exact surface points. Test
    // the Voronoi centres against the silhouettes instead (paper §3).
    w->medial_by_silhouettes = true;
    w->sampler.Sample(w->hull.mesh, options.medial.sampling, &w->surface_points);
    const SilhouetteInsideTest inside(cameras, w->silhouettes);
    w->medial_summary = extractor->Extract(w->surface_points, inside, &w->medial);
  }
  w->medial_ms = MsSince(t0);
}

TimeStats Stats(std::vector<double> v) {
  TimeStats s;
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean_ms = sum / static_cast<double>(v.size());
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  s.median_ms = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p95_ms = v[std::min(n - 1, static_cast<size_t>(std::ceil(0.95 * static_cast<double>(n))) - 1)];
  return s;
}

nlohmann::json StatsJson(const TimeStats& s) {
  return {{"median_ms", s.median_ms}, {"p95_ms", s.p95_ms}, {"mean_ms", s.mean_ms}};
}

nlohmann::json FrameJson(const FrameRecord& r) {
  nlohmann::json j;
  j["frame"] = r.frame_number;
  j["index"] = r.index;
  j["status"] = FrameStatusName(r.track.status);
  j["message"] = r.track.message;
  j["has_pose"] = r.track.has_pose;
  if (r.track.has_pose) {
    j["params"] = std::vector<double>(r.track.params.data(), r.track.params.data() + kNumPoseParams);
    nlohmann::json joints = nlohmann::json::object();
    for (int k = 0; k < kNumJoints; ++k) {
      const Vec3& p = r.track.joints[k];
      joints[kJointNames[k]] = {p.x(), p.y(), p.z()};
    }
    j["joints"] = joints;
  }
  j["fit"] = {{"status", FitStatusName(r.track.fit.status)},
              {"points", r.track.fit.num_points},
              {"em_iterations", r.track.fit.em_iterations},
              {"lm_iterations", r.track.fit.lm_iterations},
              {"cost", r.track.fit.final_cost},
              {"log_likelihood", r.track.fit.log_likelihood}};
  j["hull"] = {{"status", HullStatusName(r.hull_status)},
               {"vertices", r.hull_vertices},
               {"faces", r.hull_faces},
               {"parts", r.hull_parts}};
  j["medial_points"] = r.medial_points;
  j["medial_inside_test"] = r.medial_by_silhouettes ? "silhouettes" : "mesh";
  j["empty_silhouettes"] = r.empty_silhouettes;
  j["times_ms"] = {{"silhouettes", r.times.silhouettes_ms},
                   {"hull", r.times.hull_ms},
                   {"medial", r.times.medial_ms},
                   {"fit", r.times.fit_ms},
                   {"total", r.times.total_ms}};
  return j;
}

void NumberedName(char* buf, size_t n, const char* ext, int frame) {
  std::snprintf(buf, n, "%06d.%s", frame, ext);
}

}  // namespace

void TrackOptions::Check() const {
  silhouettes.Check();
  hull.Check();
  medial.Check();
  tracker.Check();
  SKELCAP_REQUIRE(height_m == 0.0 || (height_m > 0.5 && height_m < 2.5),
                  "track: height must be 0 (estimate) or in (0.5, 2.5) m, got " << height_m);
  SKELCAP_REQUIRE(height_frames >= 1, "track: height_frames must be >= 1, got " << height_frames);
  SKELCAP_REQUIRE(first_frame >= 0, "track: first frame must be >= 0, got " << first_frame);
  SKELCAP_REQUIRE(num_frames == -1 || num_frames >= 1,
                  "track: number of frames must be -1 (all) or >= 1, got " << num_frames);
  SKELCAP_REQUIRE(threads >= 1, "track: threads must be >= 1, got " << threads);
  SKELCAP_REQUIRE(segment_length_error >= 0.0 && segment_length_error <= 0.9,
                  "track: segment_length_error must be in [0, 0.9], got " << segment_length_error);
  SKELCAP_REQUIRE(segment_length_seed >= 0, "track: segment_length_seed must be >= 0, got " << segment_length_seed);
}

nlohmann::json TrackSummary::ToJson() const {
  nlohmann::json j;
  j["format"] = "skelcap-track-report";
  j["version"] = 1;
  j["frames"] = frames;
  j["frames_with_pose"] = frames_with_pose;
  j["lost_frames"] = lost_frames;
  j["reinitialized_frames"] = reinitialized_frames;
  j["flagged_frames"] = flagged_frames;
  nlohmann::json counts = nlohmann::json::object();
  for (int s = 0; s < static_cast<int>(status_counts.size()); ++s)
    counts[FrameStatusName(static_cast<FrameStatus>(s))] = status_counts[s];
  j["status_counts"] = counts;
  j["hull_failed_frames"] = hull_failed_frames;
  j["height_m"] = height_m;
  j["height_estimated"] = height_estimated;
  j["stage_times"] = {{"silhouettes", StatsJson(silhouettes)},
                      {"hull", StatsJson(hull)},
                      {"medial", StatsJson(medial)},
                      {"fit", StatsJson(fit)},
                      {"total", StatsJson(total)}};
  j["wall_s"] = wall_s;
  j["fps"] = fps;
  j["warnings"] = warnings;
  return j;
}

std::string TrackSummary::Report() const {
  char buf[512];
  std::string s;
  std::snprintf(buf, sizeof buf,
                "frames %d, with a pose %d, re-initialized %d, lost %d; height %.3f m%s\n", frames,
                frames_with_pose, reinitialized_frames, lost_frames, height_m,
                height_estimated ? " (estimated)" : "");
  s += buf;
  if (hull_failed_frames > 0) {
    std::snprintf(buf, sizeof buf,
                  "%d frames: the exact hull mesh failed its closed/manifold check; their medial "
                  "points were tested against the silhouettes\n",
                  hull_failed_frames);
    s += buf;
  }
  std::snprintf(buf, sizeof buf,
                "per frame (median / p95 ms): silhouettes %.2f / %.2f, hull %.2f / %.2f, medial "
                "%.2f / %.2f, fit %.2f / %.2f, total %.2f / %.2f\n",
                silhouettes.median_ms, silhouettes.p95_ms, hull.median_ms, hull.p95_ms,
                medial.median_ms, medial.p95_ms, fit.median_ms, fit.p95_ms, total.median_ms,
                total.p95_ms);
  s += buf;
  std::snprintf(buf, sizeof buf, "wall %.2f s, %.1f fps end to end\n", wall_s, fps);
  s += buf;
  return s;
}

TrackSummary TrackCapture(const std::filesystem::path& capture_dir,
                          const std::filesystem::path& out_dir, const TrackOptions& options,
                          const TrackProgress& progress) {
  options.Check();
  const auto wall0 = Clock::now();
  Capture capture = Capture::Open(capture_dir);
  const std::vector<Camera>& cameras = capture.cameras();
  SKELCAP_REQUIRE(cameras.size() >= 2, capture_dir.string() << ": the visual hull needs at least two cameras, the capture has "
                                                            << cameras.size());
  const int total_frames = capture.num_frames();
  SKELCAP_REQUIRE(options.first_frame < total_frames,
                  capture_dir.string() << ": first frame " << options.first_frame
                                       << " is past the last frame index " << total_frames - 1);
  const int end = options.num_frames < 0 ? total_frames
                                         : std::min(total_frames, options.first_frame + options.num_frames);
  const int n = end - options.first_frame;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  SKELCAP_REQUIRE(!ec && std::filesystem::is_directory(out_dir),
                  out_dir.string() << ": cannot create the output folder: " << ec.message());
  if (options.save_hulls) std::filesystem::create_directories(out_dir / "hulls");
  if (options.save_medial) std::filesystem::create_directories(out_dir / "medial");

  CaptureSilhouettes silhouettes(&capture, options.silhouettes);
  TrackSummary summary;

  // Body height: given, or the median top of the first frames' hulls.
  double height = options.height_m;
  if (height == 0.0) {
    std::vector<double> tops;
    FrameWork w;
    for (int f = options.first_frame; f < end && static_cast<int>(tops.size()) < options.height_frames; ++f) {
      ReadSilhouettes(&silhouettes, cameras, f, &w);
      const HullResult hull = ComputeVisualHull(cameras, w.silhouettes, options.hull);
      // A failed mesh still has exact vertices: its top is usable.
      if (hull.mesh.vertices.empty()) continue;
      double top = -1e300;
      for (const Vec3& v : hull.mesh.vertices) top = std::max(top, v.z());
      tops.push_back(top);
    }
    SKELCAP_REQUIRE(!tops.empty(), capture_dir.string()
                                       << ": cannot estimate the body height: no visual hull in the first "
                                       << options.height_frames << " frames; give the height (--height)");
    std::sort(tops.begin(), tops.end());
    height = tops[tops.size() / 2];
    summary.height_estimated = true;
    SKELCAP_REQUIRE(height > 0.5 && height < 2.5,
                    capture_dir.string() << ": the estimated body height " << height
                                         << " m is implausible (the hull top); give the height (--height)");
  }
  summary.height_m = height;
  const ModelSpec spec = PerturbSegmentLengths(
      options.model_file.empty() ? ModelSpec::Default() : ModelSpec::FromTomlFile(options.model_file),
      options.segment_length_error, static_cast<uint64_t>(options.segment_length_seed));
  const BodyModel model(spec, height);
  Tracker tracker(model, options.tracker);

  std::vector<FrameRecord> records;
  records.reserve(n);
  auto fit_frame = [&](FrameWork& w) {
    FrameRecord rec;
    rec.index = w.index;
    rec.frame_number = capture.FrameNumber(w.index);
    rec.hull_status = w.hull.status;
    rec.hull_message = w.hull.message;
    rec.hull_vertices = static_cast<int>(w.hull.mesh.vertices.size());
    rec.hull_faces = static_cast<int>(w.hull.mesh.faces.size());
    rec.hull_parts = w.hull.num_parts;
    rec.medial_points = static_cast<int>(w.medial.size());
    rec.medial_by_silhouettes = w.medial_by_silhouettes;
    rec.empty_silhouettes = w.empty_silhouettes;
    const auto t0 = Clock::now();
    rec.track = tracker.Step(w.medial.points);
    rec.times.fit_ms = MsSince(t0);
    rec.times.silhouettes_ms = w.silhouettes_ms;
    rec.times.hull_ms = w.hull_ms;
    rec.times.medial_ms = w.medial_ms;
    rec.times.total_ms = rec.times.silhouettes_ms + rec.times.hull_ms + rec.times.medial_ms + rec.times.fit_ms;
    char name[32];
    if (options.save_hulls && !w.hull.mesh.vertices.empty()) {
      NumberedName(name, sizeof name, "ply", rec.frame_number);
      WritePly(out_dir / "hulls" / name, w.hull.mesh);
    }
    if (options.save_medial) {
      NumberedName(name, sizeof name, "ply", rec.frame_number);
      WriteMedialPly(out_dir / "medial" / name, w.medial);
    }
    records.push_back(std::move(rec));
    if (progress) progress(static_cast<int>(records.size()), n, records.back());
  };

  if (options.threads == 1) {
    MedialAxisExtractor extractor(options.medial);
    FrameWork w;
    for (int f = options.first_frame; f < end; ++f) {
      ReadSilhouettes(&silhouettes, cameras, f, &w);
      ComputeGeometry(cameras, options, &extractor, &w);
      fit_frame(w);
    }
  } else {
    tbb::enumerable_thread_specific<std::unique_ptr<MedialAxisExtractor>> extractors;
    tbb::task_arena arena(options.threads);
    int next = options.first_frame;
    arena.execute([&] {
      tbb::parallel_pipeline(
          static_cast<size_t>(2 * options.threads),
          tbb::make_filter<void, std::shared_ptr<FrameWork>>(
              tbb::filter_mode::serial_in_order,
              [&](tbb::flow_control& fc) -> std::shared_ptr<FrameWork> {
                if (next >= end) {
                  fc.stop();
                  return nullptr;
                }
                auto w = std::make_shared<FrameWork>();
                ReadSilhouettes(&silhouettes, cameras, next++, w.get());
                return w;
              }) &
              tbb::make_filter<std::shared_ptr<FrameWork>, std::shared_ptr<FrameWork>>(
                  tbb::filter_mode::parallel,
                  [&](std::shared_ptr<FrameWork> w) {
                    auto& ex = extractors.local();
                    if (!ex) ex = std::make_unique<MedialAxisExtractor>(options.medial);
                    ComputeGeometry(cameras, options, ex.get(), w.get());
                    return w;
                  }) &
              tbb::make_filter<std::shared_ptr<FrameWork>, void>(
                  tbb::filter_mode::serial_in_order,
                  [&](std::shared_ptr<FrameWork> w) { fit_frame(*w); }));
    });
  }

  // Summary.
  std::vector<double> t_sil, t_hull, t_med, t_fit, t_total;
  JointTable joints;
  std::vector<std::optional<Pose>> poses;
  std::string jsonl;
  for (const FrameRecord& r : records) {
    ++summary.frames;
    ++summary.status_counts[static_cast<int>(r.track.status)];
    const FrameStatus s = r.track.status;
    if (s == FrameStatus::kSuspect || s == FrameStatus::kNoPoints) ++summary.lost_frames;
    if (s == FrameStatus::kReinitialized || s == FrameStatus::kLimbRecovered) ++summary.reinitialized_frames;
    if (s != FrameStatus::kTracked && !(s == FrameStatus::kInitialized && r.index == options.first_frame))
      summary.flagged_frames.push_back(r.frame_number);
    if (r.track.has_pose) ++summary.frames_with_pose;
    if (r.hull_status == HullStatus::kFailed) ++summary.hull_failed_frames;
    t_sil.push_back(r.times.silhouettes_ms);
    t_hull.push_back(r.times.hull_ms);
    t_med.push_back(r.times.medial_ms);
    t_fit.push_back(r.times.fit_ms);
    t_total.push_back(r.times.total_ms);
    JointTable::Row row;
    row.frame = r.frame_number;
    if (r.track.has_pose) row.joints = r.track.joints;
    joints.rows.push_back(row);
    poses.push_back(r.track.has_pose ? std::optional<Pose>(Pose::FromParams(r.track.params)) : std::nullopt);
    jsonl += FrameJson(r).dump();
    jsonl += '\n';
  }
  summary.silhouettes = Stats(t_sil);
  summary.hull = Stats(t_hull);
  summary.medial = Stats(t_med);
  summary.fit = Stats(t_fit);
  summary.total = Stats(t_total);
  summary.warnings = silhouettes.warnings();

  WriteJointTable(out_dir / "joints3d.csv", joints);
  WriteFileAtomic(out_dir / "poses.jsonl", jsonl);
  WriteTrc(out_dir / "motion.trc", joints, options.tracker.fps);
  if (summary.frames_with_pose > 0) {
    WriteFileAtomic(out_dir / "motion.bvh", FormatBvh(MotionFromPoses(model, poses, options.tracker.fps)));
  } else {
    summary.warnings.push_back("no frame has a pose: motion.bvh was not written");
  }
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  summary.fps = summary.wall_s > 0 ? summary.frames / summary.wall_s : 0.0;
  WriteFileAtomic(out_dir / "report.json", summary.ToJson().dump(2) + "\n");
  summary.records = std::move(records);
  return summary;
}

}  // namespace skelcap
