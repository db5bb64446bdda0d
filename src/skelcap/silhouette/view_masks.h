// The masks of a cross-view step (floor_sheet.h, gap_vote.h): one 8-bit mask
// per camera, of that camera's size.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"

namespace skelcap {

// Throws skelcap::Error, prefixed by `caller`, when masks is null, the counts
// differ, or a mask is not 8-bit of its camera's size (naming the camera).
void CheckViewMasks(const char* caller, const std::vector<Camera>& cameras,
                    const std::vector<cv::Mat>* masks);

}  // namespace skelcap
