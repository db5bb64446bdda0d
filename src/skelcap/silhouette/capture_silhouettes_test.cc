#include "skelcap/silhouette/capture_silhouettes.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/io/calibration.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 260, kHeight = 200, kFrames = 7;

// A capture folder of toy scenes: two cameras, kFrames frames in which the
// figure walks across the image; optional plates and masks.
struct ToyCapture {
  fs::path dir;
  std::vector<std::vector<cv::Mat>> truth;  // [cam][frame]
};

ToyCapture WriteToyCapture(const std::string& name, bool plates, bool masks,
                           double figure_scale = 1.0) {
  ToyCapture tc;
  tc.dir = fs::path(SKELCAP_TEST_TMP_DIR) / "silhouette" / name;
  fs::remove_all(tc.dir);
  fs::create_directories(tc.dir);
  std::vector<Camera> cams(2);
  for (int c = 0; c < 2; ++c) {
    Camera& cam = cams[c];
    cam.name = "cam" + std::to_string(c);
    cam.width = kWidth;
    cam.height = kHeight;
    cam.fx = cam.fy = 200;
    cam.cx = kWidth / 2.0;
    cam.cy = kHeight / 2.0;
    cam.cam_from_world = Rigid3(Mat3::Identity(), Vec3(0.1 * c, 0, 3));
  }
  WriteEasyMocap(tc.dir, cams);
  tc.truth.resize(2);
  for (int c = 0; c < 2; ++c) {
    for (int f = 0; f < kFrames; ++f) {
      ToySceneOptions o;
      o.width = kWidth;
      o.height = kHeight;
      o.seed = 10 + c;  // the same background for every frame of a camera
      o.plate_frames = 1;
      o.figure_centre = cv::Point2d(0.2 + 0.1 * f, 0.5);
      o.gain = 1.0 + 0.02 * f;
      o.figure_scale = figure_scale;
      const ToyScene s = MakeToyScene(o);
      char file[32];
      std::snprintf(file, sizeof(file), "%06d.png", f);
      fs::create_directories(tc.dir / "images" / cams[c].name);
      cv::imwrite((tc.dir / "images" / cams[c].name / file).string(), s.image);
      if (masks) {
        fs::create_directories(tc.dir / "mask" / cams[c].name);
        cv::imwrite((tc.dir / "mask" / cams[c].name / file).string(), s.mask);
      }
      if (plates && f == 0) {
        fs::create_directories(tc.dir / "background");
        cv::imwrite((tc.dir / "background" / (cams[c].name + ".png")).string(), s.plates[0]);
      }
      tc.truth[c].push_back(s.mask);
    }
  }
  return tc;
}

TEST(CaptureSilhouettesTest, ComputesFromPlatesAndImages) {
  const ToyCapture tc = WriteToyCapture("plates", true, false);
  Capture capture = Capture::Open(tc.dir);
  CaptureSilhouettes sil(&capture, {});
  EXPECT_FALSE(sil.reads_masks());
  SilhouetteResult r;
  for (int f = 0; f < kFrames; ++f) {
    for (int c = 0; c < 2; ++c) {
      sil.Get(f, c, &r);
      ASSERT_EQ(r.status, SilhouetteStatus::kOk) << r.message;
      EXPECT_FALSE(r.from_mask_file);
      EXPECT_GE(MaskIoU(r.mask, tc.truth[c][f]), 0.95) << "cam " << c << " frame " << f;
    }
  }
  EXPECT_EQ(sil.background_source(0), "plate image");
  EXPECT_TRUE(sil.warnings().empty());
  EXPECT_THROW(sil.Get(kFrames, 0), Error);
  EXPECT_THROW(sil.Get(0, 2), Error);
}

