#include "skelcap/fit/tracker.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <tuple>

#include "skelcap/core/error.h"
#include "skelcap/fit/length_adaptation.h"

namespace skelcap {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void SetDirection(const BodyModel& model, int segment, const Vec3& dir, Pose* pose) {
  const auto ab = model.AnglesForDirection(segment, dir);
  const int k = model.segment_joint(segment);
  pose->angles[2 * k] = ab[0];
  pose->angles[2 * k + 1] = ab[1];
}

// Points `segment` along `dir_in_body` (unit, body frame) at the pose's
// current parent orientation (the parent's angles must be set first).
void SetBodyDirection(const BodyModel& model, int segment, const Vec3& dir_in_body, Pose* pose) {
  Kinematics kin;
  model.Forward(*pose, &kin);
  const int parent = model.spec().segments[segment].parent;
  const Mat3 world_from_parent = parent < 0 ? kin.root_rotation : kin.rotation[parent];
  const Vec3 dir_in_parent =
      world_from_parent.transpose() * (kin.root_rotation * dir_in_body.normalized());
  SetDirection(model, segment, dir_in_parent, pose);
}

// A candidate: heading, posture, arms. Standing: arms down (slightly
// abducted) or raised sideways, knees and elbows slightly bent (so that the
// limits are not at their edges). Seated: thighs forward (slightly apart),
// shins down, and the arms down with the forearms forward (hands on the lap)
// or raised sideways.
Pose CandidatePose(const BodyModel& model, const Vec3& pelvis, double heading, bool arms_raised,
                   bool seated) {
  Pose pose;
  pose.world_from_body.translation = pelvis;
  pose.world_from_body.rotation = Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix();
  const double abd = arms_raised ? 1.45 : 0.15;
  SetDirection(model, kLUpperArm, Vec3(0.0, std::sin(abd), -std::cos(abd)), &pose);
  SetDirection(model, kRUpperArm, Vec3(0.0, -std::sin(abd), -std::cos(abd)), &pose);
  if (seated && !arms_raised) {
    for (int fore : {kLForearm, kRForearm}) {
      SetBodyDirection(model, fore, Vec3(std::cos(0.3), 0.0, -std::sin(0.3)), &pose);
    }
  } else {
    for (int fore : {kLForearm, kRForearm}) {
      SetDirection(model, fore, Vec3(std::sin(0.2), 0.0, -std::cos(0.2)), &pose);
    }
  }
  if (seated) {
    SetBodyDirection(model, kLThigh, Vec3(1.0, 0.12, -0.05), &pose);
    SetBodyDirection(model, kRThigh, Vec3(1.0, -0.12, -0.05), &pose);
    for (int shin : {kLShin, kRShin}) {
      SetBodyDirection(model, shin, Vec3(0.1, 0.0, -1.0), &pose);
    }
  } else {
    for (int shin : {kLShin, kRShin}) {
      SetDirection(model, shin, Vec3(-std::sin(0.1), 0.0, -std::cos(0.1)), &pose);
    }
  }
  return pose;
}

// The top of the points: the 99th percentile of their z (m); not empty.
double TopZ(const std::vector<Vec3>& points) {
  std::vector<double> z(points.size());
  for (size_t i = 0; i < points.size(); ++i) z[i] = points[i].z();
  const size_t k = static_cast<size_t>(0.99 * (z.size() - 1));
  std::nth_element(z.begin(), z.begin() + k, z.end());
  return z[k];
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// Limb chains: the segments whose joints a local re-initialization re-seeds.
struct Chain {
  int proximal;
  int distal;  // -1 for the head
};
constexpr std::array<Chain, kNumLimbChains> kChains = {{{kHeadSegment, -1},
                                                        {kLUpperArm, kLForearm},
                                                        {kRUpperArm, kRForearm},
                                                        {kLThigh, kLShin},
                                                        {kRThigh, kRShin}}};

bool ChainWeak(const Chain& chain, const std::array<bool, kNumSegments>& weak) {
  return weak[chain.proximal] || (chain.distal >= 0 && weak[chain.distal]);
}

// Points the chain's segments explain in the fit.
double ChainSupport(const Chain& chain, const FitSummary& fit) {
  return fit.segment_support[chain.proximal] +
         (chain.distal >= 0 ? fit.segment_support[chain.distal] : 0.0);
}

// Head and limb segments whose support is below min_support points, or
// whose support per metre is below ratio x the median over head and limbs
// (a limb folded onto its neighbour keeps a few shared points).
std::array<bool, kNumSegments> WeakSegments(const BodyModel& model, const FitSummary& fit,
                                            double min_support, double ratio) {
  std::array<bool, kNumSegments> weak{};
  std::vector<double> density;
  for (int s = kHeadSegment; s < kNumSegments; ++s) {
    density.push_back(fit.segment_support[s] / model.length_m(s));
  }
  const double median = Median(density);
  for (int s = kHeadSegment; s < kNumSegments; ++s) {
    weak[s] = fit.segment_support[s] < min_support ||
              fit.segment_support[s] / model.length_m(s) < ratio * median;
  }
  return weak;
}

// Re-seeds every limb chain with a weak segment in `seeds` directions (a cone
// around the rest direction for the proximal joint, the distal joint
// straight; with_rest adds the rest direction itself) and keeps the most
// likely fit. Returns the number of fits.
int ReseedLimbs(const BodyModel& model, PoseFitter* fitter, const std::vector<Vec3>& points,
                const FitOptions& options, int seeds, const std::array<bool, kNumSegments>& weak,
                Pose* pose, FitSummary* fit,
                const std::function<bool(const Pose&)>& acceptable = nullptr,
                bool with_rest = false,
                const std::array<bool, kNumLimbChains>* free_chains = nullptr) {
  int tried = 0;
  for (int c = 0; c < kNumLimbChains; ++c) {
    const Chain& chain = kChains[c];
    if (!ChainWeak(chain, weak)) continue;
    // The angle prior (if any) leaves a long-lost chain's joints free.
    std::array<bool, kNumJointAngles> free{};
    if (free_chains != nullptr && (*free_chains)[c]) {
      for (int seg : {chain.proximal, chain.distal}) {
        if (seg < 0) continue;
        const int k = model.segment_joint(seg);
        free[2 * k] = free[2 * k + 1] = true;
      }
    }
    fitter->SetAnglePriorFree(free);
    const Vec3 rest = model.spec().segments[chain.proximal].rest_direction;
    const Vec3 side = rest.unitOrthogonal();
    const Pose base = *pose;
    bool pose_ok = !acceptable || acceptable(*pose);
    for (int i = with_rest ? -1 : 0; i < seeds; ++i) {
      const double az = 2.0 * M_PI * i / seeds;
      const double tilt = i < 0 ? 0.0 : chain.distal < 0 ? 0.2 : 0.6;
      const Vec3 dir = (std::cos(tilt) * rest +
                        std::sin(tilt) * (std::cos(az) * side + std::sin(az) * rest.cross(side)))
                           .normalized();
      Pose seed = base;
      SetDirection(model, chain.proximal, dir, &seed);
      if (chain.distal >= 0) {
        const int k = model.segment_joint(chain.distal);
        seed.angles[2 * k] = 0.0;
        seed.angles[2 * k + 1] = 0.0;
      }
      const FitSummary f = fitter->Fit(points, options, &seed);
      ++tried;
      // An acceptable seed beats an unacceptable pose; then the likelihood.
      const bool seed_ok = !acceptable || acceptable(seed);
      if (seed_ok && (!pose_ok || f.log_likelihood > fit->log_likelihood)) {
        *pose = seed;
        *fit = f;
        pose_ok = true;
      }
    }
  }
  fitter->SetAnglePriorFree({});
  return tried;
}

}  // namespace

FitOptions InitOptions::DefaultFit() {
  FitOptions fit;
  fit.max_em_iterations = 40;
  fit.lm_iterations_per_m_step = 2;
  fit.anneal_start_scale = 5.0;
  fit.anneal_iterations = 10;
  // The candidates are fitted without the floor contact (as measured in
  // session 4); the tracker's own fit of the winner has it.
  fit.floor_contact_sigma_m = 0.0;
  // Each candidate keeps near its posture: on frame 0 of the standard walk
  // the right forearm's lower half has almost no medial points (it touches
  // the hip), and without this pull the arms-down candidates folded that
  // forearm up onto the upper arm (wrist 377 mm off), a pose the points
  // explain better than the truth's (docs/results/fit.md, session 4).
  // Standing candidates only (InitOptions::seated_angle_prior).
  fit.angle_prior_sigma_rad = 1.0;
  return fit;
}

void InitOptions::Check() const {
  SKELCAP_REQUIRE(num_headings >= 1, "InitOptions.num_headings must be >= 1");
  SKELCAP_REQUIRE(limb_seeds >= 1, "InitOptions.limb_seeds must be >= 1");
  SKELCAP_REQUIRE(min_foot_points >= 1, "InitOptions.min_foot_points must be >= 1");
  SKELCAP_REQUIRE(min_head_forward_fraction >= 0 && min_head_forward_fraction < 0.2,
                  "InitOptions.min_head_forward_fraction must be in [0, 0.2)");
  SKELCAP_REQUIRE(torso_clearance_fraction >= 0 && torso_clearance_fraction < 0.2,
                  "InitOptions.torso_clearance_fraction must be in [0, 0.2)");
  SKELCAP_REQUIRE(seated_thigh_forward > 0 && seated_thigh_forward <= 1,
                  "InitOptions.seated_thigh_forward must be in (0, 1]");
  SKELCAP_REQUIRE(seated_likelihood_margin >= 0,
                  "InitOptions.seated_likelihood_margin must be >= 0");
  SKELCAP_REQUIRE(max_start_spine_tilt_rad > 0 && max_start_spine_tilt_rad <= M_PI,
                  "InitOptions.max_start_spine_tilt_rad must be in (0, pi]");
  SKELCAP_REQUIRE(min_limb_support >= 0, "InitOptions.min_limb_support must be >= 0");
  SKELCAP_REQUIRE(standing_from_top_min_m >= 0, "InitOptions.standing_from_top_min_m must be >= 0");
  SKELCAP_REQUIRE(max_start_head_tilt_rad > 0 && max_start_head_tilt_rad <= M_PI,
                  "InitOptions.max_start_head_tilt_rad must be in (0, pi]");
  SKELCAP_REQUIRE(min_support_ratio >= 0 && min_support_ratio < 1,
                  "InitOptions.min_support_ratio must be in [0, 1)");
  fit.Check();
}

double EstimateHeightFromPoints(const std::vector<Vec3>& points) {
  if (points.size() < 50) return 0.0;
  return TopZ(points) / 0.935;
}

double FeetForwardOffset(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points,
                         int* count) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const Vec3 x = pose.world_from_body.rotation.col(0);
  const Vec2 fwd = Vec2(x.x(), x.y()).normalized();
  // An ankle far above the floor has no foot on it to judge: the points
  // below it are a shin's or the other leg's (a seated candidate with its
  // feet raised found "feet" in front of its ankles on the walk's frame 0
  // without its lowest 15 cm, fit/human_init_test).
  const double highest_ankle_m = 3.0 * model.spec().ankle_height_fraction * model.height_m();
  double sum = 0.0;
  int n = 0;
  for (const Vec3& p : points) {
    double best = 0.25;  // m, horizontal reach of a foot from its ankle
    int shin = -1;
    for (int s : {kLShin, kRShin}) {
      const Vec3& ankle = kin.end[s];
      if (ankle.z() > highest_ankle_m || p.z() >= ankle.z()) continue;
      const double d = (p.head<2>() - ankle.head<2>()).norm();
      if (d < best) {
        best = d;
        shin = s;
      }
    }
    if (shin < 0) continue;
    sum += (p.head<2>() - kin.end[shin].head<2>()).dot(fwd);
    ++n;
  }
  if (count != nullptr) *count = n;
  return n > 0 ? sum / n : 0.0;
}

