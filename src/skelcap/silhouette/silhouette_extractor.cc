#include "skelcap/silhouette/silhouette_extractor.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

void SilhouetteOptions::Check() const {
  background.Check();
  foreground.Check();
  cleanup.Check();
  SKELCAP_REQUIRE(
      simplify_tolerance_px >= 0.0 && std::isfinite(simplify_tolerance_px),
      "SilhouetteOptions: simplify_tolerance_px must be >= 0, got " << simplify_tolerance_px);
  SKELCAP_REQUIRE(full_fraction > 0.0 && full_fraction <= 1.0,
                  "SilhouetteOptions: full_fraction must be in (0, 1], got " << full_fraction);
  SKELCAP_REQUIRE(update_rate >= 0.0 && update_rate < 1.0,
                  "SilhouetteOptions: update_rate must be in [0, 1), got " << update_rate);
  SKELCAP_REQUIRE(
      update_margin_px >= 0 && update_margin_px <= 100,
      "SilhouetteOptions: update_margin_px must be in [0, 100], got " << update_margin_px);
}

const char* SilhouetteStatusName(SilhouetteStatus status) {
  switch (status) {
    case SilhouetteStatus::kNotRun:
      return "not run";
    case SilhouetteStatus::kOk:
      return "ok";
    case SilhouetteStatus::kEmpty:
      return "empty";
    case SilhouetteStatus::kFull:
      return "full";
  }
  return "?";
}

std::string SilhouetteResult::Report() const {
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%s: %lld px (raw %d), %d components (%d removed), %d holes (%d filled), "
                "%d vertices%s; classify %.2f ms, clean-up %.2f ms, simplify %.2f ms, "
                "total %.2f ms",
                SilhouetteStatusName(status), static_cast<long long>(foreground_px),
                raw_foreground_px, components, removed_components, holes, filled_holes, vertices,
                touches_border ? ", touches border" : "", classify_ms, cleanup_ms, simplify_ms,
                total_ms);
  return buf;
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::string Where(const std::string& camera, int frame) {
  std::string s;
  if (!camera.empty()) s += "camera '" + camera + "'";
  if (frame >= 0) s += (s.empty() ? "frame " : ", frame ") + std::to_string(frame);
  return s.empty() ? s : s + ": ";
}

// Simplified polygons, counters and status from the final crack contours.
void Finish(const std::vector<CrackContour>& contours, cv::Size size,
            const SilhouetteOptions& options, const std::string& where,
            ContourSimplifyWorkspace* workspace, SilhouetteResult* result) {
  result->silhouette.contours.clear();
  result->vertices = 0;
  result->rejected_shortcuts = 0;
  result->touches_border = false;
  result->components = result->holes = 0;
  int64_t twice = 0;
  for (const CrackContour& c : contours) {
    twice += c.twice_area;
    (c.is_hole() ? result->holes : result->components)++;
    if (!c.is_hole()) {
      for (const cv::Point& p : c.corners) {
        if (p.x == 0 || p.y == 0 || p.x == size.width || p.y == size.height) {
          result->touches_border = true;
          break;
        }
      }
    }
  }
  if (options.simplify_tolerance_px > 0.0) {
    ContourSimplifyOptions so;
    so.tolerance_px = options.simplify_tolerance_px;
    so.keep_disjoint = options.keep_contours_disjoint;
    const ContourSimplifyStats stats =
        SimplifyCrackContours(contours, so, &result->silhouette.contours, workspace);
    result->vertices = stats.vertices;
    result->rejected_shortcuts = stats.rejected_shortcuts;
  } else {
    for (const CrackContour& c : contours) {
      result->silhouette.contours.push_back(c.ToContour());
      result->vertices += static_cast<int>(c.corners.size());
    }
  }
  result->foreground_px = twice / 2;
  const double fraction =
      static_cast<double>(result->foreground_px) / (static_cast<double>(size.area()));
  char buf[160];
  if (result->foreground_px == 0) {
    result->status = SilhouetteStatus::kEmpty;
    result->message = where + "empty silhouette (no foreground pixel)";
  } else if (fraction >= options.full_fraction) {
    result->status = SilhouetteStatus::kFull;
    std::snprintf(buf, sizeof(buf), "full silhouette (%.1f%% of the image is foreground)",
                  100.0 * fraction);
    result->message = where + buf;
  } else {
    result->status = SilhouetteStatus::kOk;
    std::snprintf(buf, sizeof(buf), "%lld foreground pixels in %d component(s)",
                  static_cast<long long>(result->foreground_px), result->components);
    result->message = where + buf;
  }
}

}  // namespace

