#include "skelcap/synth/camera_rig.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

bool Finite(const Vec3& v) { return v.allFinite(); }

// Points along the 12 edges of the box; with distortion the image of an edge
// is curved, so the corners alone do not bound the projection.
std::vector<Vec3> EdgeSamples(const CaptureVolume& volume, int per_edge) {
  const std::vector<Vec3> c = volume.Corners();
  std::vector<Vec3> samples;
  for (int a = 0; a < 8; ++a) {
    for (int bit = 0; bit < 3; ++bit) {
      const int b = a | (1 << bit);
      if (b == a) continue;
      for (int i = 0; i <= per_edge; ++i) {
        const double t = static_cast<double>(i) / per_edge;
        samples.push_back((1.0 - t) * c[a] + t * c[b]);
      }
    }
  }
  return samples;
}

}  // namespace

std::vector<Vec3> CaptureVolume::Corners() const {
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i) {
    corners.emplace_back((i & 1) ? max_in_world.x() : min_in_world.x(),
                         (i & 2) ? max_in_world.y() : min_in_world.y(),
                         (i & 4) ? max_in_world.z() : min_in_world.z());
  }
  return corners;
}

CaptureVolume CaptureVolume::Grown(double margin_m) const {
  CaptureVolume v = *this;
  v.min_in_world.array() -= margin_m;
  v.max_in_world.array() += margin_m;
  return v;
}

void CaptureVolume::Check() const {
  SKELCAP_REQUIRE(Finite(min_in_world) && Finite(max_in_world),
                  "capture volume: the box corners must be finite");
  SKELCAP_REQUIRE((min_in_world.array() <= max_in_world.array()).all(),
                  "capture volume: min (" << min_in_world.transpose() << ") exceeds max ("
                                          << max_in_world.transpose() << ") on some axis");
}

void CameraRigOptions::Check() const {
  SKELCAP_REQUIRE(num_cameras >= 1 && num_cameras <= 64,
                  "camera rig: num_cameras = " << num_cameras << " is outside [1, 64]");
  SKELCAP_REQUIRE(
      width >= 16 && width <= 16384 && height >= 16 && height <= 16384,
      "camera rig: image size " << width << "x" << height << " is outside [16, 16384] pixels");
  SKELCAP_REQUIRE(std::isfinite(min_height_m) && std::isfinite(max_height_m) &&
                      min_height_m >= 0.0 && min_height_m <= max_height_m,
                  "camera rig: heights [" << min_height_m << ", " << max_height_m
                                          << "] m must satisfy 0 <= min <= max");
  SKELCAP_REQUIRE(std::isfinite(distance_m) && distance_m >= 0.0,
                  "camera rig: distance_m = " << distance_m << " must be >= 0 (0 = automatic)");
  SKELCAP_REQUIRE(std::isfinite(azimuth_offset_rad),
                  "camera rig: azimuth_offset_rad must be finite");
  SKELCAP_REQUIRE(
      std::isfinite(margin_px) && margin_px >= 0.0 && margin_px < std::min(width, height) / 4.0,
      "camera rig: margin_px = " << margin_px << " is outside [0, " << std::min(width, height) / 4.0
                                 << ")");
  SKELCAP_REQUIRE(
      std::abs(k1) <= 1.0 && std::abs(k2) <= 1.0,
      "camera rig: distortion k1 = " << k1 << ", k2 = " << k2 << " must be within [-1, 1]");
  SKELCAP_REQUIRE(
      std::abs(p1) <= 0.05 && std::abs(p2) <= 0.05,
      "camera rig: distortion p1 = " << p1 << ", p2 = " << p2 << " must be within [-0.05, 0.05]");
}

bool VolumeInsideImage(const Camera& camera, const CaptureVolume& volume, double margin_px) {
  for (const Vec3& p : EdgeSamples(volume, 32)) {
    if (camera.Depth(p) <= 1e-6) return false;
    const Vec2 px = camera.Project(p);
    if (!(px.x() >= -0.5 + margin_px && px.x() <= camera.width - 0.5 - margin_px &&
          px.y() >= -0.5 + margin_px && px.y() <= camera.height - 0.5 - margin_px)) {
      return false;
    }
  }
  return true;
}