double HeadForwardOffset(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const JointPositions joints = model.Joints(kin);
  const Vec3 x = pose.world_from_body.rotation.col(0);
  const Vec2 fwd = Vec2(x.x(), x.y()).normalized();
  return (joints[kHead] - joints[kNeck]).head<2>().dot(fwd);
}

double ThighsForward(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const Vec3 fwd = pose.world_from_body.rotation.col(0);
  double least = 1e300;
  for (int thigh : {kLThigh, kRThigh}) {
    least = std::min(least, (kin.end[thigh] - kin.start[thigh]).dot(fwd) / model.length_m(thigh));
  }
  return least;
}

namespace {

// True if a sample of the forearm `fore` (elbow to wrist) lies closer than
// clearance_m to the spine segment at kin (ArmInsideTorso for one arm).
bool ForearmInsideTorso(const Kinematics& kin, int fore, double clearance_m) {
  const Vec3 a = kin.start[kSpine];
  const Vec3 d = kin.end[kSpine] - a;
  const double dd = std::max(d.squaredNorm(), 1e-12);
  constexpr int kSamples = 8;
  for (int i = 0; i <= kSamples; ++i) {
    const Vec3 p = kin.start[fore] + (kin.end[fore] - kin.start[fore]) * (double(i) / kSamples);
    const double u = std::clamp((p - a).dot(d) / dd, 0.0, 1.0);
    if ((p - a - u * d).norm() < clearance_m) return true;
  }
  return false;
}

}  // namespace

bool ArmInsideTorso(const BodyModel& model, const Pose& pose, double clearance_m) {
  if (clearance_m <= 0) return false;
  Kinematics kin;
  model.Forward(pose, &kin);
  return ForearmInsideTorso(kin, kLForearm, clearance_m) ||
         ForearmInsideTorso(kin, kRForearm, clearance_m);
}

namespace {

// The model with no flesh offsets (the primitives on the bones), or nullopt
// when it has none.
std::optional<BodyModel> BoneModel(const BodyModel& model) {
  ModelSpec spec = model.spec();
  bool any = false;
  for (SegmentSpec& seg : spec.segments) {
    for (Vec3& off : seg.flesh_offset_fraction) {
      any = any || !off.isZero(0.0);
      off.setZero();
    }
  }
  if (!any) return std::nullopt;
  return BodyModel(spec, model.height_m());
}

}  // namespace

