#include "skelcap/synth/noise.h"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "skelcap/core/error.h"

namespace skelcap {

uint64_t MixSeed(uint64_t seed, uint64_t a, uint64_t b) {
  auto mix = [](uint64_t z) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  };
  const uint64_t h = mix(mix(mix(seed) ^ a) ^ (b * 0xD6E8FEB86659FD93ULL));
  return h == 0 ? 1 : h;
}

bool SilhouetteNoiseOptions::Enabled() const {
  return hole_rate > 0.0 || blob_rate > 0.0 || jitter_px > 0.0 || shadow_blob;
}

void SilhouetteNoiseOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(hole_rate) && hole_rate >= 0.0 && hole_rate <= 1000.0,
                  "silhouette noise: hole_rate = " << hole_rate << " outside [0, 1000]");
  SKELCAP_REQUIRE(hole_radius_px > 0.0,
                  "silhouette noise: hole_radius_px = " << hole_radius_px << " must be > 0");
  SKELCAP_REQUIRE(std::isfinite(blob_rate) && blob_rate >= 0.0 && blob_rate <= 1000.0,
                  "silhouette noise: blob_rate = " << blob_rate << " outside [0, 1000]");
  SKELCAP_REQUIRE(blob_radius_px > 0.0,
                  "silhouette noise: blob_radius_px = " << blob_radius_px << " must be > 0");
  SKELCAP_REQUIRE(blob_distance_px >= 0.0, "silhouette noise: blob_distance_px must be >= 0");
  SKELCAP_REQUIRE(std::isfinite(jitter_px) && jitter_px >= 0.0,
                  "silhouette noise: jitter_px = " << jitter_px << " must be >= 0");
  SKELCAP_REQUIRE(jitter_scale_px > 0.0, "silhouette noise: jitter_scale_px must be > 0");
  SKELCAP_REQUIRE(shadow_radius_m > 0.0, "silhouette noise: shadow_radius_m must be > 0");
  SKELCAP_REQUIRE(std::isfinite(shadow_offset_x_m) && std::isfinite(shadow_offset_y_m),
                  "silhouette noise: shadow offsets must be finite");
}

