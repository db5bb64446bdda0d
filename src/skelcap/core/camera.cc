#include "skelcap/core/camera.h"

#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {

const char* DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone: return "none";
    case DistortionModel::kRadTan: return "radtan";
    case DistortionModel::kFisheye: return "fisheye";
  }
  return "?";
}

Mat3 Camera::K() const {
  Mat3 k;
  k << fx, skew, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

void Camera::SetK(const Mat3& k) {
  fx = k(0, 0);
  fy = k(1, 1);
  cx = k(0, 2);
  cy = k(1, 2);
  skew = k(0, 1);
}

Mat34 Camera::ProjectionMatrix() const { return K() * cam_from_world.Matrix(); }

Vec3 Camera::Centre() const {
  return -cam_from_world.rotation.transpose() * cam_from_world.translation;
}

Vec3 Camera::ViewDirection() const { return cam_from_world.rotation.row(2).transpose(); }

bool Camera::HasDistortion() const {
  if (model == DistortionModel::kNone) return false;
  for (double d : dist)
    if (d != 0.0) return true;
  return false;
}

double Camera::Depth(const Vec3& point_in_world) const {
  return cam_from_world.rotation.row(2).dot(point_in_world) + cam_from_world.translation.z();
}

Vec2 Camera::IdealFromNormalized(const Vec2& xn) const {
  return Vec2(fx * xn.x() + skew * xn.y() + cx, fy * xn.y() + cy);
}

Vec2 Camera::NormalizedFromIdeal(const Vec2& p) const {
  const double y = (p.y() - cy) / fy;
  const double x = (p.x() - cx - skew * y) / fx;
  return Vec2(x, y);
}

Vec2 Camera::ProjectIdeal(const Vec3& point_in_world) const {
  const Vec3 pc = cam_from_world * point_in_world;
  return IdealFromNormalized(Vec2(pc.x() / pc.z(), pc.y() / pc.z()));
}

Vec2 Camera::Project(const Vec3& point_in_world) const {
  const Vec3 pc = cam_from_world * point_in_world;
  return IdealFromNormalized(DistortNormalized(Vec2(pc.x() / pc.z(), pc.y() / pc.z())));
}

Vec2 Camera::DistortNormalized(const Vec2& xn, Mat2* J) const {
  const double x = xn.x(), y = xn.y();
  switch (model) {
    case DistortionModel::kNone:
      if (J) J->setIdentity();
      return xn;
    case DistortionModel::kRadTan: {
      const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3];
      const double k3 = dist[4], k4 = dist[5], k5 = dist[6], k6 = dist[7];
      const double r2 = x * x + y * y;
      const double num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const double den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
      const double rad = num / den;
      const double xd = x * rad + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
      const double yd = y * rad + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
      if (J) {
        const double dnum = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        const double dden = k4 + r2 * (2.0 * k5 + 3.0 * k6 * r2);
        const double drad = (dnum * den - num * dden) / (den * den);  // d rad / d r2
        (*J)(0, 0) = rad + 2.0 * x * x * drad + 2.0 * p1 * y + 6.0 * p2 * x;
        (*J)(0, 1) = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 0) = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y;
        (*J)(1, 1) = rad + 2.0 * y * y * drad + 6.0 * p1 * y + 2.0 * p2 * x;
      }
      return Vec2(xd, yd);
    }
    case DistortionModel::kFisheye: {
      const double k1 = dist[0], k2 = dist[1], k3 = dist[2], k4 = dist[3];
      const double r = std::sqrt(x * x + y * y);
      if (r < 1e-12) {
        if (J) J->setIdentity();
        return xn;
      }
      const double th = std::atan(r);
      const double t2 = th * th;
      const double poly = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
      const double thd = th * poly;
      const double s = thd / r;
      if (J) {
        const double dthd_dth = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        const double dth_dr = 1.0 / (1.0 + r * r);
        const double ds_dr = (dthd_dth * dth_dr * r - thd) / (r * r);
        *J = s * Mat2::Identity() + (ds_dr / r) * (xn * xn.transpose());
      }
      return s * xn;
    }
  }
  return xn;
}