InitResult InitializePose(const BodyModel& flesh_model, const std::vector<Vec3>& points,
                          const InitOptions& options) {
  options.Check();
  // The candidates' model: the bones (InitOptions::candidates_on_bones);
  // joints and kinematics are the same, only the primitives differ.
  const std::optional<BodyModel> bones =
      options.candidates_on_bones ? BoneModel(flesh_model) : std::nullopt;
  const BodyModel& model = bones ? *bones : flesh_model;
  const double clearance_m = options.torso_clearance_fraction * model.height_m();
  auto clear = [&](const Pose& pose) { return !ArmInsideTorso(model, pose, clearance_m); };
  const auto t0 = Clock::now();
  InitResult best;
  if (points.empty()) {
    best.fit.status = FitSummary::Status::kTooFewPoints;
    best.fit.message = "no points";
    return best;
  }
  std::vector<double> xs(points.size()), ys(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    xs[i] = points[i].x();
    ys[i] = points[i].y();
  }
  const Vec2 centre(Median(xs), Median(ys));
  // Seated, the thighs are horizontal and the pelvis lies behind the points'
  // median (which the thighs pull forward). Its height is tried twice: at
  // knee height (the feet on the floor, a chair of the body's proportions)
  // and hung from the top of the points (the head's top, for a chair or a
  // body of other proportions).
  const double top_z = TopZ(points);
  const Vec3 head_rest = model.spec().segments[kHeadSegment].rest_direction;
  const double pelvis_to_top_m =
      model.length_m(kSpine) + model.length_m(kHeadSegment) *
                                   (1.0 + model.spec().segments[kHeadSegment].extension_fraction) *
                                   head_rest.z();
  const std::array<double, 2> seated_pelvis_z = {
      model.length_m(kLShin) + model.spec().ankle_height_fraction * model.height_m(),
      top_z - pelvis_to_top_m};
  const double seated_back_m = 0.4 * model.length_m(kLThigh);
  // The feet say which way a standing body faces. Seated (both thighs
  // flexed forward), the knees say it (the hips cannot bend backwards that
  // far) and the chair's legs beside the feet confuse the foot test; but
  // only a seated candidate is judged by its thighs: a standing walker
  // fitted mirrored bends both thighs forward too (thighs 0.68 forward,
  // feet 7 cm behind the ankles: the lead's grid cell 1.5 px / 5 cm).
  auto feet_forward = [&](const Pose& pose) {
    int n = 0;
    const double offset = FeetForwardOffset(model, pose, points, &n);
    return n >= options.min_foot_points && offset > 0.0;
  };
  auto faces_forward = [&](const Pose& pose, bool seated) {
    if (!options.prefer_feet_forward) return false;
    if (seated && ThighsForward(model, pose) > options.seated_thigh_forward) return true;
    return feet_forward(pose);
  };
  PoseFitter fitter(&model);
  FitOptions seated_fit = options.fit;
  seated_fit.angle_prior_sigma_rad = 0.0;
  // Standing arms down / raised, then seated (hands on the lap) at each height.
  struct Kind {
    bool seated;
    bool arms_raised;
    double pelvis_z;
  };
  std::vector<double> standing_z = {model.rest_pelvis_height_m()};
  if (options.standing_from_top_min_m > 0 &&
      std::abs(seated_pelvis_z[1] - standing_z[0]) > options.standing_from_top_min_m) {
    standing_z.push_back(seated_pelvis_z[1]);  // hung from the points' top
  }
  std::vector<Kind> kinds;
  for (double z : standing_z) {
    kinds.push_back({false, false, z});
    if (options.try_arms_raised) kinds.push_back({false, true, z});
  }
  if (options.try_seated) {
    for (double z : seated_pelvis_z) kinds.push_back({true, false, z});
  }
  struct Candidate {
    Pose pose;
    FitSummary fit;
    bool seated = false;
  };
  std::vector<Candidate> candidates;
  for (const Kind& kind : kinds) {
    for (int h = 0; h < options.num_headings; ++h) {
      const double heading = -M_PI + 2.0 * M_PI * h / options.num_headings;
      const Vec2 fwd(std::cos(heading), std::sin(heading));
      const double back = kind.seated ? seated_back_m : 0.0;
      const Vec3 pelvis(centre.x() - back * fwd.x(), centre.y() - back * fwd.y(), kind.pelvis_z);
      Candidate c;
      c.pose = CandidatePose(model, pelvis, heading, kind.arms_raised, kind.seated);
      c.seated = kind.seated;
      c.fit = fitter.Fit(
          points, kind.seated && !options.seated_angle_prior ? seated_fit : options.fit, &c.pose);
      ++best.num_candidates;
      if (c.fit.status == FitSummary::Status::kTooFewPoints) {
        best.fit = c.fit;
        best.total_ms = Ms(t0, Clock::now());
        return best;
      }
      candidates.push_back(std::move(c));
    }
  }
  double most_likely = -1e300;
  for (const Candidate& c : candidates) most_likely = std::max(most_likely, c.fit.log_likelihood);
  auto upright = [&](const Pose& pose) {
    Kinematics kin;
    model.Forward(pose, &kin);
    const Vec3 d = kin.end[kSpine] - kin.start[kSpine];
    return d.z() > std::cos(options.max_start_spine_tilt_rad) * d.norm();
  };
  auto head_up = [&](const Pose& pose) {
    Kinematics kin;
    model.Forward(pose, &kin);
    const JointPositions joints = model.Joints(kin);
    const Vec3 d = joints[kHead] - joints[kNeck];
    return d.z() >= std::cos(options.max_start_head_tilt_rad) * d.norm();
  };
  bool have = false;
  bool best_upright = false;  // the best candidate's spine is near vertical
  bool best_head_up = false;  // and its head above the neck
  bool best_forward = false;  // the best candidate faces forward
  bool best_clear = false;    // and keeps its forearms out of the torso
  bool best_head_forward = false;  // without the feet, its head in front of the neck
  bool best_seated = false;
  for (const Candidate& c : candidates) {
    // A seated candidate's thighs count only if it explains the points
    // nearly as well as the most likely candidate: a walker's points fitted
    // seated and mirrored (sunk 20 cm, knees bent) were 0.43 nats/point less
    // likely than the right standing body, and won by their thighs when the
    // standing bodies' feet were unknown (grid cell 1.0 px / 4 cm).
    const bool seated_ok =
        c.seated && c.fit.log_likelihood >= most_likely - options.seated_likelihood_margin;
    const bool is_upright = upright(c.pose);
    const bool is_head_up = head_up(c.pose);
    const bool forward = faces_forward(c.pose, seated_ok);
    const bool is_clear = clear(c.pose);
    const bool head_forward = !forward && options.min_head_forward_fraction > 0 &&
                              HeadForwardOffset(model, c.pose) >=
                                  options.min_head_forward_fraction * model.height_m();
    // Upright beats tilted; then the head up beats a head folded down;
    // then feet forward beats feet backward or
    // unknown; then forearms out of the torso; then, without the feet, the
    // head in front of the neck; then the likelihood.
    const auto key = std::make_tuple(is_upright, is_head_up, forward, is_clear, head_forward);
    const auto best_key =
        std::make_tuple(best_upright, best_head_up, best_forward, best_clear, best_head_forward);
    if (!have || key > best_key || (key == best_key && c.fit.log_likelihood > best.fit.log_likelihood)) {
      best.pose = c.pose;
      best.fit = c.fit;
      best_upright = is_upright;
      best_head_up = is_head_up;
      best_forward = forward;
      best_clear = is_clear;
      best_head_forward = head_forward;
      best_seated = seated_ok;
      have = true;
    }
  }
  // A limb folded onto its neighbour is a local minimum the candidates share.
  const auto weak =
      WeakSegments(model, best.fit, options.min_limb_support, options.min_support_ratio);
  // A re-seeded limb must not turn the winner away from forward (a thigh
  // re-seeded downwards on the real seated capture did).
  // Nor push a forearm into the torso (or keep it there: a re-seed that
  // takes it out is accepted even if less likely), nor fold the head down.
  std::function<bool(const Pose&)> keeps_forward = [&](const Pose& pose) {
    return (!best_forward || faces_forward(pose, best_seated)) && clear(pose) &&
           (!best_head_up || head_up(pose));
  };
  best.num_candidates += ReseedLimbs(model, &fitter, points, options.fit, options.limb_seeds, weak,
                                     &best.pose, &best.fit, keeps_forward);
  if (options.try_flexed_arms) {
    best.num_candidates += ReseedFlexedArms(model, &fitter, points, options.fit,
                                            options.flexed_arms, keeps_forward, &best.pose,
                                            &best.fit);
  }
  // Per-limb local search: every arm and leg re-seeded with the rest fixed
  // (the candidates move all limbs together, so one limb can end in a wrong
  // basin that another candidate's limb avoided).
  if (options.local_search) {
    std::array<bool, kNumSegments> all{};
    for (int s : {kLUpperArm, kRUpperArm, kLThigh, kRThigh}) all[s] = true;
    best.num_candidates += ReseedLimbs(model, &fitter, points, options.fit, options.limb_seeds, all,
                                       &best.pose, &best.fit, keeps_forward, true);
  }
  // The winner fitted again on the model itself, as the candidates were
  // (their annealing and their prior, now towards the winner). Without the
  // annealing (a local fit) the walk gave 23.2 mm but 9 frames > 100 mm,
  // against 23.4 mm and 4 (docs/results/fit.md, session 8).
  if (bones) {
    PoseFitter flesh_fitter(&flesh_model);
    best.fit = flesh_fitter.Fit(points, options.fit, &best.pose);
  }
  best.total_ms = Ms(t0, Clock::now());
  return best;
}

namespace {

// Height of the head primitive's far end (its end plus the head's extension)
// above the lower ankle.
double HeadTopAboveAnkle(const BodyModel& model, const Pose& pose) {
  Kinematics kin;
  model.Forward(pose, &kin);
  const double ext = model.spec().segments[kHeadSegment].extension_fraction;
  const Vec3 head_top =
      kin.start[kHeadSegment] + (1.0 + ext) * (kin.end[kHeadSegment] - kin.start[kHeadSegment]);
  return head_top.z() - std::min(kin.end[kLShin].z(), kin.end[kRShin].z());
}

}  // namespace

double StatureExcess(const BodyModel& model, const Pose& pose, const std::vector<Vec3>& points) {
  if (points.size() < 50) return 0.0;
  const double ankle_height = model.spec().ankle_height_fraction * model.height_m();
  return HeadTopAboveAnkle(model, pose) - (TopZ(points) - ankle_height);
}

