// Recovery (issue 10): after the person is absent, or the masks are garbage,
// for 5 frames, tracking is back to normal (status and joint error) within
// 10 frames of good data; the bad frames themselves are flagged.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "skelcap/io/joint_table.h"
#include "skelcap/pipeline/test_captures.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 26;
constexpr int kBadFirst = 6, kBadLast = 10;  // the damaged frames
constexpr int kCameras = 4;

fs::path Root() { return fs::path(SKELCAP_TEST_TMP_DIR) / "track_recovery_test"; }

TrackOptions Options() {
  TrackOptions o;
  o.height_m = 1.75;
  o.keep_records = true;  // the tests read the per-frame records
  return o;
}

// Mean joint error of each frame (m); infinity without a pose.
std::vector<double> FrameErrors(const TrackSummary& s, const JointTable& truth) {
  std::vector<double> e;
  for (const FrameRecord& r : s.records) {
    if (!r.track.has_pose) {
      e.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    const JointPositions& t = *truth.rows[static_cast<size_t>(r.index)].joints;
    double sum = 0.0;
    for (int k = 0; k < kNumJoints; ++k) sum += (r.track.joints[k] - t[k]).norm();
    e.push_back(sum / static_cast<double>(kNumJoints));
  }
  return e;
}

class TrackRecoveryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(Root());
    const SynthOptions o = pipeline_test::SmallWalk(kFrames, kCameras);
    WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, Root() / "capture");
    truth_ = new JointTable(ReadJointTable(Root() / "capture/gt/joints3d.csv"));
    clean_ = new TrackSummary(TrackCapture(Root() / "capture", Root() / "clean", Options()));
    clean_errors_ = new std::vector<double>(FrameErrors(*clean_, *truth_));
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete clean_;
    delete clean_errors_;
  }

  // A copy of the capture whose masks of the bad frames are replaced by
  // damage(camera, frame, mask).
  static fs::path Damaged(const std::string& name,
                          const std::function<void(int, int, cv::Mat*)>& damage) {
    const fs::path dir = Root() / name;
    fs::remove_all(dir);
    fs::copy(Root() / "capture", dir, fs::copy_options::recursive);
    char file[32];
    for (int c = 0; c < kCameras; ++c)
      for (int f = kBadFirst; f <= kBadLast; ++f) {
        std::snprintf(file, sizeof file, "cam%02d/%06d.png", c, f);
        const fs::path p = dir / "mask" / file;
        cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
        EXPECT_FALSE(m.empty()) << p;
        damage(c, f, &m);
        cv::imwrite(p.string(), m);
      }
    return dir;
  }

  // The bad frames are flagged; within 10 good frames the status is tracked
  // and the error within the clean run's + 3 cm on every later frame.
  static void ExpectRecovery(const TrackSummary& s) {
    ASSERT_EQ(s.frames, kFrames);
    const std::set<int> flagged(s.flagged_frames.begin(), s.flagged_frames.end());
    const std::set<int> input(s.input_flagged_frames.begin(), s.input_flagged_frames.end());
    for (int f = kBadFirst; f <= kBadLast; ++f)
      EXPECT_TRUE(flagged.count(f) || input.count(f)) << "bad frame " << f << " is not flagged";
    const std::vector<double> e = FrameErrors(s, *truth_);
    // Normal: tracked with the clean run's error, or the same outcome as the
    // clean run on a frame the clean data itself loses (an exact hull that
    // fails without vertices gives no points: docs/results/robustness.md).
    auto normal = [&](int f) {
      const size_t i = static_cast<size_t>(f);
      const FrameStatus st = s.records[i].track.status;
      if (st == FrameStatus::kNoPoints) return clean_->records[i].track.status == FrameStatus::kNoPoints;
      return (st == FrameStatus::kTracked || st == FrameStatus::kLimbRecovered ||
              st == FrameStatus::kReinitialized) &&
             e[i] <= (*clean_errors_)[i] + 0.03;
    };
    int recovered = kFrames;
    for (int f = kFrames - 1; f > kBadLast && normal(f); --f) recovered = f;
    EXPECT_LE(recovered, kBadLast + 10) << "not back to normal within 10 good frames";
    // The last frames are tracked, not re-initialized over and over.
    EXPECT_EQ(s.records.back().track.status, FrameStatus::kTracked);
  }

  static JointTable* truth_;
  static TrackSummary* clean_;
  static std::vector<double>* clean_errors_;
};
JointTable* TrackRecoveryTest::truth_ = nullptr;
TrackSummary* TrackRecoveryTest::clean_ = nullptr;
std::vector<double>* TrackRecoveryTest::clean_errors_ = nullptr;

