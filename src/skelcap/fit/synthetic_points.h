// Synthetic medial-axis data with exact truth, for the fit's tests,
// benchmark and measurements (docs/results/fit.md) while the hull and medial
// stages are not available: a parametric walking cycle of the skeletal model
// and points sampled along its segments the way the medial axis of a body
// spreads them (paper §3: about 1 cm of noise on limbs, 3 cm on the torso,
// whose medial surface is a sheet), plus hands, feet, head, uniform outliers
// and phantom blobs (the visual hull's ghost volumes).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "skelcap/body/skeleton_model.h"

namespace skelcap {

// A person walking on a circle (counter-clockwise seen from above) or a
// straight line, with sinusoidal hip/shoulder swing and knee/elbow flexion.
struct WalkOptions {
  double fps = 27.0;                           // frames per second; > 0
  double speed_mps = 1.2;                      // walking speed; >= 0
  double circle_radius_m = 2.0;                // 0 = straight line along the start heading; >= 0
  double cadence_hz = 0.9;                     // gait cycles (two steps) per second; > 0
  double start_heading_rad = 0.0;              // heading at frame 0 (body x from world x towards y)
  Vec3 start_position = Vec3(0.0, -2.0, 0.0);  // pelvis x, y at frame 0 (z is set by the model)
  double hip_swing_rad = 0.45;                 // hip flexion amplitude
  double knee_peak_rad = 1.0;                  // knee flexion at mid-swing
  double arm_swing_rad = 0.35;                 // shoulder flexion amplitude (opposite to the legs)
  double elbow_rad = 0.35;                     // mean elbow flexion
  double arm_abduction_rad = 0.12;             // arms held slightly away from the torso
  void Check() const;
};

Pose SyntheticWalkPose(const BodyModel& model, const WalkOptions& options, int frame);

struct PointSamplingOptions {
  int num_points = 1000;                   // points on the body (before outliers); >= 12
  double limb_noise_m = 0.01;              // isotropic Gaussian on arms and legs; >= 0
  double torso_noise_m = 0.03;             // on spine, shoulders, hips; >= 0
  double head_noise_m = 0.025;             // the head's points spread around its centre; >= 0
  double torso_sheet_half_width_m = 0.06;  // lateral spread of the torso's medial sheet; >= 0
  bool hands = true;                       // points past the wrists (half a hand, 0.054 H)
  bool feet = true;                        // points from the ankle forward along the foot (0.08 H)
  double outlier_fraction = 0.02;          // uniform in the body's box (+0.3 m); [0, 1)
  int num_phantom_blobs = 1;               // ghost volumes between limbs and torso/legs; >= 0
  int phantom_blob_points = 25;            // points per blob; >= 0
  double phantom_blob_sigma_m = 0.03;      // spread of a blob; > 0
  void Check() const;
};

// Points (world, m) for the model at a pose; *num_outliers (optional)
// receives how many are outliers or phantom points (they come last).
std::vector<Vec3> SampleMedialPoints(const BodyModel& model, const Pose& pose,
                                     const PointSamplingOptions& options, std::mt19937* rng,
                                     int* num_outliers = nullptr);

// A copy of `spec` whose segment lengths are scaled by independent factors
// uniform in [1 - error, 1 + error]: the truth body of a "model error" test
// (paper §5.3).
ModelSpec PerturbLengths(const ModelSpec& spec, double error, std::mt19937* rng);

}  // namespace skelcap
