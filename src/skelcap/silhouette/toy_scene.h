// A small 2D test scene for the silhouette stage (tests and benchmarks): a
// textured background, a stylised figure of ellipses (torso, head, two arms
// leaving a gap to the torso, two legs, and a hand separated from its arm)
// with shaded clothing, a cast shadow on the floor beside it and a global
// brightness change, plus sensor noise. Everything is exact: the figure's
// mask is known pixel for pixel. It is not a substitute for the rendered
// synthetic captures of synth/; it exists so that this stage can be tested
// alone and quickly.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace skelcap {

struct ToySceneOptions {
  int width = 780;
  int height = 580;
  uint32_t seed = 1;
  int plate_frames = 10;                // empty-scene frames with independent noise
  double noise_sigma = 2.0;             // Gaussian sensor noise, 8-bit levels
  double gain = 1.15;                   // global brightness factor of the frame vs the plate
  double shadow_factor = 0.6;           // brightness inside the cast shadow (1 = no shadow)
  double figure_scale = 1.0;            // figure height / image height (about)
  cv::Point2d figure_centre{0.5, 0.5};  // in image fractions
};

struct ToyScene {
  std::vector<cv::Mat> plates;  // CV_8UC3, the empty scene
  cv::Mat image;                // CV_8UC3, the figure in the scene
  cv::Mat mask;                 // CV_8U, 255 = figure (exact truth)
  cv::Mat shadow;               // CV_8U, 255 = cast shadow outside the figure
  cv::Rect hand;                // bounding box of the separated hand
  cv::Point arm_gap;            // a pixel of the background gap between left arm and torso
};

ToyScene MakeToyScene(const ToySceneOptions& options = {});

// A random binary mask for the contour tests: filled ellipses (a third of
// them cut out again: holes, islands in holes), isolated pixels flipped,
// 1 px lines (diagonal links), some of it over the image border. The same
// seed and options give the same mask.
struct RandomMaskOptions {
  int width = 160;
  int height = 120;
  int ellipses = 12;
  int max_radius_px = 30;         // major semi-axis drawn from [2, max]
  int minor_divisor = 2;          // minor semi-axis = major / divisor + 1
  double angle_step_deg = 17.0;   // ellipse k is turned by k * step
  int flipped_pixels = 300;
  int random_lines = 0;           // lines between random pixels, alternately cut and drawn
  bool corner_line = true;        // a line from (5, 5) to (w - 5, h - 30)
};
cv::Mat RandomMask(uint32_t seed, const RandomMaskOptions& options = {});

// Intersection over union of two masks (nonzero = set); 1 when both are empty.
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace skelcap
