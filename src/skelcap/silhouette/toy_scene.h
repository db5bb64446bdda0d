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

// Intersection over union of two masks (nonzero = set); 1 when both are empty.
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace skelcap
