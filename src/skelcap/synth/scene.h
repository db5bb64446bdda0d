// Colour images of a synthetic capture (issue 3): the shaded body over a room
// seen by the same cameras, with what makes background subtraction
// non-trivial — a soft shadow on the floor, a slow global illumination change
// and sensor noise — while the mask stays exact.
//
// The room: a floor of square tiles (checker of two colours with grout lines
// and a per-tile brightness variation), four walls with vertical panels and a
// skirting band, and a ceiling, all around the capture volume's centre.
// The body: Lambert + ambient shading of per-vertex normals (interpolated
// with the rasterizer's barycentrics, turned towards the camera so that the
// mesh's orientation does not matter), a colour per BodyMaterial.
// The shadow: the body projected along the light direction onto the floor
// (z = 0), rasterized into a top-down floor map, blurred with a Gaussian (in
// metres on the floor) and darkening the floor by up to shadow_strength.
// Illumination: every pixel of frame t is scaled by
//   gain(t) = 1 + illumination_amplitude * sin(2 pi t / illumination_period_s).
// Noise: zero-mean Gaussian, sensor_noise_sigma grey levels, i.i.d. per
// channel, drawn from a seeded pool (output independent of threads).
//
// Images are OpenCV BGR, 8 bits; colours in the options are RGB 0..255.
// Coverage of the body in the image is exactly the rasterizer's mask (no
// anti-aliasing), so "image pixel is body-coloured" == "mask pixel is 255".
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/types.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/rasterizer.h"

namespace skelcap {

using Rgb = std::array<uint8_t, 3>;

struct SceneOptions {
  // Room. Half-size of the square room around the volume centre, metres;
  // 0 = automatic: 1 m beyond the farthest camera. Otherwise > 0.
  double room_half_size_m = 0.0;
  double room_height_m = 3.5;  // ceiling height, metres; > 0
  double tile_size_m = 0.5;    // floor tile edge, metres; > 0
  Rgb floor_rgb_a = {168, 160, 148};
  Rgb floor_rgb_b = {112, 108, 104};
  Rgb grout_rgb = {70, 68, 66};
  std::array<Rgb, 4> wall_rgb = {Rgb{190, 182, 160}, Rgb{150, 170, 185}, Rgb{185, 165, 150},
                                 Rgb{160, 178, 150}};
  Rgb ceiling_rgb = {225, 225, 220};

  // Body colours, indexed by BodyMaterial (skin, hair, shirt, trousers, shoes).
  std::array<Rgb, static_cast<int>(BodyMaterial::kNumMaterials)> material_rgb = {
      Rgb{226, 180, 150}, Rgb{70, 48, 32}, Rgb{190, 55, 45}, Rgb{45, 65, 125}, Rgb{40, 36, 34}};
  // Direction towards the (directional) light, world; normalized in use;
  // z > 0 (the light is above the floor).
  Vec3 light_direction = Vec3(0.25, -0.15, 1.0);
  double ambient = 0.4;  // shading = ambient + diffuse * max(0, n . l); both >= 0
  double diffuse = 0.6;

  // Floor shadow: fraction of the floor's light removed under the body,
  // [0, 1] (0 disables); Gaussian blur sigma on the floor (m, >= 0) and the
  // floor map's resolution (m per cell, > 0).
  double shadow_strength = 0.35;
  double shadow_blur_m = 0.05;
  double shadow_map_resolution_m = 0.01;

  // Slow global illumination change: relative amplitude in [0, 0.5) (0
  // disables) and period in seconds (> 0).
  double illumination_amplitude = 0.04;
  double illumination_period_s = 15.0;

  // Sensor noise sigma, grey levels, [0, 50] (0 disables).
  double sensor_noise_sigma = 2.0;

  // Throws skelcap::Error naming the first option that is out of range.
  void Check() const;
};

// Area-weighted vertex normals (#V, unit; zero for isolated vertices).
void VertexNormals(const std::vector<Vec3>& vertices,
                   const std::vector<std::array<int, 3>>& triangles, std::vector<Vec3>* normals);

// The body's shadow on the floor, as a top-down map: cell (col, row) is the
// floor point origin_xy + resolution_m * (col, row); value = the factor
// (1 - strength * blurred coverage) that multiplies the floor's colour.
struct FloorShadow {
  Vec2 origin_xy = Vec2::Zero();
  double resolution_m = 0.01;
  cv::Mat1f factor;  // empty = no shadow
  // Bilinear lookup; 1 outside the map.
  float At(double x, double y) const;
};

// Per-thread scratch memory of SceneRenderer::RenderImage.
struct SceneWorkspace {
  RasterBuffers raster;
  RasterWorkspace raster_ws;
  cv::Mat1b shadow_coverage;
};

struct RenderTimings {
  double raster_s = 0.0;  // body rasterization
  double shade_s = 0.0;   // background copy, shadow, body shading, gain, noise
};

class SceneRenderer {
 public:
  // Precomputes the empty plate and the floor point of every pixel for each
  // camera (the costly, once-per-capture part). `room_centre_xy` is where the
  // room is centred (the capture volume's centre). `noise_seed` seeds the
  // sensor noise pool. Throws skelcap::Error on invalid options.
  SceneRenderer(const SceneOptions& options, const std::vector<Camera>& cameras,
                const Vec2& room_centre_xy, uint64_t noise_seed);

  const SceneOptions& Options() const { return options_; }
  int NumCameras() const { return static_cast<int>(cameras_.size()); }
  double RoomHalfSize() const { return room_half_size_m_; }
  // The empty plate of camera `cam` (BGR): gain 1, no noise, no shadow.
  const cv::Mat3b& Background(int cam) const { return views_[cam].plate; }
  // Relative illumination gain at time t (seconds).
  double Gain(double time_s) const;

  // The body's floor shadow for posed vertices (independent of the camera).
  // Empty when shadow_strength == 0. `coverage` is scratch memory.
  FloorShadow MakeShadow(const std::vector<Vec3>& vertices_in_world,
                         const std::vector<std::array<int, 3>>& triangles,
                         cv::Mat1b* coverage) const;

  // Renders camera `cam` at time `time_s`: rasterizes the body into
  // workspace->raster (whose mask is then the exact silhouette), shades it
  // over the plate darkened by `shadow`, applies the illumination gain and,
  // when noise_offset_seed is not 0, the sensor noise (pool offset chosen by
  // that seed). `normals` are VertexNormals() of the vertices. All methods
  // are const and safe to call concurrently with separate workspaces.
  void RenderImage(int cam, const std::vector<Vec3>& vertices_in_world,
                   const std::vector<Vec3>& normals,
                   const std::vector<std::array<int, 3>>& triangles,
                   const std::vector<BodyMaterial>& materials, const FloorShadow& shadow,
                   double time_s, uint64_t noise_offset_seed, cv::Mat3b* image,
                   SceneWorkspace* workspace, RenderTimings* timings = nullptr) const;

 private:
  struct View {
    cv::Mat3b plate;
    cv::Mat2f floor_xy;  // floor point of each pixel's ray; NaN when it hits no floor
  };
  SceneOptions options_;
  std::vector<Camera> cameras_;
  Vec2 room_centre_xy_;
  double room_half_size_m_ = 0.0;
  Vec3 light_;  // unit
  std::vector<View> views_;
  std::vector<int8_t> noise_pool_;
  std::array<cv::Vec3f, static_cast<int>(BodyMaterial::kNumMaterials)> albedo_bgr_;
};

}  // namespace skelcap
