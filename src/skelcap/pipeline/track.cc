#include "skelcap/pipeline/track.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <type_traits>

#include "skelcap/body/model_perturbation.h"
#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/cpu_timer.h"
#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/capture.h"
#include "skelcap/hull/voxel_carving.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/silhouette_inside.h"
#include "skelcap/pipeline/export.h"
#include "skelcap/pipeline/track_config.h"

namespace skelcap {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of the calling thread, milliseconds.
double ThreadCpuMs() { return 1e3 * ThreadCpuSeconds(); }

// Everything computed for one frame before the fit.
struct FrameWork {
  int index = 0;
  std::vector<Silhouette> silhouettes;  // ideal pixels
  int empty_silhouettes = 0;
  int full_silhouettes = 0;
  int border_silhouettes = 0;
  double silhouettes_ms = 0.0;
  double silhouettes_cpu_ms = 0.0;
  HullResult hull;
  MedialPoints medial;
  MedialSummary medial_summary;
  double hull_ms = 0.0;
  double medial_ms = 0.0;
  double hull_cpu_ms = 0.0;
  double medial_cpu_ms = 0.0;
  bool medial_by_silhouettes = false;  // hull mesh failed: silhouette inside test
  SurfaceSampler sampler;
  std::vector<Vec3> surface_points;
};

// Frames read for the height estimate, in order: height_frames frames spread
// evenly over the first height_window_s seconds of [first_frame, end), then
// every other frame of the range in order (read only while hulls are empty);
// with no window, the range in order.
std::vector<int> HeightFrames(const TrackOptions& options, int end) {
  const int first = options.first_frame;
  std::vector<int> frames;
  if (end <= first) return frames;
  const int window = std::clamp(static_cast<int>(std::lround(options.height_window_s * options.tracker.fps)), 1,
                                end - first);
  const int k = std::min(options.height_frames, window);
  std::vector<char> taken(static_cast<size_t>(end - first), 0);
  if (options.height_window_s > 0.0) {
    for (int i = 0; i < k; ++i) {
      const int f = first + (k == 1 ? 0 : static_cast<int>(std::lround(double(i) * (window - 1) / (k - 1))));
      if (!taken[f - first]) frames.push_back(f);
      taken[f - first] = 1;
    }
  }
  for (int f = first; f < end; ++f)
    if (!taken[f - first]) frames.push_back(f);
  return frames;
}

void ReadSilhouettes(CaptureSilhouettes* source, const std::vector<Camera>& cameras, int f,
                     FrameWork* w) {
  const auto t0 = Clock::now();
  const double c0 = ThreadCpuMs();
  w->index = f;
  w->silhouettes.resize(cameras.size());
  w->empty_silhouettes = 0;
  w->full_silhouettes = 0;
  w->border_silhouettes = 0;
  SilhouetteResult r;
  for (size_t c = 0; c < cameras.size(); ++c) {
    source->Get(f, static_cast<int>(c), &r);
    if (r.empty()) ++w->empty_silhouettes;
    if (r.full()) ++w->full_silhouettes;
    if (r.touches_border && !r.full()) ++w->border_silhouettes;
    w->silhouettes[c] = UndistortSilhouette(r.silhouette, cameras[c]);
  }
  w->silhouettes_ms = MsSince(t0);
  w->silhouettes_cpu_ms = ThreadCpuMs() - c0;
}

// TrackOptions::height_*: the hull tops of the HeightFrames until
// height_frames hulls had vertices, and their height_percentile. *reads
// counts the silhouette reads (replayed on resume). *first_work (if not
// null) receives the silhouettes of the first frame of the range when they
// are read (else its index is left); *hulls (if not null) the meshes whose
// tops were taken.
double EstimateHeight(CaptureSilhouettes* silhouettes, const std::vector<Camera>& cameras,
                      const TrackOptions& options, int end, const std::filesystem::path& capture_dir, int* reads,
                      FrameWork* first_work = nullptr, std::vector<HullMesh>* hulls = nullptr) {
  std::vector<double> tops;
  FrameWork w;
  for (int f : HeightFrames(options, end)) {
    if (static_cast<int>(tops.size()) >= options.height_frames) break;
    ReadSilhouettes(silhouettes, cameras, f, &w);
    ++*reads;
    if (first_work && f == options.first_frame) {
      first_work->index = w.index;
      first_work->silhouettes = w.silhouettes;
    }
    const HullResult hull = ComputeVisualHull(cameras, w.silhouettes, options.hull);
    // A failed mesh still has exact vertices: its top is usable.
    if (hull.mesh.vertices.empty()) continue;
    double top = -1e300;
    for (const Vec3& v : hull.mesh.vertices) top = std::max(top, v.z());
    tops.push_back(top);
    if (hulls) hulls->push_back(hull.mesh);
  }
  SKELCAP_REQUIRE(!tops.empty(), capture_dir.string()
                                     << ": cannot estimate the body height: no visual hull in the first "
                                     << options.height_frames << " frames; give the height (--height)");
  std::sort(tops.begin(), tops.end());
  return tops[static_cast<size_t>(std::lround(options.height_percentile * static_cast<double>(tops.size() - 1)))];
}

void ComputeGeometry(const std::vector<Camera>& cameras, const TrackOptions& options,
                     MedialAxisExtractor* extractor, FrameWork* w) {
  auto t0 = Clock::now();
  double c0 = ThreadCpuMs();
  w->hull = ComputeVisualHull(cameras, w->silhouettes, options.hull);
  w->hull_ms = MsSince(t0);
  w->hull_cpu_ms = ThreadCpuMs() - c0;
  t0 = Clock::now();
  c0 = ThreadCpuMs();
  w->medial_summary = MedialSummary();  // a frame with no medial stage reports it not run
  // A closed hull, or a failed mesh's exact vertices with the silhouette
  // inside test (medial/hull_medial.h).
  const HullMedialResult hm = ExtractHullMedial(w->hull, cameras, w->silhouettes, extractor,
                                                &w->sampler, &w->surface_points, &w->medial);
  w->medial_by_silhouettes = hm.source == HullMedialSource::kSilhouettes;
  if (hm.source != HullMedialSource::kNone) {
    w->medial_summary = hm.summary;
  } else if (w->hull.status == HullStatus::kFailed && options.fallback_voxel_m > 0.0 &&
             !w->hull.box.IsEmpty()) {
    // The exact hull failed without a usable mesh: carve voxels of the same
    // silhouettes and use the centres of the boundary voxels (occupied with
    // an empty 6-neighbour) as surface points, about half a voxel inside the
    // true surface. The Voronoi centres are tested against the silhouettes.
    VoxelCarvingOptions vo;
    vo.box = w->hull.box;
    vo.voxel_size_m = options.fallback_voxel_m;
    const VoxelCarvingResult vox = CarveVoxels(cameras, w->silhouettes, vo);
    w->surface_points = BoundaryVoxelCentres(vox);
    if (w->surface_points.size() >= 4) {
      w->medial_by_silhouettes = true;
      w->hull.message += "; surface points from " + std::to_string(w->surface_points.size()) +
                         " boundary voxels of " + std::to_string(options.fallback_voxel_m) +
                         " m";
      const SilhouetteInsideTest inside(cameras, w->silhouettes);
      w->medial_summary = extractor->Extract(w->surface_points, inside, &w->medial);
    }
  }
  w->medial_ms = MsSince(t0);
  w->medial_cpu_ms = ThreadCpuMs() - c0;
}

// TrackOptions::height_from_pose: the height of the first frame's pose (w:
// its silhouettes) fitted on the model of the hull top's height `top`.
double HeightFromFirstPose(const std::vector<Camera>& cameras, const TrackOptions& options,
                           const ModelSpec& spec, double top, FrameWork* w, TrackSummary* summary) {
  MedialAxisExtractor extractor(options.medial);
  ComputeGeometry(cameras, options, &extractor, w);
  const BodyModel model(spec, top);
  Tracker probe(model, options.tracker);
  const TrackResult r = probe.Step(w->medial.points, w->medial.radius_m);
  if (!r.has_pose) return top;
  const Pose pose = Pose::FromParams(r.params);
  summary->height_pose_fraction = StandingExtentFraction(model, pose);
  const double height =
      std::clamp(StatureFromPose(model, pose, top), kMinBodyHeightM + 0.01, kMaxBodyHeightM - 0.01);
  if (std::abs(height / top - 1.0) <= options.height_from_pose_min_change) return top;  // standing
  summary->height_top_m = top;
  return height;
}

// TrackOptions::shoulders_from_hull: the factor of the model's bar (spec at
// `height`) that gives the measured one; 1 when nothing was measured or the
// two agree within min_change.
double ShouldersFactor(const ShoulderWidthResult& measured, const ModelSpec& spec, double height,
                       double min_change) {
  if (!measured.ok || measured.bar_m <= 0.0) return 1.0;
  const double factor = measured.bar_m / (spec.segments[kShoulders].length_fraction * height);
  if (factor <= 1.0 + min_change && factor >= 1.0 / (1.0 + min_change)) return 1.0;
  return factor;
}

// Groups of points far apart on the floor plane: the occupied cells of a
// cell_m grid over (x, y), 8-connected; a group counts when it holds at
// least min_fraction of the points. One person gives one group (a thin limb
// cut off by a gap holds few points); two people apart give two.
int CountPointGroups(const std::vector<Vec3>& points, double cell_m, double min_fraction) {
  if (points.empty()) return 0;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Vec3& p : points) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  if (x0 > x1) return 0;
  const int nx = std::min(2000, static_cast<int>((x1 - x0) / cell_m) + 1);
  const int ny = std::min(2000, static_cast<int>((y1 - y0) / cell_m) + 1);
  std::vector<int> count(static_cast<size_t>(nx) * ny, 0);
  for (const Vec3& p : points) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
    const int i = std::min(nx - 1, static_cast<int>((p.x() - x0) / cell_m));
    const int j = std::min(ny - 1, static_cast<int>((p.y() - y0) / cell_m));
    ++count[static_cast<size_t>(j) * nx + i];
  }
  std::vector<int> label(count.size(), -1);
  std::vector<int> stack;
  int groups = 0;
  for (size_t start = 0; start < count.size(); ++start) {
    if (count[start] == 0 || label[start] >= 0) continue;
    long long in_group = 0;
    stack.assign(1, static_cast<int>(start));
    label[start] = 0;
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      in_group += count[static_cast<size_t>(c)];
      const int ci = c % nx, cj = c / nx;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int i = ci + di, j = cj + dj;
          if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
          const size_t k = static_cast<size_t>(j) * nx + i;
          if (count[k] == 0 || label[k] >= 0) continue;
          label[k] = 0;
          stack.push_back(static_cast<int>(k));
        }
    }
    if (static_cast<double>(in_group) >= min_fraction * static_cast<double>(points.size())) ++groups;
  }
  return groups;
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