double StandingExtentFraction(const BodyModel& model, const Pose& pose) {
  return HeadTopAboveAnkle(model, pose) / HeadTopAboveAnkle(model, Pose());
}

double StatureFromPose(const BodyModel& model, const Pose& pose, double top_m) {
  const double rest = HeadTopAboveAnkle(model, Pose());
  const double fraction = HeadTopAboveAnkle(model, pose) / rest;  // StandingExtentFraction
  if (fraction <= 0.0) return top_m;
  // The rest extent as a share of the height: the floor to the ankle and
  // the head's top above its primitive's far end make up the rest.
  const double e = rest / model.height_m();
  return top_m / (1.0 - e * (1.0 - fraction));
}

void TrackerOptions::Check() const {
  fit.Check();
  init.Check();
  SKELCAP_REQUIRE(num_particles >= 1, "TrackerOptions.num_particles must be >= 1");
  SKELCAP_REQUIRE(particle_sigma_rad > 0, "TrackerOptions.particle_sigma_rad must be > 0");
  SKELCAP_REQUIRE(particle_sigma_m > 0, "TrackerOptions.particle_sigma_m must be > 0");
  SKELCAP_REQUIRE(fps > 0, "TrackerOptions.fps must be > 0");
  SKELCAP_REQUIRE(prior_free_after_failures >= 0,
                  "TrackerOptions.prior_free_after_failures must be >= 0");
  SKELCAP_REQUIRE(arm_torso_clearance_fraction >= 0 && arm_torso_clearance_fraction < 0.2,
                  "TrackerOptions.arm_torso_clearance_fraction must be in [0, 0.2)");
  SKELCAP_REQUIRE(angle_prior_rad_per_s >= 0, "TrackerOptions.angle_prior_rad_per_s must be >= 0");
  SKELCAP_REQUIRE(min_limb_support >= 0, "TrackerOptions.min_limb_support must be >= 0");
  SKELCAP_REQUIRE(min_support_ratio >= 0 && min_support_ratio < 1,
                  "TrackerOptions.min_support_ratio must be in [0, 1)");
  SKELCAP_REQUIRE(likelihood_window >= 1, "TrackerOptions.likelihood_window must be >= 1");
  SKELCAP_REQUIRE(likelihood_drop >= 0, "TrackerOptions.likelihood_drop must be >= 0");
  SKELCAP_REQUIRE(max_root_speed_mps >= 0, "TrackerOptions.max_root_speed_mps must be >= 0");
  SKELCAP_REQUIRE(max_joint_speed_mps >= 0, "TrackerOptions.max_joint_speed_mps must be >= 0");
  SKELCAP_REQUIRE(limb_seeds >= 1, "TrackerOptions.limb_seeds must be >= 1");
  SKELCAP_REQUIRE(backwards_window_s >= 0, "TrackerOptions.backwards_window_s must be >= 0");
  SKELCAP_REQUIRE(backwards_min_travel_m > 0,
                  "TrackerOptions.backwards_min_travel_m must be > 0");
  SKELCAP_REQUIRE(limb_retry_frames >= 0, "TrackerOptions.limb_retry_frames must be >= 0");
  SKELCAP_REQUIRE(limb_patience_window >= 1 && limb_patience_window <= 32,
                  "TrackerOptions.limb_patience_window must be in [1, 32]");
  SKELCAP_REQUIRE(limb_patience_frames >= 0 && limb_patience_frames <= limb_patience_window,
                  "TrackerOptions.limb_patience_frames must be in [0, limb_patience_window]");
  SKELCAP_REQUIRE(limb_patience_period >= 1, "TrackerOptions.limb_patience_period must be >= 1");
  SKELCAP_REQUIRE(limb_patience_support_rise >= 0,
                  "TrackerOptions.limb_patience_support_rise must be >= 0");
  SKELCAP_REQUIRE(floor_from_top_tolerance_m >= 0,
                  "TrackerOptions.floor_from_top_tolerance_m must be >= 0");
  SKELCAP_REQUIRE(adapt_lengths_frames >= 1, "TrackerOptions.adapt_lengths_frames must be >= 1");
  SKELCAP_REQUIRE(revise_start_max_loss_nats >= 0,
                  "TrackerOptions.revise_start_max_loss_nats must be >= 0");
  SKELCAP_REQUIRE(adapt_lengths_stride >= 1, "TrackerOptions.adapt_lengths_stride must be >= 1");
  adapt.Check();
  SKELCAP_REQUIRE(max_fit_points == 0 || max_fit_points >= fit.min_points,
                  "TrackerOptions.max_fit_points must be 0 (no budget) or >= fit.min_points (" +
                      std::to_string(fit.min_points) + "), got " +
                      std::to_string(max_fit_points));
}

std::vector<int> ThinPointIndices(int n, int budget) {
  std::vector<int> idx;
  if (n <= 0) return idx;
  if (budget <= 0 || n <= budget) {
    idx.resize(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) idx[static_cast<size_t>(i)] = i;
    return idx;
  }
  idx.reserve(static_cast<size_t>(budget));
  for (int k = 0; k < budget; ++k) {
    idx.push_back(static_cast<int>(static_cast<int64_t>(k) * n / budget));
  }
  return idx;
}

namespace {

// The 21 low bits of v spread to every third bit (bit i to bit 3 i).
uint64_t SpreadBits21(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

std::vector<int> SpatialOrder(const std::vector<Vec3>& points) {
  const size_t n = points.size();
  std::vector<int> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
  if (n == 0) return order;
  Vec3 lo = points[0];
  for (const Vec3& p : points) lo = lo.cwiseMin(p);
  constexpr double kCell = 1e-3;  // m
  constexpr double kMaxCell = double((1 << 21) - 1);
  std::vector<uint64_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double c = std::min(std::floor((points[i][a] - lo[a]) / kCell), kMaxCell);
      code |= SpreadBits21(static_cast<uint64_t>(std::max(c, 0.0))) << a;
    }
    key[i] = code;
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (key[a] != key[b]) return key[a] < key[b];
    const Vec3& p = points[a];
    const Vec3& q = points[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  });
  return order;
}

const char* FrameStatusName(FrameStatus s) {
  switch (s) {
    case FrameStatus::kNotRun:
      return "not_run";
    case FrameStatus::kInitialized:
      return "initialized";
    case FrameStatus::kTracked:
      return "tracked";
    case FrameStatus::kLimbRecovered:
      return "limb_recovered";
    case FrameStatus::kReinitialized:
      return "reinitialized";
    case FrameStatus::kSuspect:
      return "suspect";
    case FrameStatus::kNoPoints:
      return "no_points";
  }
  return "?";
}

std::string TrackResult::BriefReport() const {
  std::ostringstream os;
  os << "frame " << frame << ": " << FrameStatusName(status) << " (" << message << "), "
     << fit.em_iterations << " EM / " << fit.lm_iterations << " LM, log-likelihood/point "
     << fit.log_likelihood << ", " << total_ms << " ms";
  return os.str();
}

namespace {

// The length factors of the starting model: every segment x 1.
std::array<double, kNumSegments> StartingLengthFactors() {
  std::array<double, kNumSegments> f{};
  f.fill(1.0);
  return f;
}

}  // namespace

Tracker::Tracker(const BodyModel& model, const TrackerOptions& options)
    : start_model_(model),
      model_(model),
      length_factors_(StartingLengthFactors()),
      options_(options),
      fitter_(&model_),
      rng_(options.seed) {
  options_.Check();
  if (options_.angle_prior_rad_per_s > 0)
    options_.fit.angle_prior_sigma_rad = options_.angle_prior_rad_per_s / options_.fps;
  revise_open_ = options_.revise_start && options_.adapt_lengths;
}

void Tracker::SetLengthFactors(const std::array<double, kNumSegments>& factors) {
  length_factors_ = factors;
  model_ = BodyModel(ScaleSegmentLengths(start_model_.spec(), factors), start_model_.height_m());
}