TEST(CaptureSilhouettesTest, ReadsMasksWhenPresentUnlessAskedToCompute) {
  const ToyCapture tc = WriteToyCapture("masks", true, true);
  Capture capture = Capture::Open(tc.dir);
  CaptureSilhouettes read(&capture, {});
  EXPECT_TRUE(read.reads_masks());
  const SilhouetteResult r = read.Get(3, 1);
  EXPECT_TRUE(r.from_mask_file);
  EXPECT_EQ(MaskIoU(r.mask, tc.truth[1][3]), 1.0);
  EXPECT_NE(r.message.find("camera 'cam1', frame 3"), std::string::npos) << r.message;
  EXPECT_THROW(read.Extractor(0), Error);

  CaptureSilhouetteOptions o;
  o.use_masks = false;
  CaptureSilhouettes computed(&capture, o);
  EXPECT_FALSE(computed.reads_masks());
  const SilhouetteResult c = computed.Get(3, 1);
  EXPECT_FALSE(c.from_mask_file);
  EXPECT_GE(MaskIoU(c.mask, tc.truth[1][3]), 0.95);
}

TEST(CaptureSilhouettesTest, CameraWithoutPlateFallsBackToTheMedianWithAWarning) {
  // A smaller figure, so that it covers every pixel in at most 3 of the 7
  // frames: the median is then the empty scene.
  const ToyCapture tc = WriteToyCapture("noplate", false, false, 0.6);
  Capture capture = Capture::Open(tc.dir);
  CaptureSilhouetteOptions o;
  o.median_frames = kFrames;
  CaptureSilhouettes sil(&capture, o);
  const SilhouetteResult r = sil.Get(1, 0);
  ASSERT_EQ(r.status, SilhouetteStatus::kOk) << r.message;
  // Close to the result with the true plate (the toy background has blotches
  // of the trousers' colour, which neither sees through; the median of frames
  // with a drifting gain is a slightly different model, hence the margin).
  const ToyCapture with_plate = WriteToyCapture("noplate_ref", true, false, 0.6);
  Capture ref_capture = Capture::Open(with_plate.dir);
  CaptureSilhouettes ref(&ref_capture, o);
  const SilhouetteResult rr = ref.Get(1, 0);
  EXPECT_GE(MaskIoU(r.mask, rr.mask), 0.85);
  EXPECT_GE(MaskIoU(r.mask, tc.truth[0][1]), 0.8);
  ASSERT_EQ(sil.warnings().size(), 1u);
  EXPECT_NE(sil.warnings()[0].find("cam0"), std::string::npos) << sil.warnings()[0];
  EXPECT_EQ(sil.background_source(0), "median of 7 frames");
}

TEST(CaptureSilhouettesTest, BadImagesThrowNamingCameraFrameAndFile) {
  const ToyCapture tc = WriteToyCapture("bad", true, false);
  // Frame 2 of cam1 has the wrong size, frame 4 of cam0 is not an image.
  cv::Mat small(kHeight / 2, kWidth / 2, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::imwrite((tc.dir / "images" / "cam1" / "000002.png").string(), small);
  std::ofstream((tc.dir / "images" / "cam0" / "000004.png").string()) << "not a png";
  Capture capture = Capture::Open(tc.dir);
  CaptureSilhouettes sil(&capture, {});
  EXPECT_NO_THROW(sil.Get(1, 1));
  for (auto [f, c, file] : {std::tuple{2, 1, "000002.png"}, std::tuple{4, 0, "000004.png"}}) {
    try {
      sil.Get(f, c);
      FAIL() << "no exception for frame " << f;
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cam" + std::to_string(c)), std::string::npos) << what;
      EXPECT_NE(what.find(file), std::string::npos) << what;
    }
  }
}

TEST(CaptureSilhouettesTest, OptionsAreChecked) {
  const ToyCapture tc = WriteToyCapture("options", true, false);
  Capture capture = Capture::Open(tc.dir);
  CaptureSilhouetteOptions o;
  o.median_frames = 1;
  EXPECT_THROW(CaptureSilhouettes(&capture, o), Error);
  o = {};
  o.silhouette.simplify_tolerance_px = -1;
  EXPECT_THROW(CaptureSilhouettes(&capture, o), Error);
}

}  // namespace
}  // namespace skelcap
