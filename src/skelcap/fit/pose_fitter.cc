#include "skelcap/fit/pose_fitter.h"

#include <algorithm>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <chrono>
#include <cmath>
#include <functional>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/fit/ceres_lm.h"

namespace skelcap {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Per-segment constants of the mixture: log(P(a = j)) - log(sqrt(2 pi) sigma_j)
// and 1 / (2 sigma_j^2); the outlier's log(prior * density).
struct MixtureConstants {
  std::array<double, kNumSegments> log_c{};
  std::array<double, kNumSegments> inv_2s2{};
  std::array<double, kNumSegments> inv_sigma{};
  double log_outlier = -INFINITY;
};

MixtureConstants MakeConstants(const BodyModel& model, const FitOptions& options,
                               double anneal = 1.0) {
  MixtureConstants c;
  double total = 0.0;
  std::array<double, kNumSegments> len{};
  for (int s = 0; s < kNumSegments; ++s) {
    len[s] = model.length_m(s) * (1.0 + model.spec().segments[s].extension_fraction);
    total += len[s];
  }
  const double inlier = options.outlier_class ? 1.0 - options.outlier_probability : 1.0;
  for (int s = 0; s < kNumSegments; ++s) {
    const double sigma = model.sigma_m(s) * options.sigma_scale * anneal;
    c.log_c[s] = std::log(inlier * len[s] / total) - std::log(std::sqrt(2.0 * M_PI) * sigma);
    c.inv_2s2[s] = 0.5 / (sigma * sigma);
    c.inv_sigma[s] = 1.0 / sigma;
  }
  if (options.outlier_class) {
    c.log_outlier = std::log(options.outlier_probability / options.outlier_range_m);
  }
  return c;
}

inline double SquaredDistanceToSegment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 e = b - a;
  const double ee = e.squaredNorm();
  double u = ee > 0 ? (x - a).dot(e) / ee : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  return (x - a - u * e).squaredNorm();
}

// The 12 segments as arrays of coordinates, for the E-step's loop over the
// segments of one point, two segments at a time (SSE2, part of every x86-64;
// a scalar loop elsewhere). Each squared distance is the same sequence of
// IEEE operations as SquaredDistanceToSegment, so the values are equal to the
// last bit: e = b - a and e.squaredNorm() are computed once per segment
// instead of once per point; Eigen sums a 3-vector's products as
// (x0 y0 + x1 y1) + x2 y2; u = dot / ee * 1 where ee > 0 and (dot / 1) * 0
// where ee = 0, whose sign of zero the squares drop; MAXPD / MINPD against
// 0 and 1 are std::clamp's comparisons (checked on 12 million random pairs
// against SquaredDistanceToSegment, and the walk's joints3d.csv is
// cmp-identical).
static_assert(kNumSegments % 2 == 0);
struct SegmentTable {
  alignas(16) double ax[kNumSegments], ay[kNumSegments], az[kNumSegments];
  alignas(16) double ex[kNumSegments], ey[kNumSegments], ez[kNumSegments];
  alignas(16) double divisor[kNumSegments];  // ee, or 1 where ee = 0
  alignas(16) double valid[kNumSegments];    // 1 where ee > 0, else 0

  explicit SegmentTable(const Kinematics& kin) {
    for (int s = 0; s < kNumSegments; ++s) {
      const Vec3& a = kin.base[s];
      const Vec3 e = kin.tip[s] - a;
      const double ee = e.squaredNorm();
      ax[s] = a.x();
      ay[s] = a.y();
      az[s] = a.z();
      ex[s] = e.x();
      ey[s] = e.y();
      ez[s] = e.z();
      divisor[s] = ee > 0 ? ee : 1.0;
      valid[s] = ee > 0 ? 1.0 : 0.0;
    }
  }

