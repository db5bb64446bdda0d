#include "skelcap/pipeline/track.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "skelcap/core/error.h"
#include "skelcap/eval/metrics.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/pipeline/export.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

// A short synthetic walk with exact masks, written once for the whole test.
class TrackTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(SKELCAP_TEST_TMP_DIR) / "track_test");
    fs::remove_all(*dir_);
    SynthOptions o;
    o.actor.motion_bvh = fs::path(SKELCAP_TEST_DATA_DIR) / "motions/cmu/104_22.bvh";
    o.actor.first_frame = 40;
    o.actor.num_frames = 12;
    o.write_images = false;
    o.write_background = false;
    o.threads = 2;
    WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, *dir_ / "capture");
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* TrackTest::dir_ = nullptr;

TEST_F(TrackTest, TracksTheWalkAndWritesEveryOutput) {
  TrackOptions options;
  int calls = 0;
  const TrackSummary s =
      TrackCapture(*dir_ / "capture", *dir_ / "out1", options,
                   [&](int done, int total, const FrameRecord&) {
                     ++calls;
                     EXPECT_EQ(done, calls);
                     EXPECT_EQ(total, 12);
                   });
  EXPECT_EQ(calls, 12);
  EXPECT_EQ(s.frames, 12);
  EXPECT_EQ(s.frames_with_pose, 12);
  EXPECT_TRUE(s.height_estimated);
  EXPECT_GT(s.height_m, 1.6);
  EXPECT_LT(s.height_m, 1.95);
  for (const char* f : {"joints3d.csv", "motion.bvh", "motion.trc", "poses.jsonl", "report.json"})
    EXPECT_TRUE(fs::exists(*dir_ / "out1" / f)) << f;

  // Accuracy against the truth. The body is found (pelvis and neck); the
  // limbs are not yet right (the automatic initialization can pick the
  // mirrored heading: docs/RESULTS.md has the figures), so only the torso is
  // held to a band here.
  const JointTable pred = ReadJointTable(*dir_ / "out1/joints3d.csv");
  const JointTable truth = ReadJointTable(*dir_ / "capture/gt/joints3d.csv");
  const EvalResult e = EvaluateJoints(pred, truth);
  EXPECT_EQ(e.compared_frames, 12);
  EXPECT_LT(e.per_joint_mpjpe_m[kPelvis], 0.15);
  EXPECT_LT(e.per_joint_mpjpe_m[kNeck], 0.10);

  // The BVH reproduces joints3d.csv within 1e-6 m.
  const JointTable from_bvh = JointsFromExportedBvh(ReadBvh(*dir_ / "out1/motion.bvh"));
  ASSERT_EQ(from_bvh.rows.size(), pred.rows.size());
  double worst = 0.0;
  for (size_t f = 0; f < pred.rows.size(); ++f)
    for (int k = 0; k < kNumJoints; ++k)
      worst = std::max(worst, ((*from_bvh.rows[f].joints)[k] - (*pred.rows[f].joints)[k]).norm());
  EXPECT_LT(worst, 1e-6);

  // poses.jsonl has one object per frame, report.json the counts.
  std::ifstream jl(*dir_ / "out1/poses.jsonl");
  int lines = 0;
  for (std::string line; std::getline(jl, line); ++lines) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["params"].size(), 24u);
    EXPECT_TRUE(j["joints"].contains("l_wrist"));
    // The triangulated surface points: the hull's vertices and the 3 cm
    // resampling of its faces (no thinning by default).
    EXPECT_GT(j["surface_points"].get<int>(), j["hull"]["vertices"].get<int>());
    // Each stage's thread CPU time is its own work: positive, not more than
    // its wall time (each stage runs on one thread), summed in total. The two
    // clocks are read at slightly different instants, so on an idle machine
    // (CPU == wall) the CPU time can exceed the wall time by microseconds:
    // the bound allows 1 % + 0.1 ms, far below a stage counted twice.
    const auto& cpu = j["cpu_ms"];
    double sum = 0.0;
    for (const char* stage : {"silhouettes", "hull", "medial", "fit"}) {
      EXPECT_GT(cpu[stage].get<double>(), 0.0) << stage;
      EXPECT_LE(cpu[stage].get<double>(), 1.01 * j["times_ms"][stage].get<double>() + 0.1) << stage;
      sum += cpu[stage].get<double>();
    }
    EXPECT_NEAR(cpu["total"].get<double>(), sum, 1e-9);
  }
  EXPECT_EQ(lines, 12);
  std::ifstream rj(*dir_ / "out1/report.json");
  const auto report = nlohmann::json::parse(rj);
  EXPECT_EQ(report["format"], "skelcap-track-report");
  EXPECT_EQ(report["frames"], 12);
  EXPECT_TRUE(report["stage_times"]["hull"].contains("p95_ms"));
  EXPECT_GT(report["stage_cpu_times"]["medial"]["median_ms"].get<double>(), 0.0);
  EXPECT_GT(s.cpu.hull.median_ms, 0.0);
  // The thread CPU clock and the wall clock are different clocks (on this
  // VM they drift apart by ~0.02 %: 85.150 vs 85.130 ms): the per-stage
  // bound above.
  EXPECT_LE(s.cpu.total.median_ms, 1.01 * s.wall.total.median_ms + 0.1);
}

