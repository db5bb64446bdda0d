#include "skelcap/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "skelcap/core/error.h"
#include "skelcap/core/cpu_timer.h"

namespace skelcap {
namespace {

// Integer hash -> [0, 1): stable procedural texture, no tables.
double Hash01(int64_t a, int64_t b, int64_t c) {
  uint64_t h = static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ULL ^
               static_cast<uint64_t>(b) * 0xC2B2AE3D27D4EB4FULL ^
               static_cast<uint64_t>(c) * 0x165667B19E3779F9ULL;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 29;
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

cv::Vec3f ToBgr(const Rgb& c, double scale) {
  return cv::Vec3f(static_cast<float>(c[2] * scale), static_cast<float>(c[1] * scale),
                   static_cast<float>(c[0] * scale));
}

cv::Vec3b Saturate(const cv::Vec3f& c) {
  return cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                   cv::saturate_cast<uint8_t>(c[2]));
}

}  // namespace

void SceneOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(room_half_size_m) && room_half_size_m >= 0.0,
                  "scene: room_half_size_m = " << room_half_size_m << " must be >= 0 (0 = auto)");
  SKELCAP_REQUIRE(room_height_m > 0.0,
                  "scene: room_height_m = " << room_height_m << " must be > 0");
  SKELCAP_REQUIRE(tile_size_m > 0.0, "scene: tile_size_m = " << tile_size_m << " must be > 0");
  SKELCAP_REQUIRE(light_direction.allFinite() && light_direction.z() > 0.0,
                  "scene: light_direction must point upwards (z > 0)");
  SKELCAP_REQUIRE(ambient >= 0.0 && diffuse >= 0.0, "scene: ambient and diffuse must be >= 0");
  SKELCAP_REQUIRE(shadow_strength >= 0.0 && shadow_strength <= 1.0,
                  "scene: shadow_strength = " << shadow_strength << " outside [0, 1]");
  SKELCAP_REQUIRE(shadow_blur_m >= 0.0, "scene: shadow_blur_m must be >= 0");
  SKELCAP_REQUIRE(shadow_map_resolution_m > 0.0, "scene: shadow_map_resolution_m must be > 0");
  SKELCAP_REQUIRE(
      illumination_amplitude >= 0.0 && illumination_amplitude < 0.5,
      "scene: illumination_amplitude = " << illumination_amplitude << " outside [0, 0.5)");
  SKELCAP_REQUIRE(illumination_period_s > 0.0, "scene: illumination_period_s must be > 0");
  SKELCAP_REQUIRE(sensor_noise_sigma >= 0.0 && sensor_noise_sigma <= 50.0,
                  "scene: sensor_noise_sigma = " << sensor_noise_sigma << " outside [0, 50]");
}

void VertexNormals(const std::vector<Vec3>& vertices,
                   const std::vector<std::array<int, 3>>& triangles, std::vector<Vec3>* normals) {
  normals->assign(vertices.size(), Vec3::Zero());
  for (const auto& t : triangles) {
    // The cross product's length is twice the area: area weighting for free.
    const Vec3 n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    (*normals)[t[0]] += n;
    (*normals)[t[1]] += n;
    (*normals)[t[2]] += n;
  }
  for (Vec3& n : *normals) {
    const double len = n.norm();
    if (len > 0.0) n /= len;
  }
}

float FloorShadow::At(double x, double y) const {
  if (factor.empty()) return 1.0f;
  const double u = (x - origin_xy.x()) / resolution_m, v = (y - origin_xy.y()) / resolution_m;
  if (!(u >= 0.0 && v >= 0.0 && u <= factor.cols - 1 && v <= factor.rows - 1)) return 1.0f;
  const int c = std::min(static_cast<int>(u), factor.cols - 2);
  const int r = std::min(static_cast<int>(v), factor.rows - 2);
  const float fu = static_cast<float>(u - c), fv = static_cast<float>(v - r);
  const float* row0 = factor.ptr<float>(r);
  const float* row1 = factor.ptr<float>(r + 1);
  return (1 - fv) * ((1 - fu) * row0[c] + fu * row0[c + 1]) +
         fv * ((1 - fu) * row1[c] + fu * row1[c + 1]);
}