  void SquaredDistances(const Vec3& x, double* d2) const {
#if defined(__SSE2__)
    const __m128d x0 = _mm_set1_pd(x.x()), x1 = _mm_set1_pd(x.y()), x2 = _mm_set1_pd(x.z());
    const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0);
    for (int s = 0; s < kNumSegments; s += 2) {
      const __m128d exs = _mm_load_pd(ex + s), eys = _mm_load_pd(ey + s), ezs = _mm_load_pd(ez + s);
      const __m128d dx = _mm_sub_pd(x0, _mm_load_pd(ax + s));
      const __m128d dy = _mm_sub_pd(x1, _mm_load_pd(ay + s));
      const __m128d dz = _mm_sub_pd(x2, _mm_load_pd(az + s));
      const __m128d dot =
          _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, exs), _mm_mul_pd(dy, eys)), _mm_mul_pd(dz, ezs));
      __m128d u = _mm_mul_pd(_mm_div_pd(dot, _mm_load_pd(divisor + s)), _mm_load_pd(valid + s));
      u = _mm_min_pd(one, _mm_max_pd(zero, u));
      const __m128d rx = _mm_sub_pd(dx, _mm_mul_pd(u, exs));
      const __m128d ry = _mm_sub_pd(dy, _mm_mul_pd(u, eys));
      const __m128d rz = _mm_sub_pd(dz, _mm_mul_pd(u, ezs));
      _mm_storeu_pd(d2 + s, _mm_add_pd(_mm_add_pd(_mm_mul_pd(rx, rx), _mm_mul_pd(ry, ry)),
                                       _mm_mul_pd(rz, rz)));
    }
#else
    const double x0 = x.x(), x1 = x.y(), x2 = x.z();
    for (int s = 0; s < kNumSegments; ++s) {
      const double dx = x0 - ax[s], dy = x1 - ay[s], dz = x2 - az[s];
      const double dot = (dx * ex[s] + dy * ey[s]) + dz * ez[s];
      double u = dot / divisor[s] * valid[s];
      u = u < 0.0 ? 0.0 : (1.0 < u ? 1.0 : u);  // std::clamp(u, 0.0, 1.0)
      const double rx = dx - u * ex[s], ry = dy - u * ey[s], rz = dz - u * ez[s];
      d2[s] = (rx * rx + ry * ry) + rz * rz;
    }
#endif
  }
};

// The top of the person's points above the head (FitOptions::head_top_sigma_m)
// at kin: the head_top_rank-th highest medial ball top (z + radius) among the
// points within head_top_radius_m horizontally of the neck, above it, and
// nearer the head's primitive than every arm's (a raised hand is the arm's).
// tops is a buffer. False if fewer points qualify.
bool HeadTopTarget(const Kinematics& kin, const std::vector<Vec3>& points,
                   const std::vector<double>& radii_m, const FitOptions& options,
                   std::vector<double>* tops, double* top_z_m) {
  const Vec3& neck = kin.start[kHeadSegment];
  const double r2 = options.head_top_radius_m * options.head_top_radius_m;
  tops->clear();
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3& x = points[i];
    if (x.z() <= neck.z()) continue;
    const double dx = x.x() - neck.x(), dy = x.y() - neck.y();
    if (dx * dx + dy * dy > r2) continue;
    const double d_head =
        SquaredDistanceToSegment(x, kin.base[kHeadSegment], kin.tip[kHeadSegment]);
    bool arm = false;
    for (int s : {kLUpperArm, kLForearm, kRUpperArm, kRForearm}) {
      if (SquaredDistanceToSegment(x, kin.base[s], kin.tip[s]) < d_head) {
        arm = true;
        break;
      }
    }
    if (!arm) tops->push_back(x.z() + radii_m[i]);
  }
  const int k = options.head_top_rank;
  if (static_cast<int>(tops->size()) < k) return false;
  std::nth_element(tops->begin(), tops->begin() + (k - 1), tops->end(), std::greater<>());
  *top_z_m = (*tops)[k - 1];
  return true;
}

struct Totals {
  double log_likelihood = 0.0;
  std::array<double, kNumSegments> support{};
  double outlier_support = 0.0;
};

