#include "skelcap/io/capture.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/calibration.h"
#include "skelcap/io/joint_table.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

constexpr int kW = 32, kH = 24;

fs::path TmpDir(const std::string& name) { return test_util::FreshTmpDir("io_capture", name); }

std::vector<Camera> TwoCameras() {
  std::vector<Camera> cams(2);
  for (int c = 0; c < 2; ++c) {
    cams[c].name = c == 0 ? "c0" : "c1";
    cams[c].width = kW;
    cams[c].height = kH;
    cams[c].fx = cams[c].fy = 30.0;
    cams[c].cx = 15.5;
    cams[c].cy = 11.5;
    cams[c].cam_from_world = Rigid3(Mat3::Identity(), Vec3(0.1 * c, 0.0, 3.0));
  }
  return cams;
}

// A colour frame whose pixels encode camera, frame and position (PNG keeps it exact).
cv::Mat Pattern(int cam, int frame, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(frame * 20, cam * 100, x + y);
  return m;
}

cv::Mat MaskPattern(int frame, int w = kW, int h = kH) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(frame, 2, 10, 12), cv::Scalar(200), cv::FILLED);  // 200: not 255
  m.at<uchar>(0, 0) = 127;  // just below the threshold
  return m;
}

std::string Num(int f) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%06d", f);
  return buf;
}

void WriteImage(const fs::path& p, const cv::Mat& m) {
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), m)) << p;
}

// Writes an MJPG video of uniform frames with grey level 20 + 30 f.
void WriteVideo(const fs::path& p, int frames, int w = kW, int h = kH) {
  WriteFileAtomicWith(p, [&](const fs::path& tmp) {
    cv::VideoWriter writer(tmp.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                           cv::Size(w, h));
    ASSERT_TRUE(writer.isOpened()) << tmp;
    for (int f = 0; f < frames; ++f)
      writer.write(cv::Mat(h, w, CV_8UC3, cv::Scalar::all(20 + 30 * f)));
  });
}

// images/ + mask/ + background/ + gt/ capture with frame numbers `frames`.
fs::path ImageCapture(const std::string& name, const std::vector<int>& frames) {
  const fs::path dir = TmpDir(name);
  WriteEasyMocap(dir, TwoCameras());
  for (int c = 0; c < 2; ++c) {
    const char* cam = c == 0 ? "c0" : "c1";
    for (int f : frames) {
      WriteImage(dir / "images" / cam / (Num(f) + ".png"), Pattern(c, f));
      WriteImage(dir / "mask" / cam / (Num(f) + ".png"), MaskPattern(f));
    }
  }
  WriteImage(dir / "background" / "c0.png", Pattern(0, 0));
  JointTable gt;
  for (int f : frames) {
    JointPositions p;
    for (int j = 0; j < kNumJoints; ++j) p[j] = Vec3(j, f, 1.0);
    gt.rows.push_back({f, p});
  }
  WriteJointTable(dir / "gt" / "joints3d.csv", gt);
  return dir;
}

