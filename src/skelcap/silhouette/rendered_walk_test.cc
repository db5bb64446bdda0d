// The silhouette stage on a rendered frame of the standard walk (synth/: the
// MakeHuman body in the room with its floor shadow, illumination drift and
// sensor noise), against the exact masks rendered with it. Frame 76 is the
// worst frame of camera cam05 on walk frames 0-99 before the fixes below
// (docs/results/silhouette.md). The visual hull intersects the cones of all
// views, so a part missing in one view is missing from the hull; and pixels
// added between two limbs keep the hull from carving them apart: both recall
// and precision matter (closing 1 -> 0 took the walk tracked from colour
// images from 52.9 to 34.9 mm; docs/results/silhouette.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <utility>

#include <opencv2/core.hpp>

#include "skelcap/io/capture.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/silhouette/toy_scene.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

struct Scores {
  double min_recall = 1.0, min_precision = 1.0, min_iou = 1.0;
};

// Recall and IoU of every camera of `capture` (frame 0) computed with `options`.
Scores Score(Capture* capture, const CaptureSilhouetteOptions& options) {
  CaptureSilhouettes sil(capture, options);
  Scores s;
  for (int c = 0; c < capture->num_cameras(); ++c) {
    const SilhouetteResult r = sil.Get(0, c);
    const cv::Mat truth = capture->Mask(0, c);
    const double found = cv::countNonZero(r.mask & truth);
    const double recall = found / std::max(1, cv::countNonZero(truth));
    const double precision = found / std::max(1, cv::countNonZero(r.mask));
    const double iou = MaskIoU(r.mask, truth);
    s.min_recall = std::min(s.min_recall, recall);
    s.min_precision = std::min(s.min_precision, precision);
    s.min_iou = std::min(s.min_iou, iou);
    std::printf("%s: recall %.4f, precision %.4f, IoU %.4f\n", capture->cameras()[c].name.c_str(), recall,
                precision, iou);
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

// Scores with the defaults, and with the defaults after `change` to the clean-up.
std::pair<Scores, Scores> DefaultsAndChanged(Capture* capture, void (*change)(CleanupOptions*)) {
  CaptureSilhouetteOptions changed = FromImages();
  change(&changed.silhouette.cleanup);
  return {Score(capture, FromImages()), Score(capture, changed)};
}

TEST_F(RenderedWalkTest, DefaultsFindNearlyAllOfTheBodyInEveryCamera) {
  Capture capture = Capture::Open(*dir_);
  const Scores s = Score(&capture, FromImages());
  // With the former 3x3 opening: 0.987 (cam05). Without the former 3x3
  // closing cam00 and cam05 lose ~0.9 % (speckle at the shaded face's edge),
  // which the tracking does not feel (see the header comment).
  EXPECT_GE(s.min_recall, 0.99);
  EXPECT_GE(s.min_precision, 0.997);  // with the former 3x3 closing: 0.9915 (cam05)
  EXPECT_GE(s.min_iou, 0.985);
}

// A 3x3 closing fills the gaps between limbs and the concave corners of the
// outline: min precision 0.9976 -> 0.9915, min IoU 0.9950 -> 0.9911 here (on
// the bench's render of the same frame, cam00: 2.7 % extra pixels).
TEST_F(RenderedWalkTest, NoClosingAddsNothingBetweenLimbs) {
  Capture capture = Capture::Open(*dir_);
  const auto [defaults, with_closing] =
      DefaultsAndChanged(&capture, [](CleanupOptions* c) { c->close_radius_px = 1; });
  EXPECT_GT(defaults.min_precision, with_closing.min_precision + 0.004);
  EXPECT_GT(defaults.min_iou, with_closing.min_iou + 0.002);
}

// A 3x3 opening erases fingers and the thin edges of the shoes (1-2 px wide);
// the component filter already removes isolated speckle.
TEST_F(RenderedWalkTest, NoOpeningKeepsThinParts) {
  Capture capture = Capture::Open(*dir_);
  const auto [defaults, with_opening] =
      DefaultsAndChanged(&capture, [](CleanupOptions* c) { c->open_radius_px = 1; });
  EXPECT_GT(defaults.min_recall, with_opening.min_recall + 0.005);
}

}  // namespace
}  // namespace skelcap
