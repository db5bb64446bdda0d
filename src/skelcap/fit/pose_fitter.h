// Fitting the skeletal model to medial-axis points by EM (paper §4.1-4.2).
//
// Generative model: point X_i belongs to segment j with prior
// P(a_i = j) ∝ length_j (primitive length incl. extension), and given that,
// its distance to the segment is N(d(X_i, s_j); 0, sigma_j^2) (1-D, 1/m).
// Optionally a uniform outlier class (Horaud et al. 2009) with prior
// outlier_probability and density 1 / outlier_range_m over the distance, so
// phantom-volume points need not be explained by a limb.
//
// E-step: w_ij = P(a_i = j | X_i, S) over all 12 segments (+ outlier).
// M-step: minimise sum_ij w_ij d^2 / (2 sigma_j^2) (+ joint-limit penalties)
// by Levenberg-Marquardt (SkeletonProblem), keeping per point only its
// `nearest_segments` most probable segments (paper §5.4).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/dense_lm.h"
#include "skelcap/fit/skeleton_problem.h"

namespace skelcap {

enum class LmBackend {
  kDenseLm,  // fit/dense_lm.h, normal equations from sparse rows (default: fastest)
  kCeres,    // ceres::Solver, LM with dense normal Cholesky, same residuals/Jacobians
};

struct FitOptions {
  int max_em_iterations = 15;        // E+M rounds; >= 1
  int lm_iterations_per_m_step = 1;  // LM linearizations per M-step (generalised EM); >= 1
  // Stop when the mean log-likelihood per point changes by less (nats); >= 0.
  double em_tolerance = 1e-3;
  int nearest_segments = 2;       // segments kept per point in the M-step; 1..12
  double min_pair_weight = 1e-3;  // drop attachments with smaller w_ij; [0, 1)
  double sigma_scale = 1.0;       // multiplies every segment sigma; > 0
  // Deterministic annealing: the first EM rounds use sigmas multiplied by
  // anneal_start_scale, shrinking geometrically to 1 over anneal_iterations
  // rounds, so that limbs a few sigmas away from their points still attract
  // them. anneal_start_scale = 1 disables; >= 1. anneal_iterations >= 1.
  double anneal_start_scale = 3.0;
  int anneal_iterations = 3;
  // Uniform outlier class (see header comment). On by default: measured on
  // the synthetic walk (docs/results/fit.md) it removes the pull of phantom
  // and stray points on the torso.
  bool outlier_class = true;
  double outlier_probability = 0.05;  // its prior; (0, 1)
  double outlier_range_m = 2.0;       // its density is 1 / range over the distance; > 0
  double limit_sigma_rad = 0.01;      // soft joint-limit penalty width; 0 disables limits
  // Pull of the joint angles towards the initial guess (a temporal prior when
  // tracking, rad); 0 disables.
  double angle_prior_sigma_rad = 0.0;
  // Floor contact (m): the lower ankle is pulled to the model's ankle height
  // above z = 0 with this sigma (fit/skeleton_problem.h): the medial points
  // alone leave the body's height nearly free. 0 disables (a capture whose
  // floor is not z = 0, or a jump); >= 0. Measured on the synthetic walk
  // (docs/results/fit.md, session 5): the common vertical error's sd over
  // frames 27 -> 20 mm, MPJPE 36.0 -> 31.9 mm.
  double floor_contact_sigma_m = 0.01;
  // Added to the floor contact's target (the model's ankle height), m; any
  // finite value. The tracker lowers it for a model that stands taller than
  // the person (TrackerOptions::floor_from_top); 0 = the model's own.
  double floor_contact_offset_m = 0.0;
  // Limb rescue (docs/results/fit.md, session 6). A forearm or shin stuck
  // in a wrong basin leaves its own points to the outlier class (on the
  // walk's episodes the truth forearm's points lie > 5 cm from every fitted
  // segment) and annealing does not reach them. After EM, per forearm/shin:
  // the points with outlier responsibility > 0.5, medial ball radius rho <=
  // limb_rescue_max_radius_m (a forearm, rho 2-3.5 cm, cannot explain a
  // torso point, rho ~10 cm) and distance 0.25..1.2 primitive lengths from
  // the elbow/knee; among the directions towards each of them, the one whose
  // primitive passes within 3 sigma of the most. When that many are at least
  // limb_rescue_min_points and limb_rescue_support_ratio x the limb's
  // current support, the limb is pointed there, EM runs again, and the more
  // likely result is kept (subject to the checks below). Needs outlier_class
  // and the points' radii (PoseFitter::SetPointRadii): without radii no
  // rescue runs. 0 disables; >= 0.
  int limb_rescue_min_points = 15;
  // A limb that explains many points is not moved for a few stray ones; >= 0.
  double limb_rescue_support_ratio = 0.75;
  // Arms, legs (walk: forearm rho p90 3.6 cm, shin 5.3, thigh median 6.6,
  // torso 10-11); > 0.
  std::array<double, 2> limb_rescue_max_radius_m{0.045, 0.06};
  // A rescue is kept only if the limb does not end folded onto its parent
  // (elbow/knee flexion above this, rad; the walk's truth reaches 1.24, the
  // kick's 1.71) nor, for an arm, with the wrist inside the torso (closer to
  // the spine segment than this fraction of the height; the walk's truth
  // wrists stay >= 0.09 H away); unexplained points inside the torso are not
  // rescue targets for arms. (0, pi] and [0, 1).
  double limb_rescue_max_flexion_rad = 1.9;
  double limb_rescue_torso_clearance_fraction = 0.055;
  // Rescue on the points' verdict under the angle prior (docs/results/fit.md,
  // session 12). With angle_prior_sigma_rad > 0, a rescue is kept only when
  // its mean log-likelihood per point (the points' term, without the prior)
  // beats the pose held before it by this margin (nats/point), and each
  // rescue is fitted twice: under the prior (which pulls the limb back
  // towards the prediction) and with the rescued limb's own joint
  // (elbow/knee) left out of it, the rest of the body under it; the more
  // likely acceptable one is kept. Measured on the bench captures: 0.02 (walk
  // frames 127 and 137, phantom and stray points, gain 0.016-0.018; the
  // moderate-noise forearm's freed rescues 0.007-0.19). Without the prior the rule
  // is the one above (any gain). 0 = the session-11 rescue (no margin, under
  // the prior only); >= 0.
  double limb_rescue_free_margin_nats = 0.02;
  // Head-top term (fit/skeleton_problem.h; docs/results/tracking.md,
  // session 13). At each E-step "the top" is found at the current pose: the
  // head_top_rank-th highest medial ball top (point z + its radius: the
  // surface above it) among the points within head_top_radius_m
  // horizontally of the neck, above the neck, and nearer the head's
  // primitive than every arm's (a raised hand is the arm's; a phantom
  // beside the body is outside the radius). The M-step then pulls the head
  // primitive's far end up to that top minus head_top_gap_m, with sigma
  // head_top_sigma_m, never down, and by at most 2 sigma per M-step (a
  // target far above pulls by steps: at once it bent the whole body). The
  // gap: the person's top stands above the model's head tip by 0.085-0.118 m
  // (p10-p90, median 0.103) on the synthetic walk's tracked frames, so 0.12
  // leaves a well-tracked head alone. Needs the points' radii
  // (PoseFitter::SetPointRadii: the tracking fits have them, the automatic
  // initialization does not); fewer than head_top_rank qualifying points:
  // no pull in that M-step. Off by default; on in the one-sided-rig preset
  // (data/configs/real_one_sided.toml, sigma 0.02: the real seated capture's
  // head 3.5 cm higher, frames with a joint step > 15 cm 32 -> 3; the walk
  // 21.3 mm either way, kick27 35.6 -> 35.3 mm). sigma 0 disables, >= 0;
  // radius > 0; gap finite; rank >= 1.
  double head_top_sigma_m = 0.0;
  double head_top_radius_m = 0.25;
  double head_top_gap_m = 0.12;
  int head_top_rank = 5;
  LmBackend backend = LmBackend::kDenseLm;
  DenseLmOptions lm;    // tolerances of each M-step (max_iterations is overridden)
  int min_points = 20;  // fewer points: status kTooFewPoints, pose unchanged; >= 1
  // Throws skelcap::Error naming the field out of range.
  void Check() const;
};

struct FitSummary {
  enum class Status { kNotRun, kConverged, kMaxIterations, kTooFewPoints, kFailed };
  Status status = Status::kNotRun;
  std::string message = "not run";
  int num_points = 0;
  int em_iterations = 0;
  int lm_iterations = 0;                // total linearizations over all M-steps
  int num_pairs = 0;                    // attachments in the last M-step
  double initial_log_likelihood = 0.0;  // mean per point at the initial pose (nats)
  double log_likelihood = 0.0;          // mean per point at the final pose (nats)
  double final_cost = 0.0;              // last M-step objective
  // Expected number of points attached to each segment (sum_i w_ij) and to
  // the outlier class, at the final pose.
  std::array<double, kNumSegments> segment_support{};
  double outlier_support = 0.0;
  int rescues_tried = 0;     // limb rescues run (FitOptions::limb_rescue_min_points)
  int rescues_accepted = 0;  // of those, kept (more likely)
  DenseLmSummary::Termination last_lm_termination = DenseLmSummary::Termination::kNotRun;
  double e_step_ms = 0.0;
  double m_step_ms = 0.0;
  double total_ms = 0.0;
  std::string BriefReport() const;
};

const char* FitStatusName(FitSummary::Status s);

// E-step alone at a pose: mean log-likelihood per point (nats) and, if
// support != nullptr, sum_i w_ij per segment. For scoring candidates.
double PoseLogLikelihood(const BodyModel& model, const std::vector<Vec3>& points,
                         const FitOptions& options, const Pose& pose,
                         std::array<double, kNumSegments>* support = nullptr);

// The top of the person's points above the head at a pose, as the head-top
// term finds it (FitOptions::head_top_sigma_m, _radius_m, _rank; the
// radii m, one per point): z of the head_top_rank-th highest medial ball
// top (m), NaN if fewer points qualify. For tests and diagnostics.
double HeadTopOfPoints(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points,
                       const std::vector<double>& radii_m, const FitOptions& options);

// Reusable fitter (buffers kept between frames). Not thread-safe; use one per
// thread. `model` must outlive the fitter.
class PoseFitter {
 public:
  explicit PoseFitter(const BodyModel* model);

