#include "skelcap/fit/synthetic_points.h"

#include <algorithm>
#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

constexpr double kTwoPi = 6.283185307179586;

void SetDirection(const BodyModel& model, int segment, const Vec3& dir, Pose* pose) {
  const auto ab = model.AnglesForDirection(segment, dir);
  const int k = model.segment_joint(segment);
  pose->angles[2 * k] = ab[0];
  pose->angles[2 * k + 1] = ab[1];
}

}  // namespace

void WalkOptions::Check() const {
  SKELCAP_REQUIRE(fps > 0, "WalkOptions.fps must be > 0");
  SKELCAP_REQUIRE(speed_mps >= 0, "WalkOptions.speed_mps must be >= 0");
  SKELCAP_REQUIRE(circle_radius_m >= 0, "WalkOptions.circle_radius_m must be >= 0");
  SKELCAP_REQUIRE(cadence_hz > 0, "WalkOptions.cadence_hz must be > 0");
}

void PointSamplingOptions::Check() const {
  SKELCAP_REQUIRE(num_points >= 12, "PointSamplingOptions.num_points must be >= 12");
  SKELCAP_REQUIRE(limb_noise_m >= 0 && torso_noise_m >= 0 && head_noise_m >= 0,
                  "PointSamplingOptions noise levels must be >= 0");
  SKELCAP_REQUIRE(torso_sheet_half_width_m >= 0,
                  "PointSamplingOptions.torso_sheet_half_width_m must be >= 0");
  SKELCAP_REQUIRE(outlier_fraction >= 0 && outlier_fraction < 1,
                  "PointSamplingOptions.outlier_fraction must be in [0, 1)");
  SKELCAP_REQUIRE(num_phantom_blobs >= 0 && phantom_blob_points >= 0,
                  "PointSamplingOptions phantom blob counts must be >= 0");
  SKELCAP_REQUIRE(phantom_blob_sigma_m > 0,
                  "PointSamplingOptions.phantom_blob_sigma_m must be > 0");
}

Pose SyntheticWalkPose(const BodyModel& model, const WalkOptions& o, int frame) {
  o.Check();
  const double t = frame / o.fps;
  const double dist = o.speed_mps * t;
  Pose pose;
  double heading = o.start_heading_rad;
  Vec3 pos = o.start_position;
  const Vec3 fwd0(std::cos(heading), std::sin(heading), 0.0);
  if (o.circle_radius_m > 0) {
    // Turning left: the centre is to the left of the start heading.
    const Vec3 left0(-fwd0.y(), fwd0.x(), 0.0);
    const Vec3 centre = o.start_position + o.circle_radius_m * left0;
    const double turn = dist / o.circle_radius_m;
    heading += turn;
    const Vec3 radial = -left0;  // from centre to start
    const Vec3 radial_t = std::cos(turn) * radial + std::sin(turn) * fwd0;
    pos = centre + o.circle_radius_m * radial_t;
  } else {
    pos += dist * fwd0;
  }
  const double p = kTwoPi * o.cadence_hz * t;
  // Pelvis: lowest at double support (twice per cycle).
  pos.z() = model.rest_pelvis_height_m() - 0.015 - 0.015 * std::cos(2.0 * p);
  pose.world_from_body.translation = pos;
  pose.world_from_body.rotation =
      Eigen::AngleAxisd(heading, Vec3::UnitZ()).toRotationMatrix() *
      Eigen::AngleAxisd(0.05 * std::sin(p), Vec3::UnitZ()).toRotationMatrix();
  // Legs: left hip flexion sin(p), right opposite; knee flexes in the swing.
  for (int side = 0; side < 2; ++side) {
    const double phase = p + side * M_PI;
    const double hip = o.hip_swing_rad * std::sin(phase);
    const double knee = 0.08 + o.knee_peak_rad * std::pow(std::max(0.0, std::cos(phase - 0.4)), 2);
    const int thigh = side == 0 ? kLThigh : kRThigh;
    const int shin = side == 0 ? kLShin : kRShin;
    SetDirection(model, thigh, Vec3(std::sin(hip), 0.0, -std::cos(hip)), &pose);
    SetDirection(model, shin, Vec3(-std::sin(knee), 0.0, -std::cos(knee)), &pose);
    // Arms swing against the same-side leg.
    const double arm = -o.arm_swing_rad * std::sin(phase);
    const double out = side == 0 ? o.arm_abduction_rad : -o.arm_abduction_rad;
    const int upper = side == 0 ? kLUpperArm : kRUpperArm;
    const int fore = side == 0 ? kLForearm : kRForearm;
    SetDirection(model, upper,
                 Vec3(std::sin(arm) * std::cos(out), std::sin(out), -std::cos(arm) * std::cos(out)),
                 &pose);
    // The upper arm's frame: flex the forearm forward in it.
    Kinematics kin;
    model.Forward(pose, &kin);
    const double elbow = o.elbow_rad + 0.5 * o.arm_swing_rad * (1.0 + std::sin(-phase));
    const Vec3 fwd_world = kin.root_rotation.col(0);
    const Vec3 up_dir = (kin.end[upper] - kin.start[upper]).normalized();
    const Vec3 fwd_perp = (fwd_world - fwd_world.dot(up_dir) * up_dir).normalized();
    const Vec3 fore_world = std::cos(elbow) * up_dir + std::sin(elbow) * fwd_perp;
    SetDirection(model, fore, kin.rotation[upper].transpose() * fore_world, &pose);
  }
  // Head: slight nod with the steps.
  SetDirection(model, kHeadSegment, Vec3(0.1 + 0.03 * std::sin(2 * p), 0.0, 1.0).normalized(),
               &pose);
  return pose;
}

