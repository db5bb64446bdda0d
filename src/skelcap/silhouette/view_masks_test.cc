#include "skelcap/silhouette/view_masks.h"

#include <gtest/gtest.h>

#include <string>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

std::vector<Camera> TwoCameras() {
  std::vector<Camera> cams(2);
  for (int c = 0; c < 2; ++c) {
    cams[c].name = "cam" + std::to_string(c);
    cams[c].width = 8;
    cams[c].height = 6;
  }
  return cams;
}

std::string Message(const std::vector<Camera>& cams, const std::vector<cv::Mat>& masks) {
  try {
    CheckViewMasks("Step", cams, &masks);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ViewMasksTest, AcceptsOneMaskPerCameraOfItsSize) {
  const std::vector<Camera> cams = TwoCameras();
  const std::vector<cv::Mat> masks(2, cv::Mat::zeros(6, 8, CV_8U));
  EXPECT_EQ(Message(cams, masks), "");
}

TEST(ViewMasksTest, NamesTheCountOrTheCameraThatIsWrong) {
  const std::vector<Camera> cams = TwoCameras();
  const std::string count = Message(cams, std::vector<cv::Mat>(1, cv::Mat::zeros(6, 8, CV_8U)));
  EXPECT_NE(count.find("Step: 1 masks for 2 cameras"), std::string::npos) << count;
  std::vector<cv::Mat> masks(2, cv::Mat::zeros(6, 8, CV_8U));
  masks[1] = cv::Mat::zeros(6, 7, CV_8U);
  const std::string size = Message(cams, masks);
  EXPECT_NE(size.find("Step: camera 'cam1': the mask is 7x6"), std::string::npos) << size;
  masks[1] = cv::Mat::zeros(6, 8, CV_32F);
  EXPECT_NE(Message(cams, masks).find("camera 'cam1'"), std::string::npos);
}

}  // namespace
}  // namespace skelcap