fs::path VideoCapture(const std::string& name, int frames0, int frames1) {
  const fs::path dir = TmpDir(name);
  WriteCalibToml(dir / "Calib.toml", TwoCameras());
  WriteVideo(dir / "videos" / "c0.avi", frames0);
  WriteVideo(dir / "videos" / "c1.avi", frames1);
  WriteVideo(dir / "background" / "c1.avi", 7);
  return dir;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Capture, ImagesMasksBackgroundAndTruth) {
  const fs::path dir = ImageCapture("images", {5, 7, 9});
  Capture cap = Capture::Open(dir);
  ASSERT_EQ(cap.num_cameras(), 2);
  EXPECT_EQ(cap.cameras()[1].name, "c1");
  EXPECT_EQ(cap.CameraIndex("c1"), 1);
  EXPECT_EQ(cap.CameraIndex("nope"), -1);
  ASSERT_EQ(cap.num_frames(), 3);
  EXPECT_EQ(cap.FrameNumber(1), 7);
  EXPECT_EQ(cap.FrameIndex(9), 2);
  EXPECT_EQ(cap.FrameIndex(6), -1);
  EXPECT_EQ(cap.frame_source(), FrameSource::kImages);
  EXPECT_TRUE(cap.has_images());
  EXPECT_FALSE(cap.has_videos());
  EXPECT_TRUE(cap.has_masks());
  EXPECT_TRUE(cap.has_background(0));
  EXPECT_FALSE(cap.has_background(1));
  EXPECT_TRUE(cap.has_gt());
  EXPECT_EQ(cap.summary().calibration, CalibrationFormat::kEasyMocap);
  EXPECT_TRUE(Contains(cap.summary().Report(), "3 frames (images)")) << cap.summary().Report();

  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < 2; ++c) {
      const cv::Mat img = cap.Image(f, c);
      ASSERT_EQ(img.type(), CV_8UC3);
      EXPECT_EQ(cv::norm(img, Pattern(c, cap.FrameNumber(f)), cv::NORM_INF), 0.0);
      const cv::Mat mask = cap.Mask(f, c);
      ASSERT_EQ(mask.type(), CV_8UC1);
      cv::Mat expected;
      cv::threshold(MaskPattern(cap.FrameNumber(f)), expected, 127, 255, cv::THRESH_BINARY);
      EXPECT_EQ(cv::norm(mask, expected, cv::NORM_INF), 0.0);
      EXPECT_EQ(mask.at<uchar>(0, 0), 0);
      EXPECT_EQ(mask.at<uchar>(5, cap.FrameNumber(f) + 1), 255);
    }
  }
  ASSERT_EQ(cap.NumBackgroundFrames(0), 1);
  const std::vector<cv::Mat> bg = cap.Background(0);
  ASSERT_EQ(bg.size(), 1u);
  EXPECT_EQ(cv::norm(bg[0], Pattern(0, 0), cv::NORM_INF), 0.0);
  EXPECT_TRUE(cap.Background(1).empty());
  ASSERT_EQ(cap.GroundTruth().rows.size(), 3u);
  EXPECT_EQ(cap.GroundTruth().rows[2].frame, 9);
  EXPECT_EQ(cap.ImagePath(0, 1), dir / "images" / "c1" / "000005.png");
  EXPECT_EQ(cap.MaskPath(2, 0), dir / "mask" / "c0" / "000009.png");
}

TEST(Capture, VideosDecodeInAnyOrder) {
  const fs::path dir = VideoCapture("videos", 5, 5);
  Capture cap = Capture::Open(dir);
  EXPECT_EQ(cap.summary().calibration, CalibrationFormat::kCalibToml);
  ASSERT_EQ(cap.num_frames(), 5);
  EXPECT_TRUE(cap.has_videos());
  EXPECT_FALSE(cap.has_masks());
  EXPECT_FALSE(cap.has_gt());
  EXPECT_EQ(cap.FrameNumber(3), 3);
  // Forward, backward (reopens), skipping ahead (grabs), and the other camera.
  for (const auto& [f, c] :
       std::vector<std::pair<int, int>>{{0, 0}, {1, 0}, {4, 0}, {2, 0}, {3, 1}, {0, 1}, {4, 1}}) {
    const cv::Mat img = cap.Image(f, c);
    ASSERT_EQ(img.size(), cv::Size(kW, kH));
    ASSERT_EQ(img.type(), CV_8UC3);
    EXPECT_NEAR(cv::mean(img)[0], 20 + 30 * f, 4.0) << "frame " << f << " camera " << c;
  }
  // Background video: all frames, or an evenly spaced subset.
  EXPECT_EQ(cap.NumBackgroundFrames(1), 7);
  EXPECT_EQ(cap.Background(1).size(), 7u);
  const std::vector<cv::Mat> three = cap.Background(1, 3);
  ASSERT_EQ(three.size(), 3u);
  EXPECT_NEAR(cv::mean(three[0])[0], 20, 4.0);        // frame 0
  EXPECT_NEAR(cv::mean(three[1])[0], 20 + 60, 4.0);   // frame 2 = 1*7/3
  EXPECT_NEAR(cv::mean(three[2])[0], 20 + 120, 4.0);  // frame 4 = 2*7/3
  EXPECT_EQ(cap.NumBackgroundFrames(0), 0);
}