// The E-step. Pairs (if not null) receive each point's `nearest_segments`
// most probable segments with w >= min_pair_weight.
void RunEStep(const Kinematics& kin, const std::vector<Vec3>& points, const FitOptions& options,
              const MixtureConstants& c, std::vector<PointSegmentPair>* pairs, Totals* totals,
              std::vector<double>* outlier_weight = nullptr) {
  *totals = Totals();
  if (pairs != nullptr) pairs->clear();
  if (outlier_weight != nullptr) outlier_weight->assign(points.size(), 0.0);
  std::array<double, kNumSegments> l{};
  alignas(64) double d2[kNumSegments];
  const SegmentTable segments(kin);
  const int keep = options.nearest_segments;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const Vec3& x = points[i];
    double lmax = c.log_outlier;
    segments.SquaredDistances(x, d2);
    for (int s = 0; s < kNumSegments; ++s) {
      l[s] = c.log_c[s] - c.inv_2s2[s] * d2[s];
      lmax = std::max(lmax, l[s]);
    }
    // exp() only where it matters: terms 30 nats below the maximum are 1e-13.
    double sum = 0.0;
    for (int s = 0; s < kNumSegments; ++s) {
      const double t = l[s] - lmax;
      l[s] = t > -30.0 ? std::exp(t) : 0.0;
      sum += l[s];
    }
    const double outlier = options.outlier_class ? std::exp(c.log_outlier - lmax) : 0.0;
    sum += outlier;
    totals->log_likelihood += lmax + std::log(sum);
    const double inv = 1.0 / sum;
    totals->outlier_support += outlier * inv;
    if (outlier_weight != nullptr) (*outlier_weight)[i] = outlier * inv;
    for (int s = 0; s < kNumSegments; ++s) {
      l[s] *= inv;
      totals->support[s] += l[s];
    }
    if (pairs == nullptr) continue;
    // Top-k by weight (k is tiny: selection by repeated max).
    for (int k = 0; k < keep; ++k) {
      int best = -1;
      double wbest = options.min_pair_weight;
      for (int s = 0; s < kNumSegments; ++s) {
        if (l[s] >= wbest && l[s] > 0.0) {
          wbest = l[s];
          best = s;
        }
      }
      if (best < 0) break;
      pairs->push_back({i, best, std::sqrt(wbest) * c.inv_sigma[best]});
      l[best] = -1.0;  // taken
    }
  }
}

}  // namespace

void FitOptions::Check() const {
  SKELCAP_REQUIRE(max_em_iterations >= 1, "FitOptions.max_em_iterations must be >= 1");
  SKELCAP_REQUIRE(lm_iterations_per_m_step >= 1,
                  "FitOptions.lm_iterations_per_m_step must be >= 1");
  SKELCAP_REQUIRE(em_tolerance >= 0, "FitOptions.em_tolerance must be >= 0");
  SKELCAP_REQUIRE(nearest_segments >= 1 && nearest_segments <= kNumSegments,
                  "FitOptions.nearest_segments must be in [1, 12]");
  SKELCAP_REQUIRE(min_pair_weight >= 0 && min_pair_weight < 1,
                  "FitOptions.min_pair_weight must be in [0, 1)");
  SKELCAP_REQUIRE(sigma_scale > 0, "FitOptions.sigma_scale must be > 0");
  SKELCAP_REQUIRE(anneal_start_scale >= 1, "FitOptions.anneal_start_scale must be >= 1");
  SKELCAP_REQUIRE(anneal_iterations >= 1, "FitOptions.anneal_iterations must be >= 1");
  SKELCAP_REQUIRE(outlier_probability > 0 && outlier_probability < 1,
                  "FitOptions.outlier_probability must be in (0, 1)");
  SKELCAP_REQUIRE(outlier_range_m > 0, "FitOptions.outlier_range_m must be > 0");
  SKELCAP_REQUIRE(limit_sigma_rad >= 0, "FitOptions.limit_sigma_rad must be >= 0");
  SKELCAP_REQUIRE(angle_prior_sigma_rad >= 0, "FitOptions.angle_prior_sigma_rad must be >= 0");
  SKELCAP_REQUIRE(floor_contact_sigma_m >= 0, "FitOptions.floor_contact_sigma_m must be >= 0");
  SKELCAP_REQUIRE(std::isfinite(floor_contact_offset_m),
                  "FitOptions.floor_contact_offset_m must be finite");
  SKELCAP_REQUIRE(min_points >= 1, "FitOptions.min_points must be >= 1");
  SKELCAP_REQUIRE(limb_rescue_min_points >= 0, "FitOptions.limb_rescue_min_points must be >= 0");
  SKELCAP_REQUIRE(limb_rescue_support_ratio >= 0,
                  "FitOptions.limb_rescue_support_ratio must be >= 0");
  SKELCAP_REQUIRE(limb_rescue_max_radius_m[0] > 0 && limb_rescue_max_radius_m[1] > 0,
                  "FitOptions.limb_rescue_max_radius_m must be > 0");
  SKELCAP_REQUIRE(limb_rescue_torso_clearance_fraction >= 0 && limb_rescue_torso_clearance_fraction < 1,
                  "FitOptions.limb_rescue_torso_clearance_fraction must be in [0, 1)");
  SKELCAP_REQUIRE(limb_rescue_max_flexion_rad > 0 && limb_rescue_max_flexion_rad <= M_PI,
                  "FitOptions.limb_rescue_max_flexion_rad must be in (0, pi]");
  SKELCAP_REQUIRE(limb_rescue_free_margin_nats >= 0,
                  "FitOptions.limb_rescue_free_margin_nats must be >= 0");
  SKELCAP_REQUIRE(head_top_sigma_m >= 0, "FitOptions.head_top_sigma_m must be >= 0");
  SKELCAP_REQUIRE(head_top_radius_m > 0, "FitOptions.head_top_radius_m must be > 0");
  SKELCAP_REQUIRE(std::isfinite(head_top_gap_m), "FitOptions.head_top_gap_m must be finite");
  SKELCAP_REQUIRE(head_top_rank >= 1, "FitOptions.head_top_rank must be >= 1");
  lm.Check();
}

