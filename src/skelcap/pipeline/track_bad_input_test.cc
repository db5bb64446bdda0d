// The bad-input table of docs/ROBUSTNESS.md, end to end through `track`:
// every damaged capture gives a skelcap::Error naming the file, camera and
// frame, or frames flagged in the summary; never a crash, never a silent
// wrong answer. Captures are a small synthetic walk, then damaged.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "skelcap/core/error.h"
#include "skelcap/pipeline/test_captures.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/pipeline/track_config.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 8;
constexpr int kCameras = 4;

fs::path Root() { return fs::path(SKELCAP_TEST_TMP_DIR) / "track_bad_input_test"; }

SynthOptions SmallWalk(int frames) {
  return pipeline_test::SmallWalk(frames, kCameras);
}

TrackOptions Options() {
  TrackOptions o;
  o.height_m = 1.75;
  o.keep_records = true;  // the tests read the per-frame records
  return o;
}

fs::path MaskFile(const fs::path& capture, int cam, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "cam%02d/%06d.png", cam, frame);
  return capture / "mask" / name;
}

// The error message of TrackCapture (fails the test when nothing is thrown).
std::string TrackError(const fs::path& capture, const std::string& out,
                       const TrackOptions& o = Options()) {
  try {
    TrackCapture(capture, Root() / out, o);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << capture << ": expected an error";
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

class TrackBadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(Root());
    WriteSyntheticCapture(SmallWalk(kFrames), SKELCAP_TEST_DATA_DIR, Root() / "capture");
  }
  // A fresh copy of the clean capture.
  static fs::path Copy(const std::string& name) {
    const fs::path dir = Root() / name;
    fs::remove_all(dir);
    fs::copy(Root() / "capture", dir, fs::copy_options::recursive);
    return dir;
  }
  static void EditMask(const fs::path& capture, int cam, int frame,
                       const std::function<void(cv::Mat*)>& edit) {
    const fs::path p = MaskFile(capture, cam, frame);
    cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(m.empty()) << p;
    edit(&m);
    ASSERT_TRUE(cv::imwrite(p.string(), m));
  }
};

TEST_F(TrackBadInputTest, MissingCameraFolderNamesTheCamera) {
  const fs::path cap = Copy("missing_camera");
  fs::remove_all(cap / "mask/cam02");
  const std::string m = TrackError(cap, "missing_camera_out");
  EXPECT_TRUE(Contains(m, "camera 'cam02' lacks all 8 of 8 frames")) << m;
}

TEST_F(TrackBadInputTest, CameraWithFewerFramesListsTheMissingOnes) {
  const fs::path cap = Copy("fewer_frames");
  fs::remove(MaskFile(cap, 1, 6));
  fs::remove(MaskFile(cap, 1, 7));
  const std::string m = TrackError(cap, "fewer_frames_out");
  EXPECT_TRUE(Contains(m, "camera 'cam01' lacks 2 of 8 frames")) << m;
  EXPECT_TRUE(Contains(m, "6-7")) << m;
}

TEST_F(TrackBadInputTest, MaskSizeDifferentFromTheCalibration) {
  const fs::path cap = Copy("size");
  EditMask(cap, 3, 5, [](cv::Mat* m) { cv::resize(*m, *m, cv::Size(200, 150)); });
  const std::string m = TrackError(cap, "size_out");
  EXPECT_TRUE(Contains(m, "000005.png")) << m;
  EXPECT_TRUE(Contains(m, "camera 'cam03', frame 5")) << m;
  EXPECT_TRUE(Contains(m, "200x150 differs from the calibration's 390x290")) << m;
}

