// Per-pixel statistical model of the empty scene seen by one camera (paper
// Sec. 3.1, "silhouettes are obtained by background subtraction").
//
// The model stores, per pixel, the mean colour mu = (B, G, R) of the empty
// scene and a noise spread s (the RMS over the three channels of the
// per-channel standard deviation, in 8-bit levels, floored at
// BackgroundModelOptions::min_spread). It is built from
//  - one plate image (spread = min_spread everywhere),
//  - several frames of the empty scene, e.g. a background video (mean and
//    spread over the frames), or
//  - the per-pixel median of frames that contain the person (the fallback for
//    a camera without a plate; correct where the person covers a pixel in
//    less than half of the frames).
// Images are 8-bit BGR (CV_8UC3), as cv::imread gives them.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace skelcap {

struct BackgroundModelOptions {
  // Floor on the per-pixel noise spread s, 8-bit levels (> 0). It keeps the
  // classifier from reacting to quantization and compression noise where the
  // plate frames happen to agree exactly, and is the spread of a model built
  // from a single image.
  double min_spread = 2.5;
  // Relative spread r (>= 0): the spread becomes sqrt(s^2 + (r |mu|)^2), an
  // allowance for colour changes proportional to the intensity that a plate
  // does not show (white balance and exposure drift between the plate and the
  // sequence, compression of bright areas). 0.01 tolerates a 1% colour drift
  // at every threshold unit. Off by default: global drift is removed by the
  // classifier's gain compensation (foreground.h).
  double relative_spread = 0.0;
  // Pixels whose mean reaches saturated_level (8-bit) in some channel have
  // a spread of at least saturated_spread levels: clipping destroys their
  // colour (lamps, windows), so small chromaticity changes mean nothing there.
  double saturated_level = 245.0;
  double saturated_spread = 10.0;
  // Ceiling on the spread, 8-bit levels (>= min_spread): pixels that flicker
  // a lot in the plate (monitors, moving leaves) would otherwise never be
  // foreground.
  double max_spread = 30.0;
  // At most this many frames are used by FromFrames / FromMedian (>= 1).
  int max_frames = 100;

  void Check() const;  // throws skelcap::Error naming the bad field
};

class BackgroundModel {
 public:
  BackgroundModel() = default;

  // From one plate image (CV_8UC3).
  static BackgroundModel FromImage(const cv::Mat& plate_bgr, const BackgroundModelOptions& options);
  // Mean and spread over frames of the empty scene (all CV_8UC3, same size,
  // at least one). Only the first options.max_frames are used.
  static BackgroundModel FromFrames(const std::vector<cv::Mat>& frames_bgr,
                                    const BackgroundModelOptions& options);
  // Per-pixel, per-channel median of frames that may contain the person;
  // spread = 1.4826 x median absolute deviation (clamped as above).
  static BackgroundModel FromMedian(const std::vector<cv::Mat>& frames_bgr,
                                    const BackgroundModelOptions& options);

  // Copies share pixel data (cv::Mat semantics); Clone() does not.
  BackgroundModel Clone() const;

  bool empty() const { return planes_[0].empty(); }
  cv::Size size() const { return planes_[0].size(); }
  int frames_used() const { return frames_used_; }

  // Planar CV_32F images (planar so that the classifier's row loops
  // vectorize): plane 0, 1, 2 = mean B, G, R (8-bit levels, >= 1 so that the
  // colour direction is defined), plane 3 = the variance s^2 (levels^2).
  const cv::Mat& plane(int k) const { return planes_[k]; }
  // Mean (B, G, R) and variance at one pixel.
  cv::Vec4f At(int row, int col) const;
  // Mean colour as a CV_8UC3 picture (for display).
  cv::Mat MeanImage() const;
  // Spread s as CV_32F (levels).
  cv::Mat Spread() const;

  // Slow update mu <- mu + rate * (I - mu) at the pixels where `background`
  // (CV_8U, same size) is nonzero. rate in [0, 1]; 0 does nothing.
  void Update(const cv::Mat& image_bgr, const cv::Mat& background, double rate);

 private:
  static BackgroundModel FromMeanAndVariance(const cv::Mat& mean, const cv::Mat& variance,
                                             const BackgroundModelOptions& options, int frames);
  cv::Mat planes_[4];
  int frames_used_ = 0;
};

}  // namespace skelcap
