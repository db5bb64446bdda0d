#include "skelcap/silhouette/toy_scene.h"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

namespace {

cv::Mat Background(const ToySceneOptions& o, cv::RNG& rng) {
  const cv::Size size(o.width, o.height);
  // Low-frequency colour blotches (walls, furniture) ...
  cv::Mat small(std::max(2, o.height / 40), std::max(2, o.width / 40), CV_32FC3);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(50), cv::Scalar::all(200));
  cv::Mat bg;
  cv::resize(small, bg, size, 0, 0, cv::INTER_CUBIC);
  // ... a tiled floor in the lower third ...
  const int floor_y = o.height * 2 / 3;
  const int tile = std::max(4, o.width / 26);
  for (int r = floor_y; r < o.height; ++r) {
    cv::Vec3f* p = bg.ptr<cv::Vec3f>(r);
    for (int c = 0; c < o.width; ++c) {
      const bool dark = ((c / tile) + (r / tile)) % 2 == 0;
      p[c] = cv::Vec3f(150, 160, 170) * (dark ? 0.75f : 1.0f);
    }
  }
  // ... and sharp edges (posters, shelves).
  for (int k = 0; k < 25; ++k) {
    const cv::Point a(rng.uniform(0, o.width), rng.uniform(0, floor_y));
    const cv::Point b(a.x + rng.uniform(-o.width / 5, o.width / 5),
                      a.y + rng.uniform(-o.height / 8, o.height / 8));
    const cv::Scalar col(rng.uniform(40, 220), rng.uniform(40, 220), rng.uniform(40, 220));
    if (k % 2)
      cv::rectangle(bg, a, b, col, cv::FILLED);
    else
      cv::line(bg, a, b, col, std::max(1, o.width / 300));
  }
  cv::Mat out;
  bg.convertTo(out, CV_8UC3);
  return out;
}

cv::Mat AddNoise(const cv::Mat& img, double sigma, cv::RNG& rng) {
  cv::Mat noise(img.size(), CV_32FC3), f, out;
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(sigma));
  img.convertTo(f, CV_32FC3);
  f += noise;
  f.convertTo(out, CV_8UC3);  // saturating
  return out;
}

}  // namespace