SilhouetteNoiseSummary AddSilhouetteNoise(const SilhouetteNoiseOptions& options,
                                          const Camera& camera, const JointPositions& joints,
                                          uint64_t seed, cv::Mat1b* mask) {
  options.Check();
  SKELCAP_REQUIRE(mask->cols == camera.width && mask->rows == camera.height,
                  "silhouette noise: mask " << mask->cols << "x" << mask->rows
                                            << " does not match camera " << camera.name);
  SilhouetteNoiseSummary summary;
  if (!options.Enabled()) return summary;
  const cv::Mat1b original = mask->clone();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto radius = [&](double r) { return r * (0.5 + unit(rng)); };

  // Jitter first: it acts on the true boundary, holes and blobs come on top.
  if (options.jitter_px > 0.0) {
    // Signed distance to the boundary (> 0 inside), at pixel centres.
    cv::Mat1f inside, outside;
    cv::distanceTransform(*mask, inside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::Mat1b inverted = 255 - *mask;
    cv::distanceTransform(inverted, outside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    // Smooth random offset field: uniform values on a coarse grid, bicubic
    // upsampling.
    const int gw =
        std::max(2, static_cast<int>(std::ceil(camera.width / options.jitter_scale_px)) + 1);
    const int gh =
        std::max(2, static_cast<int>(std::ceil(camera.height / options.jitter_scale_px)) + 1);
    cv::Mat1f coarse(gh, gw);
    for (float& v : coarse) v = static_cast<float>((2.0 * unit(rng) - 1.0) * options.jitter_px);
    cv::Mat1f field;
    cv::resize(coarse, field, mask->size(), 0, 0, cv::INTER_CUBIC);
    for (int r = 0; r < mask->rows; ++r) {
      uint8_t* m = mask->ptr<uint8_t>(r);
      const float* in = inside.ptr<float>(r);
      const float* out = outside.ptr<float>(r);
      const float* f = field.ptr<float>(r);
      for (int c = 0; c < mask->cols; ++c) {
        const float sd = m[c] ? in[c] - 0.5f : 0.5f - out[c];
        if (std::abs(sd) > options.jitter_px + 1.0) continue;
        m[c] = sd + f[c] > 0.0f ? 255 : 0;
      }
    }
  }

  if (options.hole_rate > 0.0) {
    std::poisson_distribution<int> count(options.hole_rate);
    const int n = count(rng);
    std::vector<cv::Point> fg;
    cv::findNonZero(original, fg);
    for (int i = 0; i < n && !fg.empty(); ++i) {
      const cv::Point c = fg[static_cast<size_t>(unit(rng) * fg.size()) % fg.size()];
      const int rad = std::max(1, static_cast<int>(std::lround(radius(options.hole_radius_px))));
      cv::circle(*mask, c, rad, cv::Scalar(0), cv::FILLED, cv::LINE_8);
      ++summary.holes;
    }
  }

  if (options.blob_rate > 0.0) {
    std::poisson_distribution<int> count(options.blob_rate);
    const int n = count(rng);
    cv::Rect box = cv::boundingRect(original);
    if (box.area() == 0) box = cv::Rect(0, 0, mask->cols, mask->rows);
    const double d = options.blob_distance_px;
    for (int i = 0; i < n; ++i) {
      const double x = box.x - d + unit(rng) * (box.width + 2 * d);
      const double y = box.y - d + unit(rng) * (box.height + 2 * d);
      const cv::Size axes(
          std::max(1, static_cast<int>(std::lround(radius(options.blob_radius_px)))),
          std::max(1, static_cast<int>(std::lround(radius(options.blob_radius_px)))));
      cv::ellipse(*mask,
                  cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))),
                  axes, unit(rng) * 180.0, 0, 360, cv::Scalar(255), cv::FILLED, cv::LINE_8);
      ++summary.blobs;
    }
  }

  if (options.shadow_blob) {
    const Vec3 feet = 0.5 * (joints[kLAnkle] + joints[kRAnkle]);
    const Vec3 centre(feet.x() + options.shadow_offset_x_m, feet.y() + options.shadow_offset_y_m,
                      0.0);
    std::vector<cv::Point> polygon;
    bool visible = true;
    for (int k = 0; k < 48 && visible; ++k) {
      const double a = 2.0 * std::numbers::pi * k / 48;
      const Vec3 p = centre + options.shadow_radius_m * Vec3(std::cos(a), std::sin(a), 0.0);
      if (camera.Depth(p) <= 0.05) visible = false;
      const Vec2 px = camera.Project(p);
      polygon.emplace_back(static_cast<int>(std::lround(px.x())),
                           static_cast<int>(std::lround(px.y())));
    }
    if (visible) cv::fillPoly(*mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
  }

  for (int r = 0; r < mask->rows; ++r) {
    const uint8_t* a = original.ptr<uint8_t>(r);
    const uint8_t* b = mask->ptr<uint8_t>(r);
    for (int c = 0; c < mask->cols; ++c) {
      summary.pixels_removed += a[c] && !b[c];
      summary.pixels_added += !a[c] && b[c];
    }
  }
  return summary;
}

bool CalibrationNoiseOptions::Enabled() const {
  return rotation_sigma_rad > 0.0 || translation_sigma_m > 0.0 || focal_sigma > 0.0;
}

void CalibrationNoiseOptions::Check() const {
  SKELCAP_REQUIRE(
      rotation_sigma_rad >= 0.0 && rotation_sigma_rad <= 0.5,
      "calibration noise: rotation_sigma_rad = " << rotation_sigma_rad << " outside [0, 0.5]");
  SKELCAP_REQUIRE(
      translation_sigma_m >= 0.0 && translation_sigma_m <= 1.0,
      "calibration noise: translation_sigma_m = " << translation_sigma_m << " outside [0, 1]");
  SKELCAP_REQUIRE(focal_sigma >= 0.0 && focal_sigma <= 0.2,
                  "calibration noise: focal_sigma = " << focal_sigma << " outside [0, 0.2]");
}

std::vector<Camera> PerturbCalibration(const std::vector<Camera>& cameras,
                                       const CalibrationNoiseOptions& options, uint64_t seed) {
  options.Check();
  std::vector<Camera> out = cameras;
  if (!options.Enabled()) return out;
  for (size_t i = 0; i < out.size(); ++i) {
    std::mt19937_64 rng(MixSeed(seed, i));
    std::normal_distribution<double> normal(0.0, 1.0);
    Camera& c = out[i];
    const Vec3 w(normal(rng), normal(rng), normal(rng));
    const Vec3 dc(normal(rng), normal(rng), normal(rng));
    const double df = normal(rng);
    const Vec3 centre = c.Centre() + options.translation_sigma_m * dc;
    const Mat3 r =
        RotationFromRodrigues(options.rotation_sigma_rad * w) * c.cam_from_world.rotation;
    c.cam_from_world = Rigid3(r, -r * centre);
    const double scale = std::max(0.2, 1.0 + options.focal_sigma * df);
    c.fx *= scale;
    c.fy *= scale;
  }
  return out;
}

}  // namespace skelcap