void Tracker::AdaptLengths(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                           TrackResult* result) {
  if (!options_.adapt_lengths || adapt_points_.size() >= static_cast<size_t>(
                                                            options_.adapt_lengths_frames)) {
    return;
  }
  const bool good = result->status == FrameStatus::kInitialized ||
                    result->status == FrameStatus::kTracked ||
                    result->status == FrameStatus::kLimbRecovered;
  if (!good || result->frame % options_.adapt_lengths_stride != 0) return;
  adapt_points_.push_back(points);
  adapt_poses_.push_back(*pose);
  if (adapt_points_.size() < static_cast<size_t>(options_.adapt_lengths_frames)) return;
  // Adapt on the collected frames with the floor at its own height (a model
  // of the right size stands on it), then measure the floor offset again.
  FitOptions fit_options = options_.fit;
  fit_options.floor_contact_offset_m = 0.0;
  const LengthAdaptResult adapted =
      AdaptSegmentLengths(model_, adapt_points_, fit_options, options_.adapt, &adapt_poses_);
  std::ostringstream os;
  if (adapted.changed) {
    std::array<double, kNumSegments> factors{};
    for (int s = 0; s < kNumSegments; ++s) factors[s] = length_factors_[s] * adapted.factors[s];
    SetLengthFactors(factors);
    *pose = adapt_poses_.back();
    options_.fit.floor_contact_offset_m = 0.0;
    if (options_.floor_from_top && options_.fit.floor_contact_sigma_m > 0) {
      const double excess = StatureExcess(model_, *pose, points);
      if (excess > options_.floor_from_top_tolerance_m) {
        options_.fit.floor_contact_offset_m = -excess;
      }
    }
    *fit = fitter_.Fit(points, options_.fit, pose);
    result->lengths_adapted = true;
    os << "; segment lengths adapted on " << adapt_points_.size() << " frames ("
       << adapted.Brief() << ")";
  } else {
    // Every estimate within the estimator's bias: the model, pose and fit
    // stay as they are.
    const std::array<int, kNumSegments> group = options_.adapt.SegmentGroups();
    os.precision(3);
    os << "; segment lengths kept, estimated on " << adapt_points_.size() << " frames within "
       << 100.0 * options_.adapt.min_change << " % of the model (";
    bool first = true;
    for (int s = 0; s < kNumSegments; ++s) {
      if (group[s] < 0) continue;
      os << (first ? "" : ", ") << kSegmentNames[s] << " " << adapted.estimate[s];
      first = false;
    }
    os << ")";
  }
  result->message += os.str();
  // The collected frames are not needed any more (the count stays full).
  adapt_points_.assign(adapt_points_.size(), {});
  adapt_poses_.assign(adapt_poses_.size(), Pose());
}

std::vector<TrackResult::Revision> Tracker::FitWindowAgain(const Pose& pose) {
  const std::vector<double>* radii = fitter_.point_radii();
  Pose next = pose;
  JointAngles mean;
  std::vector<TrackResult::Revision> fits(revise_points_.size());
  for (size_t i = revise_points_.size(); i-- > 0;) {
    Pose p = next;
    mean = next.angles;
    fitter_.SetAnglePriorMean(&mean);
    fitter_.SetPointRadii(revise_radii_[i].empty() ? nullptr : &revise_radii_[i]);
    TrackResult filled;
    filled.fit = fitter_.Fit(revise_points_[i], options_.fit, &p);
    Fill(p, &filled);
    filled.length_factors = length_factors_;
    fits[i] = {revise_frames_[i], filled};
    next = p;
  }
  fitter_.SetAnglePriorMean(nullptr);
  fitter_.SetPointRadii(radii);
  return fits;
}

void Tracker::ReviseWindow(const Pose& pose, TrackResult* result) {
  const std::vector<TrackResult::Revision> fits = FitWindowAgain(pose);
  result->revised.clear();
  for (size_t i = 0; i < fits.size(); ++i) {
    if (fits[i].pose.fit.log_likelihood >= revise_ll_[i] - options_.revise_start_max_loss_nats)
      result->revised.push_back(fits[i]);
  }
}

void Tracker::ReviseFacing(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                           TrackResult* result) {
  fitter_.SetAnglePriorMean(nullptr);
  const InitResult init = InitializePose(model_, points, options_.init);
  result->candidates_tried += init.num_candidates;
  // Only a body turned round (more than 90 degrees) replaces the tracked one.
  if (std::cos(init.pose.Heading() - pose->Heading()) >= 0.0) return;
  const double init_ll = PoseLogLikelihood(model_, points, options_.fit, init.pose);
  if (init_ll <= fit->log_likelihood) return;
  // More likely on this frame; it must also explain the frames before it
  // better than their first fits (on average per point): one frame of noisy
  // masks can prefer a body turned round (noise_strong's frame 4, +0.09).
  Pose turned = init.pose;
  const FitSummary turned_fit = fitter_.Fit(points, options_.fit, &turned);
  const std::vector<TrackResult::Revision> fits = FitWindowAgain(turned);
  double gain = 0.0;
  for (size_t i = 0; i < fits.size(); ++i)
    gain += fits[i].pose.fit.log_likelihood - revise_ll_[i];
  if (!fits.empty()) gain /= static_cast<double>(fits.size());
  std::ostringstream os;
  os.precision(3);
  os << "frame " << std::showpos << turned_fit.log_likelihood - fit->log_likelihood
     << ", the frames before it " << gain << std::noshowpos << " nats/point";
  if (fits.empty() || gain <= 0.0) {
    result->message += "; a body turned round was more likely (" + os.str() + "), kept";
    return;
  }
  *pose = turned;
  *fit = turned_fit;
  result->status = FrameStatus::kReinitialized;
  result->message =
      "the start faced the other way (" + os.str() + "); re-initialized on the adapted model";
  Check(points, *pose, *fit, result);
  result->too_fast = false;
}

void Tracker::UpdateRevision(const std::vector<Vec3>& points, const Pose* pose,
                             TrackResult* result) {
  if (!revise_open_) return;
  if (pose != nullptr && revise_due_) {
    ReviseWindow(*pose, result);
    revise_open_ = false;
  } else if (pose != nullptr) {
    revise_points_.push_back(points);
    const std::vector<double>* radii = fitter_.point_radii();
    revise_radii_.push_back(radii != nullptr ? *radii : std::vector<double>());
    revise_frames_.push_back(result->frame);
    revise_ll_.push_back(result->fit.log_likelihood);
    // The adaptation has run (on this frame or before): the next frame with
    // a pose revises.
    revise_due_ =
        adapt_points_.size() >= static_cast<size_t>(options_.adapt_lengths_frames);
  }
  // The writer holds the results back while they are revisable: at most
  // twice the adaptation's frames and one (then nothing is fitted again).
  if (frame_ >= 2 * options_.adapt_lengths_frames * options_.adapt_lengths_stride + 1)
    revise_open_ = false;
  if (!revise_open_) CloseRevision();
  result->revisable = revise_open_;
}

void Tracker::CloseRevision() {
  revise_open_ = false;
  revise_due_ = false;
  revise_points_.clear();
  revise_radii_.clear();
  revise_frames_.clear();
  revise_ll_.clear();
}

void ReviseResult(const TrackResult::Revision& revision, int by, TrackResult* result) {
  SKELCAP_REQUIRE(revision.frame == result->frame && by > result->frame,
                  "ReviseResult: a revision of frame " << revision.frame << " by frame " << by
                                                       << " given to frame " << result->frame);
  result->has_pose = true;
  static_cast<FittedPose&>(*result) = revision.pose;
  result->revisable = false;
  result->message += "; fitted again after the length adaptation, " +
                     std::to_string(by - result->frame) + " frames later";
}

void Tracker::Reset() {
  SetLengthFactors(StartingLengthFactors());
  adapt_points_.clear();
  adapt_poses_.clear();
  CloseRevision();  // the start only (TrackerOptions::revise_start)
  initialized_ = false;
  have_before_last_ = false;
  recent_ll_.clear();
  limb_wait_.fill(0);
  limb_failures_.fill(0);
  limb_weak_history_.fill(0);
  limb_patience_wait_.fill(0);
  limb_failed_support_.fill(0.0);
  travel_.clear();
}

