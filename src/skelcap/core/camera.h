// The camera model: pinhole intrinsics with skew, OpenCV lens distortion
// (radial-tangential with optional rational terms, or the OpenCV fisheye
// model), image size and the rigid pose cam_from_world.
//
// Coordinates:
//  - world: metres, z up (types.h);
//  - camera: x right, y down, z forward (OpenCV);
//  - normalized: (x/z, y/z) of a camera point before distortion;
//  - pixel ("distorted"): what the sensor sees, u = fx*xd + skew*yd + cx,
//    v = fy*yd + cy with (xd, yd) the distorted normalized coordinates;
//  - ideal pixel ("undistorted"): the pixel the same K would give without
//    distortion. The hull works in ideal pixels.
// Distortion follows cv::projectPoints (radtan, rational) and
// cv::fisheye::projectPoints (fisheye) exactly; Undistort inverts it by
// Newton's method to ~1e-12 px, which agrees with cv::undistortPoints run to
// convergence.
#pragma once

#include <array>
#include <string>

#include "skelcap/core/types.h"

namespace skelcap {

enum class DistortionModel {
  kNone,     // pinhole
  kRadTan,   // OpenCV: k1 k2 p1 p2 k3 [k4 k5 k6] (rational when k4..k6 != 0)
  kFisheye,  // OpenCV fisheye: k1 k2 k3 k4 (equidistant with polynomial)
};

const char* DistortionModelName(DistortionModel model);

struct Camera {
  std::string name;
  int width = 0;   // image size in pixels
  int height = 0;
  double fx = 0.0, fy = 0.0;  // focal lengths, pixels (> 0)
  double cx = 0.0, cy = 0.0;  // principal point, pixels
  double skew = 0.0;          // K(0,1), pixels
  DistortionModel model = DistortionModel::kNone;
  // kRadTan: k1 k2 p1 p2 k3 k4 k5 k6; kFisheye: k1 k2 k3 k4 (rest 0).
  std::array<double, 8> dist{};
  Rigid3 cam_from_world;

  // 3x3 intrinsic matrix [fx skew cx; 0 fy cy; 0 0 1].
  Mat3 K() const;
  void SetK(const Mat3& k);
  // Projection matrix K [R | t] for ideal pixels.
  Mat34 ProjectionMatrix() const;
  // Camera centre in world coordinates.
  Vec3 Centre() const;
  // Unit optical axis (camera +z) in world coordinates.
  Vec3 ViewDirection() const;
  bool HasDistortion() const;

  // Depth of a world point along the optical axis (> 0: in front).
  double Depth(const Vec3& point_in_world) const;
  // World point -> (distorted) pixel. Undefined for points with depth <= 0.
  Vec2 Project(const Vec3& point_in_world) const;
  // World point -> ideal pixel (no distortion).
  Vec2 ProjectIdeal(const Vec3& point_in_world) const;

  // Normalized <-> ideal pixel (K only).
  Vec2 IdealFromNormalized(const Vec2& xn) const;
  Vec2 NormalizedFromIdeal(const Vec2& ideal_px) const;
  // Distortion on normalized coordinates, with its optional 2x2 Jacobian.
  Vec2 DistortNormalized(const Vec2& xn, Mat2* J_xd_xn = nullptr) const;
  // Inverse of DistortNormalized by Newton's method.
  Vec2 UndistortNormalized(const Vec2& xd) const;
  // Distorted pixel <-> ideal pixel.
  Vec2 Undistort(const Vec2& pixel) const;
  Vec2 Distort(const Vec2& ideal_px) const;

  // Unit world direction of the viewing ray through a (distorted) pixel.
  Vec3 RayDirection(const Vec2& pixel) const;
  // Unit world direction of the viewing ray through an ideal pixel.
  Vec3 RayDirectionIdeal(const Vec2& ideal_px) const;

  // Throws skelcap::Error naming the camera when a parameter is invalid:
  // non-finite values, fx or fy <= 0, image size <= 0, R not a rotation
  // (orthonormality or det off by more than 1e-6).
  void Check() const;
};

// Fundamental matrix F with x_b^T F x_a = 0 for ideal pixels x_a of camera a
// and x_b of camera b (homogeneous [u, v, 1]).
Mat3 FundamentalMatrix(const Camera& a, const Camera& b);
// Homogeneous image of camera `other`'s centre in camera `cam` (ideal pixels).
// The third coordinate is the depth of that centre in `cam` (may be <= 0).
Vec3 Epipole(const Camera& cam, const Camera& other);
// Epipolar line l = F x_a in camera b (a*u + b*v + c = 0) for ideal pixel x_a.
Vec3 EpipolarLine(const Camera& a, const Camera& b, const Vec2& ideal_px_a);

}  // namespace skelcap
