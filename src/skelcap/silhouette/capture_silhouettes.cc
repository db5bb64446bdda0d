#include "skelcap/silhouette/capture_silhouettes.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "skelcap/core/error.h"

namespace skelcap {

void CaptureSilhouetteOptions::Check() const {
  silhouette.Check();
  floor_sheet.Check();
  gap_vote.Check();
  SKELCAP_REQUIRE(plate_frames >= 1,
                  "CaptureSilhouetteOptions: plate_frames must be >= 1, got " << plate_frames);
  SKELCAP_REQUIRE(median_frames >= 3,
                  "CaptureSilhouetteOptions: median_frames must be >= 3, got " << median_frames);
}

CaptureSilhouettes::CaptureSilhouettes(Capture* capture, const CaptureSilhouetteOptions& options)
    : capture_(capture), options_(options) {
  SKELCAP_CHECK(capture_ != nullptr);
  options_.Check();
  reads_masks_ = options_.use_masks && capture_->has_masks();
  SKELCAP_REQUIRE(reads_masks_ || capture_->has_images(),
                  capture_->dir().string()
                      << ": the capture has no colour frames (images/ or videos/) to compute "
                         "silhouettes from"
                      << (capture_->has_masks() ? " (its masks were not to be used)" : ""));
  extractors_.resize(capture_->num_cameras());
  sources_.resize(capture_->num_cameras());
}

CaptureSilhouettes::~CaptureSilhouettes() = default;

const std::string& CaptureSilhouettes::background_source(int cam) const {
  SKELCAP_REQUIRE(cam >= 0 && cam < static_cast<int>(sources_.size()),
                  "camera index " << cam << " out of range");
  return sources_[cam];
}

SilhouetteExtractor& CaptureSilhouettes::Extractor(int cam) {
  SKELCAP_REQUIRE(cam >= 0 && cam < capture_->num_cameras(),
                  capture_->dir().string() << ": camera index " << cam << " out of range [0, "
                                           << capture_->num_cameras() << ")");
  SKELCAP_REQUIRE(!reads_masks_, "silhouettes are read from mask/, there is no extractor");
  if (extractors_[cam]) return *extractors_[cam];
  const std::string& name = capture_->cameras()[cam].name;
  const BackgroundModelOptions& bo = options_.silhouette.background;
  std::vector<cv::Mat> plates = capture_->Background(cam, options_.plate_frames);
  BackgroundModel model;
  if (plates.size() == 1) {
    model = BackgroundModel::FromImage(plates[0], bo);
    sources_[cam] = "plate image";
  } else if (!plates.empty()) {
    model = BackgroundModel::FromFrames(plates, bo);
    sources_[cam] = "plate video (" + std::to_string(plates.size()) + " frames)";
  } else {
    // No plate: median of frames spread over the whole sequence (read in
    // increasing order, so a video is decoded once).
    const int total = capture_->num_frames();
    const int n = std::min(options_.median_frames, total);
    SKELCAP_REQUIRE(n >= 1, capture_->dir().string() << ": camera '" << name
                                                     << "' has no background plate and no frames");
    std::vector<cv::Mat> frames;
    for (int i = 0; i < n; ++i) {
      const int f = n == 1 ? 0 : static_cast<int>(static_cast<int64_t>(i) * (total - 1) / (n - 1));
      frames.push_back(capture_->Image(f, cam));
    }
    model = BackgroundModel::FromMedian(frames, bo);
    sources_[cam] = "median of " + std::to_string(n) + " frames";
    warnings_.push_back("camera '" + name +
                        "' has no background plate: using the per-pixel median of " +
                        std::to_string(n) +
                        " frames spread over the sequence (anything that stays still in more "
                        "than half of them is background)");
    plates.clear();
  }
  SKELCAP_REQUIRE(
      model.size() == cv::Size(capture_->cameras()[cam].width, capture_->cameras()[cam].height),
      capture_->BackgroundPath(cam).string()
          << ": camera '" << name << "': the background is " << model.size().width << "x"
          << model.size().height << " pixels, the calibration " << capture_->cameras()[cam].width
          << "x" << capture_->cameras()[cam].height);
  extractors_[cam] =
      std::make_unique<SilhouetteExtractor>(model, plates, options_.silhouette, name);
  return *extractors_[cam];
}

void CaptureSilhouettes::Get(int f, int cam, SilhouetteResult* result) {
  SKELCAP_REQUIRE(cam >= 0 && cam < capture_->num_cameras(),
                  capture_->dir().string() << ": camera index " << cam << " out of range [0, "
                                           << capture_->num_cameras() << ")");
  SKELCAP_REQUIRE(f >= 0 && f < capture_->num_frames(),
                  capture_->dir().string() << ": frame index " << f << " out of range [0, "
                                           << capture_->num_frames() << ")");
  if ((!options_.floor_sheet.enabled && !options_.gap_vote.enabled) ||
      capture_->num_cameras() < 3) {
    GetOne(f, cam, result);
    return;
  }
  if (cached_frame_ != f) {
    const int n = capture_->num_cameras();
    const auto t0 = std::chrono::steady_clock::now();
    cached_frame_ = -1;
    cached_.resize(n);
    frame_masks_.resize(n);
    for (int c = 0; c < n; ++c) {
      cached_[c] = SilhouetteResult();  // no buffer shared with a result handed out before
      GetOne(f, c, &cached_[c]);
      // Shared, not copied: the cross-view steps write only into the masks
      // of the cameras they change (restored or removed pixels), and those
      // cameras' results get the mask traced again below.
      frame_masks_[c] = cached_[c].mask;
    }
    const GapVoteStats gaps =
        RestoreVotedGaps(capture_->cameras(), options_.gap_vote, &frame_masks_);
    const FloorSheetStats sheet =
        RemoveFloorSheet(capture_->cameras(), options_.floor_sheet, &frame_masks_);
    for (int c = 0; c < n; ++c) {
      const int restored = gaps.restored_px.empty() ? 0 : gaps.restored_px[c];
      const int removed = sheet.removed_px.empty() ? 0 : sheet.removed_px[c];
      if (restored == 0 && removed == 0) continue;
      // Contours of the mask with the gaps and without the sheet; the counters of the first
      // pass (classifier, clean-up) are kept.
      SilhouetteResult redone;
      SilhouetteFromMask(frame_masks_[c], options_.silhouette, &redone);
      SilhouetteResult& r = cached_[c];
      const std::string name = capture_->cameras()[c].name;
      r.status = redone.status;
      r.mask = redone.mask;
      r.silhouette = std::move(redone.silhouette);
      r.foreground_px = redone.foreground_px;
      r.components = redone.components;
      r.holes = redone.holes;
      r.vertices = redone.vertices;
      r.rejected_shortcuts = redone.rejected_shortcuts;
      r.touches_border = redone.touches_border;
      r.simplify_ms += redone.total_ms;
      r.total_ms += redone.total_ms;
      std::string changes;
      if (restored > 0) changes += std::to_string(restored) + " gap pixels restored";
      if (removed > 0)
        changes += (changes.empty() ? "" : ", ") + std::to_string(removed) +
                   " floor-sheet pixels removed";
      r.message = "camera '" + name + "', frame " + std::to_string(capture_->FrameNumber(f)) +
                  ": " + redone.message + " (" + changes + ")";
    }
    // The cross-view step's time is shared out over the cameras.
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    double own = 0.0;
    for (const SilhouetteResult& r : cached_) own += r.total_ms;
    for (SilhouetteResult& r : cached_) r.total_ms += std::max(0.0, ms - own) / n;
    cached_frame_ = f;
  }
  *result = cached_[cam];
}

void CaptureSilhouettes::GetOne(int f, int cam, SilhouetteResult* result) {
  const std::string& name = capture_->cameras()[cam].name;
  const int frame_number = capture_->FrameNumber(f);
  if (reads_masks_) {
    if (mask_buffers_.size() != extractors_.size()) mask_buffers_.resize(extractors_.size());
    capture_->Mask(f, cam, &mask_buffers_[cam]);
    SilhouetteFromMask(mask_buffers_[cam], options_.silhouette, result);
    result->message = "camera '" + name + "', frame " + std::to_string(frame_number) + ": " +
                      result->message + " (" + capture_->MaskPath(f, cam).filename().string() + ")";
    return;
  }
  SilhouetteExtractor& extractor = Extractor(cam);
  cv::Mat image = capture_->Image(f, cam);
  SKELCAP_REQUIRE(image.size() == extractor.size(),
                  capture_->ImagePath(f, cam).string()
                      << ": camera '" << name << "', frame " << frame_number << ": the image is "
                      << image.cols << "x" << image.rows << " pixels, the background "
                      << extractor.size().width << "x" << extractor.size().height);
  extractor.Extract(image, frame_number, result);
}

}  // namespace skelcap
