#include "skelcap/pipeline/track_config.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <toml++/toml.h>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

using Type = ConfigEntry::Type;

// The shortest text that reads back as the same double (0.7, not
// 0.69999999999999996), so --print-config shows the values as written.
std::string FormatDouble(double v) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  SKELCAP_CHECK(ec == std::errc());
  std::string s(buf, end);
  // TOML floats need a '.' or an exponent.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

double ParseDouble(const std::string& key, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  SKELCAP_REQUIRE(!text.empty() && end == text.c_str() + text.size() && errno == 0 && std::isfinite(v),
                  "option " << key << ": '" << text << "' is not a finite number");
  return v;
}

int ParseInt(const std::string& key, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  SKELCAP_REQUIRE(!text.empty() && end == text.c_str() + text.size() && errno == 0 &&
                      v >= -2147483647L && v <= 2147483647L,
                  "option " << key << ": '" << text << "' is not an integer");
  return static_cast<int>(v);
}

bool ParseBool(const std::string& key, const std::string& text) {
  if (text == "true" || text == "1" || text == "on" || text == "yes") return true;
  if (text == "false" || text == "0" || text == "off" || text == "no") return false;
  SKELCAP_THROW("option " << key << ": '" << text << "' is not true or false");
}

class Binder {
 public:
  explicit Binder(std::vector<ConfigEntry>* out) : out_(out) {}

  void Double(const char* section, const char* name, double* v, const char* help) {
    const std::string key = std::string(section) + "." + name;
    Add(section, name, help, Type::kDouble, {}, [v] { return FormatDouble(*v); },
        [v, key](const std::string& t) { *v = ParseDouble(key, t); });
  }
  // An angle stored in radians, exposed in degrees.
  void Degrees(const char* section, const char* name, double* rad, const char* help) {
    const std::string key = std::string(section) + "." + name;
    Add(section, name, help, Type::kDouble, {}, [rad] { return FormatDouble(*rad * 180.0 / M_PI); },
        [rad, key](const std::string& t) { *rad = ParseDouble(key, t) * M_PI / 180.0; });
  }
  void Int(const char* section, const char* name, int* v, const char* help) {
    const std::string key = std::string(section) + "." + name;
    Add(section, name, help, Type::kInt, {}, [v] { return std::to_string(*v); },
        [v, key](const std::string& t) { *v = ParseInt(key, t); });
  }
  void Bool(const char* section, const char* name, bool* v, const char* help) {
    const std::string key = std::string(section) + "." + name;
    Add(section, name, help, Type::kBool, {}, [v] { return std::string(*v ? "true" : "false"); },
        [v, key](const std::string& t) { *v = ParseBool(key, t); });
  }
  void String(const char* section, const char* name, std::string* v, const char* help) {
    Add(section, name, help, Type::kString, {}, [v] { return *v; },
        [v](const std::string& t) { *v = t; });
  }
  template <typename E>
  void Choice(const char* section, const char* name, E* v, std::vector<std::pair<std::string, E>> names,
              const char* help) {
    const std::string key = std::string(section) + "." + name;
    std::vector<std::string> choices;
    for (const auto& [n, e] : names) choices.push_back(n);
    Add(section, name, help, Type::kChoice, choices,
        [v, names] {
          for (const auto& [n, e] : names)
            if (e == *v) return n;
          return std::string("?");
        },
        [v, names, key, choices](const std::string& t) {
          for (const auto& [n, e] : names)
            if (n == t) {
              *v = e;
              return;
            }
          std::string all;
          for (const auto& c : choices) all += (all.empty() ? "" : ", ") + c;
          SKELCAP_THROW("option " << key << ": '" << t << "' is not one of " << all);
        });
  }

 private:
  void Add(const char* section, const char* name, const char* help, Type type,
           std::vector<std::string> choices, std::function<std::string()> get,
           std::function<void(const std::string&)> set) {
    ConfigEntry e;
    e.section = section;
    e.name = name;
    e.help = help;
    e.type = type;
    e.choices = std::move(choices);
    e.get = std::move(get);
    e.set = std::move(set);
    out_->push_back(std::move(e));
  }
  std::vector<ConfigEntry>* out_;
};

