#include "skelcap/fit/flexed_arm_seeds.h"

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// Points `segment` along `dir_in_world` at the pose's current parent
// orientation.
void PointSegment(const BodyModel& model, int segment, const Vec3& dir_in_world, Pose* pose) {
  Kinematics kin;
  model.Forward(*pose, &kin);
  const int parent = model.spec().segments[segment].parent;
  const Mat3& world_from_parent = parent < 0 ? kin.root_rotation : kin.rotation[parent];
  const auto ab =
      model.AnglesForDirection(segment, world_from_parent.transpose() * dir_in_world.normalized());
  const int k = model.segment_joint(segment);
  pose->angles[2 * k] = ab[0];
  pose->angles[2 * k + 1] = ab[1];
}

}  // namespace

void FlexedArmSeedOptions::Check() const {
  SKELCAP_REQUIRE(min_gain_nats >= 0, "FlexedArmSeedOptions.min_gain_nats must be >= 0");
  for (const Vec3& d : upper_arm_directions) {
    SKELCAP_REQUIRE(d.norm() > 0 && d.z() < 0,
                    "FlexedArmSeedOptions.upper_arm_directions must point down (z < 0)");
  }
}

std::vector<Pose> FlexedArmSeeds(const BodyModel& model, const Pose& pose, int upper_arm,
                                 const FlexedArmSeedOptions& options) {
  options.Check();
  SKELCAP_CHECK(upper_arm == kLUpperArm || upper_arm == kRUpperArm);
  const int forearm = upper_arm == kLUpperArm ? kLForearm : kRForearm;
  const double side = upper_arm == kLUpperArm ? 1.0 : -1.0;
  const Mat3& world_from_body = pose.world_from_body.rotation;
  std::vector<Pose> seeds;
  for (const Vec3& d : options.upper_arm_directions) {
    Pose seed = pose;
    PointSegment(model, upper_arm, world_from_body * Vec3(d.x(), side * d.y(), d.z()), &seed);
    Kinematics kin;
    model.Forward(seed, &kin);
    const Vec3 elbow = kin.end[upper_arm];
    std::vector<Vec3> targets = {kin.end[kSpine] +
                                 world_from_body * options.face_from_neck_fraction *
                                     model.height_m()};
    if (options.to_shoulder) targets.push_back(kin.start[upper_arm]);
    for (const Vec3& target : targets) {
      Pose s = seed;
      PointSegment(model, forearm, target - elbow, &s);
      seeds.push_back(s);
    }
  }
  return seeds;
}

int ReseedFlexedArms(const BodyModel& model, PoseFitter* fitter, const std::vector<Vec3>& points,
                     const FitOptions& fit, const FlexedArmSeedOptions& options,
                     const std::function<bool(const Pose&)>& acceptable, Pose* pose,
                     FitSummary* summary) {
  options.Check();
  int tried = 0;
  Pose best = *pose;
  FitSummary best_fit = *summary;
  // One arm after the other, the second from the first's result (both hands
  // may be up); each arm's best seed must beat the pose it started from by
  // the margin.
  for (int upper_arm : {kLUpperArm, kRUpperArm}) {
    const Pose base = best;
    const double needed = best_fit.log_likelihood + options.min_gain_nats;
    for (Pose seed : FlexedArmSeeds(model, base, upper_arm, options)) {
      const FitSummary f = fitter->Fit(points, fit, &seed);
      ++tried;
      if (f.status == FitSummary::Status::kFailed || f.log_likelihood <= needed) continue;
      if (options.elbow_below_shoulder) {
        Kinematics kin;
        model.Forward(seed, &kin);
        const Vec3 up = seed.world_from_body.rotation.col(2);
        if ((kin.end[upper_arm] - kin.start[upper_arm]).dot(up) >= 0.0) continue;
      }
      if (f.log_likelihood > best_fit.log_likelihood && (!acceptable || acceptable(seed))) {
        best = seed;
        best_fit = f;
      }
    }
  }
  *pose = best;
  *summary = best_fit;
  return tried;
}

}  // namespace skelcap
