#include "skelcap/viewer/overlay.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "skelcap/core/error.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

Camera TestCamera(double k1) {
  Camera c;
  c.name = "cam";
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 500.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.model = k1 == 0.0 ? DistortionModel::kNone : DistortionModel::kRadTan;
  c.dist[0] = k1;
  // Looking along +y from (0, -4, 1): camera x = world x, camera y = -world z.
  Mat3 R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  c.cam_from_world = Rigid3(R, -R * Vec3(0, -4, 1));
  return c;
}

JointPositions TestJoints() {
  JointPositions j;
  for (int i = 0; i < kNumJoints; ++i) j[i] = Vec3(-0.7 + 0.1 * i, 0.0, 0.4 + 0.08 * i);
  return j;
}

bool IsColour(const cv::Mat& img, const Vec2& px, const cv::Scalar& bgr) {
  const cv::Vec3b v = img.at<cv::Vec3b>(static_cast<int>(std::lround(px.y())),
                                        static_cast<int>(std::lround(px.x())));
  return v[0] == bgr[0] && v[1] == bgr[1] && v[2] == bgr[2];
}

TEST(DrawSkeletonTest, DrawsEachJointAtItsProjectedPixel) {
  const Camera cam = TestCamera(0.0);
  const JointPositions joints = TestJoints();
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(40, 40, 40));
  OverlayStyle style;
  EXPECT_EQ(DrawSkeleton(cam, joints, style.bone_bgr, style.joint_bgr, style, &img), kNumJoints);
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_TRUE(IsColour(img, cam.Project(joints[j]), style.joint_bgr)) << j;
  // The middle of a bone (l_upper_arm: l_shoulder -> l_elbow) has the bone colour.
  const Vec2 mid = cam.Project(0.5 * (joints[kLShoulder] + joints[kLElbow]));
  EXPECT_TRUE(IsColour(img, mid, style.bone_bgr));
  // A pixel far from the skeleton is untouched.
  EXPECT_TRUE(IsColour(img, Vec2(5, 470), cv::Scalar(40, 40, 40)));
}

TEST(DrawSkeletonTest, UsesTheLensDistortion) {
  const Camera cam = TestCamera(-0.35);  // strong barrel distortion
  JointPositions joints = TestJoints();
  joints[kRAnkle] = Vec3(1.9, 0.0, 2.2);  // near the corner: distortion moves it far
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(40, 40, 40));
  OverlayStyle style;
  DrawSkeleton(cam, joints, style.bone_bgr, style.joint_bgr, style, &img);
  const Vec2 distorted = cam.Project(joints[kRAnkle]);
  const Vec2 ideal = cam.ProjectIdeal(joints[kRAnkle]);
  ASSERT_GT((distorted - ideal).norm(), 20.0);
  EXPECT_TRUE(IsColour(img, distorted, style.joint_bgr));
  ASSERT_TRUE(ideal.x() >= 0 && ideal.x() < cam.width && ideal.y() >= 0 && ideal.y() < cam.height);
  EXPECT_FALSE(IsColour(img, ideal, style.joint_bgr));
}

TEST(DrawSkeletonTest, SkipsJointsBehindTheCamera) {
  const Camera cam = TestCamera(0.0);
  JointPositions joints = TestJoints();
  joints[kHead] = Vec3(0, -6, 1);  // behind the camera
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(40, 40, 40));
  OverlayStyle style;
  EXPECT_EQ(DrawSkeleton(cam, joints, style.bone_bgr, style.joint_bgr, style, &img),
            kNumJoints - 1);
}

// A 3-frame synthetic capture with masks only, tracked output = its truth.
class OverlayVideoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(SKELCAP_TEST_TMP_DIR) / "overlay_test");
    fs::remove_all(*dir_);
    WriteSyntheticCapture(synth_test::WalkMasks(3), SKELCAP_TEST_DATA_DIR, *dir_ / "capture");
    const Capture capture = Capture::Open(*dir_ / "capture");
    WriteJointTable(*dir_ / "track" / "joints3d.csv", capture.GroundTruth());
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* OverlayVideoTest::dir_ = nullptr;