TrackerState Tracker::state() const {
  TrackerState st;
  st.frame = frame_;
  st.initialized = initialized_;
  st.last = last_;
  st.before_last = before_last_;
  st.have_before_last = have_before_last_;
  st.last_good = last_good_;
  st.frames_since_pose = frames_since_pose_;
  st.last_joints = last_joints_;
  st.recent_log_likelihoods = recent_ll_;
  st.limb_wait = limb_wait_;
  st.limb_failures = limb_failures_;
  st.limb_weak_history = limb_weak_history_;
  st.limb_patience_wait = limb_patience_wait_;
  st.limb_failed_support = limb_failed_support_;
  st.floor_offset_m = options_.fit.floor_contact_offset_m;
  st.travel = travel_;
  st.length_factors.assign(length_factors_.begin(), length_factors_.end());
  st.adapt_points = adapt_points_;
  st.adapt_poses = adapt_poses_;
  st.revise_open = revise_open_;
  st.revise_due = revise_due_;
  st.revise_points = revise_points_;
  st.revise_radii = revise_radii_;
  st.revise_frames = revise_frames_;
  st.revise_log_likelihoods = revise_ll_;
  std::ostringstream os;
  os << rng_;
  st.rng = os.str();
  return st;
}

void Tracker::Restore(const TrackerState& st) {
  std::istringstream is(st.rng);
  std::mt19937 rng;
  is >> rng;
  SKELCAP_REQUIRE(!is.fail(), "tracker state: the random generator state is not valid");
  rng_ = rng;
  frame_ = st.frame;
  initialized_ = st.initialized;
  last_ = st.last;
  before_last_ = st.before_last;
  have_before_last_ = st.have_before_last;
  last_good_ = st.last_good;
  frames_since_pose_ = st.frames_since_pose;
  last_joints_ = st.last_joints;
  recent_ll_ = st.recent_log_likelihoods;
  for (int c = 0; c < kNumLimbChains; ++c) {
    SKELCAP_REQUIRE(st.limb_wait[c] >= 0 && st.limb_failures[c] >= 0 &&
                        st.limb_patience_wait[c] >= 0,
                    "tracker state: a limb wait or failure count is negative");
    SKELCAP_REQUIRE(std::isfinite(st.limb_failed_support[c]) && st.limb_failed_support[c] >= 0,
                    "tracker state: a limb's support at its last failed re-seed is not >= 0");
  }
  SKELCAP_REQUIRE(std::isfinite(st.floor_offset_m), "tracker state: the floor offset is not finite");
  limb_wait_ = st.limb_wait;
  limb_failures_ = st.limb_failures;
  limb_weak_history_ = st.limb_weak_history;
  limb_patience_wait_ = st.limb_patience_wait;
  limb_failed_support_ = st.limb_failed_support;
  options_.fit.floor_contact_offset_m = st.floor_offset_m;
  travel_ = st.travel;
  SKELCAP_REQUIRE(st.length_factors.empty() || st.length_factors.size() == kNumSegments,
                  "tracker state: " << st.length_factors.size() << " length factors, not "
                                    << kNumSegments);
  SKELCAP_REQUIRE(st.adapt_points.size() == st.adapt_poses.size(),
                  "tracker state: " << st.adapt_points.size() << " adaptation frames but "
                                    << st.adapt_poses.size() << " poses");
  std::array<double, kNumSegments> factors = StartingLengthFactors();
  for (size_t s = 0; s < st.length_factors.size(); ++s) {
    SKELCAP_REQUIRE(std::isfinite(st.length_factors[s]) && st.length_factors[s] > 0,
                    "tracker state: length factor " << s << " is not a positive number");
    factors[s] = st.length_factors[s];
  }
  SetLengthFactors(factors);
  SKELCAP_REQUIRE(st.revise_points.size() == st.revise_frames.size() &&
                      st.revise_radii.size() == st.revise_frames.size() &&
                      st.revise_log_likelihoods.size() == st.revise_frames.size(),
                  "tracker state: " << st.revise_points.size() << " frames to revise but "
                                    << st.revise_frames.size() << " frame indices and "
                                    << st.revise_radii.size() << " radius lists and "
                                    << st.revise_log_likelihoods.size() << " log-likelihoods");
  for (size_t i = 0; i < st.revise_radii.size(); ++i) {
    SKELCAP_REQUIRE(st.revise_radii[i].empty() ||
                        st.revise_radii[i].size() == st.revise_points[i].size(),
                    "tracker state: frame to revise " << i << " has " << st.revise_radii[i].size()
                                                      << " radii for "
                                                      << st.revise_points[i].size() << " points");
  }
  adapt_points_ = st.adapt_points;
  adapt_poses_ = st.adapt_poses;
  revise_open_ = st.revise_open;
  revise_due_ = st.revise_due;
  revise_points_ = st.revise_points;
  revise_radii_ = st.revise_radii;
  revise_frames_ = st.revise_frames;
  revise_ll_ = st.revise_log_likelihoods;
}

Pose Tracker::Predict() {
  if (options_.prediction == Prediction::kConstantVelocity && have_before_last_) {
    Pose p = last_;
    p.world_from_body.translation +=
        last_.world_from_body.translation - before_last_.world_from_body.translation;
    const Mat3 delta =
        before_last_.world_from_body.rotation.transpose() * last_.world_from_body.rotation;
    p.world_from_body.rotation = last_.world_from_body.rotation * delta;
    p.angles += last_.angles - before_last_.angles;
    return p;
  }
  if (options_.prediction == Prediction::kParticleFilter) {
    std::normal_distribution<double> g(0.0, 1.0);
    Pose best = last_;
    double best_ll = PoseLogLikelihood(model_, *current_points_, options_.fit, last_);
    for (int i = 1; i < options_.num_particles; ++i) {
      Pose p = last_;
      for (int a = 0; a < kNumJointAngles; ++a)
        p.angles[a] += options_.particle_sigma_rad * g(rng_);
      p.world_from_body.translation += options_.particle_sigma_m * Vec3(g(rng_), g(rng_), g(rng_));
      const double ll = PoseLogLikelihood(model_, *current_points_, options_.fit, p);
      if (ll > best_ll) {
        best_ll = ll;
        best = p;
      }
    }
    return best;
  }
  return last_;
}

void Tracker::Fill(const Pose& pose, TrackResult* result) const {
  Kinematics kin;
  model_.Forward(pose, &kin);
  result->has_pose = true;
  result->params = pose.ToParams();
  result->segment_start = kin.start;
  result->segment_end = kin.end;
  result->joints = model_.Joints(kin);
}

void Tracker::Check(const std::vector<Vec3>& points, const Pose& pose, const FitSummary& fit,
                    TrackResult* r) const {
  (void)points;
  r->unsupported = WeakSegments(model_, fit, options_.min_limb_support * kept_share_,
                                options_.min_support_ratio);
  r->running_median_log_likelihood = Median(recent_ll_);
  r->low_likelihood =
      options_.likelihood_drop > 0 &&
      static_cast<int>(recent_ll_.size()) >= std::min(5, options_.likelihood_window) &&
      fit.log_likelihood < r->running_median_log_likelihood - options_.likelihood_drop;
  r->too_fast = false;
  r->walking_backwards = false;
  const int window = static_cast<int>(std::lround(options_.backwards_window_s * options_.fps));
  if (initialized_ && window >= 1 && static_cast<int>(travel_.size()) >= window) {
    const std::array<double, 4>& first = travel_.front();
    const Vec2 moved(pose.world_from_body.translation.x() - first[0],
                     pose.world_from_body.translation.y() - first[1]);
    Vec2 facing(pose.world_from_body.rotation(0, 0), pose.world_from_body.rotation(1, 0));
    for (const auto& t : travel_) facing += Vec2(t[2], t[3]);
    if (moved.norm() > options_.backwards_min_travel_m && facing.norm() > 1e-9 &&
        moved.dot(facing.normalized()) < -0.5 * moved.norm()) {
      r->walking_backwards = true;
    }
  }
  if (initialized_) {
    const double dt = frames_since_pose_ / options_.fps;
    Kinematics kin;
    model_.Forward(pose, &kin);
    const JointPositions j = model_.Joints(kin);
    const double root =
        (pose.world_from_body.translation - last_.world_from_body.translation).norm();
    if (options_.max_root_speed_mps > 0 && root / dt > options_.max_root_speed_mps)
      r->too_fast = true;
    if (options_.max_joint_speed_mps > 0) {
      for (int i = 0; i < kNumJoints; ++i) {
        if ((j[i] - last_joints_[i]).norm() / dt > options_.max_joint_speed_mps) r->too_fast = true;
      }
    }
  }
}

bool Tracker::ChainPatient(int chain) const {
  if (options_.limb_patience_frames <= 0) return false;
  const uint32_t window = options_.limb_patience_window >= 32
                              ? ~0u
                              : (1u << options_.limb_patience_window) - 1u;
  return std::popcount(limb_weak_history_[chain] & window) >= options_.limb_patience_frames;
}