std::vector<Vec3> SampleMedialPoints(const BodyModel& model, const Pose& pose,
                                     const PointSamplingOptions& o, std::mt19937* rng,
                                     int* num_outliers) {
  o.Check();
  Kinematics kin;
  model.Forward(pose, &kin);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto noise = [&](double sigma) -> Vec3 {
    return Vec3(gauss(*rng), gauss(*rng), gauss(*rng)) * sigma;
  };
  const double h = model.height_m();
  const double hand = o.hands ? 0.054 * h : 0.0;
  const double foot = o.feet ? 0.08 * h : 0.0;
  // Lengths of all the sampled parts, to share num_points by length.
  double total = hand * 2 + foot * 2 + 0.1 * h;  // head ball counts as 0.1 H
  for (int s = 0; s < kNumSegments; ++s) total += model.length_m(s);
  const double per_m = o.num_points / total;
  std::vector<Vec3> pts;
  pts.reserve(o.num_points * 2);
  const Vec3 left = kin.root_rotation.col(1);
  for (int s = 0; s < kNumSegments; ++s) {
    if (s == kHeadSegment) continue;
    const bool torso = s == kSpine || s == kShoulders || s == kHips;
    const int n = static_cast<int>(std::lround(per_m * model.length_m(s)));
    for (int i = 0; i < n; ++i) {
      // Along the flesh's medial line (SegmentSpec::flesh_offset_fraction).
      const double u = uni(*rng);
      const auto& off = model.spec().segments[s].flesh_offset_fraction;
      Vec3 x = kin.start[s] + u * (kin.end[s] - kin.start[s]) +
               kin.rotation[s] * (((1.0 - u) * off[0] + u * off[1]) * model.height_m());
      if (s == kSpine) x += (2 * uni(*rng) - 1) * o.torso_sheet_half_width_m * left;
      x += noise(torso ? o.torso_noise_m : o.limb_noise_m);
      pts.push_back(x);
    }
  }
  // Head: around the centre, a little above the neck segment's end.
  const int n_head = static_cast<int>(std::lround(per_m * 0.1 * h));
  for (int i = 0; i < n_head; ++i) pts.push_back(kin.end[kHeadSegment] + noise(o.head_noise_m));
  // Hands: along the forearm direction past the wrist.
  for (int fore : {kLForearm, kRForearm}) {
    const Vec3 dir = (kin.end[fore] - kin.start[fore]).normalized();
    const int n = static_cast<int>(std::lround(per_m * hand));
    for (int i = 0; i < n; ++i) {
      pts.push_back(kin.end[fore] + uni(*rng) * hand * dir + noise(o.limb_noise_m));
    }
  }
  // Feet: forward along the body's heading, at the ankle's height.
  const Vec3 fwd = Vec3(kin.root_rotation(0, 0), kin.root_rotation(1, 0), 0.0).normalized();
  for (int shin : {kLShin, kRShin}) {
    const int n = static_cast<int>(std::lround(per_m * foot));
    for (int i = 0; i < n; ++i) {
      Vec3 x = kin.end[shin] + (uni(*rng) * foot - 0.02 * h) * fwd;
      x.z() = std::max(0.02, x.z() - 0.01 * h);
      pts.push_back(x + noise(o.limb_noise_m));
    }
  }
  const size_t inliers = pts.size();
  // Uniform outliers in the bounding box.
  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3& x : pts) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  lo -= Vec3::Constant(0.3);
  hi += Vec3::Constant(0.3);
  lo.z() = std::max(lo.z(), 0.0);
  const int n_out = static_cast<int>(std::lround(o.outlier_fraction * inliers));
  for (int i = 0; i < n_out; ++i) {
    pts.push_back(lo + Vec3(uni(*rng), uni(*rng), uni(*rng)).cwiseProduct(hi - lo));
  }
  // Phantom blobs: ghost volumes where the visual hull cannot carve, between
  // an arm and the torso or between the knees.
  for (int b = 0; b < o.num_phantom_blobs; ++b) {
    const int site = static_cast<int>(uni(*rng) * 3.0);
    Vec3 c = Vec3::Zero();
    if (site == 0) {
      c = 0.5 * (kin.end[kLUpperArm] + 0.5 * (kin.start[kSpine] + kin.end[kSpine]));
    } else if (site == 1) {
      c = 0.5 * (kin.end[kRUpperArm] + 0.5 * (kin.start[kSpine] + kin.end[kSpine]));
    } else {
      c = 0.5 * (kin.end[kLThigh] + kin.end[kRThigh]) - 0.05 * h * Vec3::UnitZ();
    }
    for (int i = 0; i < o.phantom_blob_points; ++i)
      pts.push_back(c + noise(o.phantom_blob_sigma_m));
  }
  if (num_outliers != nullptr) *num_outliers = static_cast<int>(pts.size() - inliers);
  return pts;
}

ModelSpec PerturbLengths(const ModelSpec& spec, double error, std::mt19937* rng) {
  SKELCAP_REQUIRE(error >= 0 && error < 0.9, "PerturbLengths: error must be in [0, 0.9)");
  std::uniform_real_distribution<double> uni(1.0 - error, 1.0 + error);
  ModelSpec out = spec;
  for (SegmentSpec& seg : out.segments) seg.length_fraction *= uni(*rng);
  return out;
}

}  // namespace skelcap
