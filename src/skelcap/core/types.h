// Basic geometric types and conventions shared by every stage.
//
// Conventions (stated once, here):
//  - Units inside skelcap: metres, seconds, radians.
//  - The world is right-handed, z up, the floor is the plane z = 0.
//  - A transform named target_from_source maps coordinates in frame `source`
//    to frame `target`: x_target = target_from_source * x_source.
//  - Pixels follow OpenCV: x to the right, y down; the centre of pixel (col,
//    row) is at (col, row); pixel (col, row) covers [col-0.5, col+0.5] x
//    [row-0.5, row+0.5].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace skelcap {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat34 = Eigen::Matrix<double, 3, 4>;

// A rigid transform x_target = rotation * x_source + translation.
struct Rigid3 {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();

  Rigid3() = default;
  Rigid3(const Mat3& r, const Vec3& t) : rotation(r), translation(t) {}

  Vec3 operator*(const Vec3& x) const { return rotation * x + translation; }
  Rigid3 operator*(const Rigid3& b) const {
    return Rigid3(rotation * b.rotation, rotation * b.translation + translation);
  }
  Rigid3 Inverse() const {
    const Mat3 rt = rotation.transpose();
    return Rigid3(rt, -rt * translation);
  }
  Mat34 Matrix() const {
    Mat34 m;
    m << rotation, translation;
    return m;
  }
};

// Rodrigues vector (axis * angle) <-> rotation matrix, as cv::Rodrigues.
Mat3 RotationFromRodrigues(const Vec3& rvec);
Vec3 RodriguesFromRotation(const Mat3& rotation);

// Largest absolute deviation of R from a rotation: max(|R^T R - I|_max, |det R - 1|).
double RotationError(const Mat3& r);

}  // namespace skelcap
