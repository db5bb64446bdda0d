// Nothing lost (issue 10): an interrupted `track` resumed from its checkpoint
// ends with the same files as an uninterrupted run, whether it was stopped
// by the test option or killed with SIGKILL at an arbitrary moment.
//
// This binary has its own main(): with SKELCAP_TRACK_VICTIM_OUT set it is
// the victim of the SIGKILL test (it tracks into that folder until killed),
// otherwise it runs the tests.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "skelcap/core/error.h"
#include "skelcap/pipeline/test_captures.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 10;

fs::path Root() { return fs::path(SKELCAP_TEST_TMP_DIR) / "track_resume_test"; }
fs::path CaptureDir() { return Root() / "capture"; }

// The options of every run here: given height (no estimate), 4 small views.
// The start is not fitted again (TrackerOptions::revise_start holds the
// first frames back, no checkpoint before them): the tests below stop
// inside those frames; ResumeHoldsTheStartBackUntilItIsFittedAgain has it.
TrackOptions Options() {
  TrackOptions o;
  o.height_m = 1.75;
  o.num_frames = kFrames;
  o.save_hulls = true;
  o.save_medial = true;
  o.tracker.revise_start = false;
  return o;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// poses.jsonl without the per-frame timings, wall and CPU (the only fields
// allowed to differ).
std::string PosesWithoutTimes(const fs::path& p) {
  std::ifstream in(p);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line);
    j.erase("times_ms");
    j.erase("cpu_ms");
    out += j.dump() + "\n";
  }
  return out;
}

void ExpectSameOutputs(const fs::path& a, const fs::path& b) {
  for (const char* f : {"joints3d.csv", "motion.bvh", "motion.trc"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    ASSERT_TRUE(fs::exists(b / f)) << b / f;
    EXPECT_EQ(Slurp(a / f), Slurp(b / f)) << f;
  }
  const std::string pa = PosesWithoutTimes(a / "poses.jsonl");
  EXPECT_EQ(std::count(pa.begin(), pa.end(), '\n'), kFrames);
  EXPECT_EQ(pa, PosesWithoutTimes(b / "poses.jsonl"));
  char name[32];
  for (int f = 0; f < kFrames; ++f) {
    std::snprintf(name, sizeof name, "%06d.ply", f);
    EXPECT_EQ(Slurp(a / "medial" / name), Slurp(b / "medial" / name)) << name;
  }
  EXPECT_FALSE(fs::exists(b / "checkpoint.json"));
  EXPECT_FALSE(fs::exists(b / ".poses.jsonl.partial"));
}

class TrackResumeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(Root());
    const SynthOptions o = pipeline_test::SmallWalk(kFrames, 4, /*threads=*/1);
    WriteSyntheticCapture(o, SKELCAP_TEST_DATA_DIR, CaptureDir());
    const TrackSummary s = TrackCapture(CaptureDir(), Root() / "full", Options());
    ASSERT_TRUE(s.complete);
    ASSERT_EQ(s.frames, kFrames);
  }
};

TEST_F(TrackResumeTest, StoppedRunLeavesJournalAndCheckpointOnly) {
  TrackOptions o = Options();
  o.stop_after_frames = 3;
  const fs::path out = Root() / "stopped";
  const TrackSummary s = TrackCapture(CaptureDir(), out, o);
  EXPECT_FALSE(s.complete);
  EXPECT_EQ(s.frames, 3);
  EXPECT_TRUE(fs::exists(out / "checkpoint.json"));
  EXPECT_TRUE(fs::exists(out / ".poses.jsonl.partial"));
  for (const char* f : {"joints3d.csv", "motion.bvh", "motion.trc", "poses.jsonl", "report.json"})
    EXPECT_FALSE(fs::exists(out / f)) << f;
  const auto ck = nlohmann::json::parse(Slurp(out / "checkpoint.json"));
  EXPECT_EQ(ck["format"], "skelcap-track-checkpoint");
  EXPECT_EQ(ck["next"], 3);
  // The tracker's memory goes into it, including the travel window of the
  // backwards check (pelvis and facing per frame since it restarted).
  const auto& tracker = ck.at("tracker");
  ASSERT_TRUE(tracker.contains("travel"));
  ASSERT_FALSE(tracker.at("travel").empty());
  EXPECT_EQ(tracker.at("travel").back().size(), 4u);
}

