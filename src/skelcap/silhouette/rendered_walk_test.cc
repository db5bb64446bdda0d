// The silhouette stage on a rendered frame of the standard walk (synth/: the
// MakeHuman body in the room with its floor shadow, illumination drift and
// sensor noise), against the exact masks rendered with it. Frame 76 is the
// worst frame of camera cam05 on walk frames 0-99 before the fixes below
// (docs/results/silhouette.md). The visual hull intersects the cones of all
// views, so a part missing in one view is missing from the hull: recall (the
// fraction of the true silhouette found) matters far more than precision.
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/core.hpp>

#include "skelcap/io/capture.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/silhouette/toy_scene.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

struct Scores {
  double min_recall = 1.0, min_iou = 1.0;
};

// Recall and IoU of every camera of `capture` (frame 0) computed with `options`.
Scores Score(Capture* capture, const CaptureSilhouetteOptions& options) {
  CaptureSilhouettes sil(capture, options);
  Scores s;
  for (int c = 0; c < capture->num_cameras(); ++c) {
    const SilhouetteResult r = sil.Get(0, c);
    const cv::Mat truth = capture->Mask(0, c);
    const double recall = static_cast<double>(cv::countNonZero(r.mask & truth)) /
                          std::max(1, cv::countNonZero(truth));
    const double iou = MaskIoU(r.mask, truth);
    s.min_recall = std::min(s.min_recall, recall);
    s.min_iou = std::min(s.min_iou, iou);
    std::printf("%s: recall %.4f, IoU %.4f\n", capture->cameras()[c].name.c_str(), recall, iou);
  }
  return s;
}

class RenderedWalkTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(SKELCAP_TEST_TMP_DIR) / "silhouette" / "rendered_walk");
    fs::remove_all(*dir_);
    SynthOptions o;
    o.actor.first_frame = 76;
    o.actor.num_frames = 1;
    // The capture volume of walk frames 0-99 (`skelcap synth --frames 100`),
    // so that the cameras, and what each sees behind the body, are the same.
    o.use_fixed_volume = true;
    o.fixed_volume.min_in_world = Vec3(-0.96, -0.92, -0.03);
    o.fixed_volume.max_in_world = Vec3(1.32, 0.99, 2.00);
    o.threads = 1;
    WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, *dir_);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* RenderedWalkTest::dir_ = nullptr;

CaptureSilhouetteOptions FromImages() {
  CaptureSilhouetteOptions o;
  o.use_masks = false;
  return o;
}

TEST_F(RenderedWalkTest, DefaultsFindNearlyAllOfTheBodyInEveryCamera) {
  Capture capture = Capture::Open(*dir_);
  const Scores s = Score(&capture, FromImages());
  // With the former 3x3 opening: 0.987 (cam05).
  EXPECT_GE(s.min_recall, 0.998);
  EXPECT_GE(s.min_iou, 0.97);
}

// A 3x3 opening erases fingers and the thin edges of the shoes (1-2 px wide);
// the component filter already removes isolated speckle.
TEST_F(RenderedWalkTest, NoOpeningKeepsThinParts) {
  Capture capture = Capture::Open(*dir_);
  CaptureSilhouetteOptions opened = FromImages();
  opened.silhouette.cleanup.open_radius_px = 1;
  const Scores with = Score(&capture, FromImages()), without = Score(&capture, opened);
  EXPECT_GT(with.min_recall, without.min_recall + 0.005);
}

}  // namespace
}  // namespace skelcap