TEST_F(OverlayVideoTest, WritesOneFramePerRowWithTheSkeletonDrawn) {
  const Capture capture = Capture::Open(*dir_ / "capture");
  const Camera& cam = capture.cameras()[1];
  OverlayOptions o;
  o.camera = cam.name;
  o.contour = true;
  o.label = false;
  o.png = *dir_ / "frame1.png";
  o.png_frame = 1;
  const fs::path video = *dir_ / "overlay.mp4";
  const OverlaySummary s = WriteOverlayVideo(*dir_ / "capture", *dir_ / "track", video, o);
  EXPECT_TRUE(s.written);
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(s.frames_with_pose, 3);
  EXPECT_EQ(s.background, "masks");
  EXPECT_FALSE(s.codec.empty());

  // The PNG of frame 1 is exact: every joint in view is white at its pixel.
  const cv::Mat png = cv::imread(o.png.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(png.cols, cam.width);
  ASSERT_EQ(png.rows, cam.height);
  const JointPositions& truth = *capture.GroundTruth().rows[1].joints;
  int in_view = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec2 px = cam.Project(truth[j]);
    if (px.x() < 0 || px.y() < 0 || px.x() > cam.width - 1 || px.y() > cam.height - 1) continue;
    ++in_view;
    EXPECT_TRUE(IsColour(png, px, o.style.joint_bgr)) << kJointNames[j];
  }
  EXPECT_GE(in_view, 10);
  // The contour colour is somewhere in the image.
  cv::Mat contour_px;
  cv::inRange(png, o.style.contour_bgr, o.style.contour_bgr, contour_px);
  EXPECT_GT(cv::countNonZero(contour_px), 100);

  // The video reads back with 3 frames of the camera's size, bright at the
  // pelvis (codec losses allowed).
  cv::VideoCapture in(video.string());
  ASSERT_TRUE(in.isOpened());
  int n = 0;
  cv::Mat f;
  while (in.read(f)) {
    ASSERT_EQ(f.cols, cam.width);
    const Vec2 px = cam.Project((*capture.GroundTruth().rows[n].joints)[kPelvis]);
    const cv::Vec3b v = f.at<cv::Vec3b>(static_cast<int>(std::lround(px.y())),
                                        static_cast<int>(std::lround(px.x())));
    EXPECT_GT(v[0] + v[1] + v[2], 3 * 180) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST_F(OverlayVideoTest, BadInputIsAClearError) {
  OverlayOptions o;
  o.camera = "no_such_camera";
  try {
    WriteOverlayVideo(*dir_ / "capture", *dir_ / "track", *dir_ / "x.mp4", o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no camera 'no_such_camera'"), std::string::npos)
        << e.what();
  }
  const Capture capture = Capture::Open(*dir_ / "capture");
  o.camera = capture.cameras()[0].name;
  fs::create_directories(*dir_ / "empty");
  try {
    WriteOverlayVideo(*dir_ / "capture", *dir_ / "empty", *dir_ / "x.mp4", o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("joints3d.csv"), std::string::npos) << e.what();
  }
  // A track of more frames than the capture has.
  JointTable t = capture.GroundTruth();
  t.rows.push_back({t.rows.back().frame + 1, t.rows.back().joints});
  WriteJointTable(*dir_ / "long" / "joints3d.csv", t);
  try {
    WriteOverlayVideo(*dir_ / "capture", *dir_ / "long", *dir_ / "x.mp4", o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame count mismatch"), std::string::npos) << e.what();
  }
  // A frame number the capture does not have.
  t.rows.pop_back();
  t.rows.back().frame += 1000;
  WriteJointTable(*dir_ / "shifted" / "joints3d.csv", t);
  try {
    WriteOverlayVideo(*dir_ / "capture", *dir_ / "shifted", *dir_ / "x.mp4", o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not a frame of the capture"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(*dir_ / "x.mp4"));
  o.fps = -1;
  EXPECT_THROW(WriteOverlayVideo(*dir_ / "capture", *dir_ / "track", *dir_ / "x.mp4", o), Error);
}

}  // namespace
}  // namespace skelcap