bool Tracker::RecoverLimbs(const std::vector<Vec3>& points,
                           const std::array<bool, kNumSegments>& limbs, Pose* pose, FitSummary* fit,
                           TrackResult* result) {
  // A chain whose re-seeds failed prior_free_after_failures times in a row
  // is re-seeded outside the angle prior.
  std::array<bool, kNumLimbChains> free_chains{};
  for (int c = 0; c < kNumLimbChains; ++c)
    free_chains[c] = options_.prior_free_after_failures > 0 &&
                     limb_failures_[c] >= options_.prior_free_after_failures;
  const int tried =
      ReseedLimbs(model_, &fitter_, points, options_.fit, options_.limb_seeds, limbs, pose, fit,
                  nullptr, false, &free_chains);
  result->candidates_tried += tried;
  return tried > 0;
}

bool Tracker::ClearArmsFromTorso(const std::vector<Vec3>& points, Pose* pose, FitSummary* fit,
                                 TrackResult* result) {
  if (options_.arm_torso_clearance_fraction <= 0) return false;
  const double clearance_m = options_.arm_torso_clearance_fraction * model_.height_m();
  constexpr std::array<std::array<int, 3>, 2> kArms = {
      {{1, kLUpperArm, kLForearm}, {2, kRUpperArm, kRForearm}}};  // chain, upper arm, forearm
  auto inside_arms = [&](const Pose& p) {
    Kinematics kin;
    model_.Forward(p, &kin);
    std::array<bool, 2> inside{};
    for (int a = 0; a < 2; ++a) inside[a] = ForearmInsideTorso(kin, kArms[a][2], clearance_m);
    return inside;
  };
  std::array<bool, 2> inside = inside_arms(*pose);
  // An arm that lost its support on this frame is the limb re-seeds' (it
  // was re-seeded, or waits); only an arm whose points hold it inside is
  // taken out here.
  for (int a = 0; a < 2; ++a)
    inside[a] = inside[a] && !ChainWeak(kChains[kArms[a][0]], result->unsupported);
  if (!inside[0] && !inside[1]) return false;
  // The arms inside, re-seeded with their joints outside the prior; a seed
  // is acceptable when every one of them is clear.
  std::array<bool, kNumSegments> reseed{};
  std::array<bool, kNumLimbChains> free_chains{};
  std::string names;
  for (int a = 0; a < 2; ++a) {
    if (!inside[a]) continue;
    reseed[kArms[a][1]] = true;
    free_chains[kArms[a][0]] = true;
    names += std::string(names.empty() ? "" : ", ") + kSegmentNames[kArms[a][2]];
  }
  auto clear = [&](const Pose& p) {
    const std::array<bool, 2> now = inside_arms(p);
    return !(inside[0] && now[0]) && !(inside[1] && now[1]);
  };
  const Pose inside_pose = *pose;
  const FitSummary inside_fit = *fit;
  result->candidates_tried +=
      ReseedLimbs(model_, &fitter_, points, options_.fit, options_.limb_seeds, reseed, pose, fit,
                  clear, false, &free_chains);
  // The arm taken out only when the points agree: a clear re-seed less
  // likely than the arm inside is a limb lost elsewhere (the kick's frames
  // 107-108 took one 111 degrees off, a frame more > 100 mm).
  if (fit->log_likelihood < inside_fit.log_likelihood) {
    *pose = inside_pose;
    *fit = inside_fit;
  }
  const bool cleared = clear(*pose);
  // The checks again on the pose kept (the speed check as it was: a pose
  // re-initialized before this compares with a pose that was wrong).
  const bool too_fast = result->too_fast;
  Check(points, *pose, *fit, result);
  if (result->status == FrameStatus::kReinitialized || result->status == FrameStatus::kInitialized)
    result->too_fast = too_fast;
  if (cleared && result->status == FrameStatus::kTracked) result->status = FrameStatus::kLimbRecovered;
  result->message += std::string(result->message.empty() ? "" : "; ") +
                     (cleared ? "a forearm inside the torso was re-seeded (" + names + ")"
                              : "a forearm inside the torso (" + names + "), no re-seed clear");
  return true;
}

TrackResult Tracker::Step(const std::vector<Vec3>& points, const std::vector<double>& radii_m) {
  SKELCAP_REQUIRE(radii_m.size() == points.size(),
                  "Tracker::Step: " + std::to_string(radii_m.size()) + " point radii for " +
                      std::to_string(points.size()) + " points");
  const std::vector<double>* use_radii = &radii_m;
  const std::vector<Vec3>& use_points = ApplyBudget(points, &use_radii);
  fitter_.SetPointRadii(use_radii);
  TrackResult result;
  try {
    result = StepOn(use_points);
  } catch (...) {
    fitter_.SetPointRadii(nullptr);
    throw;
  }
  fitter_.SetPointRadii(nullptr);
  return result;
}

TrackResult Tracker::Step(const std::vector<Vec3>& points) {
  const std::vector<double>* no_radii = nullptr;
  return StepOn(ApplyBudget(points, &no_radii));
}

const std::vector<Vec3>& Tracker::ApplyBudget(const std::vector<Vec3>& points,
                                              const std::vector<double>** radii) {
  const int n = static_cast<int>(points.size());
  if (options_.max_fit_points <= 0 || n <= options_.max_fit_points) return points;
  const std::vector<int> order = SpatialOrder(points);
  std::vector<int> keep = ThinPointIndices(n, options_.max_fit_points);
  for (int& k : keep) k = order[static_cast<size_t>(k)];
  thin_points_.resize(keep.size());
  for (size_t k = 0; k < keep.size(); ++k) thin_points_[k] = points[static_cast<size_t>(keep[k])];
  if (*radii != nullptr) {
    thin_radii_.resize(keep.size());
    for (size_t k = 0; k < keep.size(); ++k) thin_radii_[k] = (**radii)[static_cast<size_t>(keep[k])];
    *radii = &thin_radii_;
  }
  kept_share_ = static_cast<double>(keep.size()) / n;
  return thin_points_;
}

