// Start seeds with a forearm flexed up (the hand at the face or on the
// shoulder), for the automatic initialization (InitializePose, fit/tracker.h).
//
// The start's candidates hold their forearms down (standing), forward
// (seated) or out (arms raised), and the winner's limb re-seeds keep the
// forearm straight: none of them reaches a forearm that points up. On the
// first frame of CMU 01_01 the left hand is raised to the face (wrist 6 cm
// above the left shoulder, elbow out and down) and the start ended with that
// forearm hanging (wrist 531 mm off; docs/results/fit.md, session 8). Here
// each arm of the winner is re-seeded with its upper arm in a few directions
// down and forward/outward and its forearm pointing from the elbow to the
// face or to the shoulder, fitted with the rest of the body from the winner,
// and the most likely acceptable fit is kept if it beats the winner.
#pragma once

#include <functional>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/pose_fitter.h"

namespace skelcap {

// The seeds of one arm, in the body frame (x forward, y to the person's
// left, z up; the right arm's are mirrored in y).
struct FlexedArmSeedOptions {
  // Upper arm directions of the left arm (unit after normalization; each
  // pointing down, z < 0): the elbow below and forward/outward of the
  // shoulder, as when a hand is raised to the face.
  std::vector<Vec3> upper_arm_directions = {
      Vec3(0.3, 0.45, -0.85), Vec3(0.6, 0.3, -0.75), Vec3(0.1, 0.75, -0.65)};
  // Where the forearm points from the elbow: the face, this many body
  // heights forward of and above the neck (the spine's end) ...
  Vec3 face_from_neck_fraction = Vec3(0.06, 0.0, 0.05);
  // ... and, if true, also the arm's own shoulder (the hand on the shoulder).
  bool to_shoulder = true;
  // A seed is kept only if it is more likely than the pose by at least this
  // much (mean log-likelihood per point, nats; >= 0). The walk's frame 0,
  // whose right forearm hangs with few points on its lower half, has a wrong
  // flexed right forearm 0.004-0.009 more likely than the right one (and the
  // track's frame 0 right wrist 390 mm off without the margin); CMU 01_01's
  // raised hand gains 0.27-0.30 (docs/results/fit.md, session 9).
  double min_gain_nats = 0.05;
  // And only if its elbow ends below its shoulder (the seeds' posture): on
  // the real capture's frame 0 (data/real/uu-4cam, seated, no truth) a right
  // arm re-seeded so gained 0.06 nats/point with the elbow ending 10 cm
  // above the shoulder, raised into the head's volume; kept out until a
  // truth says otherwise (docs/results/fit.md, session 9).
  bool elbow_below_shoulder = true;
  // Throws skelcap::Error if a direction does not point down or is zero.
  void Check() const;
};

// The seeds of the arm whose upper arm is `upper_arm` (kLUpperArm or
// kRUpperArm) at `pose`: one pose per upper-arm direction and forearm
// target, the rest of the body as in `pose`.
std::vector<Pose> FlexedArmSeeds(const BodyModel& model, const Pose& pose, int upper_arm,
                                 const FlexedArmSeedOptions& options);

// Fits every seed of both arms with `fit` (from the seed) and keeps the most
// likely one that `acceptable` accepts (nullptr = all) if it is more likely
// than *summary (the fit of *pose) by options.min_gain_nats; returns the
// number of fits run.
int ReseedFlexedArms(const BodyModel& model, PoseFitter* fitter, const std::vector<Vec3>& points,
                     const FitOptions& fit, const FlexedArmSeedOptions& options,
                     const std::function<bool(const Pose&)>& acceptable, Pose* pose,
                     FitSummary* summary);

}  // namespace skelcap
