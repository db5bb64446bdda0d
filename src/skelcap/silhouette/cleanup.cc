#include "skelcap/silhouette/cleanup.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

void CleanupOptions::Check() const {
  SKELCAP_REQUIRE(open_radius_px >= 0 && open_radius_px <= 50,
                  "CleanupOptions: open_radius_px must be in [0, 50], got " << open_radius_px);
  SKELCAP_REQUIRE(close_radius_px >= 0 && close_radius_px <= 50,
                  "CleanupOptions: close_radius_px must be in [0, 50], got " << close_radius_px);
  SKELCAP_REQUIRE(
      min_component_fraction >= 0.0 && min_component_fraction < 1.0,
      "CleanupOptions: min_component_fraction must be in [0, 1), got " << min_component_fraction);
  SKELCAP_REQUIRE(max_hole_fraction >= 0.0 && max_hole_fraction < 1.0,
                  "CleanupOptions: max_hole_fraction must be in [0, 1), got " << max_hole_fraction);
}

namespace {

const cv::Mat& Kernel(int radius, cv::Mat* kernel, int* cached_radius) {
  if (*cached_radius != radius) {
    *kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
    *cached_radius = radius;
  }
  return *kernel;
}

int64_t LargestOuterTwiceArea(const std::vector<CrackContour>& contours) {
  int64_t largest = 0;
  for (const CrackContour& c : contours) largest = std::max(largest, c.twice_area);
  return largest;
}

}  // namespace

CleanupStats CleanupMask(const cv::Mat& raw, const CleanupOptions& options, CleanupWorkspace* ws,
                         std::vector<CrackContour>* contours) {
  SKELCAP_CHECK(raw.type() == CV_8U && !raw.empty());
  CleanupStats stats;
  stats.raw_foreground_px = cv::countNonZero(raw);

  ws->padded.create(raw.rows + 2, raw.cols + 2, CV_8U);
  // Only the border needs zeroing; the interior is overwritten below.
  ws->padded.row(0).setTo(0);
  ws->padded.row(ws->padded.rows - 1).setTo(0);
  ws->padded.col(0).setTo(0);
  ws->padded.col(ws->padded.cols - 1).setTo(0);
  cv::Mat mask = ws->Mask();

  const cv::Mat* src = &raw;
  if (options.open_radius_px > 0) {
    const cv::Mat& k = Kernel(options.open_radius_px, &ws->kernel_open, &ws->kernel_open_radius);
    cv::morphologyEx(raw, ws->morph, cv::MORPH_OPEN, k, cv::Point(-1, -1), 1,
                     cv::BORDER_CONSTANT | cv::BORDER_ISOLATED);
    src = &ws->morph;
  }
  if (options.close_radius_px > 0) {
    const cv::Mat& k = Kernel(options.close_radius_px, &ws->kernel_close, &ws->kernel_close_radius);
    // BORDER_ISOLATED: the ROI must not see the zero padding around it.
    cv::morphologyEx(*src, mask, cv::MORPH_CLOSE, k, cv::Point(-1, -1), 1,
                     cv::BORDER_CONSTANT | cv::BORDER_ISOLATED);
  } else {
    src->copyTo(mask);
  }
  SKELCAP_CHECK(mask.data == ws->padded.ptr<uint8_t>(1) + 1);  // written in place

  TraceCrackContoursPadded(ws->padded, &ws->visited, contours);

  // Small components first: erasing one also erases its holes, so no hole
  // of a removed component is "filled" back afterwards.
  if (options.min_component_fraction > 0.0) {
    const double min_twice =
        options.min_component_fraction * static_cast<double>(LargestOuterTwiceArea(*contours));
    bool removed = false;
    for (const CrackContour& c : *contours) {
      if (!c.is_hole() && static_cast<double>(c.twice_area) < min_twice) {
        FillCrackContour(c, 0, &ws->padded, 1);
        ++stats.removed_components;
        removed = true;
      }
    }
    if (removed) TraceCrackContoursPadded(ws->padded, &ws->visited, contours);
  }
  // Then small holes, against the largest component that is left (the same
  // one: it is never removed).
  if (options.max_hole_fraction > 0.0) {
    const double max_twice =
        options.max_hole_fraction * static_cast<double>(LargestOuterTwiceArea(*contours));
    bool filled = false;
    for (const CrackContour& c : *contours) {
      if (c.is_hole() && static_cast<double>(-c.twice_area) < max_twice) {
        FillCrackContour(c, 255, &ws->padded, 1);
        ++stats.filled_holes;
        filled = true;
      }
    }
    if (filled) TraceCrackContoursPadded(ws->padded, &ws->visited, contours);
  }

  int64_t twice = 0;
  for (const CrackContour& c : *contours) {
    twice += c.twice_area;
    (c.is_hole() ? stats.holes : stats.components)++;
  }
  SKELCAP_CHECK(twice % 2 == 0);
  stats.foreground_px = twice / 2;
  return stats;
}

}  // namespace skelcap
