// Frame-to-frame tracking of the skeletal model (paper §4.3) with automatic
// initialization and lost-frame detection, which the paper leaves out and a
// real tool needs.
//
// Per frame: predict a guess from the previous poses (Prediction), fit it by
// EM (PoseFitter), then check the result: a limb with (almost) no supporting
// points, a log-likelihood far below the running median, or joints moving
// faster than a body moves flag the frame, which is re-initialized locally
// (the unsupported limb is re-seeded in several directions) or globally
// (InitializePose around the last position). The first frame, and any frame
// after the track was lost, starts with InitializePose: no hint is needed.
//
// The pipeline calls Tracker::Step once per frame, in order.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/flexed_arm_seeds.h"
#include "skelcap/fit/length_adaptation.h"
#include "skelcap/fit/pose_fitter.h"

namespace skelcap {

// Automatic initialization: the person is found at the median (x, y) of the
// points, and the model is fitted from num_headings headings x postures:
// standing (pelvis at the model's rest height) with the arms down, and
// raised sideways if try_arms_raised; seated if try_seated (pelvis behind the
// median at knee height, and hung from the points' top); the most likely fit
// facing forward wins. Left and right follow from the heading: the joint
// limits (knees bend backwards, elbows forwards) make a mirrored body less
// likely once any knee or elbow is bent.
struct InitOptions {
  // Headings tried, evenly spaced; >= 1. 16 rather than 8: on the synthetic
  // walk 8 headings picked the mirrored body (MPJPE 238 mm on 12 frames),
  // 16 did not (132 mm); docs/RESULTS.md.
  int num_headings = 16;
  bool try_arms_raised = true;  // also start with the arms raised sideways
  // Also start seated (thighs forward, shins down, pelvis at knee height
  // behind the points' median; arms down with the hands on the lap, or
  // raised): the bundled real capture (data/real/uu-4cam) shows a person on
  // a chair, whom no standing candidate fitted (fit/real_init_test).
  bool try_seated = true;
  // Also stand hung from the points' top (pelvis at the top minus the
  // model's pelvis-to-head-top) when that height is more than this away from
  // the rest height: a model whose trunk is much longer or shorter than the
  // person's (the size experiment at 30 %) folds its head or crouches when
  // it starts at the rest height (docs/results/size.md, session 11). On a
  // model of the right size the two heights differ by 0.02-0.08 m, so no
  // candidate is added. 0 disables; >= 0 (m).
  double standing_from_top_min_m = 0.1;
  // Feet point forward: among the candidates, prefer the most likely one
  // whose medial points below the ankles (the feet) lie in front of the
  // ankles on average (FeetForwardOffset). A mirrored body (heading + 180
  // degrees) can be nearly as likely as the right one, and was chosen on the
  // first frame of the synthetic walk (fit/human_init_test). Candidates with
  // fewer than min_foot_points such points count as unknown.
  bool prefer_feet_forward = true;
  int min_foot_points = 10;  // >= 1
  // Without the feet's verdict (too few foot points, or feet behind), a
  // candidate whose head centre lies at least this fraction of the height in
  // front of the neck (HeadForwardOffset) beats one whose head does not,
  // after the upright, feet and forearm rules: a standing person's head sits
  // forward of the neck (at least 0.037 H on the exact walk's truth, 0.043 H on
  // the kick's).
  // The strong-noise walk's feet stand inside a cast shadow, and once the
  // shadow is out of the masks (silhouette/floor_sheet.h) they have no
  // points; its mirrored candidates (head 0.010-0.015 H forward) were 0.01
  // nats/point more likely than the right ones (0.043-0.048 H). 0 disables;
  // [0, 0.2).
  double min_head_forward_fraction = 0.03;
  // A seated candidate whose two thighs both point forward by more than this
  // share of their length (ThighsForward; 0.6 = flexed 37 degrees: seated,
  // not walking) also counts as facing forward, whatever its feet say (a
  // chair's legs stand beside the feet). (0, 1].
  double seated_thigh_forward = 0.6;
  // Only a seated candidate is judged by its thighs, and only one at most
  // this many nats/point less likely than the most likely candidate (a
  // seated person is explained far better seated than standing; a walker
  // fitted seated and mirrored was 0.43 less likely than the right body,
  // lead's grid cell 1.0 px / 4 cm; docs/results/tracking.md). >= 0.
  double seated_likelihood_margin = 0.2;
  // A person starts upright, standing or seated: a candidate whose spine
  // (pelvis -> neck) tilts more than this from vertical loses to any upright
  // one, before the feet, forearm and likelihood rules. The real seated
  // capture's fat 4-camera hull made a spine lying sideways the most likely
  // start at some heights (docs/results/experiments.md, session 7). Radians
  // in (0, pi]; pi disables.
  double max_start_spine_tilt_rad = 35.0 * M_PI / 180.0;
  // Nor folds the head down: a candidate whose head bone (neck -> head
  // joint) tilts more than this from vertical loses to any whose head is
  // up, after the upright rule (a model with the spine and head 30 % too
  // long started with the neck at the chin and the head level with it, and
  // 95 frames of the walk off; docs/results/size.md, session 11). The
  // model's head bone leans 34 degrees forward at rest; the truth's leans
  // 43 degrees at the walk's frame 0, 75 at the kick's (60 was too tight).
  // Radians in (0, pi]; pi disables.
  double max_start_head_tilt_rad = 80.0 * M_PI / 180.0;
  // The winner's weak limbs (see TrackerOptions) are re-seeded limb_seeds ways.
  double min_limb_support = 3.0;   // >= 0
  double min_support_ratio = 0.3;  // [0, 1)
  int limb_seeds = 6;              // >= 1
  // Then every arm and leg (not only the weak ones) is re-seeded limb_seeds
  // + 1 ways (the rest direction and a cone around it) with the rest of the
  // body fixed, keeping what is more likely. Off: on the walk's first frames
  // it found more likely but wrong arms (right wrist 63 -> 252 mm on frame 0
  // of the test capture, 83 -> 88 mm on frame 40; docs/results/fit.md).
  bool local_search = false;
  // Then each arm re-seeded with its forearm flexed up (the hand at the face
  // or on the shoulder, fit/flexed_arm_seeds.h), kept if more likely by
  // flexed_arms.min_gain_nats: no candidate above reaches such a forearm
  // (CMU 01_01's frame 0 started with its raised left hand hanging, 531 mm
  // off; docs/results/fit.md, session 9).
  bool try_flexed_arms = true;
  FlexedArmSeedOptions flexed_arms;
  // A forearm closer than this fraction of the height to the spine segment
  // is inside the torso (a pose the medial points of the torso sheet can
  // make likely: frame 0 of the walk's test capture put the right wrist on
  // the pelvis). Such candidates lose to any that are clear. 0 disables;
  // [0, 0.2). 0.055 = 9.6 cm at 1.75 m; the truth forearms of the walk stay
  // >= 16 cm away.
  double torso_clearance_fraction = 0.055;
  // Fit of each candidate: wide annealing, more rounds, and the joint angles
  // pulled towards the candidate's posture (angle_prior_sigma_rad 1 rad).
  FitOptions fit = DefaultFit();
  // Use that prior on the seated candidates too. Off: on the real seated
  // capture (fit/real_init_test, frame 0) it held a thigh out of its
  // silhouettes (0.36 of it inside >= 3, against 0.91 without).
  bool seated_angle_prior = false;
  // Fit the candidates and the winner's limb re-seeds on the bones (the
  // model with its flesh offsets, SegmentSpec::flesh_offset_fraction, set to
  // zero), then fit the winner once more on the model itself (InitOptions::
  // fit, from the winner; not counted as a candidate). With the thighs' offsets in the model, the
  // candidates' wide annealing on the offset lines started the walk's frame 0
  // with the right forearm folded (worst joint 237 mm, fit/human_init_test;
  // 45 mm on the bones); the tracking then runs on the offsets. A model
  // without offsets is unaffected.
  bool candidates_on_bones = true;
  static FitOptions DefaultFit();
  void Check() const;
};

struct InitResult {
  Pose pose;
  FitSummary fit;  // of the winning candidate
  int num_candidates = 0;
  double total_ms = 0.0;
};

InitResult InitializePose(const BodyModel& model, const std::vector<Vec3>& points,
                          const InitOptions& options);

// Mean offset (m) along the body's horizontal forward direction, from the
// nearer ankle, of the points below an ankle and within 0.25 m of it
// horizontally (the feet; positive = the feet point forward). An ankle more
// than 3 ankle heights (ModelSpec::ankle_height_fraction) above z = 0 has no
// foot points. *count (if not null) receives the number of such points; 0
// points give 0.
double FeetForwardOffset(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points,
                         int* count = nullptr);

// Offset (m) of the head joint from the neck along the body's horizontal
// forward direction (positive = the head in front of the neck).
double HeadForwardOffset(const BodyModel& model, const Pose& pose);

// True if a sample of a forearm (elbow to wrist) lies closer than
// clearance_m to the spine segment (InitOptions::torso_clearance_fraction).
// clearance_m <= 0 gives false.
bool ArmInsideTorso(const BodyModel& model, const Pose& pose, double clearance_m);

// The smaller of the two thighs' forward components (along the body x axis)
// as a fraction of the thigh length: 1 = both thighs horizontal forward.
double ThighsForward(const BodyModel& model, const Pose& pose);

// Body height from medial points of a standing person: the 99th percentile
// of z divided by the head centre's height fraction (0.935, Drillis-Contini).
// Returns 0 when there are fewer than 50 points.
double EstimateHeightFromPoints(const std::vector<Vec3>& points);

enum class Prediction {
  kPrevious,          // guess(t+1) = pose(t) (paper's choice, default)
  kConstantVelocity,  // guess(t+1) = pose(t) + (pose(t) - pose(t-1)), per parameter
  kParticleFilter,    // best of N noisy copies of pose(t) by likelihood, then fit
};

struct TrackerOptions {
  // Per-frame fit. Its angle_prior_sigma_rad is set by the tracker from
  // angle_prior_rad_per_s when that is > 0.
  FitOptions fit;
  // The temporal prior (docs/results/fit.md, sessions 10 and 11): every fit
  // of a tracked frame pulls the 18 joint angles towards the prediction's
  // with sigma = angle_prior_rad_per_s / fps (0.05 rad at 27 fps), so that
  // a frame whose points are ambiguous keeps the last pose where they allow
  // it. Measured on the walk (23.4 -> 21.2 mm, 4 -> 1 frames > 100 mm), the
  // kick at 27 and 13.5 fps and the size experiment. 0 = the paper's fit
  // (or fit.angle_prior_sigma_rad as given); >= 0.
  double angle_prior_rad_per_s = 1.35;
  InitOptions init;
  Prediction prediction = Prediction::kPrevious;
  int num_particles = 100;           // kParticleFilter; >= 1
  double particle_sigma_rad = 0.08;  // noise of each joint angle per particle; > 0
  double particle_sigma_m = 0.02;    // noise of the root position per particle; > 0
  uint32_t seed = 1;                 // particle noise
  double fps = 27.0;                 // frame rate for the speed checks; > 0
  // Lost-frame detection (0 disables each check).
  // A head/limb segment is unsupported with fewer points than
  // min_limb_support, or fewer per metre than min_support_ratio x the median
  // over head and limbs (a limb folded onto its neighbour).
  double min_limb_support = 3.0;      // >= 0
  double min_support_ratio = 0.3;     // [0, 1); 0 disables the relative test
  int likelihood_window = 30;         // frames of the running median; >= 1
  double likelihood_drop = 1.5;       // nats/point below the running median; >= 0
  double max_root_speed_mps = 4.0;    // pelvis speed; >= 0
  double max_joint_speed_mps = 15.0;  // any joint's speed; >= 0
  // A body tracked facing against its own travel (the mirrored start of
  // the lead's grid cell 1.0 px / 4 cm was tracked walking backwards for 137
  // frames): when the pelvis moved more than backwards_min_travel_m in the
  // last backwards_window_s seconds, horizontally and within 60 degrees of
  // the opposite of the mean facing over those frames, the frame is flagged
  // and re-initialized (kept if more likely); the window then restarts, so
  // a person who really walks backwards costs one initialization per
  // window. 0 disables; >= 0.
  double backwards_window_s = 1.0;
  double backwards_min_travel_m = 0.3;  // > 0
  bool reinitialize = true;           // re-initialize flagged frames (else only flag)
  // With an angle prior (fit.angle_prior_sigma_rad > 0): every fit of a
  // tracked frame (the fit from the prediction, the limb re-seeds, the
  // fitter's limb rescue) is pulled towards the prediction's angles; false =
  // each fit towards its own starting angles (a re-seed towards its guessed
  // direction). Re-initializations are pulled towards their own start.
  bool prior_towards_prediction = true;
  // A limb whose re-seeds failed this many frames in a row (still
  // unsupported) is re-seeded with its joints outside the prior: the
  // prediction no longer says where it is (a wrong start's arm was held
  // there for 100 frames). 0 = never; >= 0.
  int prior_free_after_failures = 2;
  // An arm held inside the torso by points there: when its forearm comes
  // closer to the spine segment than this fraction of the height (at any of
  // its samples, as InitOptions::torso_clearance_fraction judges a start's
  // candidates) while neither of its segments lost its support on the
  // frame (those are the limb re-seeds'), the arm is re-seeded (limb_seeds
  // directions, its joints outside the angle prior) and the most likely
  // re-seed whose forearm is clear replaces it if it is at least as likely.
  // Any frame with a pose, after the limb re-seeds. On the size bench such
  // arms were tracked for tens of frames, supported (the walk at 20 %, seed
  // 15: a forearm 1.4-6.6 cm from the spine on frames 0-18, 35-54 degrees
  // off; at 10 %, seed 9: 0.6-5.2 cm on frames 0-10, then 8-9.6 cm to frame
  // 34), where the truth's forearms keep >= 11.8 cm (joints) away. 0.04 (7
  // cm at 1.75 m), not the start's 0.055: at 0.055 the rule also fired on
  // forearms brushing the torso for a frame or two (the kicks 9.2-10.4 cm,
  // moderate mask noise 9.6 cm; a value set between those runs). Taken
  // without the last two conditions, clear re-seeds of arms that had just
  // lost their support or that the points preferred inside went to worse
  // places (moderate noise 9 -> 15 frames > 100 mm at 0.055, kick27 12 -> 13
  // and 20 % seeds 6, 7 5 -> 8, 0 -> 4 frames at 0.04); docs/results/size.md,
  // session 17. On by default (0.04): the whole bench (`--seeds 15`) with it
  // against without, frames with a bone > 30 degrees off per 100 at 10 / 20 /
  // 30 %: 2.4 / 5.1 / 46.3 -> 0.1 / 3.7 / 42.3 (20 % seed 15 19 -> 0, 10 % seed
  // 9 35 -> 0, 30 % seed 9 62 -> 20); the walk, the kicks, moderate noise and
  // the colour images byte-identical; strong mask noise 59.0 mm / 83 -> 60.7 mm
  // / 85 frames > 100 mm (it fires on 17 of its frames). 0 disables; [0, 0.2).
  double arm_torso_clearance_fraction = 0.04;
  int limb_seeds = 6;                 // directions tried per unsupported limb; >= 1
  // Back-off: after the n-th failed re-seed in a row (the limb still
  // unsupported), a limb waits min(2^(n-1) - 1, limb_retry_frames) frames
  // before the next one (0, 1, 3, 7, then 10): a limb hidden in the hull,
  // or the chair of the real capture, made every frame re-seed it (fit 300
  // ms per frame on data/real/uu-4cam), while on the walk a second or third
  // try a frame later often brings an arm back (a fixed 10-frame wait kept
  // a wrong right arm on frames 21-58). The count and the wait restart when
  // the limb's support returns. 0 = re-seed on every frame; >= 0.
  // Default 0: with 10 (or 3) the kick (CMU 10_06, 129 frames) lost both
  // legs on frames 82-108 (67.6 mm, max 813 mm; 0: 47.9 mm, max 690 mm);
  // for a capture with a chair or a hidden limb, 10 cuts the fit from 81 to
  // 7 ms per frame (median, data/real/uu-4cam frames 0-59).
  int limb_retry_frames = 0;
  // Patience: a limb (chain) unsupported on at least limb_patience_frames
  // of the last limb_patience_window frames is re-seeded at most once every
  // limb_patience_period frames, or sooner on the first frame its support
  // (the points its segments explain after the fit from the prediction)
  // exceeds its support when its last re-seed failed by more than
  // limb_patience_support_rise points (scaled, like min_limb_support, by
  // the share of points the budget keeps). Meanwhile the limb stays where
  // the fit from the prediction puts it (under the temporal prior: near the
  // prediction). A window, not the failures in a row of limb_retry_frames:
  // on the bundled real capture (data/real/uu-4cam, a chair, 4 cameras on
  // one side) a limb is unsupported on 109 of frames 0-149 in runs of 2-23
  // broken by single supported frames, and its 6 re-seeds on each of them
  // doubled the fit's CPU (62 -> 129 ms median, docs/results/fit.md session
  // 11); limb_retry_frames's early waits cost the kick its legs (session 4).
  // Off by default: K 8 (W 16, M 10) cuts that capture's fit from 149 to
  // 29 ms per frame (median, frames 0-149) but makes the size bench's 20 %
  // seed 1 worse (4 -> 13 frames with a bone > 30 deg off); walk, kick13
  // unchanged, kick27 35.5 -> 35.4 mm. docs/results/tracking.md, session
  // 12. frames: 0 = never, else in [1, window]; window in [1, 32]; period
  // >= 1; rise >= 0.
  int limb_patience_frames = 0;
  int limb_patience_window = 16;
  int limb_patience_period = 10;
  double limb_patience_support_rise = 3.0;
  // A model of the wrong proportions (paper §5: segment lengths 20 % off)
  // cannot both stand on the floor and reach the head's points: with a
  // spine too long and the feet held on the floor (FitOptions::
  // floor_contact_sigma_m) the neck ends at the chin and the head folds
  // forward (walk, 20 % error, seeds 2 and 4: the head > 30 degrees off on
  // 85 and 66 of 100 frames). With floor_from_top, the initialization
  // measures how much taller the model stands in its first pose than the
  // points (StatureExcess); if more than floor_from_top_tolerance_m, the
  // floor contact's target is lowered by that much for the rest of the
  // track (FitOptions::floor_contact_offset_m): the body hangs from its
  // head's points, the feet pass through the floor, and every bone keeps
  // its direction. A model that stands shorter is left on the floor (its
  // head stretches up, no bone turns), and so is one of the right size: the
  // measure depends on how the head's points spread (the right model
  // measures -80 to -20 mm on the walk's frames 0, 100, 200, 300 and the
  // kick's frame 0, +50 to +65 mm on fit/synthetic_points' walk), hence the
  // tolerance; docs/results/size.md. >= 0.
  bool floor_from_top = true;
  double floor_from_top_tolerance_m = 0.08;
  // Point budget: a frame with more points is tracked on max_fit_points of
  // them, every (n / max_fit_points)-th in a spatial order of the set
  // (SpatialOrder: an even spread that keeps their distribution, hence the
  // mixture's weights and the log-likelihood per point, and the same subset
  // whatever order the points come in). The support thresholds given in
  // points (min_limb_support, InitOptions::min_limb_support,
  // FitOptions::limb_rescue_min_points) shrink by the share kept. The fit's
  // time is linear in the points: the real seated capture (data/real/uu-4cam,
  // 4 cameras, a fat hull) gives 4 400-5 800 medial points per frame, ~80 %
  // of them phantom volume the outlier class takes, where the synthetic walk
  // and kick give 760-1 600 (unchanged by 2000); docs/results/tracking.md,
  // session 8. 0 = no budget; else >= FitOptions::min_points.
  int max_fit_points = 2000;
  // The body model adapts to the person (fit/length_adaptation.h): once
  // adapt_lengths_frames frames have a pose (initialized, tracked or a limb
  // recovered; one every adapt_lengths_stride frames from the start),
  // AdaptSegmentLengths estimates the 12 segment lengths from them, and the
  // track goes on with that model (the floor offset of floor_from_top is
  // measured again on it); the earlier frames keep their poses. The factors
  // are in TrackResult::length_factors and that frame's message.
  // docs/results/size.md, session 9. frames >= 1, stride >= 1. On by
  // default since session 10, for the spine alone and only beyond the
  // estimator's bias (LengthAdaptOptions::segments, ::min_change): a model
  // of the right size keeps its lengths (walk, kick byte-identical), the
  // size bench's 20 % goes 27.4 -> 9.2 frames off per 100. Four frames
  // since session 12: the frames before the adaptation are tracked on the
  // wrong model (a spine 20 % long folds the head until it is shortened),
  // and four give the spine's estimate as well as eight (size bench 20 %:
  // 34 -> 17 frames off per 500; on the right-size captures it stays
  // within min_change, 0.99-1.01; docs/results/size.md, session 12).
  bool adapt_lengths = true;
  int adapt_lengths_frames = 4;
  int adapt_lengths_stride = 1;
  LengthAdaptOptions adapt;
  // The start fitted again once the lengths are known: on the first frame
  // with a pose after the length adaptation has run (adapted or kept), every
  // earlier frame with a pose is fitted again, backwards from that frame's
  // pose, each from the next one's new pose and under the angle prior
  // towards it, on the model in use from then on. Their results come in
  // that frame's TrackResult::revised; until then every result says
  // TrackResult::revisable, and a writer that streams them holds them back:
  // the start's output waits adapt_lengths_frames + 1 frames (at most
  // 2 adapt_lengths_frames adapt_lengths_stride + 1: past it the window
  // closes and nothing is fitted again). The start only (not after Reset).
  // The start's own errors, tracked before the track had settled or on the
  // wrong model (a forearm against the hip on frame 0, a head folded on a
  // spine too long), are fitted again from a pose found since;
  // docs/results/size.md, session 13. Needs adapt_lengths.
  bool revise_start = true;
  // A frame fitted again is kept only when its points' log-likelihood (per
  // point, FitSummary::log_likelihood) is at most this much below its first
  // fit's (nats per point, >= 0); the frames before it are still fitted
  // from its new pose. Size bench (session 13): the start's errors fixed
  // lose up to 0.037 (a forearm leaning onto the hip's points explains them
  // better than the truth's), a head folded by the adaptation at 30 % and
  // carried back loses 0.048-0.10: 0.04 keeps the first, not the second;
  // a value fitted to those runs.
  double revise_start_max_loss_nats = 0.04;
  // The start's facing chosen again on the frame that fits the start again
  // (revise_start): the automatic initialization runs once more on that
  // frame's points, on the model in use (the adapted one); when its body
  // faces more than 90 degrees away from the tracked one and explains the
  // points better (per point, under the tracking fit's mixture), and the
  // earlier frames fitted again from it are on average more likely than
  // their first fits, the frame is re-initialized from it and the start is
  // fitted again from there.
  // A standing start is nearly symmetric front to back: on a model 10 %
  // off the start chose the body turned round (the walk, 10 % seed 14: 73
  // frames "tracked" facing backwards, the head 46-52 degrees off, until
  // the person had walked far enough for the travel check at frame 73);
  // docs/results/size.md, session 14. A start facing the same way leaves
  // the track unchanged (one initialization's cost). Needs revise_start.
  bool revise_start_facing = true;
  void Check() const;
};

// Indices of the points ThinPoints keeps out of n for a budget of `budget`
// (all of them when n <= budget or budget <= 0): floor(k n / budget) for k =
// 0 .. budget - 1, increasing.
std::vector<int> ThinPointIndices(int n, int budget);

// The points' indices in a spatial order that depends on the set only, not
// on the order they come in: by the Morton (Z-order) key of their 1 mm grid
// cell from the points' lower corner, ties by x, y, z, then index. The
// point budget thins in this order (TrackerOptions::max_fit_points), so the
// same points give the same fit whatever produced them (the two hull methods
// give the real capture's medial points in different orders).
std::vector<int> SpatialOrder(const std::vector<Vec3>& points);

// How much taller (m) the model stands at `pose` than the person the points
// show: the height of the head primitive's far end (its end plus the head's
// extension) above the lower ankle, minus the height of the points' top
// (99th percentile of z) above the model's ankle height over the floor
// (z = 0). A pose's vertical position does not matter. Fewer than 50 points
// give 0.
double StatureExcess(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points);

// How far up a pose reaches compared with standing: the height of the head
// primitive's far end (as in StatureExcess) above the lower ankle at `pose`,
// over the same at the rest pose (upright, every joint angle 0). Scaling the
// model does not change it: 1 standing straight, ~0.7 seated on a chair.
double StandingExtentFraction(const BodyModel& model, const Pose& pose);

// The standing height H (m) of a person whose top is top_m (z, the measure
// TrackOptions::height_* takes as a standing person's height) while they hold
// the pose `pose` fitted on `model`: of the standing height, the part from the
// ankle to the head primitive's far end (e H, StandingExtentFraction's
// denominator) shrinks to `fraction` of itself, the floor to the ankle and
// the head's top above its far end stay, so top = H (1 - e (1 - fraction)).
// A seated person's hull top is ~0.75 of their height. A fraction <= 0 gives
// top_m.
double StatureFromPose(const BodyModel& model, const Pose& pose, double top_m);

// Limb chains of the local re-initialization: head, left arm, right arm,
// left leg, right leg (TrackerState::limb_wait).
inline constexpr int kNumLimbChains = 5;

enum class FrameStatus {
  kNotRun,
  kInitialized,    // automatic initialization (first frame, or after kLost)
  kTracked,        // fitted from the prediction, no check failed
  kLimbRecovered,  // a limb lost its support and was re-seeded
  kReinitialized,  // the frame looked lost and was re-initialized globally
  kSuspect,        // a check failed and re-initialization did not help
  kNoPoints,       // too few points: no estimate, the track continues from the last pose
};

const char* FrameStatusName(FrameStatus s);

// One frame's fitted pose as the tracker reports it: the parameters, the
// kinematics, the fit that produced them and the model's segment lengths.
struct FittedPose {
  PoseParams params = PoseParams::Zero();  // the 24 parameters (skeleton_model.h)
  std::array<Vec3, kNumSegments> segment_start{};
  std::array<Vec3, kNumSegments> segment_end{};
  JointPositions joints{};  // 15-joint table (BodyModel::Joints for the mapping)
  FitSummary fit;           // the fit that produced the pose
  // Segment lengths / the starting model's (TrackerOptions::adapt_lengths);
  // all 1 until they are adapted.
  std::array<double, kNumSegments> length_factors{};
};

struct TrackResult : FittedPose {
  int frame = 0;  // index of the Step() call
  FrameStatus status = FrameStatus::kNotRun;
  std::string message = "not run";
  bool has_pose = false;
  // Checks.
  std::array<bool, kNumSegments> unsupported{};
  bool low_likelihood = false;
  bool too_fast = false;
  bool walking_backwards = false;  // TrackerOptions::backwards_window_s
  double running_median_log_likelihood = 0.0;
  double floor_offset_m = 0.0;  // floor contact offset in use (TrackerOptions::floor_from_top)
  bool lengths_adapted = false;  // length_factors changed on this frame
  int candidates_tried = 0;  // fits beyond the first (re-initialization)
  double total_ms = 0.0;
  // TrackerOptions::revise_start: this frame's pose may still be replaced by
  // a later result's `revised` (hold it back when streaming), and the
  // earlier frames this one fitted again (ReviseResult applies one).
  bool revisable = false;
  struct Revision {
    int frame = 0;  // TrackResult::frame of the frame fitted again
    FittedPose pose;
  };
  std::vector<Revision> revised;
  std::string BriefReport() const;
};

// Puts `revision` (of result->frame) into *result: pose, joints, fit and
// length factors; the status stays, the message says it was fitted again
// on frame `by`.
void ReviseResult(const TrackResult::Revision& revision, int by, TrackResult* result);

// What the tracker remembers between frames, for checkpoints (`skelcap track
// --resume`, pipeline/track.h): restoring it into a Tracker built with the
// same model and options makes the following Step() calls give exactly the
// results an uninterrupted tracker would give.
struct TrackerState {
  int frame = 0;  // Step() calls so far
  bool initialized = false;
  Pose last, before_last;
  bool have_before_last = false;
  bool last_good = false;
  int frames_since_pose = 1;
  JointPositions last_joints{};
  std::vector<double> recent_log_likelihoods;  // the running-median window, oldest first
  // Frames each limb chain still waits before its next re-seed (back-off).
  std::array<int, kNumLimbChains> limb_wait{};
  std::array<int, kNumLimbChains> limb_failures{};  // failed re-seeds in a row
  // Patience (TrackerOptions::limb_patience_frames), per chain: bit k set =
  // unsupported k + 1 frames ago (bit 0: the last frame); frames left
  // before the next re-seed; the support (points) after the fit from the
  // prediction on the frame its last re-seed failed.
  std::array<uint32_t, kNumLimbChains> limb_weak_history{};
  std::array<int, kNumLimbChains> limb_patience_wait{};
  std::array<double, kNumLimbChains> limb_failed_support{};
  double floor_offset_m = 0.0;  // of the floor contact (TrackerOptions::floor_from_top)
  // Pelvis (x, y) and facing (x, y) of the frames since the travel window
  // restarted, oldest first (TrackerOptions::backwards_window_s).
  std::vector<std::array<double, 4>> travel;
  std::string rng;                                  // std::mt19937 state (operator<< text)
  // Length adaptation (TrackerOptions::adapt_lengths): the factors in use
  // (all 1 = the starting model; empty = all 1), and the frames collected
  // for it so far (points and poses).
  std::vector<double> length_factors;
  std::vector<std::vector<Vec3>> adapt_points;
  std::vector<Pose> adapt_poses;
  // TrackerOptions::revise_start: results are still revisable; the
  // adaptation has run (the next frame with a pose revises); the frames
  // with a pose so far, to fit again: points, radii (empty = none), Step()
  // index.
  bool revise_open = false;
  bool revise_due = false;
  std::vector<std::vector<Vec3>> revise_points;
  std::vector<std::vector<double>> revise_radii;
  std::vector<int> revise_frames;
  std::vector<double> revise_log_likelihoods;  // their first fits'
};

class Tracker {
 public:
  // Copies the model. Throws skelcap::Error on invalid options.
  Tracker(const BodyModel& model, const TrackerOptions& options);