std::string NodeText(const toml::node& node, const ConfigEntry& e, const std::string& source) {
  const std::string where = source + ": " + e.Key();
  switch (e.type) {
    case Type::kDouble:
      if (auto v = node.value<double>()) return FormatDouble(*v);
      SKELCAP_THROW(where << " must be a number");
    case Type::kInt:
      if (node.is_integer()) return std::to_string(*node.value<int64_t>());
      SKELCAP_THROW(where << " must be an integer");
    case Type::kBool:
      if (auto v = node.value<bool>()) return *v ? "true" : "false";
      SKELCAP_THROW(where << " must be true or false");
    case Type::kString:
    case Type::kChoice:
      if (auto v = node.value<std::string>()) return *v;
      SKELCAP_THROW(where << " must be a string");
  }
  return "";
}

}  // namespace

std::vector<ConfigEntry> TrackConfigEntries(TrackOptions* o) {
  std::vector<ConfigEntry> entries;
  Binder b(&entries);
  // [track]
  b.String("track", "model_file", &o->model_file, "body model file (TOML); empty = built-in model");
  b.Double("track", "height_m", &o->height_m, "body height in metres; 0 = estimate from the first frames");
  b.Int("track", "height_frames", &o->height_frames, "frames used to estimate the height");
  b.Double("track", "height_window_s", &o->height_window_s,
           "the height frames are spread over the first seconds (at tracker.fps); 0 = the first frames in a row");
  b.Double("track", "height_percentile", &o->height_percentile,
           "percentile of the height frames' hull tops taken as the height (0.5 = median)");
  b.Bool("track", "height_from_pose", &o->height_from_pose,
         "an estimated height is measured again on the first frame's pose (a seated start)");
  b.Double("track", "height_from_pose_min_change", &o->height_from_pose_min_change,
           "height_from_pose: the first pose's height replaces the hull top's when they differ by more "
           "than this share");
  b.Bool("track", "shoulders_from_hull", &o->shoulders_from_hull,
         "an estimated height's hulls also measure the shoulders' bar, which replaces the model's when "
         "they differ by more than shoulders_from_hull_min_change");
  b.Double("track", "shoulders_from_hull_min_change", &o->shoulders_from_hull_min_change,
           "shoulders_from_hull: the share the measured bar must differ from the model's to replace it");
  b.Double("track", "shoulders_low_fraction", &o->shoulder_width.low_fraction,
           "shoulders_from_hull: the lowest cutting plane, a fraction of the height");
  b.Double("track", "shoulders_high_fraction", &o->shoulder_width.high_fraction,
           "shoulders_from_hull: the highest cutting plane, a fraction of the height");
  b.Int("track", "shoulders_planes", &o->shoulder_width.planes, "shoulders_from_hull: cutting planes per hull");
  b.Double("track", "shoulders_flesh_fraction", &o->shoulder_width.flesh_fraction,
           "shoulders_from_hull: the bar is the hull's breadth minus this fraction of the height");
  b.Int("track", "first_frame", &o->first_frame, "first frame index to track");
  b.Int("track", "num_frames", &o->num_frames, "frames to track; -1 = to the end");
  b.Int("track", "threads", &o->threads, "threads for silhouettes, hull and medial points");
  b.Bool("track", "save_hulls", &o->save_hulls, "write hulls/NNNNNN.ply");
  b.Bool("track", "save_medial", &o->save_medial, "write medial/NNNNNN.ply");
  b.Double("track", "fallback_voxel_m", &o->fallback_voxel_m,
           "voxel size (m) of the surface points when the exact hull fails with no mesh; 0 = off");
  b.Double("track", "group_cell_m", &o->group_cell_m,
           "several-bodies check: floor grid cell (m) grouping the medial points");
  b.Double("track", "group_min_fraction", &o->group_min_fraction,
           "several-bodies check: fraction of the points a group must hold");
  b.Int("track", "checkpoint_every", &o->checkpoint_every,
        "frames between two checkpoints (checkpoint.json, for --resume); >= 1");
  b.Double("track", "segment_length_error", &o->segment_length_error,
           "model-size error experiment: every segment this fraction too long or short, [0, 0.9]; 0 = off");
  b.Int("track", "segment_length_seed", &o->segment_length_seed, "seed of the segment_length_error signs");
  // [silhouettes]
  CaptureSilhouetteOptions& s = o->silhouettes;
  b.Bool("silhouettes", "use_masks", &s.use_masks, "read mask/ when the capture has it");
  b.Choice("silhouettes", "method", &s.silhouette.foreground.method,
           {{"horprasert", ForegroundMethod::kHorprasert},
            {"mog2", ForegroundMethod::kMog2},
            {"knn", ForegroundMethod::kKnn}},
           "foreground classifier");
  b.Double("silhouettes", "chroma_threshold", &s.silhouette.foreground.chroma_threshold,
           "Horprasert chromaticity distortion threshold (noise spreads)");
  b.Double("silhouettes", "chroma_threshold_low", &s.silhouette.foreground.chroma_threshold_low,
           "Horprasert hysteresis: above this, foreground when connected to foreground (noise spreads)");
  b.Double("silhouettes", "brightness_min", &s.silhouette.foreground.brightness_min,
           "Horprasert: darker than this brightness ratio is foreground");
  b.Double("silhouettes", "brightness_max", &s.silhouette.foreground.brightness_max,
           "Horprasert: brighter than this brightness ratio is foreground");
  b.Double("silhouettes", "simplify_tolerance_px", &s.silhouette.simplify_tolerance_px,
           "Douglas-Peucker tolerance of the contours, pixels");
  b.Int("silhouettes", "open_radius_px", &s.silhouette.cleanup.open_radius_px, "opening radius, pixels");
  b.Int("silhouettes", "close_radius_px", &s.silhouette.cleanup.close_radius_px, "closing radius, pixels");
  b.Double("silhouettes", "min_component_fraction", &s.silhouette.cleanup.min_component_fraction,
           "components smaller than this fraction of the largest are removed");
  b.Double("silhouettes", "max_hole_fraction", &s.silhouette.cleanup.max_hole_fraction,
           "holes smaller than this fraction are filled");
  b.Double("silhouettes", "update_rate", &s.silhouette.update_rate, "slow background update rate; 0 = off");
  b.Int("silhouettes", "plate_frames", &s.plate_frames, "background video frames used for the model");
  b.Int("silhouettes", "median_frames", &s.median_frames, "frames of the median background without a plate");
  b.Bool("silhouettes", "floor_sheet", &s.floor_sheet.enabled,
         "erase foreground lying on the floor that every view agrees on (a cast shadow; silhouette/floor_sheet.h)");
  b.Double("silhouettes", "floor_z_m", &s.floor_sheet.floor_z_m, "floor height of the floor-sheet step, metres");
  b.Bool("silhouettes", "gap_vote", &s.gap_vote.enabled,
         "restore a view's small gaps (holes, thin cuts) that the other views see solid (silhouette/gap_vote.h)");
  b.Int("silhouettes", "gap_close_radius_px", &s.gap_vote.close_radius_px,
        "gap vote: a gap is what a closing of this radius fills, pixels");
  b.Int("silhouettes", "gap_max_dissenting_views", &s.gap_vote.max_dissenting_views,
        "gap vote: other views that may see background at the restoring point");
  b.Double("silhouettes", "gap_step_m", &s.gap_vote.step_m, "gap vote: step along a pixel's ray, metres");
  // [hull]
  b.Double("hull", "near_plane_m", &o->hull.near_plane_m, "points nearer to a camera are cut off, metres");
  b.Int("hull", "polar_bins", &o->hull.polar_bins, "polar bins per camera pair");
  b.Choice("hull", "method", &o->hull.method,
           {{"face_by_face", HullMethod::kFaceByFace}, {"epvh", HullMethod::kEpvh}},
           "epvh (tracking's default): the exact faces walked from the viewing edges, ~2x faster, "
           "leaves out hull parts without viewing edges (mm-sized phantoms, small: with "
           "medial.drop_small_parts the tracking is face by face's); face_by_face: the complete "
           "exact hull");
  // [medial]
  b.Double("medial", "min_radius_m", &o->medial.min_radius_m, "keep centres with ball radius above this, metres");
  b.Degrees("medial", "min_bisector_angle_deg", &o->medial.min_bisector_angle_rad,
            "keep centres with bisector angle above this, degrees");
  b.Double("medial", "spacing_m", &o->medial.sampling.spacing_m, "surface resampling spacing, metres");
  b.Bool("medial", "include_vertices", &o->medial.sampling.include_vertices,
         "use the hull vertices as surface points");
  b.Bool("medial", "drop_small_parts", &o->medial.drop_small_parts,
         "leave out the hull parts whose vertices lie within a ball of min_radius_m (no kept "
         "centre can lie inside one): mm-sized phantoms, among them those that hull.method epvh "
         "leaves out");
  b.Bool("medial", "leave_out_convex_vertices", &o->medial.leave_out_convex_vertices,
         "triangulate without the hull's convex vertices (no reflex edge) and drop the centres "
         "whose sphere holds one: the same centres less 2-4 %, none moved, ~25 % fewer points "
         "(plain sampling only; medial CPU -22 %, tracking no better: off)");
  b.Bool("medial", "drop_centres_holding_left_out", &o->medial.drop_centres_holding_left_out,
         "with leave_out_convex_vertices: drop the centres whose sphere holds a left-out vertex "
         "(the exact subset of all the points' centres); false keeps them");
  b.Double("medial", "min_separation_m", &o->medial.sampling.min_separation_m,
           "drop a surface point closer than this to one kept before it, metres; 0 = off");
  b.Int("medial", "max_surface_points", &o->medial.sampling.max_points,
        "surface-point budget per frame: a larger hull is resampled coarser and thinned evenly; 0 = off");
  b.Double("medial", "budget_thickness_cap_m", &o->medial.sampling.thickness_cap_m,
           "with a surface-point budget: thin the surface points at a separation growing with the "
           "square root of the hull's local thickness, up to this thickness (metres); 0 = off (an "
           "area-uniform budget)");
  // [fit]
  FitOptions& f = o->tracker.fit;
  b.Int("fit", "max_em_iterations", &f.max_em_iterations, "E+M rounds per frame");
  b.Int("fit", "lm_iterations_per_m_step", &f.lm_iterations_per_m_step, "LM linearizations per M-step");
  b.Double("fit", "em_tolerance", &f.em_tolerance, "EM convergence tolerance");
  b.Int("fit", "nearest_segments", &f.nearest_segments, "segments kept per point in the M-step");
  b.Double("fit", "sigma_scale", &f.sigma_scale, "multiplies every segment sigma");
  b.Bool("fit", "outlier_class", &f.outlier_class, "uniform outlier class in the E-step");
  b.Double("fit", "outlier_probability", &f.outlier_probability, "prior of the outlier class");
  b.Choice("fit", "backend", &f.backend, {{"dense", LmBackend::kDenseLm}, {"ceres", LmBackend::kCeres}},
           "Levenberg-Marquardt implementation");
  b.Int("fit", "min_points", &f.min_points, "fewer medial points: no fit for the frame");
  b.Double("fit", "floor_contact_sigma_m", &f.floor_contact_sigma_m,
           "the lower ankle pulled to the ankle height above z = 0, metres; 0 = off");
  b.Double("fit", "head_top_sigma_m", &f.head_top_sigma_m,
           "head-top term: the head's far end pulled up (never down) to the top of the medial balls above the neck, less head_top_gap_m, with this sigma, metres; 0 = off");
  b.Double("fit", "head_top_radius_m", &f.head_top_radius_m,
           "head-top term: points within this horizontal distance of the neck count for the top, metres");
  b.Double("fit", "head_top_gap_m", &f.head_top_gap_m,
           "head-top term: how far the head's top stands above the model's head tip, metres");
  b.Int("fit", "head_top_rank", &f.head_top_rank,
        "head-top term: the top is the medial ball top of this rank from the highest (1 = the highest)");
  b.Int("fit", "limb_rescue_min_points", &f.limb_rescue_min_points,
        "unexplained thin medial points along a line from an elbow/knee that make the fit retry that forearm/shin pointed at them; 0 = off");
  b.Double("fit", "limb_rescue_free_margin_nats", &f.limb_rescue_free_margin_nats,
           "with the temporal prior: a limb rescue is kept only when the points' log-likelihood beats the held pose's by this margin (nats/point), and is also fitted with the rescued elbow/knee outside the prior; 0 = off (the session-11 rescue)");
  // [tracker]
  TrackerOptions& t = o->tracker;
  b.Choice("tracker", "prediction", &t.prediction,
           {{"previous", Prediction::kPrevious},
            {"constant_velocity", Prediction::kConstantVelocity},
            {"particle_filter", Prediction::kParticleFilter}},
           "initial guess of each frame");
  b.Int("tracker", "num_particles", &t.num_particles, "particles of the particle filter");
  b.Double("tracker", "fps", &t.fps, "frame rate of the capture, frames per second");
  b.Double("tracker", "min_limb_support", &t.min_limb_support, "points a limb needs; 0 = no check");
  b.Double("tracker", "likelihood_drop", &t.likelihood_drop,
           "nats per point below the running median that flag a frame; 0 = no check");
  b.Double("tracker", "max_root_speed_mps", &t.max_root_speed_mps, "pelvis speed limit, m/s; 0 = no check");
  b.Double("tracker", "max_joint_speed_mps", &t.max_joint_speed_mps, "joint speed limit, m/s; 0 = no check");
  b.Bool("tracker", "reinitialize", &t.reinitialize, "re-initialize flagged frames");
  b.Double("tracker", "angle_prior_rad_per_s", &t.angle_prior_rad_per_s,
           "temporal prior: joint angles pulled towards the prediction with sigma = this / fps (rad/s; 0 = off)");
  b.Int("tracker", "prior_free_after_failures", &t.prior_free_after_failures,
        "a limb whose re-seeds failed this many frames in a row is re-seeded outside the temporal prior (0 = never)");
  b.Double("tracker", "arm_torso_clearance_fraction", &t.arm_torso_clearance_fraction,
           "an arm whose forearm comes closer than this fraction of the height to the spine is re-seeded out of the torso (0 = never)");
  b.Bool("tracker", "prior_towards_prediction", &t.prior_towards_prediction,
         "with the temporal prior (angle_prior_rad_per_s): every fit of a tracked frame pulled towards the prediction (false: each towards its own start)");
  b.Int("tracker", "limb_seeds", &t.limb_seeds, "directions tried per unsupported limb");
  b.Int("tracker", "limb_retry_frames", &t.limb_retry_frames,
        "longest wait between re-seeds of a limb that stays unsupported (0, 1, 3, 7 ... frames); 0 = every frame");
  b.Int("tracker", "limb_patience_frames", &t.limb_patience_frames,
        "a limb unsupported on this many of the last limb_patience_window frames is re-seeded only every limb_patience_period frames, or when its support rises (0 = never)");
  b.Int("tracker", "limb_patience_window", &t.limb_patience_window,
        "frames (1-32) over which limb_patience_frames counts a limb's unsupported frames");
  b.Int("tracker", "limb_patience_period", &t.limb_patience_period,
        "frames between re-seeds of a patient limb (limb_patience_frames)");
  b.Double("tracker", "limb_patience_support_rise", &t.limb_patience_support_rise,
           "points of support above its last failed re-seed's that end a patient limb's wait at once");
  b.Int("tracker", "init_headings", &t.init.num_headings, "headings tried by the automatic initialization");
  b.Bool("tracker", "init_flexed_arms", &t.init.try_flexed_arms,
         "the automatic initialization also re-seeds each arm with its forearm flexed up (hand at the face or shoulder)");
  b.Int("tracker", "max_fit_points", &t.max_fit_points,
        "point budget: a frame with more medial points is tracked on this many of them (an even thinning); 0 = all");
  b.Bool("tracker", "floor_from_top", &t.floor_from_top,
         "a model that stands taller than the points at the start lowers the floor contact's target by the difference (a shorter one stays on the floor)");
  b.Double("tracker", "floor_from_top_tolerance_m", &t.floor_from_top_tolerance_m,
           "stature difference (m) below which floor_from_top changes nothing");
  b.Bool("tracker", "adapt_lengths", &t.adapt_lengths,
         "estimate the 12 segment lengths from the first tracked frames and track on with them");
  b.Int("tracker", "adapt_lengths_frames", &t.adapt_lengths_frames,
        "frames the length adaptation uses (from the start, one every adapt_lengths_stride)");
  b.Int("tracker", "adapt_lengths_stride", &t.adapt_lengths_stride,
        "one frame of every this many is used by the length adaptation");
  b.Bool("tracker", "revise_start", &t.revise_start,
         "fit the first frames again on the frame after the length adaptation, backwards from "
         "its pose, on the model in use (their output waits adapt_lengths_frames + 1 frames)");
  b.Double("tracker", "revise_start_max_loss_nats", &t.revise_start_max_loss_nats,
           "revise_start: a frame fitted again is kept unless its log-likelihood per point is "
           "more than this below its first fit's");
  b.Bool("tracker", "revise_start_facing", &t.revise_start_facing,
         "revise_start: the revising frame is initialized again on the model in use; a body "
         "facing the other way that explains its points and (on average) the earlier frames "
         "fitted again from it better re-initializes it");
  b.Int("tracker", "adapt_rounds", &t.adapt.rounds, "length adaptation: pose fits + length steps");
  b.Double("tracker", "adapt_prior_sigma", &t.adapt.prior_sigma,
           "length adaptation: sigma of each log length factor towards the starting model");
  b.Double("tracker", "adapt_coverage_weight", &t.adapt.coverage_weight,
           "length adaptation: weight of the term that keeps a segment from reaching past its points");
  b.String("tracker", "adapt_segments", &t.adapt.segments,
           "length adaptation: the segments adapted, comma-separated names ('+' joins them "
           "into one factor) or \"all\"");
  b.Bool("tracker", "adapt_symmetric", &t.adapt.symmetric,
         "length adaptation: left and right segments share one length factor");
  b.Double("tracker", "adapt_min_change", &t.adapt.min_change,
           "length adaptation: factors within 1 +- this are not applied (the estimator's bias)");
  b.Double("tracker", "adapt_restart_change", &t.adapt.restart_change,
           "length adaptation: the descent also started with the factors at 1 - this and 1 + "
           "this when the first descent leaves the head without points, the more likely "
           "result kept (0 = one descent from the model)");
  b.Double("tracker", "adapt_restart_head_share", &t.adapt.restart_head_share,
           "length adaptation: the head's support (share of the points) below which the "
           "descent is started again (adapt_restart_change)");
  b.Bool("tracker", "adapt_restart_feed_head", &t.adapt.restart_feed_head,
         "length adaptation: a restarted descent is kept only when its head has "
         "adapt_restart_head_share of the points again");
  b.Double("tracker", "init_standing_from_top_min_m", &t.init.standing_from_top_min_m,
           "the automatic initialization also stands the model hung from the points' top when "
           "that pelvis height is more than this from the rest height (m; 0 = never)");
  b.Double("tracker", "init_max_head_tilt_rad", &t.init.max_start_head_tilt_rad,
           "the automatic initialization prefers candidates whose head bone tilts at most this "
           "from vertical (rad; pi = no preference)");
  return entries;
}

