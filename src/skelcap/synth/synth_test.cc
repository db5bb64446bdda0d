#include "skelcap/synth/synth.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"
#include "skelcap/io/calibration.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/synth/test_meshes.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

fs::path TmpDir(const std::string& name) { return test_util::FreshTmpDir("synth", name); }

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A small, fast capture: 4 frames of the capsule walker, 3 cameras at half
// the paper's resolution.
SynthOptions SmallOptions() {
  SynthOptions o;
  o.rig.num_cameras = 3;
  o.rig.width = 390;
  o.rig.height = 290;
  o.seed = 5;
  return o;
}

CapsuleWalker SmallWalker(int frames = 4) {
  CapsuleWalkerOptions w;
  w.num_frames = frames;
  return CapsuleWalker(w);
}

TEST(SynthTest, WritesTheCaptureLayout) {
  const fs::path out = TmpDir("layout");
  const CapsuleWalker walker = SmallWalker();
  const SynthSummary s = WriteSyntheticCapture(walker, SmallOptions(), out);
  EXPECT_EQ(s.status, SynthStatus::kSuccess);
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.cameras, 3);
  EXPECT_EQ(s.images_written, 12);
  EXPECT_EQ(s.masks_written, 12);
  EXPECT_EQ(s.masks_touching_border, 0);
  EXPECT_EQ(s.masks_empty, 0);
  EXPECT_GT(s.foreground_pixels, 0);
  EXPECT_FALSE(s.Report().empty());
  EXPECT_TRUE(fs::exists(out / "intri.yml"));
  EXPECT_TRUE(fs::exists(out / "extri.yml"));
  EXPECT_FALSE(fs::exists(out / "gt" / "calibration"));
  for (const std::string cam : {"cam00", "cam01", "cam02"}) {
    const cv::Mat bg =
        cv::imread((out / "background" / (cam + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(bg.empty()) << cam;
    EXPECT_EQ(bg.type(), CV_8UC3);
    for (int f = 0; f < 4; ++f) {
      char name[16];
      std::snprintf(name, sizeof(name), "%06d.png", f);
      const cv::Mat m = cv::imread((out / "mask" / cam / name).string(), cv::IMREAD_UNCHANGED);
      const cv::Mat im = cv::imread((out / "images" / cam / name).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(m.type(), CV_8UC1) << cam << " " << name;
      ASSERT_EQ(im.type(), CV_8UC3) << cam << " " << name;
      EXPECT_EQ(m.cols, 390);
      EXPECT_EQ(m.rows, 290);
      EXPECT_EQ(cv::countNonZero((m != 0) & (m != 255)), 0) << "masks are 0/255";
    }
  }
  // No temporary files left behind.
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().rfind(".", 0), std::string::npos) << e.path();
  }
}

TEST(SynthTest, CalibrationAndTruthReadBack) {
  const fs::path out = TmpDir("truth");
  const CapsuleWalker walker = SmallWalker();
  SynthOptions o = SmallOptions();
  o.write_images = false;
  o.write_background = false;
  const SynthSummary s = WriteSyntheticCapture(walker, o, out);
  const std::vector<Camera> expected = MakeCameraRing(o.rig, s.volume);
  const std::vector<Camera> got = ReadCalibration(out);
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].name, expected[i].name);
    EXPECT_EQ(got[i].width, expected[i].width);
    EXPECT_NEAR(got[i].fx, expected[i].fx, 1e-9);
    EXPECT_NEAR(got[i].cx, expected[i].cx, 1e-9);
    EXPECT_LT((got[i].cam_from_world.rotation - expected[i].cam_from_world.rotation).norm(), 1e-12);
    EXPECT_LT((got[i].Centre() - expected[i].Centre()).norm(), 1e-9);
  }
  const JointTable table = ReadJointTable(out / "gt" / "joints3d.csv");
  ASSERT_EQ(table.rows.size(), 4u);
  for (int f = 0; f < 4; ++f) {
    std::vector<Vec3> v;
    JointPositions j;
    walker.Pose(f, &v, &j);
    ASSERT_TRUE(table.rows[f].joints.has_value());
    EXPECT_EQ(table.rows[f].frame, f);
    for (int k = 0; k < kNumJoints; ++k) EXPECT_EQ((*table.rows[f].joints)[k], j[k]);
  }
  std::ifstream in(out / "gt" / "body.json");
  const nlohmann::json body = nlohmann::json::parse(in);
  EXPECT_EQ(body["format"], kBodyJsonFormat);
  EXPECT_EQ(body["version"], kBodyJsonVersion);
  EXPECT_DOUBLE_EQ(body["height_m"].get<double>(), 1.75);
  const BodyDimensions d = walker.Dimensions();
  for (size_t i = 0; i < kModelSegmentNames.size(); ++i) {
    EXPECT_DOUBLE_EQ(body["segment_length_m"][kModelSegmentNames[i]].get<double>(),
                     d.segment_length_m[i]);
  }
}