SceneRenderer::SceneRenderer(const SceneOptions& options, const std::vector<Camera>& cameras,
                             const Vec2& room_centre_xy, uint64_t noise_seed)
    : options_(options), cameras_(cameras), room_centre_xy_(room_centre_xy) {
  options_.Check();
  SKELCAP_REQUIRE(!cameras_.empty(), "scene: no cameras");
  light_ = options_.light_direction.normalized();
  for (int m = 0; m < static_cast<int>(BodyMaterial::kNumMaterials); ++m) {
    albedo_bgr_[m] = ToBgr(options_.material_rgb[m], 1.0);
  }
  room_half_size_m_ = options_.room_half_size_m;
  if (room_half_size_m_ == 0.0) {
    for (const Camera& c : cameras_) {
      const Vec3 o = c.Centre();
      room_half_size_m_ = std::max({room_half_size_m_, std::abs(o.x() - room_centre_xy_.x()),
                                    std::abs(o.y() - room_centre_xy_.y())});
    }
    room_half_size_m_ += 1.0;
  }
  const double half = room_half_size_m_, height = options_.room_height_m;
  const double tile = options_.tile_size_m;
  const double grout = std::min(0.012, 0.1 * tile);
  int max_pixels = 0;
  views_.resize(cameras_.size());
  for (size_t ci = 0; ci < cameras_.size(); ++ci) {
    const Camera& cam = cameras_[ci];
    cam.Check();
    max_pixels = std::max(max_pixels, cam.width * cam.height);
    View& view = views_[ci];
    view.plate.create(cam.height, cam.width);
    view.floor_xy.create(cam.height, cam.width);
    const Vec3 o = cam.Centre();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int row = 0; row < cam.height; ++row) {
      for (int col = 0; col < cam.width; ++col) {
        const Vec3 d = cam.RayDirection(Vec2(col, row));
        // Nearest of floor, ceiling and the four walls along the ray.
        double t_best = std::numeric_limits<double>::infinity();
        int surface = -1;  // 0..3 walls (+x, +y, -x, -y), 4 floor, 5 ceiling
        auto consider = [&](double t, int s) {
          if (t > 1e-9 && t < t_best) {
            t_best = t;
            surface = s;
          }
        };
        if (d.z() < 0) consider(-o.z() / d.z(), 4);
        if (d.z() > 0) consider((height - o.z()) / d.z(), 5);
        if (d.x() > 0) consider((room_centre_xy_.x() + half - o.x()) / d.x(), 0);
        if (d.x() < 0) consider((room_centre_xy_.x() - half - o.x()) / d.x(), 2);
        if (d.y() > 0) consider((room_centre_xy_.y() + half - o.y()) / d.y(), 1);
        if (d.y() < 0) consider((room_centre_xy_.y() - half - o.y()) / d.y(), 3);
        cv::Vec2f floor_xy(nan, nan);
        cv::Vec3f colour(0, 0, 0);
        if (surface >= 0) {
          const Vec3 p = o + t_best * d;
          const double x = p.x() - room_centre_xy_.x(), y = p.y() - room_centre_xy_.y();
          // Fine speckle (2 cm cells): texture for background subtraction.
          if (surface == 4) {
            floor_xy = cv::Vec2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
            const double u = x / tile, v = y / tile;
            const int64_t i = static_cast<int64_t>(std::floor(u)),
                          j = static_cast<int64_t>(std::floor(v));
            const double fu = (u - i) * tile, fv = (v - j) * tile;
            const double speckle = 0.96 + 0.08 * Hash01(std::llround(std::floor(x / 0.02)),
                                                        std::llround(std::floor(y / 0.02)), 7);
            if (fu < grout || fv < grout) {
              colour = ToBgr(options_.grout_rgb, speckle);
            } else {
              const double tile_var = 0.92 + 0.16 * Hash01(i, j, 1);
              colour = ToBgr(((i + j) & 1) ? options_.floor_rgb_b : options_.floor_rgb_a,
                             tile_var * speckle);
            }
          } else if (surface == 5) {
            colour = ToBgr(options_.ceiling_rgb,
                           0.97 + 0.03 * Hash01(std::llround(x / 0.05), std::llround(y / 0.05), 9));
          } else {
            // Along-wall coordinate and height.
            const double s = (surface == 0 || surface == 2) ? y : x;
            const double z = p.z();
            const double panel = 0.8;
            const int64_t k = static_cast<int64_t>(std::floor(s / panel));
            const double fs = s / panel - k;
            double shade = (k & 1) ? 0.92 : 1.0;
            if (fs < 0.02) shade *= 0.7;            // panel seam
            if (z > 0.95 && z < 1.0) shade *= 0.8;  // rail
            if (z < 0.12) shade *= 0.45;            // skirting
            shade *= 0.96 + 0.08 * Hash01(std::llround(std::floor(s / 0.02)),
                                          std::llround(std::floor(z / 0.02)), 11 + surface);
            colour = ToBgr(options_.wall_rgb[surface], 0.92 * shade);
          }
        }
        view.plate(row, col) = Saturate(colour);
        view.floor_xy(row, col) = floor_xy;
      }
    }
  }
  if (options_.sensor_noise_sigma > 0.0) {
    // One pool, read at a per-image random offset: Gaussian noise at the cost
    // of a memory read instead of a random draw per channel.
    std::mt19937_64 rng(noise_seed);
    std::normal_distribution<double> normal(0.0, options_.sensor_noise_sigma);
    noise_pool_.resize(static_cast<size_t>(max_pixels) * 3 + 65536);
    for (int8_t& n : noise_pool_) {
      n = static_cast<int8_t>(std::clamp<long>(std::lround(normal(rng)), -127, 127));
    }
  }
}

