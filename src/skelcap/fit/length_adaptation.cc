#include "skelcap/fit/length_adaptation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/core/geometry.h"

namespace skelcap {
namespace {

// One frame's attachments at its pose: (point, segment, sqrt(w) / sigma),
// and each segment's support.
struct FrameData {
  std::vector<PointSegmentPair> pairs;
  std::array<double, kNumSegments> support{};  // sum_i w_ij
};

// The fit's E-step (pose_fitter.cc: the mixture with priors by primitive
// length, Gaussian distances, the uniform outlier class), without annealing.
FrameData Attach(const BodyModel& model, const std::vector<Vec3>& points, const Pose& pose,
                 const FitOptions& fit) {
  Kinematics kin;
  model.Forward(pose, &kin);
  std::array<double, kNumSegments> log_c{}, inv_2s2{}, inv_sigma{};
  double total = 0.0;
  for (int s = 0; s < kNumSegments; ++s) total += (kin.tip[s] - kin.base[s]).norm();
  const double inlier = fit.outlier_class ? 1.0 - fit.outlier_probability : 1.0;
  for (int s = 0; s < kNumSegments; ++s) {
    const double sigma = model.sigma_m(s) * fit.sigma_scale;
    const double len = std::max((kin.tip[s] - kin.base[s]).norm(), 1e-6);
    log_c[s] = std::log(inlier * len / total) - std::log(std::sqrt(2.0 * M_PI) * sigma);
    inv_2s2[s] = 0.5 / (sigma * sigma);
    inv_sigma[s] = 1.0 / sigma;
  }
  const double log_outlier =
      fit.outlier_class ? std::log(fit.outlier_probability / fit.outlier_range_m) : -INFINITY;
  FrameData data;
  std::array<double, kNumSegments> l{};
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    double lmax = log_outlier;
    for (int s = 0; s < kNumSegments; ++s) {
      const double d = PointSegmentDistance(points[i], kin.base[s], kin.tip[s]);
      l[s] = log_c[s] - inv_2s2[s] * d * d;
      lmax = std::max(lmax, l[s]);
    }
    double sum = fit.outlier_class ? std::exp(log_outlier - lmax) : 0.0;
    for (int s = 0; s < kNumSegments; ++s) {
      l[s] = std::exp(l[s] - lmax);
      sum += l[s];
    }
    for (int s = 0; s < kNumSegments; ++s) {
      l[s] /= sum;
      data.support[s] += l[s];
    }
    for (int k = 0; k < fit.nearest_segments; ++k) {
      int best = -1;
      double wbest = std::max(fit.min_pair_weight, 1e-12);
      for (int s = 0; s < kNumSegments; ++s) {
        if (l[s] >= wbest) {
          wbest = l[s];
          best = s;
        }
      }
      if (best < 0) break;
      data.pairs.push_back({i, best, std::sqrt(wbest) * inv_sigma[best]});
      l[best] = -1.0;
    }
  }
  return data;
}

using LogFactors = Eigen::Matrix<double, kNumSegments, 1>;
using PoseStep = Eigen::Matrix<double, kNumPoseParams, 1>;

std::array<double, kNumSegments> Factors(const LogFactors& s) {
  std::array<double, kNumSegments> f{};
  for (int j = 0; j < kNumSegments; ++j) f[j] = std::exp(s[j]);
  return f;
}

// The pose moved by a tangent step y: translation + y[0..2], rotation
// R Exp(y[3..5]), angles + y[6..].
Pose Moved(const Pose& pose, const PoseStep& y) {
  Pose p = pose;
  p.world_from_body.translation += y.head<3>();
  p.world_from_body.rotation = pose.world_from_body.rotation * ExpSO3(y.segment<3>(3));
  p.angles += y.tail<kNumJointAngles>();
  return p;
}

double Excess(double a, double lo, double hi) { return a < lo ? a - lo : a > hi ? a - hi : 0.0; }

// One frame's residuals at a model and pose, the attachments held: the data
// pairs, the floor contact, the joint limits (as the fit's M-step,
// fit/skeleton_problem.h).
void FrameResiduals(const BodyModel& model, const std::vector<Vec3>& x, const Pose& pose,
                    const FrameData& data, const FitOptions& fit, Eigen::VectorXd* r) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const int n = static_cast<int>(data.pairs.size());
  r->resize(n + 1 + kNumJointAngles);
  for (int k = 0; k < n; ++k) {
    const PointSegmentPair& p = data.pairs[static_cast<size_t>(k)];
    (*r)[k] = p.scale * PointSegmentDistance(x[static_cast<size_t>(p.point)], kin.base[p.segment],
                                        kin.tip[p.segment]);
  }
  double floor = 0.0;
  if (fit.floor_contact_sigma_m > 0) {
    const double target =
        model.spec().ankle_height_fraction * model.height_m() + fit.floor_contact_offset_m;
    floor = (std::min(kin.end[kLShin].z(), kin.end[kRShin].z()) - target) /
            fit.floor_contact_sigma_m;
  }
  (*r)[n] = floor;
  for (int k = 0; k < kNumModelJoints; ++k) {
    const SegmentSpec& seg = model.spec().segments[kJointSegment[k]];
    for (int c = 0; c < 2; ++c) {
      const auto& lim = c == 0 ? seg.alpha_limits : seg.beta_limits;
      const double a = pose.angles[2 * k + c];
      (*r)[n + 1 + 2 * k + c] =
          fit.limit_sigma_rad > 0 ? Excess(a, lim[0], lim[1]) / fit.limit_sigma_rad : 0.0;
    }
  }
}

