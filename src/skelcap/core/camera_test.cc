#include "skelcap/core/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

Camera RandomCamera(std::mt19937& rng, DistortionModel model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Camera c;
  c.name = "rand";
  c.width = 780;
  c.height = 580;
  c.fx = 600 + 200 * u(rng);
  c.fy = c.fx * (1.0 + 0.02 * u(rng));
  c.cx = 390 + 20 * u(rng);
  c.cy = 290 + 20 * u(rng);
  c.model = model;
  if (model == DistortionModel::kRadTan) {
    c.dist = {-0.3 + 0.1 * u(rng), 0.1 + 0.05 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng),
              0.02 * u(rng), 0.0, 0.0, 0.0};
  } else if (model == DistortionModel::kFisheye) {
    c.dist = {0.05 * u(rng), 0.01 * u(rng), 0.005 * u(rng), 0.001 * u(rng), 0, 0, 0, 0};
  }
  const Vec3 rvec(u(rng), u(rng), u(rng));
  c.cam_from_world = Rigid3(RotationFromRodrigues(rvec), Vec3(u(rng), u(rng), 4.0 + u(rng)));
  return c;
}

// A world point in front of the camera that projects inside its image.
Vec3 RandomVisiblePoint(std::mt19937& rng, const Camera& c) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 pc(0.5 * u(rng), 0.4 * u(rng), 1.0);
  const double depth = 2.0 + 3.0 * (u(rng) + 1.0);
  return c.cam_from_world.Inverse() * (pc * depth);
}

cv::Mat CvK(const Camera& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

TEST(CameraTest, ProjectMatchesOpenCvRadTan) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    Camera c = RandomCamera(rng, DistortionModel::kRadTan);
    if (trial % 2) {  // exercise the rational terms too
      c.dist[5] = 0.05;
      c.dist[6] = -0.01;
      c.dist[7] = 0.002;
    }
    std::vector<cv::Point3d> pts;
    std::vector<Vec3> world;
    for (int i = 0; i < 20; ++i) {
      world.push_back(RandomVisiblePoint(rng, c));
      pts.emplace_back(world.back().x(), world.back().y(), world.back().z());
    }
    const Vec3 rvec = RodriguesFromRotation(c.cam_from_world.rotation);
    const Vec3 t = c.cam_from_world.translation;
    std::vector<cv::Point2d> out;
    cv::Mat dist(1, 8, CV_64F);
    for (int k = 0; k < 8; ++k) dist.at<double>(k) = c.dist[k];
    cv::projectPoints(pts, cv::Vec3d(rvec.x(), rvec.y(), rvec.z()), cv::Vec3d(t.x(), t.y(), t.z()),
                      CvK(c), dist, out);
    for (size_t i = 0; i < pts.size(); ++i) {
      const Vec2 p = c.Project(world[i]);
      EXPECT_NEAR(p.x(), out[i].x, 1e-8);
      EXPECT_NEAR(p.y(), out[i].y, 1e-8);
    }
  }
}

TEST(CameraTest, ProjectMatchesOpenCvFisheye) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 30; ++trial) {
    const Camera c = RandomCamera(rng, DistortionModel::kFisheye);
    std::vector<cv::Point3d> pts;
    std::vector<Vec3> world;
    for (int i = 0; i < 20; ++i) {
      world.push_back(RandomVisiblePoint(rng, c));
      pts.emplace_back(world.back().x(), world.back().y(), world.back().z());
    }
    const Vec3 rvec = RodriguesFromRotation(c.cam_from_world.rotation);
    const Vec3 t = c.cam_from_world.translation;
    std::vector<cv::Point2d> out;
    cv::Mat dist = (cv::Mat_<double>(1, 4) << c.dist[0], c.dist[1], c.dist[2], c.dist[3]);
    cv::fisheye::projectPoints(pts, out, cv::Vec3d(rvec.x(), rvec.y(), rvec.z()),
                               cv::Vec3d(t.x(), t.y(), t.z()), CvK(c), dist);
    for (size_t i = 0; i < pts.size(); ++i) {
      const Vec2 p = c.Project(world[i]);
      EXPECT_NEAR(p.x(), out[i].x, 1e-8);
      EXPECT_NEAR(p.y(), out[i].y, 1e-8);
    }
  }
}

TEST(CameraTest, UndistortMatchesOpenCvToMicroPixel) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const Camera c = RandomCamera(rng, DistortionModel::kRadTan);
    std::vector<cv::Point2d> in, out;
    // Pixels that real points project to (inside the invertible region of
    // the distortion).
    for (int i = 0; i < 50; ++i) {
      const Vec2 p = c.Project(RandomVisiblePoint(rng, c));
      in.emplace_back(p.x(), p.y());
    }
    cv::Mat dist(1, 5, CV_64F);
    for (int k = 0; k < 5; ++k) dist.at<double>(k) = c.dist[k];
    // OpenCV's default stops after 5 iterations; run it to convergence.
    cv::undistortPoints(in, out, CvK(c), dist, cv::noArray(), CvK(c),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
    for (size_t i = 0; i < in.size(); ++i) {
      const Vec2 p = c.Undistort(Vec2(in[i].x, in[i].y));
      EXPECT_NEAR(p.x(), out[i].x, 1e-6);
      EXPECT_NEAR(p.y(), out[i].y, 1e-6);
      // And our inverse is exact: distorting it back gives the input pixel.
      const Vec2 back = c.Distort(p);
      EXPECT_NEAR(back.x(), in[i].x, 1e-9);
      EXPECT_NEAR(back.y(), in[i].y, 1e-9);
    }
  }
}