const char* FitStatusName(FitSummary::Status s) {
  switch (s) {
    case FitSummary::Status::kNotRun:
      return "not run";
    case FitSummary::Status::kConverged:
      return "converged";
    case FitSummary::Status::kMaxIterations:
      return "max iterations";
    case FitSummary::Status::kTooFewPoints:
      return "too few points";
    case FitSummary::Status::kFailed:
      return "failed";
  }
  return "?";
}

std::string FitSummary::BriefReport() const {
  std::ostringstream os;
  os << "fit: " << FitStatusName(status) << ", " << num_points << " points, " << em_iterations
     << " EM / " << lm_iterations << " LM iterations, log-likelihood/point "
     << initial_log_likelihood << " -> " << log_likelihood << ", " << total_ms << " ms";
  return os.str();
}

double PoseLogLikelihood(const BodyModel& model, const std::vector<Vec3>& points,
                         const FitOptions& options, const Pose& pose,
                         std::array<double, kNumSegments>* support) {
  options.Check();
  if (points.empty()) return 0.0;
  Kinematics kin;
  model.Forward(pose, &kin);
  Totals totals;
  RunEStep(kin, points, options, MakeConstants(model, options), nullptr, &totals);
  if (support != nullptr) *support = totals.support;
  return totals.log_likelihood / static_cast<double>(points.size());
}

double HeadTopOfPoints(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points,
                       const std::vector<double>& radii_m, const FitOptions& options) {
  options.Check();
  SKELCAP_REQUIRE(radii_m.size() == points.size(),
                  "HeadTopOfPoints: " << radii_m.size() << " radii for " << points.size()
                                      << " points");
  Kinematics kin;
  model.Forward(pose, &kin);
  std::vector<double> tops;
  double top_z = 0.0;
  if (!HeadTopTarget(kin, points, radii_m, options, &tops, &top_z)) return std::nan("");
  return top_z;
}

PoseFitter::PoseFitter(const BodyModel* model) : model_(model) { SKELCAP_CHECK(model != nullptr); }