  // Fits *pose (in: initial guess, out: result) to the points (world, m).
  // Expected data outcomes (too few points, not converged) are in the summary.
  FitSummary Fit(const std::vector<Vec3>& points, const FitOptions& options, Pose* pose);

  // Medial ball radii of the points of the following Fit() calls (m, same
  // order and size as their points; nullptr = unknown, the default). The
  // vector must outlive those calls. Only the limb rescue
  // (FitOptions::limb_rescue_min_points) and the head-top term
  // (FitOptions::head_top_sigma_m) use them; a size mismatch throws
  // skelcap::Error.
  void SetPointRadii(const std::vector<double>* radii_m) { radii_m_ = radii_m; }
  const std::vector<double>* point_radii() const { return radii_m_; }

  // The angle prior's mean for the following Fit() calls
  // (FitOptions::angle_prior_sigma_rad): a tracker passes the frame's
  // prediction, so that a fit started elsewhere (a limb re-seed, the limb
  // rescue's guess) is pulled towards where the body was, not held at its own
  // guess. nullptr (the default) = each fit's starting angles. The angles
  // must outlive those calls.
  void SetAnglePriorMean(const JointAngles* mean) { prior_mean_ = mean; }
  // Angles the prior leaves free in the following Fit() calls (a limb lost
  // for several frames: the prediction no longer says where it is); all
  // false by default.
  void SetAnglePriorFree(const std::array<bool, kNumJointAngles>& free) { prior_free_ = free; }

 private:
  // EM from *pose (no rescue). outlier_weight (if not null) receives each
  // point's outlier responsibility at the final pose.
  FitSummary RunEm(const std::vector<Vec3>& points, const FitOptions& options, Pose* pose,
                   std::vector<double>* outlier_weight = nullptr);

  const BodyModel* model_;
  std::vector<PointSegmentPair> pairs_;
  std::vector<double> outlier_weight_;
  std::vector<double> head_tops_;  // FitOptions::head_top_sigma_m's buffer
  const std::vector<double>* radii_m_ = nullptr;
  const JointAngles* prior_mean_ = nullptr;
  std::array<bool, kNumJointAngles> prior_free_{};
  DenseLmSolver lm_;
};

}  // namespace skelcap