TEST(CameraTest, FisheyeUndistortMatchesOpenCv) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(0.0, 780.0), uy(0.0, 580.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Camera c = RandomCamera(rng, DistortionModel::kFisheye);
    std::vector<cv::Point2d> in, out;
    for (int i = 0; i < 50; ++i) in.emplace_back(ux(rng), uy(rng));
    cv::Mat dist = (cv::Mat_<double>(1, 4) << c.dist[0], c.dist[1], c.dist[2], c.dist[3]);
    cv::fisheye::undistortPoints(in, out, CvK(c), dist, cv::noArray(), CvK(c));
    for (size_t i = 0; i < in.size(); ++i) {
      const Vec2 p = c.Undistort(Vec2(in[i].x, in[i].y));
      // OpenCV's fisheye inverse iterates to 1e-8 in normalized units.
      EXPECT_NEAR(p.x(), out[i].x, 1e-4);
      EXPECT_NEAR(p.y(), out[i].y, 1e-4);
      const Vec2 back = c.Distort(p);
      EXPECT_NEAR(back.x(), in[i].x, 1e-9);
      EXPECT_NEAR(back.y(), in[i].y, 1e-9);
    }
  }
}

TEST(CameraTest, DistortionJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  for (DistortionModel m : {DistortionModel::kRadTan, DistortionModel::kFisheye}) {
    Camera c = RandomCamera(rng, m);
    if (m == DistortionModel::kRadTan) c.dist[5] = 0.03;
    for (const Vec2& xn : {Vec2(0.1, -0.2), Vec2(-0.4, 0.3), Vec2(0.01, 0.02)}) {
      Mat2 J;
      c.DistortNormalized(xn, &J);
      const double h = 1e-7;
      for (int k = 0; k < 2; ++k) {
        Vec2 d = Vec2::Zero();
        d[k] = h;
        const Vec2 fd = (c.DistortNormalized(xn + d) - c.DistortNormalized(xn - d)) / (2 * h);
        EXPECT_NEAR(J(0, k), fd.x(), 1e-6);
        EXPECT_NEAR(J(1, k), fd.y(), 1e-6);
      }
    }
  }
}

TEST(CameraTest, RayThroughProjectionHitsThePoint) {
  std::mt19937 rng(6);
  const Camera c = RandomCamera(rng, DistortionModel::kRadTan);
  for (int i = 0; i < 20; ++i) {
    const Vec3 x = RandomVisiblePoint(rng, c);
    const Vec3 d = c.RayDirection(c.Project(x));
    const Vec3 v = x - c.Centre();
    EXPECT_LT((v.normalized() - d).norm(), 1e-9);
  }
}

TEST(CameraTest, EpipolarConstraintHolds) {
  std::mt19937 rng(7);
  const Camera a = RandomCamera(rng, DistortionModel::kNone);
  const Camera b = RandomCamera(rng, DistortionModel::kNone);
  const Mat3 F = FundamentalMatrix(a, b);
  for (int i = 0; i < 20; ++i) {
    const Vec3 x = RandomVisiblePoint(rng, a);
    const Vec2 pa = a.ProjectIdeal(x), pb = b.ProjectIdeal(x);
    const Vec3 l = F * pa.homogeneous();
    const double dist = std::abs(l.dot(pb.homogeneous())) / l.head<2>().norm();
    EXPECT_LT(dist, 1e-6);
  }
  // The epipole of b in a lies on every epipolar line of b's points in a.
  const Vec3 e = Epipole(a, b);
  const Mat3 Fba = FundamentalMatrix(b, a);
  const Vec3 l = Fba * Vec3(100, 200, 1);
  EXPECT_LT(std::abs(l.dot(e / e.z())) / l.head<2>().norm(), 1e-6);
}

TEST(CameraTest, CheckRejectsInvalidParameters) {
  std::mt19937 rng(8);
  const Camera good = RandomCamera(rng, DistortionModel::kRadTan);
  EXPECT_NO_THROW(good.Check());
  Camera c = good;
  c.fx = 0.0;
  EXPECT_THROW(c.Check(), Error);
  c = good;
  c.fy = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(c.Check(), Error);
  c = good;
  c.cam_from_world.rotation(0, 0) += 1e-3;
  try {
    c.Check();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rand"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not a rotation"), std::string::npos);
  }
  c = good;
  c.width = 0;
  EXPECT_THROW(c.Check(), Error);
}

}  // namespace
}  // namespace skelcap