TEST_F(TrackResumeTest, ResumedTwiceGivesTheSameFiles) {
  const fs::path out = Root() / "twice";
  TrackOptions o = Options();
  o.stop_after_frames = 3;
  TrackCapture(CaptureDir(), out, o);
  o.resume = true;
  o.threads = 2;  // the thread count may change
  const TrackSummary s2 = TrackCapture(CaptureDir(), out, o);
  EXPECT_EQ(s2.resumed_from, 3);
  EXPECT_FALSE(s2.complete);
  o.stop_after_frames = -1;
  o.threads = 1;
  const TrackSummary s3 = TrackCapture(CaptureDir(), out, o);
  EXPECT_TRUE(s3.complete);
  EXPECT_EQ(s3.resumed_from, 6);
  EXPECT_EQ(s3.frames, kFrames);
  ExpectSameOutputs(Root() / "full", out);
  const auto report = nlohmann::json::parse(Slurp(out / "report.json"));
  EXPECT_EQ(report["resumed_from"], 6);
  EXPECT_EQ(report["frames"], kFrames);
}

TEST_F(TrackResumeTest, CheckpointEveryThreeFramesRetracksTheRest) {
  const fs::path out = Root() / "every3";
  TrackOptions o = Options();
  o.checkpoint_every = 3;
  o.stop_after_frames = 5;  // checkpoints at 3 and at the stop (5)
  TrackCapture(CaptureDir(), out, o);
  o.stop_after_frames = -1;
  o.resume = true;
  const TrackSummary s = TrackCapture(CaptureDir(), out, o);
  EXPECT_EQ(s.resumed_from, 5);
  ExpectSameOutputs(Root() / "full", out);
}