TEST(Capture, MissingImageFramesAreListedPerCamera) {
  const fs::path dir = ImageCapture("missing", {0, 1, 2, 3, 4});
  fs::remove(dir / "images" / "c1" / "000001.png");
  fs::remove(dir / "images" / "c1" / "000002.png");
  fs::remove(dir / "images" / "c1" / "000004.png");
  const std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "camera 'c1' lacks 3 of 5 frames")) << m;
  EXPECT_TRUE(Contains(m, "1-2, 4")) << m;
  EXPECT_TRUE(Contains(m, (dir / "images" / "c1").string())) << m;
  EXPECT_FALSE(Contains(m, "'c0'")) << m;
}

TEST(Capture, MissingCameraFolderAndMasks) {
  fs::path dir = ImageCapture("missing_cam", {0, 1});
  fs::remove_all(dir / "images" / "c0");
  std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "camera 'c0' lacks all 2 of 2 frames")) << m;
  dir = ImageCapture("missing_mask", {0, 1});
  fs::remove(dir / "mask" / "c0" / "000001.png");
  m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "same mask frames")) << m;
  EXPECT_TRUE(Contains(m, "camera 'c0' lacks 1 of 2 frames")) << m;
}

TEST(Capture, ImageSizeMustMatchCalibration) {
  // First frame: detected at Open().
  fs::path dir = ImageCapture("size_first", {0, 1});
  WriteImage(dir / "images" / "c1" / "000000.png", Pattern(1, 0, kW + 1, kH));
  std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "camera 'c1', frame 0")) << m;
  EXPECT_TRUE(Contains(m, "000000.png")) << m;
  EXPECT_TRUE(Contains(m, "33x24")) << m;
  // A later frame: detected when read, or at Open() with check_all_sizes.
  dir = ImageCapture("size_later", {0, 1});
  WriteImage(dir / "mask" / "c0" / "000001.png", MaskPattern(1, kW, kH - 2));
  Capture cap = Capture::Open(dir);
  EXPECT_NO_THROW(cap.Mask(0, 0));
  m = ErrorOf([&] { cap.Mask(1, 0); });
  EXPECT_TRUE(Contains(m, "camera 'c0', frame 1")) << m;
  EXPECT_TRUE(Contains(m, (dir / "mask" / "c0" / "000001.png").string())) << m;
  CaptureOptions all;
  all.check_all_sizes = true;
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir, all); }), "frame 1"));
}

TEST(Capture, VideoSizeMustMatchCalibration) {
  const fs::path dir = VideoCapture("video_size", 3, 3);
  WriteVideo(dir / "videos" / "c1.avi", 3, kW + 8, kH);
  const std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "camera 'c1'")) << m;
  EXPECT_TRUE(Contains(m, "c1.avi")) << m;
  EXPECT_TRUE(Contains(m, "40x24")) << m;
}

TEST(Capture, VideosOfDifferentLengths) {
  const fs::path dir = VideoCapture("lengths", 5, 3);
  const std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "c0.avi: 5, c1.avi: 3")) << m;
  EXPECT_TRUE(Contains(m, "frames 3-4")) << m;
  CaptureOptions opt;
  opt.truncate_videos_to_shortest = true;
  Capture cap = Capture::Open(dir, opt);
  EXPECT_EQ(cap.num_frames(), 3);
  ASSERT_EQ(cap.summary().notes.size(), 1u);
  EXPECT_TRUE(Contains(cap.summary().notes[0], "using the first 3")) << cap.summary().notes[0];
}

TEST(Capture, MasksOnlyAndCalibrationOnly) {
  fs::path dir = ImageCapture("masks_only", {2, 3});
  fs::remove_all(dir / "images");
  Capture cap = Capture::Open(dir);
  EXPECT_EQ(cap.frame_source(), FrameSource::kMasksOnly);
  EXPECT_FALSE(cap.has_images());
  EXPECT_EQ(cap.num_frames(), 2);
  EXPECT_EQ(cap.FrameNumber(0), 2);
  EXPECT_TRUE(Contains(ErrorOf([&] { cap.Image(0, 0); }), "no images or videos"));

  dir = TmpDir("calib_only");
  WriteEasyMocap(dir, TwoCameras());
  Capture empty = Capture::Open(dir);
  EXPECT_EQ(empty.num_frames(), 0);
  EXPECT_EQ(empty.frame_source(), FrameSource::kNone);
  EXPECT_FALSE(empty.has_masks() || empty.has_gt() || empty.has_any_background());
}