nlohmann::json StageStatsJson(const StageTimeStats& s) {
  return {{"silhouettes", StatsJson(s.silhouettes)},
          {"hull", StatsJson(s.hull)},
          {"medial", StatsJson(s.medial)},
          {"fit", StatsJson(s.fit)},
          {"total", StatsJson(s.total)}};
}

// One clock's per-frame stage times over a run, summarised at its end.
class StageSamples {
 public:
  void Reserve(int frames) {
    for (std::vector<double>& v : ms_) v.reserve(static_cast<size_t>(std::max(frames, 0)));
  }
  void Add(const StageTimes& t) {
    ms_[0].push_back(t.silhouettes_ms);
    ms_[1].push_back(t.hull_ms);
    ms_[2].push_back(t.medial_ms);
    ms_[3].push_back(t.fit_ms);
    ms_[4].push_back(t.total_ms);
  }
  StageTimeStats Summarise() const {
    return {Stats(ms_[0]), Stats(ms_[1]), Stats(ms_[2]), Stats(ms_[3]), Stats(ms_[4])};
  }

 private:
  std::array<std::vector<double>, 5> ms_;  // silhouettes, hull, medial, fit, total
};

nlohmann::json StageTimesJson(const StageTimes& t) {
  return {{"silhouettes", t.silhouettes_ms},
          {"hull", t.hull_ms},
          {"medial", t.medial_ms},
          {"fit", t.fit_ms},
          {"total", t.total_ms}};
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
               {"message", r.hull_message},
               {"vertices", r.hull_vertices},
               {"faces", r.hull_faces},
               {"parts", r.hull_parts}};
  j["medial_points"] = r.medial_points;
  j["surface_points"] = r.surface_points;
  j["small_parts"] = r.small_parts;
  j["point_groups"] = r.point_groups;
  j["medial_inside_test"] = r.medial_by_silhouettes ? "silhouettes" : "mesh";
  j["empty_silhouettes"] = r.empty_silhouettes;
  j["full_silhouettes"] = r.full_silhouettes;
  j["border_silhouettes"] = r.border_silhouettes;
  j["times_ms"] = StageTimesJson(r.times);
  j["cpu_ms"] = StageTimesJson(r.cpu_times);
  return j;
}

