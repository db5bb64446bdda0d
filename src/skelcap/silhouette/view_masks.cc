#include "skelcap/silhouette/view_masks.h"

#include "skelcap/core/error.h"

namespace skelcap {

void CheckViewMasks(const char* caller, const std::vector<Camera>& cameras,
                    const std::vector<cv::Mat>* masks) {
  SKELCAP_CHECK(masks != nullptr);
  SKELCAP_REQUIRE(masks->size() == cameras.size(),
                  caller << ": " << masks->size() << " masks for " << cameras.size() << " cameras");
  for (size_t c = 0; c < cameras.size(); ++c) {
    const cv::Mat& m = (*masks)[c];
    SKELCAP_REQUIRE(m.type() == CV_8U && m.cols == cameras[c].width && m.rows == cameras[c].height,
                    caller << ": camera '" << cameras[c].name << "': the mask is " << m.cols << "x"
                           << m.rows << " (type " << m.type() << "), the camera "
                           << cameras[c].width << "x" << cameras[c].height << " (8-bit)");
  }
}

}  // namespace skelcap