TEST_F(TrackResumeTest, ResumeRefusesOtherOptionsOrNoCheckpoint) {
  const fs::path out = Root() / "other";
  TrackOptions o = Options();
  o.stop_after_frames = 2;
  TrackCapture(CaptureDir(), out, o);
  o.resume = true;
  o.tracker.fit.max_em_iterations += 1;
  try {
    TrackCapture(CaptureDir(), out, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("checkpoint.json"), std::string::npos) << m;
    EXPECT_NE(m.find("max_em_iterations"), std::string::npos) << m;
  }
  // A finished run has nothing to resume.
  try {
    TrackCapture(CaptureDir(), Root() / "full", o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no checkpoint"), std::string::npos) << e.what();
  }
  // A journal cut shorter than its checkpoint (a damaged folder) is named.
  o = Options();
  o.resume = true;
  fs::resize_file(out / ".poses.jsonl.partial", 10);
  try {
    TrackCapture(CaptureDir(), out, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(".poses.jsonl.partial"), std::string::npos) << e.what();
  }
}

// With the length adaptation (TrackerOptions::adapt_lengths, on every segment) the checkpoint
// carries the adapted factors and the frames collected for it: a run
// stopped while collecting (after 2 of the 4 frames) or after the
// adaptation (frame 3) resumes to the files of one uninterrupted run.
TEST_F(TrackResumeTest, ResumeKeepsTheAdaptedLengthsAndTheCollectedFrames) {
  TrackOptions o = Options();
  o.tracker.adapt_lengths = true;
  o.tracker.adapt_lengths_frames = 4;
  o.tracker.adapt.rounds = 2;
  o.tracker.adapt.segments = "all";  // every factor, applied however small
  o.tracker.adapt.min_change = 0.0;
  const fs::path full = Root() / "adapt_full";
  ASSERT_TRUE(TrackCapture(CaptureDir(), full, o).complete);
  const std::string poses = Slurp(full / "poses.jsonl");
  ASSERT_NE(poses.find("segment lengths adapted on 4 frames"), std::string::npos);
  // The adapted model tracks differently from the starting one.
  ASSERT_NE(Slurp(full / "joints3d.csv"), Slurp(Root() / "full" / "joints3d.csv"));
  for (int stop : {2, 6}) {
    SCOPED_TRACE(stop);
    const fs::path out = Root() / ("adapt_stop" + std::to_string(stop));
    TrackOptions s = o;
    s.stop_after_frames = stop;
    TrackCapture(CaptureDir(), out, s);
    const auto ck = nlohmann::json::parse(Slurp(out / "checkpoint.json"));
    const auto& tracker = ck.at("tracker");
    ASSERT_EQ(tracker.at("length_factors").size(), static_cast<size_t>(kNumSegments));
    ASSERT_EQ(tracker.at("adapt_points").size(), stop < 4 ? static_cast<size_t>(stop) : 4u);
    if (stop < 4) {
      EXPECT_FALSE(tracker.at("adapt_points").back().empty());
      EXPECT_EQ(tracker.at("length_factors")[0], 1.0);
    } else {
      EXPECT_NE(tracker.at("length_factors")[0], 1.0);
    }
    s.stop_after_frames = -1;
    s.resume = true;
    const TrackSummary r = TrackCapture(CaptureDir(), out, s);
    EXPECT_EQ(r.resumed_from, stop);
    ExpectSameOutputs(full, out);
  }
}

// TrackerOptions::revise_start (the default): the first frames wait until
// the frame after the length adaptation (frame 3 of the 4 collected) has
// fitted them again, so a run stopped inside them (after 2 frames) writes
// neither their journal lines nor a checkpoint past the start, and resumes
// from frame 0; one stopped after them (6) resumes from there. Both end
// with the files of one uninterrupted run, whose first frames say they were
// fitted again and whose later ones are those of the run without it.
TEST_F(TrackResumeTest, ResumeHoldsTheStartBackUntilItIsFittedAgain) {
  TrackOptions o = Options();
  o.tracker.revise_start = true;
  const fs::path full = Root() / "revise_full";
  ASSERT_TRUE(TrackCapture(CaptureDir(), full, o).complete);
  {
    std::ifstream revised(full / "poses.jsonl"), plain(Root() / "full" / "poses.jsonl");
    std::string a, b;
    for (int f = 0; f < kFrames; ++f) {
      ASSERT_TRUE(std::getline(revised, a) && std::getline(plain, b)) << f;
      const auto ja = nlohmann::json::parse(a), jb = nlohmann::json::parse(b);
      const bool again = ja.at("message").get<std::string>().find("fitted again") != std::string::npos;
      EXPECT_EQ(again, f < 4) << f;
      if (f >= 4) {
        EXPECT_EQ(ja.at("joints"), jb.at("joints")) << f;
      }
    }
  }
  for (int stop : {2, 6}) {
    SCOPED_TRACE(stop);
    const fs::path out = Root() / ("revise_stop" + std::to_string(stop));
    TrackOptions s = o;
    s.stop_after_frames = stop;
    const TrackSummary stopped = TrackCapture(CaptureDir(), out, s);
    EXPECT_EQ(stopped.frames, stop < 4 ? 0 : stop);
    const auto ck = nlohmann::json::parse(Slurp(out / "checkpoint.json"));
    EXPECT_EQ(ck.at("next"), stop < 4 ? 0 : stop);
    EXPECT_EQ(ck.at("tracker").at("revise_open"), stop < 4);
    s.stop_after_frames = -1;
    s.resume = true;
    const TrackSummary r = TrackCapture(CaptureDir(), out, s);
    EXPECT_EQ(r.resumed_from, stop < 4 ? 0 : stop);
    ExpectSameOutputs(full, out);
  }
}

// With the limb patience engaged (TrackerOptions::limb_patience_frames; every
// limb made "unsupported" by an unreachable support threshold) the checkpoint
// carries each limb chain's window of unsupported frames, its wait and its
// support at the last failed re-seed: a run stopped mid-wait resumes to the
// files of one uninterrupted run.
TEST_F(TrackResumeTest, ResumeKeepsTheLimbPatience) {
  TrackOptions o = Options();
  o.tracker.min_limb_support = 1e6;
  o.tracker.limb_patience_frames = 1;
  o.tracker.limb_patience_window = 4;
  o.tracker.limb_patience_period = 3;
  const fs::path full = Root() / "patience_full";
  ASSERT_TRUE(TrackCapture(CaptureDir(), full, o).complete);
  const fs::path out = Root() / "patience_stop";
  TrackOptions s = o;
  s.stop_after_frames = 5;
  TrackCapture(CaptureDir(), out, s);
  const auto ck = nlohmann::json::parse(Slurp(out / "checkpoint.json"));
  const auto& tracker = ck.at("tracker");
  int weak = 0, waiting = 0;
  for (const auto& h : tracker.at("limb_weak_history")) weak += h.get<uint32_t>() != 0;
  for (const auto& w : tracker.at("limb_patience_wait")) waiting += w.get<int>() != 0;
  EXPECT_GT(weak, 0);
  EXPECT_GT(waiting, 0);
  ASSERT_EQ(tracker.at("limb_failed_support").size(), tracker.at("limb_weak_history").size());
  s.stop_after_frames = -1;
  s.resume = true;
  const TrackSummary r = TrackCapture(CaptureDir(), out, s);
  EXPECT_EQ(r.resumed_from, 5);
  ExpectSameOutputs(full, out);
}

// A real kill: a child process tracks into `out`; it is sent SIGKILL as soon
// as its checkpoint passes frame 4, wherever it is then (inside a fit, in
// the middle of a journal line or of a checkpoint write).
TEST_F(TrackResumeTest, SigkillAtAnArbitraryMomentThenResume) {
  const fs::path out = Root() / "killed";
  fs::remove_all(out);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setenv("SKELCAP_TRACK_VICTIM_OUT", out.c_str(), 1);
    setenv("SKELCAP_TRACK_VICTIM_CAPTURE", CaptureDir().c_str(), 1);
    execl("/proc/self/exe", "track_resume_victim", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool killed = false;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) break;  // finished (too fast) or failed
    std::ifstream in(out / "checkpoint.json");
    if (in.good()) {
      try {
        const auto ck = nlohmann::json::parse(in);
        if (ck["next"].get<int>() >= 4) {
          kill(pid, SIGKILL);
          waitpid(pid, &status, 0);
          killed = true;
          break;
        }
      } catch (const nlohmann::json::exception&) {
        // Cannot happen with atomic writes; the assertion below would catch a
        // torn checkpoint on resume anyway.
        ADD_FAILURE() << "torn checkpoint";
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(killed) << "the child ended before it could be killed (status " << status << ")";
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(out / "joints3d.csv"));
  TrackOptions o = Options();
  o.resume = true;
  const TrackSummary s = TrackCapture(CaptureDir(), out, o);
  EXPECT_GE(s.resumed_from, 4);
  EXPECT_LT(s.resumed_from, kFrames);
  ExpectSameOutputs(Root() / "full", out);
}

}  // namespace
}  // namespace skelcap

int main(int argc, char** argv) {
  if (const char* out = std::getenv("SKELCAP_TRACK_VICTIM_OUT")) {
    try {
      skelcap::TrackCapture(std::getenv("SKELCAP_TRACK_VICTIM_CAPTURE"), out, skelcap::Options());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "victim: %s\n", e.what());
      return 2;
    }
    return 0;
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