std::vector<Camera> MakeCameraRing(const CameraRigOptions& options, const CaptureVolume& volume) {
  options.Check();
  volume.Check();
  const Vec3 target = volume.Centre();
  const double half_diagonal = 0.5 * volume.Size().head<2>().norm();
  const double distance =
      options.distance_m > 0.0 ? options.distance_m : std::max(3.0, 1.25 * half_diagonal + 1.5);
  const bool distorted =
      options.k1 != 0.0 || options.k2 != 0.0 || options.p1 != 0.0 || options.p2 != 0.0;

  std::vector<Camera> cameras;
  const int n = options.num_cameras;
  for (int i = 0; i < n; ++i) {
    Camera cam;
    cam.name = (i < 10 ? "cam0" : "cam") + std::to_string(i);
    cam.width = options.width;
    cam.height = options.height;
    cam.cx = 0.5 * (options.width - 1);
    cam.cy = 0.5 * (options.height - 1);

    const double azimuth = options.azimuth_offset_rad + 2.0 * std::numbers::pi * i / n;
    // Golden-ratio sequence: heights well spread for any N, neighbours differ.
    const double frac = std::fmod(i * 0.6180339887498949, 1.0);
    const double z = options.min_height_m + (options.max_height_m - options.min_height_m) * frac;
    const Vec3 centre(target.x() + distance * std::cos(azimuth),
                      target.y() + distance * std::sin(azimuth), z);
    const bool inside = (centre.array() >= volume.min_in_world.array()).all() &&
                        (centre.array() <= volume.max_in_world.array()).all();
    SKELCAP_REQUIRE(!inside, "camera rig: camera " << cam.name << " at (" << centre.transpose()
                                                   << ") stands inside the capture volume; "
                                                      "increase distance_m");

    // Look-at with the world z axis up: camera x = forward x up (right),
    // y = forward x right (down in the image).
    const Vec3 forward = (target - centre).normalized();
    Vec3 right = forward.cross(Vec3::UnitZ());
    if (right.norm() < 1e-9) right = Vec3::UnitX();  // looking straight down or up
    right.normalize();
    const Vec3 down = forward.cross(right);
    Mat3 rotation;
    rotation.row(0) = right.transpose();
    rotation.row(1) = down.transpose();
    rotation.row(2) = forward.transpose();
    cam.cam_from_world = Rigid3(rotation, -rotation * centre);

    // Largest focal length keeping every corner inside: the box is convex, so
    // its pinhole image is the convex hull of the corner images.
    const double half_w = 0.5 * options.width - options.margin_px;
    const double half_h = 0.5 * options.height - options.margin_px;
    double focal = std::numeric_limits<double>::infinity();
    for (const Vec3& corner : volume.Corners()) {
      const Vec3 pc = cam.cam_from_world * corner;
      SKELCAP_REQUIRE(pc.z() > 1e-3, "camera rig: camera " << cam.name
                                                           << " sees a corner of the capture "
                                                              "volume behind it; increase "
                                                              "distance_m");
      const double xn = std::abs(pc.x() / pc.z()), yn = std::abs(pc.y() / pc.z());
      if (xn > 0.0) focal = std::min(focal, (half_w - 0.5) / xn);
      if (yn > 0.0) focal = std::min(focal, (half_h - 0.5) / yn);
    }
    SKELCAP_CHECK(std::isfinite(focal) && focal > 0.0);
    cam.fx = cam.fy = focal;
    if (distorted) {
      cam.model = DistortionModel::kRadTan;
      cam.dist = {options.k1, options.k2, options.p1, options.p2, 0.0, 0.0, 0.0, 0.0};
      // Pincushion distortion or decentring can push the volume out: shrink.
      for (int it = 0; it < 200 && !VolumeInsideImage(cam, volume, options.margin_px); ++it) {
        cam.fx *= 0.98;
        cam.fy = cam.fx;
      }
      SKELCAP_REQUIRE(VolumeInsideImage(cam, volume, options.margin_px),
                      "camera rig: camera " << cam.name
                                            << ": no focal length fits the capture volume "
                                               "inside the distorted image; reduce k1/k2");
    }
    cam.Check();
    cameras.push_back(std::move(cam));
  }
  return cameras;
}

}  // namespace skelcap