// The objective: 1/2 sum of squared residuals + coverage_weight x sum over
// frames and segments of the support times the log length factor (the
// 1 / length of a density uniform along the primitive) + the prior.
struct Objective {
  const BodyModel& start;
  const std::vector<std::vector<Vec3>>& frames;
  const std::vector<FrameData>& data;
  const FitOptions& fit;
  const LengthAdaptOptions& options;
  LogFactors support_total;  // sum over frames of each segment's support

  double Value(const LogFactors& s, const std::vector<Pose>& poses) const {
    const BodyModel model(ScaleSegmentLengths(start.spec(), Factors(s)), start.height_m());
    double v = 0.0;
    Eigen::VectorXd r;
    for (size_t f = 0; f < frames.size(); ++f) {
      FrameResiduals(model, frames[f], poses[f], data[f], fit, &r);
      v += 0.5 * r.squaredNorm();
    }
    v += options.coverage_weight * support_total.dot(s);
    v += 0.5 * (s / options.prior_sigma).squaredNorm();
    return v;
  }
};

}  // namespace

namespace {

// The segment of the other side (the same segment for the trunk and head).
int Mirror(int s) {
  switch (s) {
    case kLUpperArm: return kRUpperArm;
    case kRUpperArm: return kLUpperArm;
    case kLForearm: return kRForearm;
    case kRForearm: return kLForearm;
    case kLThigh: return kRThigh;
    case kRThigh: return kLThigh;
    case kLShin: return kRShin;
    case kRShin: return kLShin;
    default: return s;
  }
}

// The free parameters z of the log factors: s = P z (a column per group of
// LengthAdaptOptions::SegmentGroups; a fixed segment has none).
Eigen::MatrixXd FreeParameters(const LengthAdaptOptions& options) {
  const std::array<int, kNumSegments> group = options.SegmentGroups();
  const int n = *std::max_element(group.begin(), group.end()) + 1;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(kNumSegments, n);
  for (int s = 0; s < kNumSegments; ++s)
    if (group[s] >= 0) P(s, group[s]) = 1.0;
  return P;
}

// One damped Gauss-Newton step on the lengths and all the poses together
// (the poses eliminated by their Schur complement; numerical Jacobians), in
// the free parameters s = P z. Returns false when no step lowers the
// objective.
bool JointStep(const Objective& obj, const Eigen::MatrixXd& P, double* damping, LogFactors* s,
               std::vector<Pose>* poses) {
  if (P.cols() == 0) return false;
  const size_t nf = obj.frames.size();
  const ModelSpec& spec0 = obj.start.spec();
  const double h0 = obj.start.height_m();
  const BodyModel model(ScaleSegmentLengths(spec0, Factors(*s)), h0);
  constexpr double kHs = 1e-4, kHy = 1e-5;
  std::vector<BodyModel> plus, minus;
  for (int j = 0; j < kNumSegments; ++j) {
    LogFactors sp = *s, sm = *s;
    sp[j] += kHs;
    sm[j] -= kHs;
    plus.emplace_back(ScaleSegmentLengths(spec0, Factors(sp)), h0);
    minus.emplace_back(ScaleSegmentLengths(spec0, Factors(sm)), h0);
  }
  const double w_prior = 1.0 / (obj.options.prior_sigma * obj.options.prior_sigma);
  Eigen::Matrix<double, kNumSegments, kNumSegments> C =
      w_prior * Eigen::Matrix<double, kNumSegments, kNumSegments>::Identity();
  LogFactors gs = w_prior * *s + obj.options.coverage_weight * obj.support_total;
  std::vector<Eigen::Matrix<double, kNumPoseParams, kNumPoseParams>> A(nf);
  std::vector<Eigen::Matrix<double, kNumPoseParams, kNumSegments>> B(nf);
  std::vector<PoseStep> gy(nf);
  Eigen::VectorXd r0, rp, rm;
  for (size_t f = 0; f < nf; ++f) {
    const Pose& pose = (*poses)[f];
    FrameResiduals(model, obj.frames[f], pose, obj.data[f], obj.fit, &r0);
    Eigen::MatrixXd Jy(r0.size(), kNumPoseParams), Js(r0.size(), kNumSegments);
    for (int k = 0; k < kNumPoseParams; ++k) {
      PoseStep y = PoseStep::Zero();
      y[k] = kHy;
      FrameResiduals(model, obj.frames[f], Moved(pose, y), obj.data[f], obj.fit, &rp);
      y[k] = -kHy;
      FrameResiduals(model, obj.frames[f], Moved(pose, y), obj.data[f], obj.fit, &rm);
      Jy.col(k) = (rp - rm) / (2.0 * kHy);
    }
    for (int j = 0; j < kNumSegments; ++j) {
      if (P.row(j).isZero()) {  // a fixed segment: its column is not used
        Js.col(j).setZero();
        continue;
      }
      FrameResiduals(plus[static_cast<size_t>(j)], obj.frames[f], pose, obj.data[f], obj.fit, &rp);
      FrameResiduals(minus[static_cast<size_t>(j)], obj.frames[f], pose, obj.data[f], obj.fit,
                     &rm);
      Js.col(j) = (rp - rm) / (2.0 * kHs);
    }
    A[f] = Jy.transpose() * Jy;
    B[f] = Jy.transpose() * Js;
    gy[f] = Jy.transpose() * r0;
    C += Js.transpose() * Js;
    gs += Js.transpose() * r0;
  }
  const double before = obj.Value(*s, *poses);
  const Eigen::MatrixXd Cz = P.transpose() * C * P;
  const Eigen::VectorXd gz = P.transpose() * gs;
  for (int attempt = 0; attempt < 6; ++attempt) {
    Eigen::MatrixXd S = Cz;
    S.diagonal() *= 1.0 + *damping;
    Eigen::VectorXd rhs = gz;
    std::vector<Eigen::LDLT<Eigen::Matrix<double, kNumPoseParams, kNumPoseParams>>> Ainv(nf);
    for (size_t f = 0; f < nf; ++f) {
      Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> Ad = A[f];
      Ad.diagonal() *= 1.0 + *damping;
      Ad.diagonal().array() += 1e-9;
      Ainv[f].compute(Ad);
      const Eigen::MatrixXd Bz = B[f] * P;
      S -= Bz.transpose() * Ainv[f].solve(Bz);
      rhs -= Bz.transpose() * Ainv[f].solve(gy[f]);
    }
    LogFactors ds = P * (-S.ldlt().solve(rhs));
    const double largest = ds.cwiseAbs().maxCoeff();
    if (largest > obj.options.max_step) ds *= obj.options.max_step / largest;
    const double bound = std::log(1.0 + obj.options.max_change);
    const LogFactors trial_s = (*s + ds).cwiseMax(-bound).cwiseMin(bound);
    std::vector<Pose> trial_poses(nf);
    for (size_t f = 0; f < nf; ++f) {
      const PoseStep dy = -Ainv[f].solve(gy[f] + B[f] * (trial_s - *s));
      trial_poses[f] = Moved((*poses)[f], dy);
    }
    if (obj.Value(trial_s, trial_poses) < before) {
      *s = trial_s;
      *poses = std::move(trial_poses);
      *damping = std::max(1e-4, *damping * 0.3);
      return true;
    }
    *damping *= 10.0;
  }
  return false;
}

}  // namespace