void NumberedName(char* buf, size_t n, const char* ext, int frame) {
  std::snprintf(buf, n, "%06d.%s", frame, ext);
}

// ---- Checkpoints (see track.h) -------------------------------------------

constexpr const char* kCheckpointFormat = "skelcap-track-checkpoint";
constexpr int kCheckpointVersion = 1;
constexpr const char* kCheckpointName = "checkpoint.json";
constexpr const char* kJournalName = ".poses.jsonl.partial";

// Doubles go through nlohmann::json, which prints the shortest text that
// reads back to the same double: the state round-trips exactly.
nlohmann::json PoseJson(const Pose& p) {
  const Mat3& r = p.world_from_body.rotation;
  const Vec3& t = p.world_from_body.translation;
  std::vector<double> rot(r.data(), r.data() + 9);
  return {{"rotation", rot},
          {"translation", {t.x(), t.y(), t.z()}},
          {"angles", std::vector<double>(p.angles.data(), p.angles.data() + kNumJointAngles)}};
}

double JsonDouble(const nlohmann::json& j) {
  // nlohmann writes NaN and infinities as null.
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

template <typename Vec>
void ReadVector(const nlohmann::json& j, Vec* out, size_t n, const char* what) {
  SKELCAP_REQUIRE(j.is_array() && j.size() == n, what << ": expected " << n << " numbers");
  for (size_t i = 0; i < n; ++i) (*out)[static_cast<Eigen::Index>(i)] = JsonDouble(j[i]);
}

// One value per limb chain under `key`, absent in checkpoints written before
// the field existed (then *out keeps its zeros).
template <typename T, size_t N>
void ReadOptionalChainArray(const nlohmann::json& j, const char* key, std::array<T, N>* out) {
  if (!j.contains(key)) return;
  const auto& w = j.at(key);
  SKELCAP_REQUIRE(w.is_array() && w.size() == N, key << ": expected " << N << " numbers");
  for (size_t c = 0; c < N; ++c) {
    if constexpr (std::is_floating_point_v<T>)
      (*out)[c] = JsonDouble(w[c]);
    else
      (*out)[c] = w[c].get<T>();
  }
}

Pose PoseFromJson(const nlohmann::json& j) {
  Pose p;
  const auto& rot = j.at("rotation");
  SKELCAP_REQUIRE(rot.is_array() && rot.size() == 9, "pose rotation: expected 9 numbers");
  for (int i = 0; i < 9; ++i) p.world_from_body.rotation.data()[i] = JsonDouble(rot[i]);
  ReadVector(j.at("translation"), &p.world_from_body.translation, 3, "pose translation");
  ReadVector(j.at("angles"), &p.angles, kNumJointAngles, "pose angles");
  return p;
}

nlohmann::json JointsJson(const JointPositions& joints) {
  nlohmann::json j = nlohmann::json::array();
  for (const Vec3& p : joints) j.push_back({p.x(), p.y(), p.z()});
  return j;
}

JointPositions JointsFromJson(const nlohmann::json& j) {
  SKELCAP_REQUIRE(j.is_array() && j.size() == static_cast<size_t>(kNumJoints),
                  "joints: expected " << kNumJoints << " points");
  JointPositions out{};
  for (int k = 0; k < kNumJoints; ++k) ReadVector(j[k], &out[k], 3, "joint");
  return out;
}

// The length adaptation's collected frames: per frame its points as
// [x, y, z] (an empty list once the adaptation has run).
nlohmann::json PointFramesJson(const std::vector<std::vector<Vec3>>& frames) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& points : frames) {
    nlohmann::json f = nlohmann::json::array();
    for (const Vec3& p : points) f.push_back({p.x(), p.y(), p.z()});
    j.push_back(std::move(f));
  }
  return j;
}

std::vector<double> DoublesFromJson(const nlohmann::json& j, const char* what) {
  SKELCAP_REQUIRE(j.is_array(), what << ": expected a list of numbers");
  std::vector<double> v;
  v.reserve(j.size());
  for (const auto& x : j) v.push_back(JsonDouble(x));
  return v;
}

std::vector<std::vector<Vec3>> PointFramesFromJson(const nlohmann::json& j) {
  std::vector<std::vector<Vec3>> frames;
  for (const auto& f : j) {
    SKELCAP_REQUIRE(f.is_array(), "expected a list of points per frame");
    std::vector<Vec3> points;
    points.reserve(f.size());
    for (const auto& p : f) {
      Vec3 x;
      ReadVector(p, &x, 3, "point");
      points.push_back(x);
    }
    frames.push_back(std::move(points));
  }
  return frames;
}

nlohmann::json StateJson(const TrackerState& st) {
  nlohmann::json adapt_poses = nlohmann::json::array();
  for (const Pose& p : st.adapt_poses) adapt_poses.push_back(PoseJson(p));
  return {{"frame", st.frame},
          {"initialized", st.initialized},
          {"last", PoseJson(st.last)},
          {"before_last", PoseJson(st.before_last)},
          {"have_before_last", st.have_before_last},
          {"last_good", st.last_good},
          {"frames_since_pose", st.frames_since_pose},
          {"last_joints", JointsJson(st.last_joints)},
          {"recent_log_likelihoods", st.recent_log_likelihoods},
          {"limb_wait", st.limb_wait},
          {"limb_failures", st.limb_failures},
          {"limb_weak_history", st.limb_weak_history},
          {"limb_patience_wait", st.limb_patience_wait},
          {"limb_failed_support", st.limb_failed_support},
          {"floor_offset_m", st.floor_offset_m},
          {"travel", st.travel},
          {"length_factors", st.length_factors},
          {"adapt_points", PointFramesJson(st.adapt_points)},
          {"adapt_poses", std::move(adapt_poses)},
          {"revise_open", st.revise_open},
          {"revise_due", st.revise_due},
          {"revise_points", PointFramesJson(st.revise_points)},
          {"revise_radii", st.revise_radii},
          {"revise_frames", st.revise_frames},
          {"revise_log_likelihoods", st.revise_log_likelihoods},
          {"rng", st.rng}};
}

