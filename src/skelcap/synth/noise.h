// Seeded perturbations of a synthetic capture for robustness experiments
// (issue 3): silhouette noise on the written masks (false-negative holes,
// false-positive blobs, boundary jitter, a shadow blob at the feet) and
// calibration noise on the written calibration (the images are rendered with
// the true cameras). Everything is a pure function of (options, seed), so a
// capture is reproducible and independent of the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/joints.h"

namespace skelcap {

// Mixes a seed with up to two indices (frame, camera) into an independent
// 64-bit seed (SplitMix64 finalizer); never returns 0.
uint64_t MixSeed(uint64_t seed, uint64_t a, uint64_t b = 0);

struct SilhouetteNoiseOptions {
  // False-negative holes: a Poisson number (mean hole_rate per mask, >= 0)
  // of filled discs removed from the silhouette, centred on random
  // foreground pixels, radius uniform in [0.5, 1.5] x hole_radius_px (> 0).
  double hole_rate = 0.0;
  double hole_radius_px = 3.0;
  // False-positive blobs: a Poisson number (mean blob_rate per mask) of
  // filled ellipses added, centred uniformly within blob_distance_px (>= 0)
  // of the silhouette's bounding box, semi-axes uniform in [0.5, 1.5] x
  // blob_radius_px (> 0).
  double blob_rate = 0.0;
  double blob_radius_px = 4.0;
  double blob_distance_px = 40.0;
  // Boundary jitter: the boundary moves along its normal by a smooth random
  // offset of amplitude up to jitter_px (>= 0; 0 = off) that varies over
  // jitter_scale_px (> 0) along the image.
  double jitter_px = 0.0;
  double jitter_scale_px = 10.0;
  // Shadow blob: a floor disc (z = 0) of radius shadow_radius_m (> 0)
  // centred under the midpoint of the ankles plus (shadow_offset_x_m,
  // shadow_offset_y_m) metres, projected into the image and added to the
  // silhouette: a cast shadow misclassified as foreground.
  bool shadow_blob = false;
  double shadow_radius_m = 0.3;
  double shadow_offset_x_m = 0.0;
  double shadow_offset_y_m = 0.0;

  bool Enabled() const;
  // Throws skelcap::Error naming the first option that is out of range.
  void Check() const;
};

struct SilhouetteNoiseSummary {
  int holes = 0;
  int blobs = 0;
  int64_t pixels_removed = 0;  // foreground -> background
  int64_t pixels_added = 0;    // background -> foreground
};

// Perturbs `mask` (0/255, the camera's image size) in place. `joints` gives
// the feet for the shadow blob. Same (options, seed, input) -> same output.
SilhouetteNoiseSummary AddSilhouetteNoise(const SilhouetteNoiseOptions& options,
                                          const Camera& camera, const JointPositions& joints,
                                          uint64_t seed, cv::Mat1b* mask);

struct CalibrationNoiseOptions {
  // Per camera: a rotation by a random vector with i.i.d. N(0, sigma^2)
  // components (radians, applied on the camera side: R' = exp(w) R); the
  // centre moved by i.i.d. N(0, sigma^2) per axis (metres); fx and fy
  // scaled by the same factor 1 + N(0, sigma^2) (relative). All >= 0.
  double rotation_sigma_rad = 0.0;
  double translation_sigma_m = 0.0;
  double focal_sigma = 0.0;

  bool Enabled() const;
  void Check() const;
};

// The cameras with calibration noise; camera i uses MixSeed(seed, i).
std::vector<Camera> PerturbCalibration(const std::vector<Camera>& cameras,
                                       const CalibrationNoiseOptions& options, uint64_t seed);

}  // namespace skelcap
