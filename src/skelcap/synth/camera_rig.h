// Virtual camera rigs for synthetic captures (issue 3): a ring of N cameras
// around a capture volume, all looking at its centre, each with the focal
// length that keeps the whole volume inside its image (so that a person
// anywhere in the volume is always fully visible).
//
// The default rig follows the paper's set-up (Ménier et al. 2006, §5): six
// 780x580 cameras; here they stand on a circle around the volume at heights
// spread between 1.2 m and 2.8 m so that the views are not coplanar.
//
// World frame: metres, z up, floor z = 0 (core/types.h). Cameras follow
// core/camera.h (OpenCV: x right, y down, z forward).
#pragma once

#include <string>
#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/types.h"

namespace skelcap {

// An axis-aligned box in the world frame (metres).
struct CaptureVolume {
  Vec3 min_in_world = Vec3(-2.0, -2.0, 0.0);
  Vec3 max_in_world = Vec3(2.0, 2.0, 2.0);

  Vec3 Centre() const { return 0.5 * (min_in_world + max_in_world); }
  Vec3 Size() const { return max_in_world - min_in_world; }
  // The 8 corners, x fastest, then y, then z.
  std::vector<Vec3> Corners() const;
  // The box grown by `margin_m` on every side.
  CaptureVolume Grown(double margin_m) const;
  // Throws skelcap::Error when min > max on some axis or a value is not finite.
  void Check() const;
};

struct CameraRigOptions {
  int num_cameras = 6;  // cameras on the ring; [1, 64]
  int width = 780;      // image size, pixels; [16, 16384]
  int height = 580;
  // Camera centre heights (metres above the floor) are spread over
  // [min_height_m, max_height_m] in a low-discrepancy order (golden ratio), so
  // that neighbouring cameras differ in height. 0 <= min <= max.
  double min_height_m = 1.2;
  double max_height_m = 2.8;
  // Horizontal distance of every camera centre from the volume centre,
  // metres; 0 = automatic: 1.25 x the volume's horizontal half-diagonal +
  // 1.5 m (at least 3 m). Must put every camera outside the volume.
  double distance_m = 0.0;
  // Azimuth of camera 0 around the volume centre (radians, 0 = on the +x
  // axis); the others follow counter-clockwise at 2 pi / N steps.
  double azimuth_offset_rad = 0.3;
  // Free border (pixels) kept between the projected volume and the image edge;
  // [0, min(width, height) / 4).
  double margin_px = 8.0;
  // Optional OpenCV radial-tangential lens distortion applied to every camera
  // (all 0 = ideal pinhole). |k1|, |k2| <= 1, |p1|, |p2| <= 0.05. The focal
  // length is reduced until the distorted projection of the volume fits.
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;

  // Throws skelcap::Error naming the first option that is out of range.
  void Check() const;
};

// Makes the ring of cameras named "cam00", "cam01", ... looking at the centre
// of `volume`. Each camera has square pixels, no skew, the principal point at
// the image centre ((width-1)/2, (height-1)/2), and the largest focal length
// for which every point of `volume` projects at least margin_px inside the
// image. Throws skelcap::Error when the options are invalid or a camera would
// stand inside the volume.
std::vector<Camera> MakeCameraRing(const CameraRigOptions& options, const CaptureVolume& volume);

// True when every point of `volume` (its 12 edges sampled densely; the box is
// convex, so for an undistorted camera this is exact) projects in front of the
// camera and at least `margin_px` inside its image.
bool VolumeInsideImage(const Camera& camera, const CaptureVolume& volume, double margin_px);

}  // namespace skelcap