// A mask cut in the middle of a write (truncated PNG), then garbage bytes:
// the error names the file, camera and frame; what was tracked before is
// kept, and after the file is repaired --resume finishes the run with the
// same results as a clean run.
TEST_F(TrackBadInputTest, CorruptMaskStopsWithItsNameAndTheRunResumes) {
  const fs::path cap = Copy("corrupt");
  const fs::path bad = MaskFile(cap, 2, 5);
  const std::string good = [&] {
    std::ifstream in(bad, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  fs::resize_file(bad, good.size() / 2);
  std::string m = TrackError(cap, "corrupt_out");
  EXPECT_TRUE(Contains(m, bad.string())) << m;
  EXPECT_TRUE(Contains(m, "camera 'cam02', frame 5: cannot read the image")) << m;
  EXPECT_TRUE(fs::exists(Root() / "corrupt_out/checkpoint.json"));
  {
    std::ofstream out(bad, std::ios::binary | std::ios::trunc);
    out << "this is not a PNG file";
  }
  TrackOptions o = Options();
  o.resume = true;
  m = TrackError(cap, "corrupt_out", o);
  EXPECT_TRUE(Contains(m, "camera 'cam02', frame 5: cannot read the image")) << m;
  {
    std::ofstream out(bad, std::ios::binary | std::ios::trunc);
    out << good;
  }
  const TrackSummary s = TrackCapture(cap, Root() / "corrupt_out", o);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.resumed_from, 5);
  TrackCapture(Root() / "capture", Root() / "clean_out", Options());
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(Root() / "corrupt_out/joints3d.csv"), slurp(Root() / "clean_out/joints3d.csv"));
}

TEST_F(TrackBadInputTest, EmptyAndFullFrameMasksAreFlagged) {
  const fs::path cap = Copy("empty_full");
  for (int c = 0; c < kCameras; ++c) {
    EditMask(cap, c, 2, [](cv::Mat* m) { m->setTo(0); });
    EditMask(cap, c, 4, [](cv::Mat* m) { m->setTo(255); });
  }
  EditMask(cap, 1, 6, [](cv::Mat* m) { m->setTo(255); });  // one view only
  const TrackSummary s = TrackCapture(cap, Root() / "empty_full_out", Options());
  ASSERT_EQ(s.frames, kFrames);
  const FrameRecord& empty = s.records[2];
  EXPECT_EQ(empty.empty_silhouettes, kCameras);
  EXPECT_EQ(empty.track.status, FrameStatus::kNoPoints);
  EXPECT_FALSE(empty.track.has_pose);
  const FrameRecord& full = s.records[4];
  EXPECT_EQ(full.full_silhouettes, kCameras);
  EXPECT_EQ(s.records[6].full_silhouettes, 1);
  const std::set<int> input(s.input_flagged_frames.begin(), s.input_flagged_frames.end());
  const std::set<int> flagged(s.flagged_frames.begin(), s.flagged_frames.end());
  EXPECT_EQ(input, (std::set<int>{2, 4, 6}));
  EXPECT_TRUE(flagged.count(2));
}

// Camera 1 sees the person cut by the image edge (the body shifted out of
// the left border): the silhouette touches the border, the frame is flagged.
TEST_F(TrackBadInputTest, PersonPartlyOutsideAViewIsFlagged) {
  const fs::path cap = Copy("outside");
  for (int f = 3; f <= 4; ++f)
    EditMask(cap, 1, f, [](cv::Mat* m) {
      cv::Mat nz;
      cv::findNonZero(*m, nz);
      const cv::Rect box = cv::boundingRect(nz);
      const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -(box.x + box.width / 2), 0, 1, 0);
      cv::warpAffine(*m, *m, shift, m->size(), cv::INTER_NEAREST);
    });
  const TrackSummary s = TrackCapture(cap, Root() / "outside_out", Options());
  EXPECT_EQ(s.records[3].border_silhouettes, 1);
  EXPECT_EQ(s.records[4].border_silhouettes, 1);
  EXPECT_EQ(s.records[5].border_silhouettes, 0);
  EXPECT_EQ(s.input_flagged_frames, (std::vector<int>{3, 4}));
}