FitSummary PoseFitter::RunEm(const std::vector<Vec3>& points, const FitOptions& options,
                             Pose* pose, std::vector<double>* outlier_weight) {
  const auto t0 = Clock::now();
  FitSummary summary;
  summary.num_points = static_cast<int>(points.size());
  const MixtureConstants c_final = MakeConstants(*model_, options);
  std::vector<MixtureConstants> c_anneal;
  if (options.anneal_start_scale > 1.0) {
    for (int e = 0; e < options.anneal_iterations; ++e) {
      const double scale = std::pow(options.anneal_start_scale,
                                    1.0 - static_cast<double>(e) / options.anneal_iterations);
      c_anneal.push_back(MakeConstants(*model_, options, scale));
    }
  }
  const double inv_n = 1.0 / static_cast<double>(points.size());
  SkeletonProblem problem(model_, &points, &pairs_, options.limit_sigma_rad);
  if (options.angle_prior_sigma_rad > 0) {
    JointAngles sigma = JointAngles::Constant(options.angle_prior_sigma_rad);
    for (int i = 0; i < kNumJointAngles; ++i)
      if (prior_free_[i]) sigma[i] = 0.0;
    problem.SetAnglePrior(prior_mean_ != nullptr ? *prior_mean_ : pose->angles, sigma);
  }
  if (options.floor_contact_sigma_m > 0) {
    problem.SetFloorContact(
        model_->spec().ankle_height_fraction * model_->height_m() + options.floor_contact_offset_m,
        options.floor_contact_sigma_m);
  }
  DenseLmOptions lm_options = options.lm;
  lm_options.max_iterations = options.lm_iterations_per_m_step;
  const bool head_top = options.head_top_sigma_m > 0 && radii_m_ != nullptr;

  Kinematics kin;
  Totals totals;
  double previous_ll = 0.0;
  summary.status = FitSummary::Status::kMaxIterations;
  for (int em = 0; em < options.max_em_iterations; ++em) {
    const auto te = Clock::now();
    const bool annealing = em < static_cast<int>(c_anneal.size());
    model_->Forward(*pose, &kin);
    RunEStep(kin, points, options, annealing ? c_anneal[em] : c_final, &pairs_, &totals,
             annealing ? nullptr : outlier_weight);
    double ll = totals.log_likelihood * inv_n;
    if (em == 0 && annealing) {
      // Report the initial likelihood under the final sigmas.
      Totals t0_totals;
      RunEStep(kin, points, options, c_final, nullptr, &t0_totals);
      summary.initial_log_likelihood = t0_totals.log_likelihood * inv_n;
    } else if (em == 0) {
      summary.initial_log_likelihood = ll;
    }
    const auto tm = Clock::now();
    summary.e_step_ms += Ms(te, tm);
    // The head-top term's target at this pose; EM converges on the points'
    // log-likelihood plus the term's (a head with a handful of points moves
    // the likelihood per point by less than em_tolerance).
    double objective = ll;
    if (head_top) {
      double top_z = 0.0;
      if (HeadTopTarget(kin, points, *radii_m_, options, &head_tops_, &top_z)) {
        // A far target pulls by steps of 2 sigma per M-step, not at once: a
        // pull 50 cm strong bends the whole body before the E-step can
        // follow (fit/pose_fitter_test HeadTopTermLiftsAFoldedHeadThatHasFewPoints).
        const double target = std::min(top_z - options.head_top_gap_m,
                                       kin.tip[kHeadSegment].z() + 2.0 * options.head_top_sigma_m);
        problem.SetHeadTop(target, options.head_top_sigma_m);
        const double below = std::min(0.0, kin.tip[kHeadSegment].z() - target);
        objective -= 0.5 * below * below /
                     (options.head_top_sigma_m * options.head_top_sigma_m) * inv_n;
      } else {
        problem.SetHeadTop(0.0, 0.0);
      }
    }
    const bool was_annealing = em > 0 && em - 1 < static_cast<int>(c_anneal.size());
    if (em > 0 && !annealing && !was_annealing &&
        std::abs(objective - previous_ll) < options.em_tolerance) {
      summary.status = FitSummary::Status::kConverged;
      break;
    }
    previous_ll = objective;
    problem.SetAnchor(*pose);
    Eigen::VectorXd y = problem.AnchorVector();
    DenseLmSummary lm_summary;
    if (options.backend == LmBackend::kCeres) {
      lm_summary = SolveWithCeres(lm_options, &problem, &y);
    } else {
      lm_summary = lm_.Solve(lm_options, &problem, &y);
    }
    summary.m_step_ms += Ms(tm, Clock::now());
    summary.em_iterations = em + 1;
    summary.lm_iterations += lm_summary.iterations;
    summary.last_lm_termination = lm_summary.termination;
    summary.final_cost = lm_summary.final_cost;
    summary.num_pairs = static_cast<int>(pairs_.size());
    if (lm_summary.termination == DenseLmSummary::Termination::kFailed) {
      summary.status = FitSummary::Status::kFailed;
      summary.message = "the M-step could not evaluate the objective";
      break;
    }
    *pose = problem.PoseAt(y);
  }
  if (summary.status == FitSummary::Status::kMaxIterations) {
    // One more E-step so that likelihood and support describe the final pose.
    const auto te = Clock::now();
    model_->Forward(*pose, &kin);
    RunEStep(kin, points, options, c_final, nullptr, &totals, outlier_weight);
    summary.e_step_ms += Ms(te, Clock::now());
  }
  summary.log_likelihood = totals.log_likelihood * inv_n;
  summary.segment_support = totals.support;
  summary.outlier_support = totals.outlier_support;
  if (summary.status == FitSummary::Status::kConverged) summary.message = "EM converged";
  if (summary.status == FitSummary::Status::kMaxIterations) {
    summary.message = "EM stopped at max_em_iterations";
  }
  summary.total_ms = Ms(t0, Clock::now());
  return summary;
}