void LengthAdaptOptions::Check() const {
  SKELCAP_REQUIRE(rounds >= 1, "LengthAdaptOptions.rounds must be >= 1");
  SKELCAP_REQUIRE(gauss_newton_steps >= 1, "LengthAdaptOptions.gauss_newton_steps must be >= 1");
  SKELCAP_REQUIRE(prior_sigma > 0, "LengthAdaptOptions.prior_sigma must be > 0");
  SKELCAP_REQUIRE(max_step > 0, "LengthAdaptOptions.max_step must be > 0");
  SKELCAP_REQUIRE(max_change > 0, "LengthAdaptOptions.max_change must be > 0");
  SKELCAP_REQUIRE(coverage_weight >= 0, "LengthAdaptOptions.coverage_weight must be >= 0");
  SKELCAP_REQUIRE(min_change >= 0, "LengthAdaptOptions.min_change must be >= 0");
  SKELCAP_REQUIRE(restart_change >= 0 && restart_change < 0.5,
                  "LengthAdaptOptions.restart_change must be in [0, 0.5)");
  SKELCAP_REQUIRE(restart_head_share >= 0 && restart_head_share <= 1,
                  "LengthAdaptOptions.restart_head_share must be in [0, 1]");
  SegmentGroups();  // throws on a bad list
}