  // Points beyond TrackerOptions::max_fit_points are thinned first
  // (TrackResult::fit.num_points says how many the fit used).
  TrackResult Step(const std::vector<Vec3>& points);
  // The same with the points' medial ball radii (m, one per point), which the
  // tracking fits' limb rescue uses (FitOptions::limb_rescue_min_points).
  TrackResult Step(const std::vector<Vec3>& points, const std::vector<double>& radii_m);
  // Forgets the track; the next Step initializes.
  void Reset();
  // The model in use (after a length adaptation, the adapted one).
  const BodyModel& model() const { return model_; }
  // The options in use (fit.angle_prior_sigma_rad set from angle_prior_rad_per_s).
  const TrackerOptions& options() const { return options_; }
  // Segment lengths / the starting model's (all 1 until adapted).
  const std::array<double, kNumSegments>& length_factors() const { return length_factors_; }
  // Checkpoints (TrackerState).
  TrackerState state() const;
  void Restore(const TrackerState& state);  // throws skelcap::Error on a bad rng text

 private:
  TrackResult StepOn(const std::vector<Vec3>& points);  // the budget applied
  // The point budget (max_fit_points): above it an even thinning of the
  // points, and of **radii when it is not null (then pointed at the kept
  // radii), into thin_points_ / thin_radii_, with kept_share_ set; otherwise
  // the points themselves.
  const std::vector<Vec3>& ApplyBudget(const std::vector<Vec3>& points,
                                       const std::vector<double>** radii);
  Pose Predict();
  void Check(const std::vector<Vec3>& points, const Pose& pose, const FitSummary& fit,
             TrackResult* result) const;
  // TrackerOptions::limb_patience_frames: the chain was unsupported often
  // enough lately.
  bool ChainPatient(int chain) const;
  bool RecoverLimbs(const std::vector<Vec3>& points, const std::array<bool, kNumSegments>& limbs,
                    Pose* pose, FitSummary* fit, TrackResult* result);
  // TrackerOptions::arm_torso_clearance_fraction: an arm whose forearm lies
  // inside the torso at *pose is re-seeded (then *pose, *fit, the checks,
  // the status and the message change); returns whether one was.
  bool ClearArmsFromTorso(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                          TrackResult* result);
  void Fill(const Pose& pose, TrackResult* result) const;