TEST(Capture, BadLayouts) {
  const fs::path none = TmpDir("no_calib");
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(none); }), "no calibration"));
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(none / "nope"); }), "not found"));

  // A camera without a video.
  fs::path dir = VideoCapture("no_video", 3, 3);
  fs::remove(dir / "videos" / "c1.avi");
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir); }), "camera 'c1' has no video"));

  // Two frames with the same number, and two backgrounds for one camera.
  dir = ImageCapture("dup", {0, 1});
  WriteImage(dir / "images" / "c0" / "1.png", Pattern(0, 1));
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir); }), "frame 1 appears twice"));
  fs::remove(dir / "images" / "c0" / "1.png");
  WriteImage(dir / "background" / "c0.jpg", Pattern(0, 0));
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir); }), "two backgrounds"));
  fs::remove(dir / "background" / "c0.jpg");

  // Out-of-range indices, an unreadable image and a broken ground-truth file.
  Capture cap = Capture::Open(dir);
  EXPECT_TRUE(Contains(ErrorOf([&] { cap.Image(2, 0); }), "frame index 2 out of range"));
  EXPECT_TRUE(Contains(ErrorOf([&] { cap.Image(0, 2); }), "camera index 2 out of range"));
  std::ofstream(dir / "images" / "c1" / "000001.png") << "not a png";
  EXPECT_TRUE(Contains(ErrorOf([&] { cap.Image(1, 1); }), "cannot read the image"));
  std::ofstream(dir / "gt" / "joints3d.csv") << "frame\n";
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir); }), "joints3d.csv:1"));
}

TEST(Capture, TomlCalibrationJpegAndGreyImagesUnnumberedFiles) {
  const fs::path dir = TmpDir("mixed");
  WriteCalibToml(dir / "Calib.toml", TwoCameras());
  for (int f = 0; f < 2; ++f) {
    WriteImage(dir / "images" / "c0" / (Num(f) + ".jpg"), Pattern(0, f));
    WriteImage(dir / "images" / "c1" / (Num(f) + ".png"), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(77)));
  }
  // Files that are not frames are ignored.
  std::ofstream(dir / "images" / "c0" / "notes.txt") << "x";
  WriteImage(dir / "images" / "c0" / "thumb.png", Pattern(0, 0));
  WriteImage(dir / "images" / "c1" / ".000005.png", Pattern(0, 0));
  Capture cap = Capture::Open(dir);
  EXPECT_EQ(cap.summary().calibration, CalibrationFormat::kCalibToml);
  ASSERT_EQ(cap.num_frames(), 2);
  const cv::Mat jpg = cap.Image(1, 0);
  EXPECT_EQ(jpg.type(), CV_8UC3);
  EXPECT_NEAR(cv::mean(jpg)[0], 20.0, 3.0);  // lossy, close to the written 20
  const cv::Mat grey = cap.Image(0, 1);
  ASSERT_EQ(grey.type(), CV_8UC3);  // converted to BGR
  EXPECT_EQ(grey.at<cv::Vec3b>(3, 4), cv::Vec3b(77, 77, 77));
  EXPECT_FALSE(cap.has_masks());
  EXPECT_TRUE(Contains(ErrorOf([&] { cap.Mask(0, 0); }), "no masks"));
}

TEST(Capture, ExtraFoldersAreNotedNotFatal) {
  const fs::path dir = ImageCapture("extra", {0});
  WriteImage(dir / "images" / "c9" / "000000.png", Pattern(0, 0));
  WriteVideo(dir / "videos" / "c0.avi", 1);
  Capture cap = Capture::Open(dir);
  ASSERT_EQ(cap.summary().notes.size(), 2u);
  EXPECT_TRUE(Contains(cap.summary().notes[0], "c9")) << cap.summary().notes[0];
  EXPECT_TRUE(Contains(cap.summary().notes[1], "images/")) << cap.summary().notes[1];
  EXPECT_EQ(cap.frame_source(), FrameSource::kImages);
}

}  // namespace
}  // namespace skelcap

