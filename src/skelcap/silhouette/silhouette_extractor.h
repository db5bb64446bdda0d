// Stage 1 of the pipeline for one camera (paper Sec. 3.1, Fig. 1 (a) -> (b)):
// colour frame -> foreground classification (foreground.h) -> clean-up
// (cleanup.h) -> crack contours simplified by Douglas-Peucker (contour.h) ->
// Silhouette (core/polygon.h), in distorted pixel coordinates of the camera
// (the hull undistorts them with UndistortSilhouette).
//
// Expected outcomes of the data are reported in SilhouetteResult, never
// thrown: an empty silhouette (nobody in view, or everything classified
// background) and a full one (the model no longer matches the scene, e.g.
// the light was switched). Bad input (an image of the wrong size or type)
// throws skelcap::Error naming the camera and frame.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/polygon.h"
#include "skelcap/silhouette/background_model.h"
#include "skelcap/silhouette/cleanup.h"
#include "skelcap/silhouette/contour_simplify.h"
#include "skelcap/silhouette/foreground.h"

namespace skelcap {

struct SilhouetteOptions {
  BackgroundModelOptions background;
  ForegroundOptions foreground;
  CleanupOptions cleanup;
  // Douglas-Peucker tolerance of the contour polygons, pixels (>= 0; 0 keeps
  // the exact crack polygons, which have a vertex at every boundary turn).
  // 0.7 px. Session 9 measured 0.8 px: 28 % fewer hull vertices on the walk,
  // hull and medial stages ~30 % cheaper, walk and kick pose errors unchanged,
  // but the model-size experiment worse (frames with a bone > 30 deg off per
  // 100 at 10 % / 20 % size error: 3.6 / 27.4 at 0.7 px, 18.2 / 31.8 at 0.8,
  // 18.0 / 32.2 at 0.75; docs/results/size.md), so 0.7 stays.
  double simplify_tolerance_px = 0.7;
  // Keep the simplified contours of the camera simple and mutually disjoint
  // (SimplifyCrackContours, contour_simplify.h): a Douglas-Peucker shortcut
  // that would cross or touch another contour segment is rejected. Same
  // polygons as plain Douglas-Peucker whenever those are already disjoint.
  bool keep_contours_disjoint = true;
  // A silhouette covering at least this fraction of the image is flagged
  // kFull (in (0, 1]).
  double full_fraction = 0.9;
  // Slow background update: after each frame the Horprasert model's mean
  // moves by this fraction towards the image at pixels that are background
  // and farther than update_margin_px from the foreground (in [0, 1); 0 =
  // off). Only the Horprasert method is updated.
  double update_rate = 0.0;
  int update_margin_px = 8;

  void Check() const;  // throws skelcap::Error naming the bad field
};

enum class SilhouetteStatus {
  kNotRun,  // default
  kOk,      // a non-empty silhouette that is not full-frame
  kEmpty,   // no foreground pixel left after clean-up
  kFull,    // foreground covers >= full_fraction of the image
};
const char* SilhouetteStatusName(SilhouetteStatus status);

struct SilhouetteResult {
  SilhouetteStatus status = SilhouetteStatus::kNotRun;
  std::string message;  // one line: what happened, with camera and frame when known

  cv::Mat mask;           // CV_8U, image size: 255 foreground / 0 background (after clean-up)
  Silhouette silhouette;  // simplified contours (distorted pixels); exact area = foreground_px
                          // when simplify_tolerance_px == 0
  bool from_mask_file = false;  // true when read from a capture's mask/ instead of computed

  // Counters.
  int64_t foreground_px = 0;    // cleaned mask pixel count
  int raw_foreground_px = 0;    // classifier output pixel count
  int components = 0;           // outer contours kept
  int holes = 0;                // hole contours kept
  int removed_components = 0;   // small components erased
  int filled_holes = 0;         // small holes filled
  int vertices = 0;             // total polygon vertices after simplification
  int rejected_shortcuts = 0;   // simplified segments split because they met another contour
  bool touches_border = false;  // some contour runs along the image border

  // Timings, milliseconds (wall clock of this thread).
  double classify_ms = 0.0;
  double cleanup_ms = 0.0;   // morphology, components, holes, tracing
  double simplify_ms = 0.0;  // Douglas-Peucker
  double total_ms = 0.0;

  bool empty() const { return status == SilhouetteStatus::kEmpty; }
  bool full() const { return status == SilhouetteStatus::kFull; }
  // One line: status, counts and timings.
  std::string Report() const;
};

// Builds the contours, counters and status of `result` from a cleaned mask
// (CV_8U, nonzero = foreground). Used for masks read from files; the
// computed path does the same inside SilhouetteExtractor::Extract.
void SilhouetteFromMask(const cv::Mat& mask, const SilhouetteOptions& options,
                        SilhouetteResult* result);

// The per-camera extractor: a background model and classifier plus reusable
// buffers. One object per camera; Extract is not thread-safe on one object,
// different objects may run concurrently.
class SilhouetteExtractor {
 public:
  // `camera` names the camera in messages. `plate_frames` (optional) trains
  // MOG2/KNN; Horprasert uses `model`.
  SilhouetteExtractor(const BackgroundModel& model, const std::vector<cv::Mat>& plate_frames,
                      const SilhouetteOptions& options, std::string camera = "");

  // Processes one frame (CV_8UC3 of the model's size; throws skelcap::Error
  // otherwise, naming camera and frame). `result` is overwritten; passing the
  // same object every frame reuses its buffers.
  void Extract(const cv::Mat& image_bgr, int frame, SilhouetteResult* result);
  SilhouetteResult Extract(const cv::Mat& image_bgr, int frame = -1) {
    SilhouetteResult r;
    Extract(image_bgr, frame, &r);
    return r;
  }

  const SilhouetteOptions& options() const { return options_; }
  const std::string& camera() const { return camera_; }
  const BackgroundModel& model() const { return classifier_.model(); }
  cv::Size size() const { return classifier_.size(); }

 private:
  SilhouetteOptions options_;
  std::string camera_;
  ForegroundClassifier classifier_;
  cv::Mat raw_;
  cv::Mat update_bg_;
  CleanupWorkspace cleanup_;
  std::vector<CrackContour> contours_;
  ContourSimplifyWorkspace simplify_;
};

}  // namespace skelcap
