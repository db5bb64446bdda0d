#include "skelcap/core/types.h"

#include <algorithm>
#include <cmath>

namespace skelcap {

Mat3 RotationFromRodrigues(const Vec3& rvec) {
  const double angle = rvec.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

Vec3 RodriguesFromRotation(const Mat3& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

double RotationError(const Mat3& r) {
  const double orth = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
  const double det = std::abs(r.determinant() - 1.0);
  return std::max(orth, det);
}

}  // namespace skelcap
