// Silhouettes of a whole capture (io/capture.h): the Silhouette of camera c
// at frame f, read from the capture's mask/ folder when it has one, computed
// from the colour frames and background plates otherwise (paper Sec. 3.1).
//
// Background per camera, in order of preference:
//  1. its plate(s) in background/: a video gives the per-pixel mean and spread
//     over up to `plate_frames` of its frames (evenly spaced), an image the
//     image itself with the floor spread (background_model.h);
//  2. no plate: the per-pixel median of `median_frames` frames of the
//     sequence, evenly spaced over it, with a warning (warnings()). The median
//     is the empty scene wherever the person covers a pixel in fewer than half
//     of those frames; a person who never moves stays in the background.
// Models are built lazily, on the first frame asked of each camera.
//
// Then, per frame and across all cameras (3 or more): first the small gaps
// (holes, thin cuts) of one view that the other views all see solid are
// restored (gap_vote.h), then the floor sheet (floor_sheet.h:
// foreground lying on the floor that every view agrees on, a cast shadow) is
// erased from the masks before the contours are traced, read masks and
// computed ones alike (3 cameras or more). A frame is processed whole on the
// first Get of one of its cameras (building the background models of all
// cameras then) and kept until another frame is asked.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "skelcap/io/capture.h"
#include "skelcap/silhouette/floor_sheet.h"
#include "skelcap/silhouette/gap_vote.h"
#include "skelcap/silhouette/silhouette_extractor.h"

namespace skelcap {

struct CaptureSilhouetteOptions {
  SilhouetteOptions silhouette;
  // Read mask/ when the capture has it (exact masks of a synthetic capture);
  // false computes the silhouettes from the images even then.
  bool use_masks = true;
  // Plate video frames used for the model (>= 1).
  int plate_frames = 100;
  // Sequence frames used for the median fallback (>= 3).
  int median_frames = 31;
  // Cross-view removal of the floor sheet (floor_sheet.h). On by default: it
  // leaves masks with nothing below the floor unchanged (the exact walk,
  // byte-identical) and took the strong-noise walk's shadow sheet out of
  // the hull (docs/results/silhouette.md, session 10).
  FloorSheetOptions floor_sheet;
  // Cross-view restoration of small gaps (gap_vote.h), before the floor
  // sheet; it reads the masks as the first pass left them. Off by default.
  GapVoteOptions gap_vote;

  void Check() const;  // throws skelcap::Error naming the bad field
};

class CaptureSilhouettes {
 public:
  // `capture` is not owned and must outlive this object; it is used (Image(),
  // not const) by Get. Throws skelcap::Error on bad options or when the
  // capture has neither masks nor images.
  CaptureSilhouettes(Capture* capture, const CaptureSilhouetteOptions& options);
  ~CaptureSilhouettes();
  CaptureSilhouettes(const CaptureSilhouettes&) = delete;
  CaptureSilhouettes& operator=(const CaptureSilhouettes&) = delete;

  // Silhouette of camera `cam` at frame index `f` (0 <= f < num_frames).
  // Bad input throws skelcap::Error naming the camera, the frame and the file
  // (unreadable image, image or plate of the wrong size); an empty or full
  // silhouette is reported in the result.
  void Get(int f, int cam, SilhouetteResult* result);
  SilhouetteResult Get(int f, int cam) {
    SilhouetteResult r;
    Get(f, cam, &r);
    return r;
  }

  // True when silhouettes are read from mask/.
  bool reads_masks() const { return reads_masks_; }
  // How the background of each camera was obtained, once built: "plate
  // video (N frames)", "plate image", "median of N frames", or "" (not yet).
  const std::string& background_source(int cam) const;
  // Warnings so far (one sentence each, naming the camera).
  const std::vector<std::string>& warnings() const { return warnings_; }
  // The extractor of camera `cam` (building its model if needed); for
  // overlays and inspection. Not available when reading masks (throws).
  SilhouetteExtractor& Extractor(int cam);

 private:
  Capture* capture_;
  CaptureSilhouetteOptions options_;
  bool reads_masks_ = false;
  std::vector<std::unique_ptr<SilhouetteExtractor>> extractors_;
  std::vector<std::string> sources_;
  std::vector<std::string> warnings_;
  // The frame processed last (a cross-view step on): its results per camera.
  int cached_frame_ = -1;
  std::vector<SilhouetteResult> cached_;
  std::vector<cv::Mat> frame_masks_;
  // Per camera, the decoded mask file (reused from frame to frame).
  std::vector<cv::Mat> mask_buffers_;

  // One camera's silhouette without the cross-view step.
  void GetOne(int f, int cam, SilhouetteResult* result);
};

}  // namespace skelcap
