// `skelcap track`: the whole pipeline on a capture folder (issue 8).
//
// Per frame: the silhouette of every camera (read from mask/ or computed from
// the colour frames, silhouette/), undistorted to ideal pixels, the exact
// visual hull (hull/), its medial-axis points (medial/), and the skeletal fit
// and tracking (fit/). Frames are processed in order; with threads > 1 the
// silhouettes, hulls and medial points of later frames are computed while the
// current frame is fitted. Every stage is deterministic and the fit consumes
// frames in order, so the results do not depend on the thread count.
//
// Outputs in the output folder (docs/FORMATS.md), each written atomically:
//   joints3d.csv   the 15-joint table (frames without an estimate are empty)
//   motion.bvh     the skeleton animation (pipeline/export.h)
//   motion.trc     OpenSim markers, y up
//   poses.jsonl    one JSON object per frame: parameters, joints, status,
//                  cost, log-likelihood, per-stage timings
//   report.json    frames, statuses, lost/re-initialized frames, per-stage
//                  time (median, p95), end-to-end fps
//   hulls/NNNNNN.ply, medial/NNNNNN.ply   with save_hulls / save_medial (a
//                  hull that failed its closed/manifold check is written too,
//                  for inspection; poses.jsonl says which)
//
// Nothing lost (docs/ROBUSTNESS.md). While the run goes, every frame's
// poses.jsonl line is appended to the journal `.poses.jsonl.partial` (flushed
// per frame), and every checkpoint_every frames the journal is synced and
// `checkpoint.json` (format "skelcap-track-checkpoint" v1: the options, the
// frame range, the next frame, the height, the journal length and the
// tracker's state, fit/tracker.h TrackerState) is replaced atomically. At the
// end the journal becomes poses.jsonl (rename), the other outputs are
// written atomically from it, and the checkpoint is removed. A run killed at
// any moment leaves the journal and a checkpoint; `resume` continues from the
// checkpoint (the journal is cut back to the checkpointed length, the frames
// after it are tracked again) and ends with the same joints3d.csv,
// motion.bvh, motion.trc and poses.jsonl as an uninterrupted run (poses.jsonl
// up to the "times_ms" of each line; report.json differs in its timings).
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "skelcap/fit/tracker.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/pipeline/shoulder_width.h"
#include "skelcap/silhouette/capture_silhouettes.h"

