#include "skelcap/silhouette/gap_vote.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/synth/camera_rig.h"

namespace skelcap {
namespace {

// A capsule: the points within radius_m of the segment [p, q] (world, m).
struct Capsule {
  Vec3 p, q;
  double radius_m;
};

// Distance between the ray o + t d (t >= 0, |d| = 1) and the segment [p, q],
// by a fine search along the ray's closest approach (exact enough for a
// mask: the minimum of a convex function, ternary search).
double RaySegmentDistance(const Vec3& o, const Vec3& d, const Vec3& p, const Vec3& q) {
  auto dist_at = [&](double t) {
    const Vec3 x = o + t * d;
    const Vec3 pq = q - p;
    const double s = std::clamp((x - p).dot(pq) / pq.squaredNorm(), 0.0, 1.0);
    return (x - (p + s * pq)).norm();
  };
  double lo = 0.0, hi = 20.0;
  for (int k = 0; k < 80; ++k) {
    const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
    if (dist_at(a) < dist_at(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return dist_at(0.5 * (lo + hi));
}

struct Scene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> masks;  // exact, ray cast through the pixel centres
};

Scene MakeScene(const std::vector<Capsule>& capsules) {
  Scene s;
  CaptureVolume volume;
  volume.min_in_world = Vec3(-1.0, -1.0, 0.0);
  volume.max_in_world = Vec3(1.0, 1.0, 1.8);
  s.cameras = MakeCameraRing(CameraRigOptions{}, volume);
  for (const Camera& cam : s.cameras) {
    cv::Mat m = cv::Mat::zeros(cam.height, cam.width, CV_8U);
    const Vec3 o = cam.Centre();
    // Only the pixels near the capsules' projections are cast.
    cv::Rect box;
    for (const Capsule& c : capsules) {
      for (const Vec3& e : {c.p, c.q}) {
        const Vec2 px = cam.Project(e);
        const int r = static_cast<int>(std::ceil(c.radius_m * cam.fx / cam.Depth(e))) + 4;
        const cv::Rect b(static_cast<int>(px.x()) - r, static_cast<int>(px.y()) - r, 2 * r + 1,
                         2 * r + 1);
        box = box.area() == 0 ? b : (box | b);
      }
    }
    box &= cv::Rect(0, 0, cam.width, cam.height);
    for (int v = box.y; v < box.y + box.height; ++v) {
      for (int u = box.x; u < box.x + box.width; ++u) {
        const Vec3 d = cam.RayDirection(Vec2(u + 0.5, v + 0.5));
        for (const Capsule& c : capsules) {
          if (RaySegmentDistance(o, d, c.p, c.q) <= c.radius_m) {
            m.at<uint8_t>(v, u) = 255;
            break;
          }
        }
      }
    }
    s.masks.push_back(m);
  }
  return s;
}

GapVoteOptions On() {
  GapVoteOptions o;
  o.enabled = true;  // off by default
  return o;
}

int CountNonZeroAnd(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat both;
  cv::bitwise_and(a, b, both);
  return cv::countNonZero(both);
}

// A forearm (capsule of radius 3.5 cm, 0.5 m long, horizontal at 1.1 m) with
// a disc of radius 7 px painted over its middle in view 0 (a cut right
// across it): the other five views see the forearm there, so the cut is
// restored; nothing outside the forearm is added.
TEST(GapVoteTest, CutAcrossAForearmInOneViewIsRestored) {
  const Capsule arm{Vec3(-0.25, 0.05, 1.1), Vec3(0.25, -0.05, 1.1), 0.035};
  Scene s = MakeScene({arm});
  const std::vector<cv::Mat> exact = [&] {
    std::vector<cv::Mat> e;
    for (const cv::Mat& m : s.masks) e.push_back(m.clone());
    return e;
  }();
  const Vec2 mid = s.cameras[0].Project(Vec3(0.0, 0.0, 1.1));
  cv::Mat cut = cv::Mat::zeros(s.masks[0].size(), CV_8U);
  cv::circle(cut, cv::Point(static_cast<int>(mid.x()), static_cast<int>(mid.y())), 7, cv::Scalar(255),
             cv::FILLED);
  const int lost = CountNonZeroAnd(cut, exact[0]);
  ASSERT_GT(lost, 60);  // the forearm is ~15 px wide in view 0: cut through
  s.masks[0].setTo(0, cut);

  const GapVoteStats stats = RestoreVotedGaps(s.cameras, On(), &s.masks);
  EXPECT_TRUE(stats.ran);
  cv::Mat added;
  cv::bitwise_xor(s.masks[0], exact[0], added);  // what still differs from the exact mask
  const int back = lost - CountNonZeroAnd(cut, added);  // cut pixels restored (correctly)
  cv::Mat outside;
  cv::bitwise_not(exact[0], outside);
  const int wrong = CountNonZeroAnd(s.masks[0], outside);
  EXPECT_GE(back, 0.9 * lost) << "restored " << back << " of " << lost;
  EXPECT_LE(wrong, 0.1 * lost) << wrong << " pixels outside the forearm";
  // The uncut views are left as they were.
  for (size_t c = 1; c < s.masks.size(); ++c)
    EXPECT_EQ(cv::countNonZero(s.masks[c] != exact[c]), 0) << "camera " << c;
}

// Two legs (vertical capsules of radius 5 cm, 4 cm apart): the gap between
// them is narrower than the closing in the views that see it, but the views
// on the opposite side see through it as well, so nothing is restored there.
TEST(GapVoteTest, TrueGapThatAnotherViewSeesThroughIsKept) {
  const Capsule left{Vec3(-0.07, 0.0, 0.15), Vec3(-0.07, 0.0, 0.9), 0.05};
  const Capsule right{Vec3(0.07, 0.0, 0.15), Vec3(0.07, 0.0, 0.9), 0.05};
  Scene s = MakeScene({left, right});
  std::vector<cv::Mat> exact;
  for (const cv::Mat& m : s.masks) exact.push_back(m.clone());
  const GapVoteStats stats = RestoreVotedGaps(s.cameras, On(), &s.masks);
  EXPECT_TRUE(stats.ran);
  int gap_views = 0;
  for (size_t c = 0; c < s.masks.size(); ++c) {
    if (stats.candidate_px[c] > 100) ++gap_views;
    EXPECT_LE(stats.restored_px[c], 0.02 * stats.candidate_px[c] + 5)
        << "camera " << c << ": " << stats.restored_px[c] << " of " << stats.candidate_px[c]
        << " gap pixels restored";
  }
  EXPECT_GE(gap_views, 2);  // the closing does bridge the gap in some views
}

// A blob of noise next to the forearm in view 0 only (a disc of radius 8 px,
// 6 px from its outline): the gap between them is a bridge of view 0's mask,
// and the other views see the forearm but not the blob, so it is not joined.
TEST(GapVoteTest, BlobSeenByOneViewIsNotJoinedToTheBody) {
  const Capsule arm{Vec3(-0.25, 0.0, 1.1), Vec3(0.25, 0.0, 1.1), 0.035};
  Scene s = MakeScene({arm});
  const cv::Mat exact = s.masks[0].clone();
  // Straight below the forearm's middle in view 0, 6 px below its outline.
  const Vec2 mid = s.cameras[0].Project(Vec3(0.0, 0.0, 1.1));
  int bottom = static_cast<int>(mid.y());
  while (bottom + 1 < exact.rows && exact.at<uint8_t>(bottom + 1, static_cast<int>(mid.x())) != 0)
    ++bottom;
  const cv::Point blob(static_cast<int>(mid.x()), bottom + 6 + 8);
  cv::circle(s.masks[0], blob, 8, cv::Scalar(255), cv::FILLED);
  const cv::Mat noisy = s.masks[0].clone();
  const GapVoteStats stats = RestoreVotedGaps(s.cameras, On(), &s.masks);
  EXPECT_GT(stats.candidate_px[0], 20);  // the gap to the blob is a bridge of view 0
  EXPECT_EQ(stats.restored_px[0], 0);
  EXPECT_EQ(cv::countNonZero(s.masks[0] != noisy), 0);
}

TEST(GapVoteTest, OffByDefaultOrTooFewViewsLeavesTheMasksAlone) {
  const Capsule arm{Vec3(-0.25, 0.0, 1.1), Vec3(0.25, 0.0, 1.1), 0.035};
  Scene s = MakeScene({arm});
  const Vec2 mid = s.cameras[0].Project(Vec3(0.0, 0.0, 1.1));
  cv::circle(s.masks[0], cv::Point(static_cast<int>(mid.x()), static_cast<int>(mid.y())), 7,
             cv::Scalar(0), cv::FILLED);
  const cv::Mat before = s.masks[0].clone();
  const GapVoteOptions off;  // the default
  EXPECT_FALSE(RestoreVotedGaps(s.cameras, off, &s.masks).ran);
  EXPECT_EQ(cv::countNonZero(s.masks[0] != before), 0);
  std::vector<Camera> two(s.cameras.begin(), s.cameras.begin() + 2);
  std::vector<cv::Mat> two_masks(s.masks.begin(), s.masks.begin() + 2);
  EXPECT_FALSE(RestoreVotedGaps(two, On(), &two_masks).ran);
  EXPECT_EQ(cv::countNonZero(two_masks[0] != before), 0);
}

TEST(GapVoteTest, BadInputIsRejectedNamingTheCamera) {
  const Capsule arm{Vec3(-0.25, 0.0, 1.1), Vec3(0.25, 0.0, 1.1), 0.035};
  Scene s = MakeScene({arm});
  s.masks[2] = cv::Mat::zeros(10, 10, CV_8U);
  try {
    RestoreVotedGaps(s.cameras, On(), &s.masks);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(s.cameras[2].name), std::string::npos) << e.what();
  }
  GapVoteOptions bad;
  bad.step_m = 0.0;
  EXPECT_THROW(bad.Check(), Error);
  bad = On();
  bad.max_dissenting_views = 4;  // 6 views: at least two must agree
  Scene t = MakeScene({arm});
  EXPECT_THROW(RestoreVotedGaps(t.cameras, bad, &t.masks), Error);
}

}  // namespace
}  // namespace skelcap