double SceneRenderer::Gain(double time_s) const {
  return 1.0 + options_.illumination_amplitude *
                   std::sin(2.0 * 3.14159265358979323846 * time_s / options_.illumination_period_s);
}

FloorShadow SceneRenderer::MakeShadow(const std::vector<Vec3>& vertices_in_world,
                                      const std::vector<std::array<int, 3>>& triangles,
                                      cv::Mat1b* coverage) const {
  FloorShadow shadow;
  shadow.resolution_m = options_.shadow_map_resolution_m;
  if (options_.shadow_strength == 0.0 || vertices_in_world.empty()) return shadow;
  // Each vertex slides along the light direction down to the floor.
  std::vector<Vec2> floor(vertices_in_world.size());
  Vec2 lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vec2 hi = -lo;
  for (size_t i = 0; i < vertices_in_world.size(); ++i) {
    const Vec3& p = vertices_in_world[i];
    const double z = std::max(0.0, p.z());
    floor[i] = Vec2(p.x() - z * light_.x() / light_.z(), p.y() - z * light_.y() / light_.z());
    lo = lo.cwiseMin(floor[i]);
    hi = hi.cwiseMax(floor[i]);
  }
  const double res = shadow.resolution_m;
  const double margin = 3.0 * options_.shadow_blur_m + 2.0 * res;
  shadow.origin_xy = lo - Vec2(margin, margin);
  const int cols = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * margin) / res)) + 1;
  const int rows = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * margin) / res)) + 1;
  SKELCAP_REQUIRE(cols <= 8192 && rows <= 8192, "scene: the body's floor shadow spans "
                                                    << cols * res << " x " << rows * res
                                                    << " m; increase "
                                                       "shadow_map_resolution_m");
  coverage->create(rows, cols);
  coverage->setTo(0);
  for (Vec2& f : floor) f = (f - shadow.origin_xy) / res;
  for (const auto& t : triangles) {
    RasterizeTriangle(floor[t[0]], floor[t[1]], floor[t[2]], cols, rows,
                      [&](int c, int r, double, double, double) { (*coverage)(r, c) = 1; });
  }
  coverage->convertTo(shadow.factor, CV_32F);
  if (options_.shadow_blur_m > 0.0) {
    const double sigma = options_.shadow_blur_m / res;
    cv::GaussianBlur(shadow.factor, shadow.factor, cv::Size(0, 0), sigma, sigma,
                     cv::BORDER_CONSTANT);
  }
  shadow.factor.convertTo(shadow.factor, CV_32F, -options_.shadow_strength, 1.0);
  return shadow;
}

