// Per-pixel foreground classification against a background model (paper
// Sec. 3.1, Fig. 1 (a) -> (b), before clean-up).
//
// Default method: the brightness / chromaticity distortion test of
// Horprasert, Harwood and Davis ("A statistical approach for real-time robust
// background subtraction and shadow detection", ICCV Frame-Rate Workshop
// 1999). With I the observed colour and mu the background mean of a pixel
// (BGR vectors, 8-bit levels) and s its noise spread (background_model.h):
//   brightness distortion   alpha = (I . mu) / |mu|^2   (1 = unchanged,
//                                   < 1 darker, e.g. a cast shadow),
//   chromaticity distortion CD    = |I - alpha mu|      (distance of I from
//                                   the line through 0 and mu).
// A pixel is foreground when
//   CD > chroma_threshold * s                            (a different colour), or
//   alpha < brightness_min or alpha > brightness_max, with also
//   |alpha - 1| |mu| > brightness_threshold * s          (much darker than a
//                                   shadow or much brighter than a highlight).
// Hysteresis (recall): a pixel whose CD only exceeds the lower
// chroma_threshold_low * s is foreground when it is 8-connected, through
// such pixels, to a pixel that passes the test above. Shaded skin in front of
// a beige wall (a face turned from the light, a forearm) has a CD of 3-4 s,
// scattered around the threshold;
// the visual hull, an intersection, loses in every view what one view misses.
// The low threshold must stay well above the noise: at 2.5 s, 4 % of pure
// noise pixels pass and chains of them grow from the body's outline.
// Everything else is background: unchanged, shadowed (brightness_min <= alpha
// < 1) or lit up (1 < alpha <= brightness_max, e.g. a global illumination
// change). The thresholds are in units of the pixel's own noise spread, so one
// setting suits flat and textured, clean and noisy regions. The |mu| factor of
// the second rule keeps near-black background pixels, whose alpha is noise,
// from turning foreground.
//
// Global colour gain: before the test, the model mean of every channel k is
// multiplied by the median over the image of I_k / mu_k (a robust estimate
// while the person covers less than half of the image). This removes global
// illumination changes and white-balance / exposure drift between the plate
// and the sequence (a real studio's cameras are rarely locked), so that the
// thresholds only have to absorb noise and local effects (shadows).
//
// Alternatives: OpenCV's MOG2 and KNN subtractors with shadow detection
// (pixels they label "shadow" count as background), trained on the plate
// frames and then frozen (learning rate 0), so all methods see the same data.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include "skelcap/silhouette/background_model.h"

namespace skelcap {

enum class ForegroundMethod { kHorprasert, kMog2, kKnn };

const char* ForegroundMethodName(ForegroundMethod method);
// "horprasert", "mog2", "knn"; throws skelcap::Error for anything else.
ForegroundMethod ParseForegroundMethod(const std::string& name);

struct ForegroundOptions {
  ForegroundMethod method = ForegroundMethod::kHorprasert;

  // --- Horprasert (units: the pixel's noise spread s) ---
  // Chromaticity distortion above this many s is foreground (> 0). The CD of
  // pure noise is Rayleigh-distributed with scale s: 4 s is exceeded by 3
  // pixels in 10000 (isolated speckle, removed by the clean-up), 5 s by 4 in
  // a million. Lower values find skin in front of a beige wall.
  double chroma_threshold = 4.0;
  // Lower chromaticity threshold of the hysteresis (see above), in
  // (0, chroma_threshold]; equal to chroma_threshold turns it off. The CD of
  // pure noise exceeds 3.8 s at 7 pixels in 10000. 3.0-3.8 give the same
  // silhouettes on the walk (docs/results/silhouette.md).
  double chroma_threshold_low = 3.8;
  // Brightness distortion range that counts as background when the colour is
  // unchanged: cast shadows darken to about 0.5-0.8, global illumination drifts
  // by +-30%. Darker than brightness_min (dark clothes on a light wall) or
  // brighter than brightness_max is foreground. 0 < min < 1 < max.
  double brightness_min = 0.4;
  double brightness_max = 1.6;
  // ... and the brightness change must also exceed this many s (> 0).
  double brightness_threshold = 5.0;
  // Estimate and remove a global per-channel gain per frame (see above).
  bool compensate_colour_gain = true;
  // ... from every n-th pixel of every n-th row (in [1, 64]).
  int gain_sample_step = 8;