// Two people: the walk and a second copy of the body 1.6 m to the side.
class TwoPeople final : public MeshSequence {
 public:
  explicit TwoPeople(const SyntheticActor* a) : one_(a) {
    const auto& t = one_.Triangles();
    int nv = 0;
    for (const auto& tri : t)
      for (int v : tri) nv = std::max(nv, v + 1);
    triangles_ = t;
    for (const auto& tri : t) triangles_.push_back({tri[0] + nv, tri[1] + nv, tri[2] + nv});
    materials_ = one_.TriangleMaterials();
    materials_.insert(materials_.end(), materials_.begin(), materials_.end());
  }
  int NumFrames() const override { return one_.NumFrames(); }
  double Fps() const override { return one_.Fps(); }
  const std::vector<std::array<int, 3>>& Triangles() const override { return triangles_; }
  const std::vector<BodyMaterial>& TriangleMaterials() const override { return materials_; }
  void Pose(int frame, std::vector<Vec3>* v, JointPositions* joints) const override {
    one_.Pose(frame, v, joints);
    const size_t n = v->size();
    v->reserve(2 * n);
    for (size_t i = 0; i < n; ++i) v->push_back((*v)[i] + Vec3(0.0, 1.6, 0.0));
  }
  BodyDimensions Dimensions() const override { return one_.Dimensions(); }

 private:
  ActorSequence one_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<BodyMaterial> materials_;
};

TEST_F(TrackBadInputTest, TwoPeopleAreFlagged) {
  SynthOptions o = SmallWalk(3);
  const SyntheticActor actor(o.actor, SKELCAP_TEST_DATA_DIR);
  const TwoPeople two(&actor);
  WriteSyntheticCapture(two, o, Root() / "two");
  const TrackSummary s = TrackCapture(Root() / "two", Root() / "two_out", Options());
  ASSERT_EQ(s.frames, 3);
  for (const FrameRecord& r : s.records) EXPECT_GE(r.point_groups, 2) << r.frame_number;
  EXPECT_EQ(s.input_flagged_frames, (std::vector<int>{0, 1, 2}));
}

TEST_F(TrackBadInputTest, CleanWalkIsNotFlagged) {
  const TrackSummary s = TrackCapture(Root() / "capture", Root() / "clean_flags_out", Options());
  EXPECT_TRUE(s.input_flagged_frames.empty());
  for (const FrameRecord& r : s.records) EXPECT_EQ(r.point_groups, 1) << r.frame_number;
}

// Colour frames with the background plates of cameras 0 and 1 swapped: the
// foreground covers most of those views and reaches the image border.
TEST_F(TrackBadInputTest, BackgroundPlateFromAnotherCameraIsFlagged) {
  SynthOptions o = SmallWalk(2);
  o.write_images = true;
  o.write_background = true;
  o.write_masks = false;
  const fs::path cap = Root() / "plates";
  WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, cap);
  fs::rename(cap / "background/cam00.png", cap / "background/tmp.png");
  fs::rename(cap / "background/cam01.png", cap / "background/cam00.png");
  fs::rename(cap / "background/tmp.png", cap / "background/cam01.png");
  const TrackSummary s = TrackCapture(cap, Root() / "plates_out", Options());
  ASSERT_EQ(s.frames, 2);
  for (const FrameRecord& r : s.records)
    EXPECT_GE(r.full_silhouettes + r.border_silhouettes, 2) << r.frame_number;
  EXPECT_EQ(s.input_flagged_frames, (std::vector<int>{0, 1}));
}

TEST_F(TrackBadInputTest, ConfigWithUnknownKeyOrOutOfRangeValueNamesFileAndKey) {
  TrackOptions o;
  try {
    LoadTrackConfigString("[hull]\npolar_binz = 3\n", "my.toml", &o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), "my.toml: unknown key 'polar_binz' in [hull]")) << e.what();
  }
  try {
    LoadTrackConfigString("[track]\nthreads = 0\n", "my.toml", &o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), "my.toml")) << e.what();
    EXPECT_TRUE(Contains(e.what(), "threads must be >= 1")) << e.what();
  }
  try {
    LoadTrackConfigString("[tracker]\nfps = -3\n", "my.toml", &o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(Contains(e.what(), "my.toml")) << e.what();
    EXPECT_TRUE(Contains(e.what(), "fps must be > 0")) << e.what();
  }
}

}  // namespace
}  // namespace skelcap