FitSummary PoseFitter::Fit(const std::vector<Vec3>& points, const FitOptions& options, Pose* pose) {
  options.Check();
  const auto t0 = Clock::now();
  if (static_cast<int>(points.size()) < options.min_points) {
    FitSummary summary;
    summary.num_points = static_cast<int>(points.size());
    summary.status = FitSummary::Status::kTooFewPoints;
    summary.message = "only " + std::to_string(summary.num_points) + " points (need " +
                      std::to_string(options.min_points) + ")";
    return summary;
  }
  if (radii_m_ != nullptr && radii_m_->size() != points.size()) {
    throw Error("PoseFitter: " + std::to_string(radii_m_->size()) + " point radii for " +
                std::to_string(points.size()) + " points");
  }
  const bool rescue =
      options.limb_rescue_min_points > 0 && options.outlier_class && radii_m_ != nullptr;
  // The rescue's unexplained points are those of EM's last E-step, which is
  // at the final pose with the final sigmas.
  FitSummary summary = RunEm(points, options, pose, rescue ? &outlier_weight_ : nullptr);
  if (!rescue || summary.status == FitSummary::Status::kFailed) return summary;
  // Limb rescue: points left to the outlier class within reach of an elbow
  // or knee (FitOptions::limb_rescue_min_points).
  Kinematics kin;
  model_->Forward(*pose, &kin);
  constexpr std::array<int, 4> kDistal = {kLForearm, kRForearm, kLShin, kRShin};
  const double clearance = options.limb_rescue_torso_clearance_fraction * model_->height_m();
  const auto inside_torso = [&](const Kinematics& k, const Vec3& x) {
    return SquaredDistanceToSegment(x, k.start[kSpine], k.end[kSpine]) < clearance * clearance;
  };
  // Per limb, the unexplained points a forearm/shin from its joint could
  // take; the direction (towards one of them) whose primitive passes within
  // 3 sigma of the most of them.
  std::array<std::vector<Vec3>, 4> targets;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    if (outlier_weight_[i] <= 0.5) continue;
    const bool torso_point = inside_torso(kin, points[i]);
    const double rho = (*radii_m_)[i];
    for (int d = 0; d < 4; ++d) {
      if (d < 2 && torso_point) continue;  // no arm is sent into the torso
      if (rho > options.limb_rescue_max_radius_m[d < 2 ? 0 : 1]) continue;
      const int s = kDistal[d];
      const double reach = (kin.tip[s] - kin.start[s]).norm();
      const double r = (points[i] - kin.start[s]).norm();
      if (r >= 0.25 * reach && r <= 1.2 * reach) targets[d].push_back(points[i]);
    }
  }
  std::array<Vec3, 4> best_dir{};
  std::array<int, 4> count{};
  for (int d = 0; d < 4; ++d) {
    if (static_cast<int>(targets[d].size()) < options.limb_rescue_min_points) continue;
    const int s = kDistal[d];
    const Vec3 joint = kin.start[s];
    const double reach = (kin.tip[s] - kin.start[s]).norm();
    const double tube = 3.0 * model_->sigma_m(s) * options.sigma_scale;
    for (const Vec3& q : targets[d]) {
      const Vec3 u = (q - joint).normalized();
      const Vec3 tip = joint + reach * u;
      int n = 0;
      for (const Vec3& p : targets[d]) n += SquaredDistanceToSegment(p, joint, tip) < tube * tube;
      if (n > count[d]) {
        count[d] = n;
        best_dir[d] = u;
      }
    }
  }
  int tried = 0, accepted = 0;
  for (int d = 0; d < 4; ++d) {
    const int s = kDistal[d];
    if (count[d] < options.limb_rescue_min_points ||
        count[d] < options.limb_rescue_support_ratio * summary.segment_support[s]) {
      continue;
    }
    Kinematics k;
    model_->Forward(*pose, &k);
    const int parent = model_->spec().segments[s].parent;
    const Vec3 dir_in_parent = k.rotation[parent].transpose() * best_dir[d];
    const auto ab = model_->AnglesForDirection(s, dir_in_parent);
    Pose seed = *pose;
    const int j = model_->segment_joint(s);
    seed.angles[2 * j] = ab[0];
    seed.angles[2 * j + 1] = ab[1];
    const Pose start = seed;
    const double held_ll = summary.log_likelihood;
    const FitSummary f = RunEm(points, options, &seed);
    ++tried;
    // The mixture prefers a limb folded onto its parent or a forearm inside
    // the torso where points are sparse (docs/results/fit.md, sessions 4 and
    // 6): a rescue may not end there.
    const auto acceptable = [&](const Pose& p, const FitSummary& r) {
      Kinematics kr;
      model_->Forward(p, &kr);
      const Vec3 parent_dir = (kr.end[parent] - kr.start[parent]).normalized();
      const Vec3 child_dir = (kr.end[s] - kr.start[s]).normalized();
      const bool folded = std::acos(std::clamp(parent_dir.dot(child_dir), -1.0, 1.0)) >
                          options.limb_rescue_max_flexion_rad;
      const bool in_torso = d < 2 && inside_torso(kr, kr.end[s]);
      return r.status != FitSummary::Status::kFailed && !folded && !in_torso;
    };
    const bool ok_prior = acceptable(seed, f);
    // Under the temporal prior a rescue must beat the held pose by the
    // margin (FitOptions::limb_rescue_free_margin_nats).
    const double margin =
        options.angle_prior_sigma_rad > 0 ? options.limb_rescue_free_margin_nats : 0.0;
    if (ok_prior && f.log_likelihood > held_ll + margin) {
      *pose = seed;
      summary = f;
      ++accepted;
    }
    // The same rescue with the limb's joint outside the angle prior, which
    // would pull it back to the prediction; the rest of the body stays under
    // it. The points alone must prefer it to the held pose by the margin.
    if (margin > 0 && !(prior_free_[2 * j] && prior_free_[2 * j + 1])) {
      const std::array<bool, kNumJointAngles> saved = prior_free_;
      prior_free_[2 * j] = prior_free_[2 * j + 1] = true;
      Pose freed = start;
      const FitSummary g = RunEm(points, options, &freed);
      prior_free_ = saved;
      ++tried;
      const bool ok_free = acceptable(freed, g);
      if (ok_free && g.log_likelihood > held_ll + margin &&
          g.log_likelihood > summary.log_likelihood) {
        *pose = freed;
        summary = g;
        ++accepted;
      }
    }
  }
  summary.rescues_tried = tried;
  summary.rescues_accepted = accepted;
  summary.total_ms = Ms(t0, Clock::now());
  return summary;
}

}  // namespace skelcap