  // --- OpenCV MOG2 / KNN ---
  // MOG2: squared Mahalanobis distance threshold (varThreshold, > 0).
  double mog2_var_threshold = 25.0;
  // KNN: squared distance threshold (dist2Threshold, > 0, levels^2).
  double knn_dist2_threshold = 600.0;
  // Shadow: a pixel darker than the model by a factor in [shadow_threshold, 1]
  // with the same colour is shadow (OpenCV's `tau`, in (0, 1)).
  double shadow_threshold = 0.4;

  void Check() const;  // throws skelcap::Error naming the bad field
};

// A trained per-camera classifier. Not copyable for MOG2/KNN (OpenCV state);
// Classify is not safe to call concurrently on one object.
class ForegroundClassifier {
 public:
  ForegroundClassifier() = default;
  // Horprasert: uses a copy of `model` (updates do not reach the caller's). MOG2/KNN: trained on
  // `plate_frames` (or, when empty, on model.MeanImage()). Throws skelcap::Error on bad options.
  ForegroundClassifier(const BackgroundModel& model, const std::vector<cv::Mat>& plate_frames,
                       const ForegroundOptions& options);

  // Writes 255 (foreground) / 0 (background) into *mask (CV_8U, resized to
  // the image). `image_bgr` must be CV_8UC3 of the model's size (checked by
  // the caller, see SilhouetteExtractor).
  void Classify(const cv::Mat& image_bgr, cv::Mat* mask);

  const ForegroundOptions& options() const { return options_; }
  BackgroundModel& model() { return model_; }
  const BackgroundModel& model() const { return model_; }
  cv::Size size() const { return model_.size(); }
  // Per-channel (B, G, R) gain applied to the model for the last frame (1
  // without compensation or for MOG2/KNN).
  cv::Vec3f last_gains() const { return gains_; }

 private:
  ForegroundOptions options_;
  BackgroundModel model_;
  cv::Ptr<cv::BackgroundSubtractor> opencv_;
  cv::Mat opencv_mask_;
  std::vector<int> stack_;
  cv::Vec3f gains_{1.0f, 1.0f, 1.0f};
};

// Median per-channel ratio image / model mean over every step-th pixel of
// every step-th row, skipping dark and saturated values; 1 for a channel with
// fewer than 100 usable samples.
cv::Vec3f EstimateColourGains(const BackgroundModel& model, const cv::Mat& image_bgr, int step = 8);

// The Horprasert test alone (with the hysteresis), on one image, against the
// model mean scaled by `gains` (B, G, R): *mask (CV_8U) gets 255 where
// foreground. `model` must be of the image's size. `stack` (optional) is the
// flood fill's scratch memory, reused between calls.
void ClassifyHorprasert(const BackgroundModel& model, const cv::Mat& image_bgr,
                        const ForegroundOptions& options, cv::Mat* mask,
                        cv::Vec3f gains = cv::Vec3f(1.0f, 1.0f, 1.0f),
                        std::vector<int>* stack = nullptr);

// Hysteresis on a mask of 255 (strong), 1 (weak) and 0: weak pixels
// 8-connected through weak pixels to a strong one become 255, the other weak
// ones 0. Returns how many weak pixels were kept. `stack` as above.
int GrowWeakForeground(cv::Mat* mask, std::vector<int>* stack = nullptr);

}  // namespace skelcap