  // The length adaptation's collection and, when due, the adaptation itself
  // (then *pose, *fit and result's message change).
  void AdaptLengths(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                    TrackResult* result);
  void SetLengthFactors(const std::array<double, kNumSegments>& factors);
  // TrackerOptions::revise_start, at the end of a Step() (pose: its final
  // pose, nullptr without one): keeps the frame for the revision, or
  // revises the window (ReviseWindow) when the adaptation has run; closes
  // the window past its length; sets result->revisable.
  void UpdateRevision(const std::vector<Vec3>& points, const Pose* pose, TrackResult* result);
  void ReviseWindow(const Pose& pose, TrackResult* result);
  // Every frame of the revision window fitted again backwards from `pose`
  // (window order; ReviseWindow keeps those within the loss margin).
  std::vector<TrackResult::Revision> FitWindowAgain(const Pose& pose);
  // TrackerOptions::revise_start_facing, on the revising frame.
  void ReviseFacing(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                    TrackResult* result);
  // Closes the revision window: nothing is fitted again from now on.
  void CloseRevision();

  BodyModel start_model_;  // as given
  BodyModel model_;        // in use
  std::array<double, kNumSegments> length_factors_{};
  std::vector<std::vector<Vec3>> adapt_points_;
  std::vector<Pose> adapt_poses_;
  // TrackerOptions::revise_start (TrackerState::revise_*).
  bool revise_open_ = false;
  bool revise_due_ = false;
  std::vector<std::vector<Vec3>> revise_points_;
  std::vector<std::vector<double>> revise_radii_;
  std::vector<int> revise_frames_;
  std::vector<double> revise_ll_;
  TrackerOptions options_;
  PoseFitter fitter_;
  std::mt19937 rng_;
  int frame_ = 0;
  bool initialized_ = false;
  Pose last_, before_last_;
  bool have_before_last_ = false;
  bool last_good_ = false;
  int frames_since_pose_ = 1;
  JointPositions last_joints_{};
  JointAngles prior_mean_ = JointAngles::Zero();  // the frame's prediction (prior_towards_prediction)
  const std::vector<Vec3>* current_points_ = nullptr;  // valid during Step()
  std::vector<double> recent_ll_;
  std::array<int, kNumLimbChains> limb_wait_{};
  std::array<int, kNumLimbChains> limb_failures_{};
  std::array<uint32_t, kNumLimbChains> limb_weak_history_{};
  std::array<int, kNumLimbChains> limb_patience_wait_{};
  std::array<double, kNumLimbChains> limb_failed_support_{};
  std::vector<std::array<double, 4>> travel_;  // TrackerState::travel
  // Point budget (max_fit_points): the kept points and radii of this frame,
  // and the share kept (scales the support thresholds; 1 without thinning).
  std::vector<Vec3> thin_points_;
  std::vector<double> thin_radii_;
  double kept_share_ = 1.0;
  // options_.fit.floor_contact_offset_m is the track's (floor_from_top).
};

}  // namespace skelcap