ToyScene MakeToyScene(const ToySceneOptions& o) {
  SKELCAP_REQUIRE(o.width >= 64 && o.height >= 64, "MakeToyScene: the image must be >= 64x64");
  cv::RNG rng(o.seed);
  ToyScene scene;
  const cv::Mat bg = Background(o, rng);
  for (int i = 0; i < o.plate_frames; ++i) scene.plates.push_back(AddNoise(bg, o.noise_sigma, rng));

  // The figure, in units of u (about its height).
  const double u = 0.8 * o.height * o.figure_scale;
  const double cx = o.figure_centre.x * o.width, cy = o.figure_centre.y * o.height;
  auto P = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(cx + x * u)),
                     static_cast<int>(std::lround(cy + y * u)));
  };
  auto L = [&](double v) { return std::max(1, static_cast<int>(std::lround(v * u))); };
  cv::Mat part(o.height, o.width, CV_8U, cv::Scalar(0));  // 1 skin, 2 shirt, 3 trousers, 4 hair
  cv::line(part, P(-0.05, 0.13), P(-0.12, 0.45), 3, L(0.07));
  cv::line(part, P(0.05, 0.13), P(0.12, 0.45), 3, L(0.07));
  cv::ellipse(part, P(0, -0.05), cv::Size(L(0.12), L(0.2)), 0, 0, 360, 2, cv::FILLED);
  cv::ellipse(part, P(0, -0.21), cv::Size(L(0.17), L(0.045)), 0, 0, 360, 2, cv::FILLED);
  // Left arm akimbo: upper arm, forearm and torso enclose a real hole.
  cv::line(part, P(-0.15, -0.2), P(-0.27, -0.02), 2, L(0.06));
  cv::line(part, P(-0.27, -0.02), P(-0.10, 0.1), 1, L(0.05));
  cv::line(part, P(0.15, -0.2), P(0.3, -0.05), 2, L(0.06));
  cv::circle(part, P(0.37, 0.02), L(0.03), 1, cv::FILLED);  // the separated hand
  cv::ellipse(part, P(0, -0.33), cv::Size(L(0.06), L(0.075)), 0, 0, 360, 1, cv::FILLED);
  cv::ellipse(part, P(0, -0.37), cv::Size(L(0.062), L(0.04)), 0, 180, 360, 4, cv::FILLED);
  scene.mask = (part != 0);
  const int hr = L(0.03);
  scene.hand = cv::Rect(P(0.37, 0.02) - cv::Point(hr, hr), cv::Size(2 * hr + 1, 2 * hr + 1));
  scene.arm_gap = P(-0.17, -0.03);

  // Cast shadow on the floor to the right of the feet.
  cv::Mat shadow(o.height, o.width, CV_8U, cv::Scalar(0));
  cv::ellipse(shadow, P(0.3, 0.46), cv::Size(L(0.3), L(0.06)), -8, 0, 360, 255, cv::FILLED);
  scene.shadow = shadow & ~scene.mask;

  const cv::Vec3f colours[5] = {
      {0, 0, 0}, {110, 140, 200}, {50, 70, 180}, {110, 60, 35}, {25, 30, 40}};
  cv::Mat img(o.height, o.width, CV_32FC3);
  for (int r = 0; r < o.height; ++r) {
    const cv::Vec3b* b = bg.ptr<cv::Vec3b>(r);
    const uint8_t* pt = part.ptr<uint8_t>(r);
    const uint8_t* sh = shadow.ptr<uint8_t>(r);
    cv::Vec3f* out = img.ptr<cv::Vec3f>(r);
    for (int c = 0; c < o.width; ++c) {
      if (pt[c]) {
        // Clothing shaded across the body, with stripes on the shirt.
        const double x = (c - cx) / (0.4 * u);
        double shade = 0.7 + 0.3 * std::cos(std::min(1.5, std::abs(x)));
        if (pt[c] == 2 && (r / std::max(2, L(0.02))) % 2) shade *= 0.85;
        out[c] = colours[pt[c]] * static_cast<float>(shade * o.gain);
      } else {
        const double f = o.gain * (sh[c] ? o.shadow_factor : 1.0);
        out[c] = cv::Vec3f(b[c][0], b[c][1], b[c][2]) * static_cast<float>(f);
      }
    }
  }
  cv::Mat img8;
  img.convertTo(img8, CV_8UC3);
  scene.image = AddNoise(img8, o.noise_sigma, rng);
  return scene;
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  SKELCAP_REQUIRE(a.size() == b.size() && a.type() == CV_8U && b.type() == CV_8U,
                  "MaskIoU: the masks must be CV_8U of the same size");
  const cv::Mat na = a != 0, nb = b != 0;
  const int inter = cv::countNonZero(na & nb);
  const int uni = cv::countNonZero(na | nb);
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

cv::Mat RandomMask(uint32_t seed, const RandomMaskOptions& o) {
  SKELCAP_REQUIRE(o.width > 10 && o.height > 30 && o.max_radius_px >= 2 && o.minor_divisor >= 1,
                  "RandomMask: bad options");
  const int w = o.width, h = o.height;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ux(-10, w + 10), uy(-10, h + 10), ur(2, o.max_radius_px);
  cv::Mat m(h, w, CV_8U, cv::Scalar(0));
  for (int k = 0; k < o.ellipses; ++k) {
    const cv::Point c(ux(rng), uy(rng));
    const int r = ur(rng);
    cv::ellipse(m, c, cv::Size(r, r / o.minor_divisor + 1), k * o.angle_step_deg, 0, 360,
                cv::Scalar(k % 3 ? 255 : 0), cv::FILLED);
  }
  std::uniform_int_distribution<int> px(0, w - 1), py(0, h - 1);
  for (int k = 0; k < o.flipped_pixels; ++k) m.at<uint8_t>(py(rng), px(rng)) ^= 255;
  for (int k = 0; k < o.random_lines; ++k)
    cv::line(m, cv::Point(px(rng), py(rng)), cv::Point(px(rng), py(rng)),
             cv::Scalar(k % 2 ? 255 : 0), 1);
  if (o.corner_line) cv::line(m, cv::Point(5, 5), cv::Point(w - 5, h - 30), cv::Scalar(255), 1);
  return m;
}

}  // namespace skelcap