// The undamaged walk: every frame has a pose, except frames whose exact
// hull failed without a single vertex (no medial points: flagged, never a
// silent guess); no input flag; the mean joint error stays bounded.
TEST_F(TrackRecoveryTest, CleanRunIsTrackedThroughout) {
  EXPECT_TRUE(clean_->input_flagged_frames.empty());
  int lost = 0;
  for (size_t f = 0; f < clean_->records.size(); ++f) {
    const FrameRecord& r = clean_->records[f];
    if (r.track.status == FrameStatus::kNoPoints) {
      ++lost;
      EXPECT_EQ(r.hull_vertices, 0) << f;
      EXPECT_FALSE(r.track.has_pose) << f;
      continue;
    }
    EXPECT_TRUE(r.track.has_pose) << f;
    EXPECT_LT((*clean_errors_)[f], 0.25) << f;
  }
  EXPECT_LE(lost, 3);
  EXPECT_EQ(clean_->frames_with_pose, kFrames - lost);
}

TEST_F(TrackRecoveryTest, PersonAbsentForFiveFramesThenBack) {
  const fs::path cap = Damaged("absent", [](int, int, cv::Mat* m) { m->setTo(0); });
  const TrackSummary s = TrackCapture(cap, Root() / "absent_out", Options());
  for (int f = kBadFirst; f <= kBadLast; ++f) {
    EXPECT_EQ(s.records[static_cast<size_t>(f)].track.status, FrameStatus::kNoPoints) << f;
    EXPECT_EQ(s.records[static_cast<size_t>(f)].empty_silhouettes, kCameras) << f;
  }
  ExpectRecovery(s);
}

TEST_F(TrackRecoveryTest, GarbageMasksForFiveFramesThenBack) {
  // Random blobs, different in every view: no consistent body.
  const fs::path cap = Damaged("garbage", [](int c, int f, cv::Mat* m) {
    std::mt19937 rng(static_cast<uint32_t>(100 * f + c));
    std::uniform_int_distribution<int> x(0, m->cols - 1), y(0, m->rows - 1), r(5, 40);
    m->setTo(0);
    for (int k = 0; k < 12; ++k) cv::circle(*m, cv::Point(x(rng), y(rng)), r(rng), 255, cv::FILLED);
  });
  const TrackSummary s = TrackCapture(cap, Root() / "garbage_out", Options());
  ExpectRecovery(s);
}

// When the exact hull fails with no mesh at all (here provoked by a coarse
// 2 px contour simplification of the 4-camera capture, which breaks the hull
// on a few frames), the surface points come from voxel carving and the frame
// keeps its medial points and its pose; without the fallback it has neither.
TEST_F(TrackRecoveryTest, VoxelFallbackWhenTheHullFailsWithoutAMesh) {
  TrackOptions o = Options();
  o.silhouettes.silhouette.simplify_tolerance_px = 2.0;
  // Plain per-contour Douglas-Peucker: its crossing contours are what breaks
  // the hull (the default disjoint simplification does not).
  o.silhouettes.silhouette.keep_contours_disjoint = false;
  // The provocation is face by face's: tracking's default EPVH does not fail
  // without a mesh on these frames.
  o.hull.method = HullMethod::kFaceByFace;
  const TrackSummary with = TrackCapture(Root() / "capture", Root() / "fallback_on", o);
  o.fallback_voxel_m = 0.0;
  const TrackSummary without = TrackCapture(Root() / "capture", Root() / "fallback_off", o);
  ASSERT_EQ(with.records.size(), without.records.size());
  int meshless = 0;
  for (size_t i = 0; i < with.records.size(); ++i) {
    const FrameRecord& a = with.records[i];
    const FrameRecord& b = without.records[i];
    EXPECT_EQ(a.hull_status, b.hull_status) << "frame " << a.index;
    if (a.hull_status != HullStatus::kFailed || a.hull_vertices > 0) continue;
    ++meshless;
    EXPECT_TRUE(a.medial_by_silhouettes) << "frame " << a.index;
    EXPECT_GT(a.medial_points, 500) << "frame " << a.index;
    EXPECT_TRUE(a.track.has_pose) << "frame " << a.index;
    EXPECT_EQ(b.medial_points, 0) << "frame " << a.index;
  }
  // The provocation must actually provoke: otherwise this test checks nothing.
  EXPECT_GE(meshless, 1);
  // Frames with a mesh are computed identically by both runs.
  for (size_t i = 0; i < with.records.size(); ++i) {
    if (with.records[i].hull_vertices > 0) {
      EXPECT_EQ(with.records[i].medial_points, without.records[i].medial_points);
    }
  }
}

}  // namespace
}  // namespace skelcap