Vec2 Camera::UndistortNormalized(const Vec2& xd) const {
  if (!HasDistortion()) return xd;
  Vec2 xn = xd;
  if (model == DistortionModel::kFisheye) {
    // Solve theta_d(theta) = |xd| for theta in 1D first (robust for strong
    // distortion), then the direction is that of xd.
    const double rd = xd.norm();
    if (rd < 1e-15) return xd;
    const double k1 = dist[0], k2 = dist[1], k3 = dist[2], k4 = dist[3];
    double th = std::min(rd, 1.5);
    for (int it = 0; it < 50; ++it) {
      const double t2 = th * th;
      const double f = th * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - rd;
      const double df = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
      const double step = f / df;
      th -= step;
      if (std::abs(step) < 1e-16) break;
    }
    return xd * (std::tan(th) / rd);
  }
  // Damped Newton: a step is halved until the residual decreases, so that a
  // pixel near the edge of a strongly distorted image does not jump to the
  // far, folded branch of the distortion polynomial.
  Mat2 J;
  Vec2 f = DistortNormalized(xn, &J) - xd;
  for (int it = 0; it < 100 && f.squaredNorm() > 1e-32; ++it) {
    const Vec2 step = J.partialPivLu().solve(f);
    double scale = 1.0;
    for (int halving = 0; halving < 30; ++halving, scale *= 0.5) {
      Mat2 J_try;
      const Vec2 x_try = xn - scale * step;
      const Vec2 f_try = DistortNormalized(x_try, &J_try) - xd;
      if (f_try.squaredNorm() < f.squaredNorm()) {
        xn = x_try;
        f = f_try;
        J = J_try;
        break;
      }
    }
    if (scale * step.lpNorm<Eigen::Infinity>() < 1e-17) break;
  }
  return xn;
}

Vec2 Camera::Undistort(const Vec2& pixel) const {
  if (!HasDistortion()) return pixel;
  return IdealFromNormalized(UndistortNormalized(NormalizedFromIdeal(pixel)));
}

Vec2 Camera::Distort(const Vec2& ideal_px) const {
  if (!HasDistortion()) return ideal_px;
  return IdealFromNormalized(DistortNormalized(NormalizedFromIdeal(ideal_px)));
}

Vec3 Camera::RayDirectionIdeal(const Vec2& ideal_px) const {
  const Vec2 xn = NormalizedFromIdeal(ideal_px);
  return (cam_from_world.rotation.transpose() * Vec3(xn.x(), xn.y(), 1.0)).normalized();
}

Vec3 Camera::RayDirection(const Vec2& pixel) const {
  return RayDirectionIdeal(Undistort(pixel));
}

void Camera::Check() const {
  auto finite = [](double v) { return std::isfinite(v); };
  const std::string who = "camera '" + name + "'";
  SKELCAP_REQUIRE(width > 0 && height > 0,
                  who << ": image size " << width << "x" << height << " is not positive");
  SKELCAP_REQUIRE(finite(fx) && finite(fy) && finite(cx) && finite(cy) && finite(skew),
                  who << ": intrinsic matrix K has a non-finite value");
  SKELCAP_REQUIRE(fx > 0.0 && fy > 0.0,
                  who << ": focal length fx=" << fx << ", fy=" << fy << " must be > 0");
  for (double d : dist)
    SKELCAP_REQUIRE(finite(d), who << ": distortion coefficients have a non-finite value");
  SKELCAP_REQUIRE(cam_from_world.rotation.allFinite() && cam_from_world.translation.allFinite(),
                  who << ": rotation or translation has a non-finite value");
  const double err = RotationError(cam_from_world.rotation);
  SKELCAP_REQUIRE(err <= 1e-6, who << ": R is not a rotation (orthonormality or determinant off by "
                                   << err << " > 1e-6)");
}

namespace {
Mat3 Skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}
}  // namespace

Mat3 FundamentalMatrix(const Camera& a, const Camera& b) {
  // b_from_a = b_from_world * world_from_a; E = [t]x R.
  const Rigid3 b_from_a = b.cam_from_world * a.cam_from_world.Inverse();
  const Mat3 E = Skew(b_from_a.translation) * b_from_a.rotation;
  return b.K().inverse().transpose() * E * a.K().inverse();
}

Vec3 Epipole(const Camera& cam, const Camera& other) {
  const Vec3 pc = cam.cam_from_world * other.Centre();
  return cam.K() * pc;
}

Vec3 EpipolarLine(const Camera& a, const Camera& b, const Vec2& ideal_px_a) {
  return FundamentalMatrix(a, b) * Vec3(ideal_px_a.x(), ideal_px_a.y(), 1.0);
}

}  // namespace skelcap