// Every truth joint lies inside the body, so it projects inside every exact
// mask.
void ExpectJointsInsideMasks(const fs::path& out, const MeshSequence& body, int frames) {
  const std::vector<Camera> cams = ReadCalibration(out);
  for (int f = 0; f < frames; ++f) {
    std::vector<Vec3> v;
    JointPositions j;
    body.Pose(f, &v, &j);
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", f);
    for (const Camera& cam : cams) {
      const cv::Mat1b m =
          cv::imread((out / "mask" / cam.name / name).string(), cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(m.empty());
      for (int k = 0; k < kNumJoints; ++k) {
        const Vec2 px = cam.Project(j[k]);
        const int c = static_cast<int>(std::lround(px.x())),
                  r = static_cast<int>(std::lround(px.y()));
        ASSERT_TRUE(c >= 0 && r >= 0 && c < m.cols && r < m.rows);
        EXPECT_EQ(m(r, c), 255) << kJointNames[k] << " frame " << f << " " << cam.name;
      }
    }
  }
}

TEST(SynthTest, EveryJointProjectsInsideEveryMask) {
  const fs::path out = TmpDir("joints");
  const CapsuleWalker walker = SmallWalker(3);
  SynthOptions o = SmallOptions();
  o.write_images = false;
  o.rig.k1 = -0.2;  // with lens distortion too
  WriteSyntheticCapture(walker, o, out);
  ExpectJointsInsideMasks(out, walker, 3);
}

TEST(SynthTest, ActorJointsProjectInsideEveryMask) {
  const fs::path out = TmpDir("actor");
  SynthOptions o = SmallOptions();
  o.rig.num_cameras = 6;
  o.write_images = false;
  o.actor.motion_bvh = fs::path(SKELCAP_TEST_DATA_DIR) / "motions" / "cmu" / "104_22.bvh";
  o.actor.first_frame = 100;
  o.actor.num_frames = 3;
  const SynthSummary s = WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, out);
  EXPECT_EQ(s.masks_written, 18);
  EXPECT_EQ(s.masks_touching_border, 0);
  const SyntheticActor actor(o.actor, SKELCAP_TEST_DATA_DIR);
  ExpectJointsInsideMasks(out, ActorSequence(&actor), 3);
}

TEST(SynthTest, OutputDoesNotDependOnThreadsAndNoiseIsSeeded) {
  const CapsuleWalker walker = SmallWalker(4);
  SynthOptions o = SmallOptions();
  o.silhouette_noise.hole_rate = 3;
  o.silhouette_noise.blob_rate = 3;
  o.silhouette_noise.jitter_px = 1.5;
  o.silhouette_noise.shadow_blob = true;
  o.calibration_noise.rotation_sigma_rad = 0.005;
  o.calibration_noise.translation_sigma_m = 0.01;
  o.calibration_noise.focal_sigma = 0.005;
  o.threads = 1;
  const fs::path a = TmpDir("seed_a"), b = TmpDir("seed_b"), c = TmpDir("seed_c");
  const SynthSummary sa = WriteSyntheticCapture(walker, o, a);
  o.threads = 2;
  WriteSyntheticCapture(walker, o, b);
  o.seed = 6;
  WriteSyntheticCapture(walker, o, c);
  EXPECT_GT(sa.noise_pixels_changed, 0);
  int differ_c = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    EXPECT_EQ(ReadBytes(e.path()), ReadBytes(b / rel)) << rel;
    differ_c += ReadBytes(e.path()) != ReadBytes(c / rel);
  }
  EXPECT_GT(differ_c, 20);
  // The written calibration is noisy; the true one is kept under gt/.
  const std::vector<Camera> noisy = ReadCalibration(a);
  const std::vector<Camera> truth = ReadCalibration(a / "gt" / "calibration");
  ASSERT_EQ(noisy.size(), truth.size());
  EXPECT_NE(noisy[0].fx, truth[0].fx);
  EXPECT_EQ(truth[0].fx, MakeCameraRing(o.rig, sa.volume)[0].fx);
}

TEST(SynthTest, RigCanBeReadFromACalibration) {
  const CapsuleWalker walker = SmallWalker(2);
  SynthOptions o = SmallOptions();
  o.write_images = false;
  o.rig.k1 = -0.1;
  const fs::path a = TmpDir("calib_a"), b = TmpDir("calib_b");
  WriteSyntheticCapture(walker, o, a);
  // A second capture filmed by the first one's (distorted) cameras.
  SynthOptions o2 = SmallOptions();
  o2.write_images = false;
  o2.rig.num_cameras = 5;  // ignored: the calibration wins
  o2.calibration = a;
  const SynthSummary s = WriteSyntheticCapture(walker, o2, b);
  EXPECT_EQ(s.cameras, 3);
  const std::vector<Camera> ca = ReadCalibration(a), cb = ReadCalibration(b);
  ASSERT_EQ(ca.size(), cb.size());
  for (size_t i = 0; i < ca.size(); ++i) {
    EXPECT_EQ(ca[i].name, cb[i].name);
    EXPECT_EQ(ca[i].fx, cb[i].fx);
    EXPECT_EQ(ca[i].dist, cb[i].dist);
    EXPECT_EQ(ReadBytes(a / "mask" / ca[i].name / "000001.png"),
              ReadBytes(b / "mask" / cb[i].name / "000001.png"));
  }
}

TEST(SynthTest, RejectsBadOptions) {
  SynthOptions o;
  o.png_compression = 12;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.threads = -1;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.rig.num_cameras = 0;
  EXPECT_THROW(WriteSyntheticCapture(SmallWalker(), o, TmpDir("bad")), Error);
}

}  // namespace
}  // namespace skelcap