TEST_F(TrackTest, ThreadsGiveIdenticalResults) {
  TrackOptions options;
  options.num_frames = 6;
  options.save_hulls = true;
  options.save_medial = true;
  TrackCapture(*dir_ / "capture", *dir_ / "t1", options);
  options.threads = 2;
  TrackCapture(*dir_ / "capture", *dir_ / "t2", options);
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(*dir_ / "t1/joints3d.csv"), slurp(*dir_ / "t2/joints3d.csv"));
  EXPECT_EQ(slurp(*dir_ / "t1/motion.bvh"), slurp(*dir_ / "t2/motion.bvh"));
  EXPECT_TRUE(fs::exists(*dir_ / "t2/hulls/000000.ply"));
  EXPECT_TRUE(fs::exists(*dir_ / "t2/medial/000005.ply"));
}

TEST_F(TrackTest, TheDefaultEpvhHullTracksAsFaceByFace) {
  // Tracking's defaults: EPVH and the medial stage without the hull's small
  // parts. EPVH leaves out parts that face by face finds (here too: the
  // parts differ), all of them small, so the medial points of every frame
  // and the joints are face by face's with the small parts left out.
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  auto parts = [](const fs::path& out) {
    int n = 0, small = 0;
    std::ifstream in(out / "poses.jsonl");
    for (std::string line; std::getline(in, line);) {
      const auto j = nlohmann::json::parse(line);
      n += j["hull"]["parts"].get<int>();
      small += j["small_parts"].get<int>();
    }
    return std::pair(n, small);
  };
  TrackOptions options;
  ASSERT_EQ(options.hull.method, HullMethod::kEpvh);
  options.save_medial = true;
  TrackCapture(*dir_ / "capture", *dir_ / "epvh", options);
  options.hull.method = HullMethod::kFaceByFace;
  TrackCapture(*dir_ / "capture", *dir_ / "fbf", options);
  const auto [epvh_parts, epvh_small] = parts(*dir_ / "epvh");
  const auto [fbf_parts, fbf_small] = parts(*dir_ / "fbf");
  EXPECT_GT(fbf_parts, epvh_parts);
  EXPECT_EQ(fbf_parts - epvh_parts, fbf_small - epvh_small);
  EXPECT_EQ(slurp(*dir_ / "epvh/joints3d.csv"), slurp(*dir_ / "fbf/joints3d.csv"));
  int differ = 0;
  for (int f = 0; f < 12; ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "medial/%06d.ply", f);
    differ += slurp(*dir_ / "epvh" / name) != slurp(*dir_ / "fbf" / name);
  }
  EXPECT_EQ(differ, 0);
}