TrackResult Tracker::StepOn(const std::vector<Vec3>& points) {
  // With a point budget the counts in points shrink by the share kept
  // (TrackerOptions::max_fit_points); restored on every way out.
  struct Scaled {
    Tracker* t;
    int rescue_min_points;
    double init_min_support;
    ~Scaled() {
      t->options_.fit.limb_rescue_min_points = rescue_min_points;
      t->options_.init.min_limb_support = init_min_support;
      t->kept_share_ = 1.0;
    }
  } scaled{this, options_.fit.limb_rescue_min_points, options_.init.min_limb_support};
  struct PriorMean {
    PoseFitter* fitter;
    ~PriorMean() {
      fitter->SetAnglePriorMean(nullptr);
      fitter->SetAnglePriorFree({});
    }
  } prior_mean_guard{&fitter_};
  if (kept_share_ < 1.0) {
    options_.fit.limb_rescue_min_points = static_cast<int>(
        std::ceil(kept_share_ * scaled.rescue_min_points));
    options_.init.min_limb_support = kept_share_ * scaled.init_min_support;
  }
  const auto t0 = Clock::now();
  TrackResult result;
  result.frame = frame_++;
  current_points_ = &points;
  if (static_cast<int>(points.size()) < options_.fit.min_points) {
    result.status = FrameStatus::kNoPoints;
    result.message = "only " + std::to_string(points.size()) + " points";
    ++frames_since_pose_;
    UpdateRevision(points, nullptr, &result);
    result.total_ms = Ms(t0, Clock::now());
    return result;
  }
  Pose pose;
  FitSummary fit;
  if (!initialized_) {
    const InitResult init = InitializePose(model_, points, options_.init);
    pose = init.pose;
    // The initial pose is fitted without the floor contact: how much taller
    // than the person the model stands in it sets the track's floor offset.
    options_.fit.floor_contact_offset_m = 0.0;
    if (options_.floor_from_top && options_.fit.floor_contact_sigma_m > 0) {
      const double excess = StatureExcess(model_, pose, points);
      if (excess > options_.floor_from_top_tolerance_m) {
        options_.fit.floor_contact_offset_m = -excess;
      }
    }
    fit = fitter_.Fit(points, options_.fit, &pose);  // same units as the running median
    result.candidates_tried = init.num_candidates;
    result.status = FrameStatus::kInitialized;
    result.message = "automatic initialization, best of " + std::to_string(init.num_candidates);
    if (options_.fit.floor_contact_offset_m != 0.0) {
      std::ostringstream os;
      os << "; the model stands " << std::lround(-1000.0 * options_.fit.floor_contact_offset_m)
         << " mm taller than the points: floor contact offset";
      result.message += os.str();
    }
    Check(points, pose, fit, &result);
  } else {
    pose = Predict();
    if (options_.prior_towards_prediction) {
      prior_mean_ = pose.angles;
      fitter_.SetAnglePriorMean(&prior_mean_);
    }
    fit = fitter_.Fit(points, options_.fit, &pose);
    result.status = FrameStatus::kTracked;
    result.message = "ok";
    Check(points, pose, fit, &result);
    const bool limb_bad =
        std::any_of(result.unsupported.begin(), result.unsupported.end(), [](bool b) { return b; });
    if (options_.reinitialize && limb_bad && !result.low_likelihood && !result.too_fast) {
      // Back-off: chains that failed a re-seed lately wait their turn.
      std::array<bool, kNumSegments> reseed = result.unsupported;
      std::array<bool, kNumLimbChains> chain_reseeded{};
      std::array<double, kNumLimbChains> support{};
      std::array<bool, kNumLimbChains> patient{};
      for (int c = 0; c < kNumLimbChains; ++c) patient[c] = ChainPatient(c);
      bool any_reseed = false;
      for (int c = 0; c < kNumLimbChains; ++c) {
        const Chain& chain = kChains[c];
        const bool weak = ChainWeak(chain, result.unsupported);
        support[c] = ChainSupport(chain, fit);
        // A patient chain waits its period, unless its support rises; else
        // the back-off's wait, if any.
        bool waits = false;
        if (weak && patient[c] && limb_patience_wait_[c] > 0) {
          if (support[c] >
              limb_failed_support_[c] + options_.limb_patience_support_rise * kept_share_) {
            limb_patience_wait_[c] = 0;
          } else {
            --limb_patience_wait_[c];
            waits = true;
          }
        }
        if (!waits && weak && limb_wait_[c] > 0) {
          --limb_wait_[c];
          waits = true;
        }
        if (waits) {
          reseed[chain.proximal] = false;
          if (chain.distal >= 0) reseed[chain.distal] = false;
        } else if (weak) {
          chain_reseeded[c] = true;
          any_reseed = true;
        }
      }
      // The segments that lost their support, named in the message.
      std::string lost;
      for (int s = kHeadSegment; s < kNumSegments; ++s) {
        if (result.unsupported[s]) lost += std::string(lost.empty() ? "" : ", ") + kSegmentNames[s];
      }
      if (any_reseed) {
        const double before = fit.log_likelihood;
        RecoverLimbs(points, reseed, &pose, &fit, &result);
        Check(points, pose, fit, &result);
        const bool still = std::any_of(result.unsupported.begin(), result.unsupported.end(),
                                       [](bool b) { return b; });
        for (int c = 0; c < kNumLimbChains; ++c) {
          if (chain_reseeded[c] && ChainWeak(kChains[c], result.unsupported)) {
            limb_failures_[c] = std::min(limb_failures_[c] + 1, 30);
            limb_wait_[c] =
                std::min((1 << (limb_failures_[c] - 1)) - 1, options_.limb_retry_frames);
            if (patient[c]) limb_patience_wait_[c] = options_.limb_patience_period - 1;
            limb_failed_support_[c] = support[c];
          }
        }
        if (fit.log_likelihood > before && !still) {
          result.status = FrameStatus::kLimbRecovered;
          result.message = "a limb lost its points and was re-seeded (" + lost + ")";
        } else {
          result.message = "a limb has no supporting points (" + lost + ")";
        }
      } else {
        result.message = "a limb has no supporting points (" + lost + "; re-seed backed off)";
      }
    }
    const bool backwards = result.walking_backwards;
    if (options_.reinitialize && (result.low_likelihood || result.too_fast || backwards)) {
      fitter_.SetAnglePriorMean(nullptr);
      const InitResult init = InitializePose(model_, points, options_.init);
      result.candidates_tried += init.num_candidates;
      // Compare under the tracking fit's mixture (the init may use another).
      const double init_ll = PoseLogLikelihood(model_, points, options_.fit, init.pose);
      if (init_ll > fit.log_likelihood) {
        pose = init.pose;
        fit = fitter_.Fit(points, options_.fit, &pose);  // same units as the running median
        result.status = FrameStatus::kReinitialized;
        result.message = result.too_fast ? "moved too fast; re-initialized"
                         : result.low_likelihood
                             ? "likelihood far below the running median; re-initialized"
                             : "facing against its travel; re-initialized";
        Check(points, pose, fit, &result);
        // After a global re-initialization the speed check compares with a
        // pose that was wrong: do not count it against the new one.
        result.too_fast = false;
      }
    }
    if (options_.revise_start_facing && revise_open_ && revise_due_ &&
        result.status != FrameStatus::kReinitialized) {
      ReviseFacing(points, &pose, &fit, &result);
    }
    if (result.status == FrameStatus::kTracked &&
        (result.low_likelihood || result.too_fast || result.walking_backwards)) {
      result.status = FrameStatus::kSuspect;
      result.message = result.too_fast         ? "joints moved faster than a body moves"
                       : result.low_likelihood ? "likelihood far below the running median"
                                               : "facing against its travel";
    }
    // The travel window restarts after a flag, flagged or re-initialized.
    if (backwards) travel_.clear();
  }
  ClearArmsFromTorso(points, &pose, &fit, &result);
  fitter_.SetAnglePriorMean(nullptr);
  AdaptLengths(points, &pose, &fit, &result);
  result.fit = fit;
  result.floor_offset_m = options_.fit.floor_contact_offset_m;
  result.length_factors = length_factors_;
  Fill(pose, &result);
  // A limb whose support is back may be re-seeded at once when it is lost
  // again; a fresh start forgets the waits.
  for (int c = 0; c < kNumLimbChains; ++c) {
    if (result.status == FrameStatus::kInitialized ||
        result.status == FrameStatus::kReinitialized ||
        !ChainWeak(kChains[c], result.unsupported)) {
      limb_wait_[c] = 0;
      limb_failures_[c] = 0;
    }
    // Patience: the window of unsupported frames (a fresh start empties it).
    const bool fresh = result.status == FrameStatus::kInitialized ||
                       result.status == FrameStatus::kReinitialized;
    limb_weak_history_[c] =
        fresh ? 0u
              : (limb_weak_history_[c] << 1) | (ChainWeak(kChains[c], result.unsupported) ? 1u : 0u);
    if (fresh || !ChainPatient(c)) {
      limb_patience_wait_[c] = 0;
      limb_failed_support_[c] = 0.0;
    }
  }
  // Constant velocity only between two consecutive well-tracked frames.
  const bool good =
      result.status == FrameStatus::kTracked || result.status == FrameStatus::kLimbRecovered;
  before_last_ = last_;
  have_before_last_ =
      initialized_ && frames_since_pose_ == 1 && good && last_good_ && !result.lengths_adapted;
  last_good_ = good || result.status == FrameStatus::kInitialized;
  last_ = pose;
  last_joints_ = result.joints;
  if (result.status == FrameStatus::kInitialized || result.status == FrameStatus::kReinitialized)
    travel_.clear();
  travel_.push_back({pose.world_from_body.translation.x(), pose.world_from_body.translation.y(),
                     pose.world_from_body.rotation(0, 0), pose.world_from_body.rotation(1, 0)});
  const size_t keep = static_cast<size_t>(
      std::max<long>(1, std::lround(options_.backwards_window_s * options_.fps)));
  if (travel_.size() > keep) travel_.erase(travel_.begin());
  initialized_ = true;
  frames_since_pose_ = 1;
  if (!result.low_likelihood) {
    recent_ll_.push_back(fit.log_likelihood);
    if (static_cast<int>(recent_ll_.size()) > options_.likelihood_window) {
      recent_ll_.erase(recent_ll_.begin());
    }
  }
  current_points_ = nullptr;
  UpdateRevision(points, &pose, &result);
  result.total_ms = Ms(t0, Clock::now());
  return result;
}

}  // namespace skelcap