void SceneRenderer::RenderImage(int cam_index, const std::vector<Vec3>& vertices_in_world,
                                const std::vector<Vec3>& normals,
                                const std::vector<std::array<int, 3>>& triangles,
                                const std::vector<BodyMaterial>& materials,
                                const FloorShadow& shadow, double time_s,
                                uint64_t noise_offset_seed, cv::Mat3b* image, SceneWorkspace* ws,
                                RenderTimings* timings) const {
  SKELCAP_CHECK(cam_index >= 0 && cam_index < NumCameras());
  SKELCAP_REQUIRE(
      materials.size() == triangles.size(),
      "scene: " << materials.size() << " materials for " << triangles.size() << " triangles");
  SKELCAP_REQUIRE(
      normals.size() == vertices_in_world.size(),
      "scene: " << normals.size() << " normals for " << vertices_in_world.size() << " vertices");
  const Camera& cam = cameras_[cam_index];
  const View& view = views_[cam_index];
  const double t0 = ThreadCpuSeconds();
  ws->raster.Reset(cam.width, cam.height, true);
  RasterizeMesh(cam, vertices_in_world, triangles, RasterOptions{}, &ws->raster, &ws->raster_ws);
  const double t1 = ThreadCpuSeconds();

  view.plate.copyTo(*image);
  if (!shadow.factor.empty()) {
    // Image region of the shadow map: its floor rectangle's projection.
    const double x0 = shadow.origin_xy.x(), y0 = shadow.origin_xy.y();
    const double x1 = x0 + shadow.resolution_m * (shadow.factor.cols - 1);
    const double y1 = y0 + shadow.resolution_m * (shadow.factor.rows - 1);
    int c0 = 0, c1 = cam.width - 1, r0 = 0, r1 = cam.height - 1;
    bool all_in_front = true;
    double u0 = 1e30, u1 = -1e30, v0 = 1e30, v1 = -1e30;
    for (int k = 0; k < 4; ++k) {
      const Vec3 p((k & 1) ? x1 : x0, (k & 2) ? y1 : y0, 0.0);
      if (cam.Depth(p) <= 0.05) {
        all_in_front = false;
        break;
      }
      const Vec2 px = cam.Project(p);
      u0 = std::min(u0, px.x());
      u1 = std::max(u1, px.x());
      v0 = std::min(v0, px.y());
      v1 = std::max(v1, px.y());
    }
    if (all_in_front) {  // a few pixels of slack for the distortion's curvature
      c0 = std::max(c0, static_cast<int>(std::floor(u0)) - 4);
      c1 = std::min(c1, static_cast<int>(std::ceil(u1)) + 4);
      r0 = std::max(r0, static_cast<int>(std::floor(v0)) - 4);
      r1 = std::min(r1, static_cast<int>(std::ceil(v1)) + 4);
    }
    for (int row = r0; row <= r1; ++row) {
      const cv::Vec2f* fxy = view.floor_xy.ptr<cv::Vec2f>(row);
      cv::Vec3b* out = image->ptr<cv::Vec3b>(row);
      for (int col = c0; col <= c1; ++col) {
        if (std::isnan(fxy[col][0])) continue;
        const float f = shadow.At(fxy[col][0], fxy[col][1]);
        if (f < 1.0f) {
          for (int ch = 0; ch < 3; ++ch) {
            out[col][ch] = static_cast<uint8_t>(std::lround(out[col][ch] * f));
          }
        }
      }
    }
  }

  // Body shading over the exact coverage.
  const Vec3 eye = cam.Centre();
  for (int row = 0; row < cam.height; ++row) {
    const int* tri = ws->raster.triangle.ptr<int>(row);
    const cv::Vec2f* bc = ws->raster.barycentric.ptr<cv::Vec2f>(row);
    cv::Vec3b* out = image->ptr<cv::Vec3b>(row);
    for (int col = 0; col < cam.width; ++col) {
      const int id = tri[col];
      if (id < 0) continue;
      const auto& t = triangles[id];
      const double b1 = bc[col][0], b2 = bc[col][1], b0 = 1.0 - b1 - b2;
      Vec3 n = b0 * normals[t[0]] + b1 * normals[t[1]] + b2 * normals[t[2]];
      const Vec3 p = b0 * vertices_in_world[t[0]] + b1 * vertices_in_world[t[1]] +
                     b2 * vertices_in_world[t[2]];
      if (n.dot(eye - p) < 0.0) n = -n;
      const double len = n.norm();
      const double lambert = len > 0.0 ? std::max(0.0, n.dot(light_) / len) : 0.0;
      const double s = options_.ambient + options_.diffuse * lambert;
      out[col] = Saturate(albedo_bgr_[static_cast<int>(materials[id])] * static_cast<float>(s));
    }
  }

  // Global gain and sensor noise in one pass over the bytes.
  const double gain = Gain(time_s);
  if (gain != 1.0 || (!noise_pool_.empty() && noise_offset_seed != 0)) {
    std::array<uint8_t, 256> lut;
    for (int v = 0; v < 256; ++v) lut[v] = cv::saturate_cast<uint8_t>(std::lround(v * gain));
    uint8_t* px = image->ptr<uint8_t>();
    SKELCAP_CHECK(image->isContinuous());
    const size_t n = static_cast<size_t>(cam.width) * cam.height * 3;
    if (!noise_pool_.empty() && noise_offset_seed != 0) {
      std::mt19937_64 rng(noise_offset_seed);
      const size_t offset = rng() % (noise_pool_.size() - n + 1);
      const int8_t* noise = noise_pool_.data() + offset;
      for (size_t i = 0; i < n; ++i) {
        const int v = lut[px[i]] + noise[i];
        px[i] = static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
      }
    } else {
      for (size_t i = 0; i < n; ++i) px[i] = lut[px[i]];
    }
  }
  const double t2 = ThreadCpuSeconds();
  if (timings) {
    timings->raster_s += t1 - t0;
    timings->shade_s += t2 - t1;
  }
}

}  // namespace skelcap