std::array<int, kNumSegments> LengthAdaptOptions::SegmentGroups() const {
  std::array<int, kNumSegments> group{};
  group.fill(-1);
  int next = 0;
  if (segments == "all") {
    for (int s = 0; s < kNumSegments; ++s) group[s] = next++;
  } else {
    std::istringstream in(segments);
    for (std::string item; std::getline(in, item, ',');) {
      bool any = false;
      std::istringstream names(item);
      for (std::string name; std::getline(names, name, '+');) {
        const size_t a = name.find_first_not_of(" \t"), b = name.find_last_not_of(" \t");
        name = a == std::string::npos ? "" : name.substr(a, b - a + 1);
        if (name.empty()) continue;
        int found = -1;
        for (int s = 0; s < kNumSegments; ++s)
          if (name == kSegmentNames[s]) found = s;
        SKELCAP_REQUIRE(found >= 0, "LengthAdaptOptions.segments: unknown segment \""
                                        << name << "\" in \"" << segments
                                        << "\" (\"all\" or of spine, shoulders, hips, head, "
                                           "l_upper_arm, ...)");
        SKELCAP_REQUIRE(group[found] < 0, "LengthAdaptOptions.segments: " << name
                                              << " is named twice in \"" << segments << "\"");
        group[found] = next;
        any = true;
      }
      if (any) ++next;
    }
  }
  if (symmetric) {
    for (int s = 0; s < kNumSegments; ++s) {
      const int m = Mirror(s);
      if (m == s || group[s] < 0 || group[m] == group[s]) continue;
      SKELCAP_REQUIRE(group[m] >= 0, "LengthAdaptOptions.segments: with symmetric, "
                                         << kSegmentNames[s] << " and " << kSegmentNames[m]
                                         << " are adapted together or not at all (segments \""
                                         << segments << "\")");
      const int from = group[m], to = group[s];
      for (int& g : group)
        if (g == from) g = to;
    }
  }
  // Renumber the groups 0, 1, ... in the order of their first segment.
  std::array<int, kNumSegments> renumber{};
  renumber.fill(-1);
  int count = 0;
  for (int& g : group) {
    if (g < 0) continue;
    if (renumber[static_cast<size_t>(g)] < 0) renumber[static_cast<size_t>(g)] = count++;
    g = renumber[static_cast<size_t>(g)];
  }
  return group;
}

ModelSpec ScaleSegmentLengths(const ModelSpec& spec,
                              const std::array<double, kNumSegments>& factors) {
  ModelSpec out = spec;
  for (int s = 0; s < kNumSegments; ++s) out.segments[s].length_fraction *= factors[s];
  return out;
}

std::string LengthAdaptResult::Brief() const {
  std::ostringstream os;
  os.precision(3);
  for (int s = 0; s < kNumSegments; ++s) {
    os << (s ? ", " : "") << kSegmentNames[s] << " " << factors[s];
  }
  return os.str();
}