namespace skelcap {
namespace {

// Bad-input table (docs/ROBUSTNESS.md): files cut short or overwritten.
TEST(CaptureBadInput, TruncatedJpegAndPngAreErrorsNamingCameraFrameFile) {
  const fs::path dir = ImageCapture("truncated", {0, 1});
  // A JPEG cut in half decodes "successfully" with grey rows in libjpeg:
  // the missing end-of-image marker is caught.
  cv::Mat big(240, 320, CV_8UC3);
  cv::randu(big, 0, 255);
  const fs::path jpg = dir / "truncated.jpg";
  ASSERT_TRUE(cv::imwrite(jpg.string(), big));
  const auto jpg_size = fs::file_size(jpg);
  fs::resize_file(jpg, jpg_size / 2);
  ASSERT_FALSE(cv::imread(jpg.string()).empty()) << "libjpeg no longer fills truncated files";
  fs::remove(dir / "images" / "c1" / "000001.png");
  cv::Mat small = Pattern(1, 1);
  ASSERT_TRUE(cv::imwrite((dir / "images" / "c1" / "000001.jpg").string(), small));
  {
    Capture cap = Capture::Open(dir);
    EXPECT_FALSE(cap.Image(1, 1).empty());  // the whole JPEG reads
  }
  const fs::path cut = dir / "images" / "c1" / "000001.jpg";
  fs::resize_file(cut, fs::file_size(cut) - 2);
  Capture cap = Capture::Open(dir);
  std::string m = ErrorOf([&] { cap.Image(1, 1); });
  EXPECT_TRUE(Contains(m, cut.string())) << m;
  EXPECT_TRUE(Contains(m, "camera 'c1', frame 1: cannot read the image: the JPEG is truncated"))
      << m;
  // A PNG mask cut short.
  const fs::path mask = dir / "mask" / "c0" / "000001.png";
  fs::resize_file(mask, fs::file_size(mask) / 2);
  m = ErrorOf([&] { cap.Mask(1, 0); });
  EXPECT_TRUE(Contains(m, mask.string())) << m;
  EXPECT_TRUE(Contains(m, "camera 'c0', frame 1: cannot read the image")) << m;
}

TEST(CaptureBadInput, CorruptOrTruncatedVideo) {
  fs::path dir = VideoCapture("corrupt_video", 6, 6);
  {
    std::ofstream out(dir / "videos" / "c1.avi", std::ios::binary | std::ios::trunc);
    out << std::string(4096, 'x');
  }
  std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "c1.avi")) << m;
  EXPECT_TRUE(Contains(m, "camera 'c1': cannot open the video")) << m;

  dir = VideoCapture("truncated_video", 6, 6);
  const fs::path v = dir / "videos" / "c0.avi";
  fs::resize_file(v, fs::file_size(v) / 2);
  m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "c0.avi")) << m;
  EXPECT_TRUE(Contains(m, "differ in length") || Contains(m, "cannot open the video")) << m;
}

TEST(CaptureBadInput, TwoCamerasAtTheSamePlace) {
  const fs::path dir = TmpDir("same_centre");
  std::vector<Camera> cams = TwoCameras();
  cams[1].cam_from_world = cams[0].cam_from_world;
  // Same centre, another orientation: still one viewpoint.
  cams[1].cam_from_world.rotation = Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  cams[1].cam_from_world.translation = cams[1].cam_from_world.rotation * cams[0].Centre() * -1.0;
  WriteEasyMocap(dir, cams);
  const std::string m = ErrorOf([&] { Capture::Open(dir); });
  EXPECT_TRUE(Contains(m, "cameras 'c0' and 'c1' have their centres")) << m;
  CaptureOptions o;
  o.min_camera_distance_m = 0.0;
  EXPECT_EQ(Capture::Open(dir, o).num_cameras(), 2);
  o.min_camera_distance_m = -1.0;
  EXPECT_TRUE(Contains(ErrorOf([&] { Capture::Open(dir, o); }), "min_camera_distance_m"));
}

}  // namespace
}  // namespace skelcap