TEST_F(TrackTest, BadInputIsNamed) {
  TrackOptions options;
  options.first_frame = 1000;
  try {
    TrackCapture(*dir_ / "capture", *dir_ / "bad", options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("first frame 1000"), std::string::npos) << e.what();
  }
  options = {};
  options.threads = 0;
  EXPECT_THROW(TrackCapture(*dir_ / "capture", *dir_ / "bad", options), Error);
  EXPECT_THROW(TrackCapture(*dir_ / "no_such_capture", *dir_ / "bad", TrackOptions{}), Error);
}

// The CMU kick's first `frames` frames, exact masks, seen by 4 cameras of
// 390x290: written to dir/capture of a fresh folder `name` (returned).
fs::path SmallKickCapture(const char* name, int frames) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / name;
  fs::remove_all(dir);
  SynthOptions o = synth_test::MotionMasks("10_06.bvh", frames, 0, 2);
  o.rig.num_cameras = 4;
  o.rig.width = 390;
  o.rig.height = 290;
  WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, dir / "capture");
  return dir;
}

// The CMU kick (10_06) starts with a run-up: the head 11 cm below standing
// height at frame 0 and lower still at frame 9. The median hull top of the
// first frames makes the body too short; the tops spread over the first
// seconds find it standing taller.
TEST(TrackHeightTest, ACrouchedStartDoesNotShrinkTheBody) {
  const fs::path dir = SmallKickCapture("track_height_test", 60);
  TrackOptions first;  // the first 10 frames in a row, their median
  first.height_window_s = 0.0;
  first.height_percentile = 0.5;
  TrackOptions spread;  // the defaults: 10 frames over 4 s (the whole 60-frame capture), 75th percentile
  EXPECT_EQ(spread.height_window_s, 4.0);
  EXPECT_EQ(spread.height_percentile, 0.75);
  const double h_first = EstimateCaptureHeight(dir / "capture", first);
  const double h_spread = EstimateCaptureHeight(dir / "capture", spread);
  std::printf("kick: height %.3f m from the first frames, %.3f m spread over the capture (body 1.75 m)\n", h_first,
              h_spread);
  EXPECT_LT(h_first, 1.63);
  EXPECT_GT(h_spread, 1.64);
  EXPECT_LT(h_spread, 1.80);
  // Options are checked.
  spread.height_percentile = 1.5;
  EXPECT_THROW(EstimateCaptureHeight(dir / "capture", spread), Error);
}

// TrackOptions::height_from_pose leaves a standing start's height alone: the
// kick's first pose (its run-up, the head 11 cm low) reaches within 10 % of
// standing, so the hull top's height stays, bit for bit, and the track is the
// one without the option.
TEST(TrackHeightTest, AStandingStartKeepsTheHullTopsHeightFromItsPose) {
  const fs::path dir = SmallKickCapture("track_height_pose_test", 3);
  TrackOptions off;
  off.height_from_pose = false;
  TrackOptions on;
  EXPECT_TRUE(on.height_from_pose);  // the default
  const TrackSummary a = TrackCapture(dir / "capture", dir / "off", off);
  const TrackSummary b = TrackCapture(dir / "capture", dir / "on", on);
  std::printf("kick: height %.3f m, the first pose reaches %.3f of standing\n", b.height_m,
              b.height_pose_fraction);
  EXPECT_GT(b.height_pose_fraction, 0.9);  // measured
  EXPECT_EQ(b.height_top_m, 0.0);          // not replaced
  EXPECT_EQ(b.height_m, a.height_m);
  std::ifstream ja(dir / "off" / "joints3d.csv"), jb(dir / "on" / "joints3d.csv");
  const std::string ta((std::istreambuf_iterator<char>(ja)), std::istreambuf_iterator<char>());
  const std::string tb((std::istreambuf_iterator<char>(jb)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(ta.empty());
  EXPECT_EQ(ta, tb);
  on.height_from_pose_min_change = 0.0;  // checked
  EXPECT_THROW(TrackCapture(dir / "capture", dir / "bad", on), Error);
}

}  // namespace
}  // namespace skelcap