void SilhouetteFromMask(const cv::Mat& mask, const SilhouetteOptions& options,
                        SilhouetteResult* result) {
  options.Check();
  SKELCAP_REQUIRE(mask.type() == CV_8U && !mask.empty(),
                  "SilhouetteFromMask: the mask must be a non-empty 8-bit single-channel image");
  const auto t0 = Clock::now();
  *result = SilhouetteResult();
  result->from_mask_file = true;
  // Buffers kept per thread: the padded mask and the visited flags are
  // image-sized (above malloc's mmap threshold), and allocating them per call
  // cost page faults on every camera frame.
  struct Buffers {
    CrackTraceWorkspace trace;
    std::vector<CrackContour> contours;
    ContourSimplifyWorkspace simplify;
  };
  thread_local Buffers buffers;
  // One pass: the 0 / 255 mask and the same with a zero border for the
  // tracer (what cv::compare and cv::copyMakeBorder gave in two).
  result->mask.create(mask.size(), CV_8U);
  cv::Mat& padded = buffers.trace.padded;
  padded.create(mask.rows + 2, mask.cols + 2, CV_8U);
  const int w = mask.cols;
  std::memset(padded.ptr<uint8_t>(0), 0, padded.cols);
  std::memset(padded.ptr<uint8_t>(padded.rows - 1), 0, padded.cols);
  for (int r = 0; r < mask.rows; ++r) {
    const uint8_t* __restrict in = mask.ptr<uint8_t>(r);
    uint8_t* __restrict out = result->mask.ptr<uint8_t>(r);
    uint8_t* __restrict pad = padded.ptr<uint8_t>(r + 1);
    pad[0] = 0;
    pad[w + 1] = 0;
    for (int c = 0; c < w; ++c) {
      const uint8_t v = in[c] != 0 ? 255 : 0;
      out[c] = v;
      pad[c + 1] = v;
    }
  }
  TraceCrackContoursPadded(padded, &buffers.trace.visited, &buffers.contours);
  // The traced contours' signed areas sum to the foreground pixel count
  // exactly (contour.h): cv::countNonZero's figure without its pass.
  int64_t twice = 0;
  for (const CrackContour& c : buffers.contours) twice += c.twice_area;
  result->raw_foreground_px = static_cast<int>(twice / 2);
  const auto t1 = Clock::now();
  result->cleanup_ms = Ms(t0, t1);
  Finish(buffers.contours, mask.size(), options, "", &buffers.simplify, result);
  const auto t2 = Clock::now();
  result->simplify_ms = Ms(t1, t2);
  result->total_ms = Ms(t0, t2);
}

SilhouetteExtractor::SilhouetteExtractor(const BackgroundModel& model,
                                         const std::vector<cv::Mat>& plate_frames,
                                         const SilhouetteOptions& options, std::string camera)
    : options_(options), camera_(std::move(camera)) {
  options_.Check();
  classifier_ = ForegroundClassifier(model, plate_frames, options_.foreground);
}

void SilhouetteExtractor::Extract(const cv::Mat& image_bgr, int frame, SilhouetteResult* result) {
  const std::string where = Where(camera_, frame);
  SKELCAP_REQUIRE(!image_bgr.empty(), where << "the image is empty");
  SKELCAP_REQUIRE(image_bgr.type() == CV_8UC3,
                  where << "the image is not 8-bit BGR (OpenCV type " << image_bgr.type() << ")");
  SKELCAP_REQUIRE(image_bgr.size() == size(),
                  where << "the image is " << image_bgr.cols << "x" << image_bgr.rows
                        << " pixels but the background model (calibration) is " << size().width
                        << "x" << size().height);
  const auto t0 = Clock::now();
  classifier_.Classify(image_bgr, &raw_);
  const auto t1 = Clock::now();
  const CleanupStats stats = CleanupMask(raw_, options_.cleanup, &cleanup_, &contours_);
  cleanup_.Mask().copyTo(result->mask);
  const auto t2 = Clock::now();
  Finish(contours_, image_bgr.size(), options_, where, &simplify_, result);
  const auto t3 = Clock::now();
  SKELCAP_CHECK(result->foreground_px == stats.foreground_px);
  result->from_mask_file = false;
  result->raw_foreground_px = stats.raw_foreground_px;
  result->removed_components = stats.removed_components;
  result->filled_holes = stats.filled_holes;
  result->classify_ms = Ms(t0, t1);
  result->cleanup_ms = Ms(t1, t2);
  result->simplify_ms = Ms(t2, t3);

  if (options_.update_rate > 0.0 && options_.foreground.method == ForegroundMethod::kHorprasert &&
      result->status == SilhouetteStatus::kOk) {
    // Background = not within the margin of the foreground.
    const int r = options_.update_margin_px;
    if (r > 0) {
      cv::dilate(result->mask, update_bg_,
                 cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
    } else {
      result->mask.copyTo(update_bg_);
    }
    cv::bitwise_not(update_bg_, update_bg_);
    classifier_.model().Update(image_bgr, update_bg_, options_.update_rate);
  }
  result->total_ms = Ms(t0, Clock::now());
}

}  // namespace skelcap