TrackerState StateFromJson(const nlohmann::json& j) {
  TrackerState st;
  st.frame = j.at("frame").get<int>();
  st.initialized = j.at("initialized").get<bool>();
  st.last = PoseFromJson(j.at("last"));
  st.before_last = PoseFromJson(j.at("before_last"));
  st.have_before_last = j.at("have_before_last").get<bool>();
  st.last_good = j.at("last_good").get<bool>();
  st.frames_since_pose = j.at("frames_since_pose").get<int>();
  st.last_joints = JointsFromJson(j.at("last_joints"));
  for (const auto& v : j.at("recent_log_likelihoods")) st.recent_log_likelihoods.push_back(JsonDouble(v));
  st.rng = j.at("rng").get<std::string>();
  // Absent in checkpoints written before TrackerOptions::floor_from_top.
  if (j.contains("floor_offset_m")) st.floor_offset_m = JsonDouble(j.at("floor_offset_m"));
  // Absent in checkpoints written before TrackerOptions::backwards_window_s.
  if (j.contains("travel")) {
    for (const auto& t : j.at("travel")) {
      SKELCAP_REQUIRE(t.is_array() && t.size() == 4, "travel: expected 4 numbers per frame");
      st.travel.push_back({JsonDouble(t[0]), JsonDouble(t[1]), JsonDouble(t[2]), JsonDouble(t[3])});
    }
  }
  // Absent in checkpoints written before TrackerOptions::adapt_lengths was
  // checkpointed (then the starting model, nothing collected).
  if (j.contains("length_factors")) {
    for (const auto& v : j.at("length_factors")) st.length_factors.push_back(JsonDouble(v));
  }
  if (j.contains("adapt_points")) st.adapt_points = PointFramesFromJson(j.at("adapt_points"));
  // Absent before TrackerOptions::revise_start (then nothing to revise).
  if (j.contains("revise_open")) st.revise_open = j.at("revise_open").get<bool>();
  if (j.contains("revise_due")) st.revise_due = j.at("revise_due").get<bool>();
  if (j.contains("revise_points")) st.revise_points = PointFramesFromJson(j.at("revise_points"));
  if (j.contains("revise_radii")) {
    for (const auto& f : j.at("revise_radii"))
      st.revise_radii.push_back(DoublesFromJson(f, "revise_radii (per frame)"));
  }
  if (j.contains("revise_frames")) {
    for (const auto& v : j.at("revise_frames")) st.revise_frames.push_back(v.get<int>());
  }
  if (j.contains("revise_log_likelihoods"))
    st.revise_log_likelihoods = DoublesFromJson(j.at("revise_log_likelihoods"), "revise_log_likelihoods");
  if (j.contains("adapt_poses")) {
    for (const auto& p : j.at("adapt_poses")) st.adapt_poses.push_back(PoseFromJson(p));
  }
  // Absent in checkpoints written before the back-off (limb_wait,
  // limb_failures) and before TrackerOptions::limb_patience_frames.
  ReadOptionalChainArray(j, "limb_wait", &st.limb_wait);
  ReadOptionalChainArray(j, "limb_failures", &st.limb_failures);
  ReadOptionalChainArray(j, "limb_weak_history", &st.limb_weak_history);
  ReadOptionalChainArray(j, "limb_patience_wait", &st.limb_patience_wait);
  ReadOptionalChainArray(j, "limb_failed_support", &st.limb_failed_support);
  return st;
}

// The options that decide the results, as TOML text: all but the thread
// count and the checkpoint/resume controls.
std::string OptionsFingerprint(TrackOptions o) {
  o.threads = 1;
  o.checkpoint_every = 1;
  o.resume = false;
  o.stop_after_frames = -1;
  std::string out;
  std::istringstream in(TrackConfigToml(o));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') out += line + "\n";
  return out;
}

// The first line that differs between two fingerprints ("" when equal).
std::string FirstDifference(const std::string& was, const std::string& now) {
  std::istringstream a(was), b(now);
  std::string la, lb, section;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(a, la));
    const bool gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "";
    if (ga && !la.empty() && la[0] == '[') section = la;
    if (!ga || !gb || la != lb)
      return section + " '" + (ga ? la : "(nothing)") + "' was given, now '" + (gb ? lb : "(nothing)") + "'";
  }
}

template <typename Enum>
Enum EnumFromName(const std::string& name, const char* (*to_name)(Enum), int count, const char* what) {
  for (int i = 0; i < count; ++i)
    if (name == to_name(static_cast<Enum>(i))) return static_cast<Enum>(i);
  SKELCAP_THROW(what << " '" << name << "' is unknown");
}

StageTimes StageTimesFromJson(const nlohmann::json& t) {
  StageTimes s;
  s.silhouettes_ms = JsonDouble(t.at("silhouettes"));
  s.hull_ms = JsonDouble(t.at("hull"));
  s.medial_ms = JsonDouble(t.at("medial"));
  s.fit_ms = JsonDouble(t.at("fit"));
  s.total_ms = JsonDouble(t.at("total"));
  return s;
}