namespace skelcap {

struct TrackOptions {
  CaptureSilhouetteOptions silhouettes;
  // Tracking's hull is EPVH, with the medial stage leaving out the hull's
  // small parts (MedialOptions::drop_small_parts); the library's defaults
  // (HullOptions: face by face, the complete exact hull, as `skelcap hull`
  // and `skelcap medial` compute it; MedialOptions: every part) are not
  // changed. EPVH leaves out the hull parts without viewing edges; every one
  // of them on the bench's walk (207 on 147 of 414 frames), kick (85 on 54 of
  // 129) and the real capture (417 on 303 of 426) is small, so with both
  // defaults the medial points, and the tracking, are byte-identical to face
  // by face's with the small parts left out, at about half the hull's CPU
  // (docs/results/hull.md, session 13). `hull.method = "face_by_face"`
  // gives the same tracking; `medial.drop_small_parts = false` with it, the
  // tracking of sessions 1-12.
  HullOptions hull = [] {
    HullOptions h;
    h.method = HullMethod::kEpvh;
    return h;
  }();
  MedialOptions medial = [] {
    MedialOptions m;
    m.drop_small_parts = true;
    return m;
  }();
  TrackerOptions tracker;
  // Body model file (TOML, body/skeleton_model.h); empty = the built-in model.
  std::string model_file;
  // Body height in metres, (0.5, 2.5); 0 = estimated from the hull's top,
  // which a standing person's head touches: height_frames frames spread
  // evenly over the first height_window_s seconds (at tracker.fps; 0 = the
  // first height_frames frames in a row), and the height_percentile of their
  // tops (0.5 = the median). A person who crouches or leans at the start (the
  // CMU kick's run-up: its head 11 cm below standing height at frame 0) makes
  // the first frames' median too short; a high percentile over a few seconds
  // finds them standing taller, and a short moment with the hands above the
  // head (a few of the frames) does not move it.
  double height_m = 0.0;
  // Defaults, measured (docs/results/experiments.md, session 7): the CMU
  // kick 43.7 -> 37.4 mm (height 1.601 -> 1.653 m, body 1.75), the standard
  // walk 28.6 -> 29.1 mm (1.735 -> 1.738 m; its frames > 100 mm 2 -> 7, a
  // chaotic count: a 0.2 % height change moves it that much either way).
  int height_frames = 10;           // >= 1
  double height_window_s = 4.0;     // >= 0
  double height_percentile = 0.75;  // [0, 1]
  // A person who does not stand at the start (seated: the hull's top is
  // ~0.75 of their height) is given the height of their first pose: with
  // height_m 0, the first frame is tracked once more, on the model of the
  // hull top's height, and when StatureFromPose (fit/tracker.h: the top
  // undone by how far up that pose reaches compared with standing) differs
  // from it by more than height_from_pose_min_change (a share, > 0), the
  // model takes that height (at most 2.49 m). Measured once, on the hull
  // top's model: fitted again on the larger model the seated start folds
  // (the head onto the chest), and a second measure ran away to the 2.49 m
  // limit (docs/results/tracking.md, session 15). A standing start keeps the
  // hull top's height (the cost: one fit of the first frame). On by default
  // since session 16: every run of `skelcap bench --seeds 15` (57 runs, all
  // standing starts) is byte-identical with it, and the real seated capture
  // loses fewer frames (docs/results/tracking.md, "Session 16 (lead)").
  bool height_from_pose = true;
  double height_from_pose_min_change = 0.1;
  // The shoulders' bar measured from the hulls of the height estimate
  // (pipeline/shoulder_width.h; with height_m 0 only, those hulls at hand,
  // and a standing start, not one height_from_pose replaced): when the
  // measured bar / the model's is outside [1 / (1 + m), 1 + m] (m =
  // shoulders_from_hull_min_change, >= 0), the model starts with the
  // measured bar (its shoulders' length_fraction scaled). The length
  // adaptation cannot see the bar (docs/results/size.md, session 16).
  // Off: on the size bench (session 17) it reads the bar within 1 % on
  // every 30 % and 20 % seed and keeps the right-size captures' (0.92-1.06
  // of the model) within 0.12, the right arm's 30 % frames fall 468 -> 149
  // and 30 % goes 46.3 -> 36.4 frames off per 100, but the spine's estimate
  // moves with the bar and the head folds on 20 % seeds 4 and 15 (0 -> 44,
  // 19 -> 60): 20 % 5.1 -> 11.1.
  bool shoulders_from_hull = false;
  double shoulders_from_hull_min_change = 0.12;
  ShoulderWidthOptions shoulder_width;
  // Frame range: indices [first_frame, first_frame + num_frames); -1 = to the end.
  int first_frame = 0;
  int num_frames = -1;
  // Worker threads for silhouettes, hull and medial points; >= 1.
  int threads = 1;
  // When the exact hull fails without a usable mesh (no vertices), surface
  // points come from voxel carving of the same silhouettes at this voxel size
  // (metres, [0.005, 0.1]; 0 = off: the frame then has no medial points).
  double fallback_voxel_m = 0.02;
  bool save_hulls = false;   // hulls/NNNNNN.ply
  bool save_medial = false;  // medial/NNNNNN.ply
  // Model-size error experiment (paper §5.2, `skelcap bench`): every segment
  // length of the model is made too long or too short by this fraction,
  // [0, 0.9]; 0 = off. Signs per segment from segment_length_seed (>= 0);
  // body/model_perturbation.h.
  double segment_length_error = 0.0;
  int segment_length_seed = 1;
  // Several-bodies check (FrameRecord::point_groups): grid cell on the floor
  // plane in metres, (0, 1]; a group counts with at least this fraction of
  // the medial points, (0, 0.5].
  double group_cell_m = 0.15;
  double group_min_fraction = 0.15;
  // Frames between two checkpoints (checkpoint.json); >= 1. A resumed run
  // re-tracks at most checkpoint_every - 1 frames, or, killed at the start,
  // the frames held back until they are fitted again
  // (TrackerOptions::revise_start: none is written before then).
  int checkpoint_every = 1;
  // Continue the interrupted run whose checkpoint is in the output folder.
  // The options (but threads) and the capture must be those of the
  // interrupted run: a difference is an error naming the option.
  bool resume = false;
  // For tests: stop after this many frames of this call as if the process
  // had been killed (journal and checkpoint written, no final outputs);
  // -1 = run to the end.
  int stop_after_frames = -1;
  // Return every frame's record in TrackSummary::records (read back from the
  // journal at the end). Off by default: a long run then holds nothing per
  // frame in memory but 40 bytes of timings. Not a config key.
  bool keep_records = false;
  void Check() const;
};

// Per-stage milliseconds of one frame: wall clock (FrameRecord::times) or
// the CPU time of the thread that ran the stage (FrameRecord::cpu_times; a
// stage runs on one thread, so this is its own work whatever the machine's
// load and the thread count).
struct StageTimes {
  double silhouettes_ms = 0.0;
  double hull_ms = 0.0;
  double medial_ms = 0.0;
  double fit_ms = 0.0;
  double total_ms = 0.0;  // sum of the four
};

struct FrameRecord {
  int index = 0;         // frame index in the capture
  int frame_number = 0;  // the capture's frame number (file name)
  HullStatus hull_status = HullStatus::kNotRun;
  std::string hull_message;
  int hull_vertices = 0;
  int hull_faces = 0;
  int hull_parts = 0;
  int medial_points = 0;
  // Points given to the medial triangulation (hull vertices + resampling,
  // after thinning; MedialSummary::num_surface_points).
  int surface_points = 0;
  // Hull parts left out of the medial stage as small
  // (MedialOptions::drop_small_parts; MedialSummary::small_parts).
  int small_parts = 0;
  // Groups of medial points apart on the floor plane, each holding at least
  // group_min_fraction of them (TrackOptions): 1 for one person, 2 or more
  // when several people (or a large phantom) are in the volume.
  int point_groups = 0;
  // The hull mesh failed its check (kFailed): the medial points were taken
  // from its vertices and tested against the silhouettes instead of the mesh.
  bool medial_by_silhouettes = false;
  int empty_silhouettes = 0;  // cameras whose silhouette was empty
  // Cameras whose silhouette covers the whole image (a wrong or missing
  // background, a lens cap off... ) or touches the image border (the person
  // partly outside the view: the hull is cut by that view's frustum).
  int full_silhouettes = 0;
  int border_silhouettes = 0;
  StageTimes times;      // wall clock
  StageTimes cpu_times;  // thread CPU time (0 when read from an older journal)
  TrackResult track;
};

struct TimeStats {
  double median_ms = 0.0;
  double p95_ms = 0.0;
  double mean_ms = 0.0;
};

struct StageTimeStats {
  TimeStats silhouettes, hull, medial, fit, total;
};

struct TrackSummary {
  int frames = 0;
  std::array<int, 7> status_counts{};  // by FrameStatus
  int frames_with_pose = 0;
  int lost_frames = 0;            // kSuspect + kNoPoints
  int reinitialized_frames = 0;   // kReinitialized + kLimbRecovered
  int hull_failed_frames = 0;     // hull kFailed (medial points by the silhouette test)
  std::vector<int> flagged_frames;  // frame numbers not kTracked / kInitialized
  // Frame numbers where the input looks wrong (FrameRecord): some camera's
  // silhouette was empty, full or touched the image border, or the medial
  // points form several groups (point_groups > 1: two people?).
  std::vector<int> input_flagged_frames;
  double height_m = 0.0;
  bool height_estimated = false;
  // TrackOptions::height_from_pose: the hull top's height it replaced (0 =
  // not replaced) and the first pose's StandingExtentFraction (0 = not measured).
  double height_top_m = 0.0;
  double height_pose_fraction = 0.0;
  // TrackOptions::shoulders_from_hull: the hulls' breadth at the shoulders
  // (0 = not measured) and the factor applied to the model's bar (1 = kept).
  double shoulder_breadth_m = 0.0;
  double shoulder_bar_m = 0.0;  // the bar measured (0 = not measured)
  double shoulders_factor = 1.0;
  StageTimeStats wall;  // wall clock per frame and stage
  // Thread CPU time per frame and stage: comparable across machine loads.
  StageTimeStats cpu;
  double wall_s = 0.0;       // the whole run, including reading and writing
  double fps = 0.0;          // frames / wall_s
  std::vector<std::string> warnings;
  // False when the run stopped early (stop_after_frames): only the journal
  // and the checkpoint were written.
  bool complete = false;
  int resumed_from = -1;  // frame index a resumed run continued from; -1 = not resumed
  // Every frame, in order, with TrackOptions::keep_records (else empty). They
  // are read back from the journal (poses.jsonl): the fields poses.jsonl does
  // not hold (segment_start/segment_end, the tracker's check flags) are left
  // at their defaults.
  std::vector<FrameRecord> records;

  nlohmann::json ToJson() const;  // report.json (format "skelcap-track-report", version 1)
  std::string Report() const;     // a few lines for the terminal
};

// Called after every frame with (frames done, frames in total, last record).
using TrackProgress = std::function<void(int, int, const FrameRecord&)>;

// The body height TrackCapture estimates for this capture and options when
// options.height_m is 0 (TrackOptions::height_*), metres; throws
// skelcap::Error as TrackCapture does, or when no frame has a hull.
double EstimateCaptureHeight(const std::filesystem::path& capture_dir, const TrackOptions& options);

// Tracks the capture in `capture_dir` and writes the outputs into `out_dir`
// (created). Bad input (capture layout, calibration, images, options) throws
// skelcap::Error naming the file, camera or frame; data outcomes (empty hull,
// lost frame) are reported per frame.
TrackSummary TrackCapture(const std::filesystem::path& capture_dir,
                          const std::filesystem::path& out_dir, const TrackOptions& options,
                          const TrackProgress& progress = nullptr);

}  // namespace skelcap