void LoadTrackConfigString(const std::string& text, const std::string& source, TrackOptions* options) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    SKELCAP_THROW(source << ": line " << e.source().begin.line << ": " << e.description());
  }
  std::vector<ConfigEntry> entries = TrackConfigEntries(options);
  std::map<std::string, ConfigEntry*> by_key;
  std::map<std::string, bool> sections;
  for (ConfigEntry& e : entries) {
    by_key[e.Key()] = &e;
    sections[e.section] = true;
  }
  for (const auto& [sec, node] : root) {
    const std::string section(sec.str());
    SKELCAP_REQUIRE(sections.count(section) && node.is_table(),
                    source << ": unknown section [" << section << "]");
    for (const auto& [k, value] : *node.as_table()) {
      const std::string key = section + "." + std::string(k.str());
      auto it = by_key.find(key);
      SKELCAP_REQUIRE(it != by_key.end(), source << ": unknown key '" << k.str() << "' in [" << section << "]");
      try {
        it->second->set(NodeText(value, *it->second, source));
      } catch (const Error& e) {
        SKELCAP_THROW(source << ": " << e.what());
      }
    }
  }
  // An out-of-range value is named with the file here rather than later
  // without it.
  try {
    options->Check();
  } catch (const Error& e) {
    SKELCAP_THROW(source << ": " << e.what());
  }
}

void LoadTrackConfig(const std::filesystem::path& file, TrackOptions* options) {
  std::ifstream in(file, std::ios::binary);
  SKELCAP_REQUIRE(in, file.string() << ": cannot open the config file");
  std::stringstream ss;
  ss << in.rdbuf();
  LoadTrackConfigString(ss.str(), file.string(), options);
}

std::string TrackConfigToml(const TrackOptions& options) {
  TrackOptions copy = options;
  std::vector<ConfigEntry> entries = TrackConfigEntries(&copy);
  std::ostringstream os;
  os << "# skelcap track configuration (every option with its effective value)\n";
  std::string section;
  for (const ConfigEntry& e : entries) {
    if (e.section != section) {
      section = e.section;
      os << "\n[" << section << "]\n";
    }
    os << "# " << e.help;
    if (e.type == Type::kChoice) {
      os << " (";
      for (size_t i = 0; i < e.choices.size(); ++i) os << (i ? ", " : "") << e.choices[i];
      os << ")";
    }
    os << "\n" << e.name << " = ";
    if (e.type == Type::kString || e.type == Type::kChoice) {
      os << toml::value<std::string>(e.get());
    } else {
      os << e.get();
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace skelcap