// A poses.jsonl line back into a FrameRecord (the fields it holds).
FrameRecord RecordFromJson(const nlohmann::json& j) {
  FrameRecord r;
  r.frame_number = j.at("frame").get<int>();
  r.index = j.at("index").get<int>();
  r.track.frame = r.index;
  r.track.status = EnumFromName<FrameStatus>(j.at("status").get<std::string>(), FrameStatusName, 7, "status");
  r.track.message = j.at("message").get<std::string>();
  r.track.has_pose = j.at("has_pose").get<bool>();
  if (r.track.has_pose) {
    ReadVector(j.at("params"), &r.track.params, kNumPoseParams, "params");
    const auto& joints = j.at("joints");
    for (int k = 0; k < kNumJoints; ++k) ReadVector(joints.at(kJointNames[k]), &r.track.joints[k], 3, "joint");
  }
  const auto& fit = j.at("fit");
  r.track.fit.status =
      EnumFromName<FitSummary::Status>(fit.at("status").get<std::string>(), FitStatusName, 5, "fit status");
  r.track.fit.num_points = fit.at("points").get<int>();
  r.track.fit.em_iterations = fit.at("em_iterations").get<int>();
  r.track.fit.lm_iterations = fit.at("lm_iterations").get<int>();
  r.track.fit.final_cost = JsonDouble(fit.at("cost"));
  r.track.fit.log_likelihood = JsonDouble(fit.at("log_likelihood"));
  const auto& hull = j.at("hull");
  r.hull_status = EnumFromName<HullStatus>(hull.at("status").get<std::string>(), HullStatusName, 5, "hull status");
  r.hull_message = hull.at("message").get<std::string>();
  r.hull_vertices = hull.at("vertices").get<int>();
  r.hull_faces = hull.at("faces").get<int>();
  r.hull_parts = hull.at("parts").get<int>();
  r.medial_points = j.at("medial_points").get<int>();
  r.point_groups = j.at("point_groups").get<int>();
  r.medial_by_silhouettes = j.at("medial_inside_test").get<std::string>() == "silhouettes";
  r.empty_silhouettes = j.at("empty_silhouettes").get<int>();
  r.full_silhouettes = j.at("full_silhouettes").get<int>();
  r.border_silhouettes = j.at("border_silhouettes").get<int>();
  r.times = StageTimesFromJson(j.at("times_ms"));
  // Absent in journals written before the CPU times and the surface count.
  if (j.contains("cpu_ms")) r.cpu_times = StageTimesFromJson(j.at("cpu_ms"));
  if (j.contains("surface_points")) r.surface_points = j.at("surface_points").get<int>();
  if (j.contains("small_parts")) r.small_parts = j.at("small_parts").get<int>();
  return r;
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  SKELCAP_REQUIRE(in.good(), p.string() << ": cannot read the file");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The journal: poses.jsonl lines appended and flushed frame by frame.
class Journal {
 public:
  Journal(const std::filesystem::path& path, bool append) : path_(path) {
    f_ = std::fopen(path.string().c_str(), append ? "ab" : "wb");
    SKELCAP_REQUIRE(f_ != nullptr, path.string() << ": cannot open the journal for writing");
    std::fseek(f_, 0, SEEK_END);
    bytes_ = std::ftell(f_);
  }
  ~Journal() {
    if (f_) std::fclose(f_);
  }
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  void Append(const std::string& line) {
    SKELCAP_REQUIRE(std::fwrite(line.data(), 1, line.size(), f_) == line.size() && std::fflush(f_) == 0,
                    path_.string() << ": cannot write the journal (disk full?)");
    bytes_ += static_cast<long>(line.size());
  }
  // Makes everything appended so far durable.
  void Sync() {
    SKELCAP_REQUIRE(std::fflush(f_) == 0 && ::fsync(fileno(f_)) == 0,
                    path_.string() << ": cannot sync the journal");
  }
  void Close() {
    Sync();
    SKELCAP_REQUIRE(std::fclose(f_) == 0, path_.string() << ": cannot close the journal");
    f_ = nullptr;
  }
  long bytes() const { return bytes_; }

 private:
  std::filesystem::path path_;
  std::FILE* f_ = nullptr;
  long bytes_ = 0;
};

// A rename made durable (fsync of the folder).
void DurableRename(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  SKELCAP_REQUIRE(!ec, to.string() << ": cannot rename " << from.string() << ": " << ec.message());
  const int fd = ::open(to.parent_path().empty() ? "." : to.parent_path().c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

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
  j["input_flagged_frames"] = input_flagged_frames;
  j["height_m"] = height_m;
  j["height_estimated"] = height_estimated;
  j["height_top_m"] = height_top_m;
  j["height_pose_fraction"] = height_pose_fraction;
  j["shoulder_breadth_m"] = shoulder_breadth_m;
  j["shoulder_bar_m"] = shoulder_bar_m;
  j["shoulders_factor"] = shoulders_factor;
  j["stage_times"] = StageStatsJson(wall);
  j["stage_cpu_times"] = StageStatsJson(cpu);
  j["wall_s"] = wall_s;
  j["fps"] = fps;
  j["warnings"] = warnings;
  j["resumed_from"] = resumed_from;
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
  if (height_top_m > 0.0) {
    std::snprintf(buf, sizeof buf,
                  "height from the first pose: the hull top says %.3f m, the first pose reaches %.2f of "
                  "standing\n",
                  height_top_m, height_pose_fraction);
    s += buf;
  }
  if (shoulder_breadth_m > 0.0) {
    std::snprintf(buf, sizeof buf, "shoulders from the hull: breadth %.3f m, bar %.3f m; the model's bar %s %.3f\n",
                  shoulder_breadth_m, shoulder_bar_m, shoulders_factor == 1.0 ? "kept," : "scaled by",
                  shoulders_factor);
    s += buf;
  }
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
                wall.silhouettes.median_ms, wall.silhouettes.p95_ms, wall.hull.median_ms,
                wall.hull.p95_ms, wall.medial.median_ms, wall.medial.p95_ms, wall.fit.median_ms,
                wall.fit.p95_ms, wall.total.median_ms, wall.total.p95_ms);
  s += buf;
  std::snprintf(buf, sizeof buf,
                "thread CPU per frame (median ms): silhouettes %.2f, hull %.2f, medial %.2f, fit "
                "%.2f, total %.2f\n",
                cpu.silhouettes.median_ms, cpu.hull.median_ms, cpu.medial.median_ms,
                cpu.fit.median_ms, cpu.total.median_ms);
  s += buf;
  std::snprintf(buf, sizeof buf, "wall %.2f s, %.1f fps end to end\n", wall_s, fps);
  s += buf;
  return s;
}

namespace {

// End (exclusive) of the frame range to track; checks the cameras and the
// first frame against the capture.
int RangeEnd(const std::filesystem::path& capture_dir, const Capture& capture, const TrackOptions& options) {
  SKELCAP_REQUIRE(capture.cameras().size() >= 2, capture_dir.string()
                                                     << ": the visual hull needs at least two cameras, the capture has "
                                                     << capture.cameras().size());
  const int total_frames = capture.num_frames();
  SKELCAP_REQUIRE(options.first_frame < total_frames,
                  capture_dir.string() << ": first frame " << options.first_frame
                                       << " is past the last frame index " << total_frames - 1);
  return options.num_frames < 0 ? total_frames : std::min(total_frames, options.first_frame + options.num_frames);
}

}  // namespace

double EstimateCaptureHeight(const std::filesystem::path& capture_dir, const TrackOptions& options) {
  options.Check();
  Capture capture = Capture::Open(capture_dir);
  const int end = RangeEnd(capture_dir, capture, options);
  CaptureSilhouettes silhouettes(&capture, options.silhouettes);
  int reads = 0;
  return EstimateHeight(&silhouettes, capture.cameras(), options, end, capture_dir, &reads);
}

TrackSummary TrackCapture(const std::filesystem::path& capture_dir,
                          const std::filesystem::path& out_dir, const TrackOptions& options,
                          const TrackProgress& progress) {
  namespace fs = std::filesystem;
  options.Check();
  const auto wall0 = Clock::now();
  Capture capture = Capture::Open(capture_dir);
  const std::vector<Camera>& cameras = capture.cameras();
  const int end = RangeEnd(capture_dir, capture, options);
  const int n = end - options.first_frame;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  SKELCAP_REQUIRE(!ec && fs::is_directory(out_dir),
                  out_dir.string() << ": cannot create the output folder: " << ec.message());
  if (options.save_hulls) fs::create_directories(out_dir / "hulls");
  if (options.save_medial) fs::create_directories(out_dir / "medial");
  const fs::path checkpoint_path = out_dir / kCheckpointName;
  const fs::path journal_path = out_dir / kJournalName;
  const std::string fingerprint = OptionsFingerprint(options);
  const std::string capture_text = fs::absolute(capture_dir).lexically_normal().string();

  CaptureSilhouettes silhouettes(&capture, options.silhouettes);
  TrackSummary summary;
  // Frames in the journal. Nothing per frame is kept in memory: the summary
  // and the exports are made from the journal at the end (constant memory on
  // long runs).
  int frames_done = 0;

  ModelSpec spec = PerturbSegmentLengths(
      options.model_file.empty() ? ModelSpec::Default() : ModelSpec::FromTomlFile(options.model_file),
      options.segment_length_error, static_cast<uint64_t>(options.segment_length_seed));

  // A resumed run: the checkpoint, the journal cut back to it.
  std::optional<TrackerState> restored;
  int start = options.first_frame;
  int height_reads = 0;  // silhouette reads of the height estimate (replayed on resume)
  double height = options.height_m;
  if (options.resume) {
    SKELCAP_REQUIRE(fs::is_regular_file(checkpoint_path),
                    checkpoint_path.string() << ": no checkpoint to resume from"
                                             << (fs::exists(out_dir / "report.json")
                                                     ? " (report.json exists: the run finished)"
                                                     : ""));
    nlohmann::json ck;
    try {
      ck = nlohmann::json::parse(Slurp(checkpoint_path));
    } catch (const nlohmann::json::exception& e) {
      SKELCAP_THROW(checkpoint_path.string() << ": not a valid checkpoint: " << e.what());
    }
    try {
      SKELCAP_REQUIRE(ck.is_object() && ck.value("format", "") == kCheckpointFormat &&
                          ck.value("version", 0) == kCheckpointVersion,
                      checkpoint_path.string() << ": not a " << kCheckpointFormat << " v" << kCheckpointVersion
                                               << " file");
      SKELCAP_REQUIRE(ck.at("capture").get<std::string>() == capture_text,
                      checkpoint_path.string() << ": the interrupted run tracked the capture "
                                               << ck.at("capture").get<std::string>() << ", not "
                                               << capture_text);
      const std::string diff = FirstDifference(ck.at("options").get<std::string>(), fingerprint);
      SKELCAP_REQUIRE(diff.empty(), checkpoint_path.string()
                                        << ": the interrupted run had other options: " << diff
                                        << " (resume with the same options; only threads may change)");
      SKELCAP_REQUIRE(ck.at("end").get<int>() == end && ck.at("first_frame").get<int>() == options.first_frame,
                      checkpoint_path.string() << ": the interrupted run tracked other frames");
      start = ck.at("next").get<int>();
      SKELCAP_REQUIRE(start >= options.first_frame && start <= end,
                      checkpoint_path.string() << ": next frame " << start << " outside the run");
      height = ck.at("height_m").get<double>();
      summary.height_estimated = ck.at("height_estimated").get<bool>();
      height_reads = ck.at("height_reads").get<int>();
      summary.height_top_m = ck.value("height_top_m", 0.0);
      summary.height_pose_fraction = ck.value("height_pose_fraction", 0.0);
      summary.shoulder_breadth_m = ck.value("shoulder_breadth_m", 0.0);
      summary.shoulder_bar_m = ck.value("shoulder_bar_m", 0.0);
      summary.shoulders_factor = ck.value("shoulders_factor", 1.0);
      restored = StateFromJson(ck.at("tracker"));
      const long bytes = ck.at("journal_bytes").get<long>();
      // Killed after the journal became poses.jsonl: take it back.
      if (!fs::exists(journal_path) && fs::exists(out_dir / "poses.jsonl"))
        fs::rename(out_dir / "poses.jsonl", journal_path);
      SKELCAP_REQUIRE(fs::is_regular_file(journal_path) && static_cast<long>(fs::file_size(journal_path)) >= bytes,
                      journal_path.string() << ": the journal is missing or shorter than the checkpoint's "
                                            << bytes << " bytes");
      fs::resize_file(journal_path, static_cast<uintmax_t>(bytes));
    } catch (const nlohmann::json::exception& e) {
      SKELCAP_THROW(checkpoint_path.string() << ": not a valid checkpoint: " << e.what());
    }
    // Check the kept frames (they are read again at the end, for the exports).
    std::ifstream journal(journal_path, std::ios::binary);
    SKELCAP_REQUIRE(journal.good(), journal_path.string() << ": cannot read the journal");
    int line_no = 0;
    for (std::string line; std::getline(journal, line);) {
      ++line_no;
      try {
        RecordFromJson(nlohmann::json::parse(line));
      } catch (const std::exception& e) {
        SKELCAP_THROW(journal_path.string() << ": line " << line_no << ": " << e.what());
      }
    }
    SKELCAP_REQUIRE(line_no == start - options.first_frame,
                    journal_path.string() << ": " << line_no << " frames, the checkpoint says "
                                          << start - options.first_frame);
    frames_done = line_no;
    summary.resumed_from = start;
  } else {
    if (fs::exists(checkpoint_path))
      summary.warnings.push_back("discarded the checkpoint of an interrupted run in " + out_dir.string() +
                                 " (track --resume continues such a run)");
    fs::remove(checkpoint_path, ec);
    // Body height: given, or a percentile of the hull tops of frames spread
    // over the first seconds.
    if (height == 0.0) {
      FrameWork first_work;
      first_work.index = -1;
      std::vector<HullMesh> hulls;
      height = EstimateHeight(&silhouettes, cameras, options, end, capture_dir, &height_reads,
                              options.height_from_pose ? &first_work : nullptr,
                              options.shoulders_from_hull ? &hulls : nullptr);
      summary.height_estimated = true;
      SKELCAP_REQUIRE(IsPlausibleBodyHeight(height),
                      capture_dir.string() << ": the estimated body height " << height
                                           << " m is implausible (the hull top); give the height (--height)");
      const double top = height;
      if (first_work.index == options.first_frame)
        height = HeightFromFirstPose(cameras, options, spec, height, &first_work, &summary);
      // The cutting planes are fractions of a standing height: a start the
      // first pose found not standing (height_top_m set) is not measured.
      if (options.shoulders_from_hull && summary.height_top_m == 0.0) {
        const ShoulderWidthResult sw = MeasureShoulderWidth(hulls, top, options.shoulder_width);
        if (sw.ok) {
          summary.shoulder_breadth_m = sw.breadth;
          summary.shoulder_bar_m = sw.bar_m;
        }
        const double factor = ShouldersFactor(sw, spec, height, options.shoulders_from_hull_min_change);
        summary.shoulders_factor = factor;
      }
    }
  }
  spec.segments[kShoulders].length_fraction *= summary.shoulders_factor;
  summary.height_m = height;
  const BodyModel model(spec, height);
  Tracker tracker(model, options.tracker);
  if (restored) {
    tracker.Restore(*restored);
    // Computed silhouettes adapt their background frame after frame: replay
    // the reads of the interrupted run so that the model is the same.
    if (!silhouettes.reads_masks()) {
      FrameWork w;
      const std::vector<int> height_frames = HeightFrames(options, end);
      for (int i = 0; i < height_reads && i < static_cast<int>(height_frames.size()); ++i)
        ReadSilhouettes(&silhouettes, cameras, height_frames[i], &w);
      for (int f = options.first_frame; f < start; ++f) ReadSilhouettes(&silhouettes, cameras, f, &w);
    }
  }

  Journal journal(journal_path, options.resume);
  auto write_checkpoint = [&](int next) {
    journal.Sync();
    nlohmann::json ck;
    ck["format"] = kCheckpointFormat;
    ck["version"] = kCheckpointVersion;
    ck["capture"] = capture_text;
    ck["first_frame"] = options.first_frame;
    ck["end"] = end;
    ck["next"] = next;
    ck["height_m"] = height;
    ck["height_estimated"] = summary.height_estimated;
    ck["height_reads"] = height_reads;
    ck["height_top_m"] = summary.height_top_m;
    ck["height_pose_fraction"] = summary.height_pose_fraction;
    ck["shoulder_breadth_m"] = summary.shoulder_breadth_m;
    ck["shoulder_bar_m"] = summary.shoulder_bar_m;
    ck["shoulders_factor"] = summary.shoulders_factor;
    ck["journal_bytes"] = journal.bytes();
    ck["tracker"] = StateJson(tracker.state());
    ck["options"] = fingerprint;
    WriteFileAtomic(checkpoint_path, ck.dump(1) + "\n");
  };
  if (!options.resume) write_checkpoint(start);

  const int stop = options.stop_after_frames < 0 ? end : std::min(end, start + options.stop_after_frames);
  int since_checkpoint = 0;
  std::vector<FrameRecord> held;  // revisable results (TrackerOptions::revise_start)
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
    rec.surface_points = w.medial_summary.num_surface_points;
    rec.small_parts = w.medial_summary.small_parts.small_parts;
    rec.point_groups = CountPointGroups(w.medial.points, options.group_cell_m, options.group_min_fraction);
    rec.medial_by_silhouettes = w.medial_by_silhouettes;
    rec.empty_silhouettes = w.empty_silhouettes;
    rec.full_silhouettes = w.full_silhouettes;
    rec.border_silhouettes = w.border_silhouettes;
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    rec.track = tracker.Step(w.medial.points, w.medial.radius_m);
    rec.times.fit_ms = MsSince(t0);
    rec.cpu_times.fit_ms = ThreadCpuMs() - c0;
    rec.cpu_times.silhouettes_ms = w.silhouettes_cpu_ms;
    rec.cpu_times.hull_ms = w.hull_cpu_ms;
    rec.cpu_times.medial_ms = w.medial_cpu_ms;
    rec.cpu_times.total_ms = rec.cpu_times.silhouettes_ms + rec.cpu_times.hull_ms +
                             rec.cpu_times.medial_ms + rec.cpu_times.fit_ms;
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
    // Results the tracker may still revise (TrackerOptions::revise_start)
    // wait here: no journal line and no checkpoint until they are final, so
    // that a resumed run starts before them. A run that stops early drops
    // them (its checkpoint is older); the end of the capture writes them.
    for (const TrackResult::Revision& r : rec.track.revised) {
      for (FrameRecord& h : held) {
        if (h.track.frame == r.frame) ReviseResult(r, rec.track.frame, &h.track);
      }
    }
    rec.track.revised.clear();
    held.push_back(std::move(rec));
    if (held.back().track.revisable && w.index + 1 < end) {
      if (w.index + 1 == stop) held.clear();
      return;
    }
    // The tracker's state is the last frame's: one checkpoint after them all.
    for (FrameRecord& h : held) journal.Append(FrameJson(h).dump() + "\n");
    since_checkpoint += static_cast<int>(held.size());
    if (since_checkpoint >= options.checkpoint_every || w.index + 1 == stop) {
      write_checkpoint(w.index + 1);
      since_checkpoint = 0;
    }
    for (FrameRecord& h : held) {
      ++frames_done;
      if (progress) progress(frames_done, n, h);
    }
    held.clear();
  };

  if (options.threads == 1) {
    MedialAxisExtractor extractor(options.medial);
    FrameWork w;
    for (int f = start; f < stop; ++f) {
      ReadSilhouettes(&silhouettes, cameras, f, &w);
      ComputeGeometry(cameras, options, &extractor, &w);
      fit_frame(w);
    }
  } else if (start < stop) {
    tbb::enumerable_thread_specific<std::unique_ptr<MedialAxisExtractor>> extractors;
    tbb::task_arena arena(options.threads);
    int next = start;
    arena.execute([&] {
      tbb::parallel_pipeline(
          static_cast<size_t>(2 * options.threads),
          tbb::make_filter<void, std::shared_ptr<FrameWork>>(
              tbb::filter_mode::serial_in_order,
              [&](tbb::flow_control& fc) -> std::shared_ptr<FrameWork> {
                if (next >= stop) {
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

  summary.complete = stop == end;
  for (const std::string& w : silhouettes.warnings()) summary.warnings.push_back(w);
  if (summary.complete) journal.Close();

  // Summary and exports, streamed from the journal: one frame at a time, so
  // that memory does not grow with the length of the run (the timings, 40
  // bytes a frame, are kept for their medians). Frames tracked before a
  // resume come from the journal too; the journal's numbers read back to
  // the same doubles, so a resumed run writes the same bytes.
  std::optional<JointTableWriter> joints_out;
  std::optional<TrcWriter> trc_out;
  std::optional<BvhExportWriter> bvh_out;
  if (summary.complete) {
    joints_out.emplace(out_dir / "joints3d.csv");
    trc_out.emplace(out_dir / "motion.trc", options.tracker.fps, frames_done,
                    frames_done > 0 ? capture.FrameNumber(options.first_frame) : 0);
    if (frames_done > 0) bvh_out.emplace(out_dir / "motion.bvh", model, options.tracker.fps, frames_done);
  }
  StageSamples wall_samples, cpu_samples;
  wall_samples.Reserve(frames_done);
  cpu_samples.Reserve(frames_done);
  {
    std::ifstream journal_in(journal_path, std::ios::binary);
    SKELCAP_REQUIRE(journal_in.good(), journal_path.string() << ": cannot read the journal");
    int line_no = 0;
    for (std::string line; std::getline(journal_in, line);) {
      ++line_no;
      FrameRecord r;
      try {
        r = RecordFromJson(nlohmann::json::parse(line));
      } catch (const std::exception& e) {
        SKELCAP_THROW(journal_path.string() << ": line " << line_no << ": " << e.what());
      }
      ++summary.frames;
      ++summary.status_counts[static_cast<int>(r.track.status)];
      const FrameStatus s = r.track.status;
      if (s == FrameStatus::kSuspect || s == FrameStatus::kNoPoints) ++summary.lost_frames;
      if (s == FrameStatus::kReinitialized || s == FrameStatus::kLimbRecovered) ++summary.reinitialized_frames;
      if (s != FrameStatus::kTracked && !(s == FrameStatus::kInitialized && r.index == options.first_frame))
        summary.flagged_frames.push_back(r.frame_number);
      if (r.track.has_pose) ++summary.frames_with_pose;
      if (r.hull_status == HullStatus::kFailed) ++summary.hull_failed_frames;
      if (r.empty_silhouettes > 0 || r.full_silhouettes > 0 || r.border_silhouettes > 0 ||
          r.point_groups > 1)
        summary.input_flagged_frames.push_back(r.frame_number);
      wall_samples.Add(r.times);
      cpu_samples.Add(r.cpu_times);
      if (summary.complete) {
        JointTable::Row row;
        row.frame = r.frame_number;
        if (r.track.has_pose) row.joints = r.track.joints;
        joints_out->Add(row);
        trc_out->Add(row);
        if (bvh_out) bvh_out->Add(r.track.has_pose ? std::optional<Pose>(Pose::FromParams(r.track.params)) : std::nullopt);
      }
      if (options.keep_records) summary.records.push_back(std::move(r));
    }
    SKELCAP_REQUIRE(line_no == frames_done, journal_path.string() << ": " << line_no << " frames, "
                                                                  << frames_done << " were tracked");
  }
  summary.wall = wall_samples.Summarise();
  summary.cpu = cpu_samples.Summarise();
  if (!summary.complete) {
    summary.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
    return summary;
  }

  // Final outputs, each atomic; poses.jsonl is the journal renamed. The
  // checkpoint goes last: a kill before that leaves a resumable run.
  joints_out->Commit();
  trc_out->Commit();
  if (summary.frames_with_pose > 0) {
    bvh_out->Commit();
  } else {
    bvh_out.reset();  // its temporary is removed
    fs::remove(out_dir / "motion.bvh", ec);
    summary.warnings.push_back("no frame has a pose: motion.bvh was not written");
  }
  DurableRename(journal_path, out_dir / "poses.jsonl");
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  summary.fps = summary.wall_s > 0 ? summary.frames / summary.wall_s : 0.0;
  WriteFileAtomic(out_dir / "report.json", summary.ToJson().dump(2) + "\n");
  fs::remove(checkpoint_path, ec);
  return summary;
}

}  // namespace skelcap