LengthAdaptResult AdaptSegmentLengths(const BodyModel& model,
                                      const std::vector<std::vector<Vec3>>& frames,
                                      const FitOptions& fit, const LengthAdaptOptions& options,
                                      std::vector<Pose>* poses) {
  options.Check();
  fit.Check();
  SKELCAP_REQUIRE(poses != nullptr && poses->size() == frames.size(),
                  "AdaptSegmentLengths: " << frames.size() << " frames but "
                                          << (poses ? poses->size() : 0) << " poses");
  const double nf = std::max<double>(1.0, static_cast<double>(frames.size()));
  const Eigen::MatrixXd P = FreeParameters(options);
  // One descent from the log factors s0 and the poses p; the factors with
  // min_change applied and the poses refitted on that model.
  struct Descent {
    LogFactors s = LogFactors::Zero();  // before min_change
    LogFactors applied = LogFactors::Zero();
    double cost_before = 0.0, cost_after = 0.0;
    LogFactors support = LogFactors::Zero();  // per segment, mean over the frames, at the end
    int rounds = 0;
    std::vector<Pose> poses;
  };
  auto descend = [&](const LogFactors& s0, std::vector<Pose> p) {
    Descent d;
    d.s = s0;
    std::vector<FrameData> data(frames.size());
    auto attach_all = [&](const BodyModel& current, LogFactors* support) {
      PoseFitter fitter(&current);
      support->setZero();
      for (size_t f = 0; f < frames.size(); ++f) {
        fitter.Fit(frames[f], fit, &p[f]);
        data[f] = Attach(current, frames[f], p[f], fit);
        for (int j = 0; j < kNumSegments; ++j) (*support)[j] += data[f].support[j];
      }
    };
    double damping = 1e-3;
    for (int round = 0; round < options.rounds; ++round) {
      const BodyModel current(ScaleSegmentLengths(model.spec(), Factors(d.s)), model.height_m());
      Objective obj{model, frames, data, fit, options, LogFactors::Zero()};
      attach_all(current, &obj.support_total);
      if (round == 0) d.cost_before = obj.Value(d.s, p) / nf;
      for (int step = 0; step < options.gauss_newton_steps; ++step) {
        if (!JointStep(obj, P, &damping, &d.s, &p)) break;
      }
      d.rounds = round + 1;
    }
    const double band = std::log(1.0 + options.min_change);
    d.applied = d.s;
    for (int j = 0; j < kNumSegments; ++j)
      if (std::abs(d.applied[j]) <= band) d.applied[j] = 0.0;
    const BodyModel adapted(ScaleSegmentLengths(model.spec(), Factors(d.applied)),
                            model.height_m());
    Objective obj{model, frames, data, fit, options, LogFactors::Zero()};
    attach_all(adapted, &obj.support_total);
    d.cost_after = obj.Value(d.applied, p) / nf;
    d.support = obj.support_total / nf;
    d.poses = std::move(p);
    return d;
  };
  Descent best = descend(LogFactors::Zero(), *poses);
  double points = 0.0;  // mean per frame
  for (const std::vector<Vec3>& x : frames) points += static_cast<double>(x.size()) / nf;
  // The head left with less than restart_head_share of the points (mean per
  // frame): the first descent's trigger, and with restart_feed_head a
  // restart that stays in the minimum that starved it.
  auto head_starved = [&](const Descent& d) {
    return d.support[kHeadSegment] < options.restart_head_share * points;
  };
  const bool head_unsupported = head_starved(best);
  const double restarts[2] = {1.0 - options.restart_change, 1.0 + options.restart_change};
  // Two models compared on the frames: each frame fitted from either
  // descent's pose (the prior off), its more likely fit taken.
  FitOptions compare_fit = fit;
  compare_fit.angle_prior_sigma_rad = 0.0;
  auto likelihood = [&](const LogFactors& applied, const Descent& a, const Descent& b) {
    const BodyModel m(ScaleSegmentLengths(model.spec(), Factors(applied)), model.height_m());
    PoseFitter fitter(&m);
    double ll = 0.0;
    for (size_t f = 0; f < frames.size(); ++f) {
      double most = -INFINITY;
      for (const Descent* d : {&a, &b}) {
        Pose q = d->poses[f];
        most = std::max(most, fitter.Fit(frames[f], compare_fit, &q).log_likelihood);
      }
      ll += most / nf;
    }
    return ll;
  };
  for (const double start : restarts) {
    if (options.restart_change == 0.0 || !head_unsupported) break;  // one descent
    const Descent d = descend(P * Eigen::VectorXd::Constant(P.cols(), std::log(start)), *poses);
    if (d.applied == best.applied || (options.restart_feed_head && head_starved(d))) continue;
    const double ll_best = likelihood(best.applied, best, d), ll_d = likelihood(d.applied, best, d);
    if (ll_d > ll_best) best = d;
  }
  LengthAdaptResult result;
  result.estimate = Factors(best.s);
  result.factors = Factors(best.applied);
  for (int j = 0; j < kNumSegments; ++j)
    if (best.applied[j] != 0.0) result.changed = true;
  result.spec = ScaleSegmentLengths(model.spec(), result.factors);
  result.cost_before = best.cost_before;
  result.cost_after = best.cost_after;
  result.rounds = best.rounds;
  *poses = std::move(best.poses);
  return result;
}

}  // namespace skelcap
