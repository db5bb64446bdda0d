// `skelcap bench`: the experiments of Ménier, Boyer, Raffin (3DPVT 2006, §5)
// on synthetic captures with exact truth (issue 8), written as the markdown
// tables of docs/results/experiments.md.
//
// Why a subcommand and not a shell script: every run is still a plain
// `skelcap synth` / `skelcap track` process (its exact command line is in the
// tables, so any row can be re-run by hand), but the orchestration, the
// caching, the evaluation and the tables are C++ on skelcap's own types
// (report.json and joints3d.csv are read with nlohmann::json and the
// joint-table reader, the metrics are eval/metrics.h), so the experiments
// need nothing beyond what the build already needs (no jq, no Python).
//
// Captures are synthesized once into <cache>/<mode>/captures/<id> and reused;
// runs go to <cache>/<mode>/runs/<id>. A capture or run whose stamp file
// (bench_stamp.txt: the command line, with the cache and data folders as
// <cache> and <data> for captures, and for runs the skelcap binary's size
// and modification time) matches is not redone; --fresh redoes everything.
// Up to --jobs processes run at once (default: 2, one per core of this
// machine), each with one worker thread so that the per-stage times of a run
// are single-core times.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "skelcap/cli/command.h"
#include "skelcap/core/data_dir.h"
#include "skelcap/core/error.h"
#include "skelcap/eval/metrics.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/joint_table.h"

extern char** environ;

namespace skelcap::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------- options

enum class BenchMode { kSmoke, kQuick, kFull };

const char* ModeName(BenchMode m) {
  switch (m) {
    case BenchMode::kSmoke:
      return "smoke";
    case BenchMode::kQuick:
      return "quick";
    case BenchMode::kFull:
      return "full";
  }
  return "?";
}

struct BenchOptions {
  BenchMode mode = BenchMode::kFull;
  // Frames of the walk capture (the standard walk has 414 at 27 fps); -1 = all.
  int walk_frames = -1;
  // Frames 0..subset_frames-1 of the walk for the repeated experiments
  // (model-size error, noisy silhouettes, walk predictions); >= 1.
  int subset_frames = 100;
  // Frames of the kick at 27 fps (10_06 has 129); -1 = all. The half-rate
  // capture gets (kick_frames + 1) / 2.
  int kick_frames = -1;
  int seeds = 5;                                // model-size seeds per level, >= 1
  std::vector<double> size_errors = {0.1, 0.2, 0.3};  // each in (0, 0.9]
  bool colour_images = true;                    // experiment 4b (background subtraction)
  bool predictions_on_walk = true;              // experiment 5 on the walk subset too
  bool predictions_on_kick = true;              // experiment 5 on the kick (else previous pose only)
  int noise_levels = 2;                         // experiment 4a: the first N of NoiseLevels()
  bool kick = true;                             // experiments 2 and 5 on the kick
  // No run is started after this many minutes (the running ones finish, the
  // tables say "not run"); 0 = no limit.
  double deadline_min = 0.0;
  int jobs = 2;                                 // concurrent processes, >= 1
  fs::path cache = "out/bench";
  fs::path out = "docs/results/experiments.md";
  bool fresh = false;
  // Options added to every track run, each "section.key=value" (a key of
  // `skelcap track --print-config`), as "--section.key value": one experiment
  // over the whole guard set with a setting other than the default. The runs'
  // stamps hold them, so cached runs made without them are redone.
  std::vector<std::string> track_options;
  std::string command_line;  // as typed, for the header

  void Check() const {
    SKELCAP_REQUIRE(walk_frames == -1 || walk_frames >= 2, "bench: --walk-frames must be -1 or >= 2, got " << walk_frames);
    SKELCAP_REQUIRE(subset_frames >= 2, "bench: --subset-frames must be >= 2, got " << subset_frames);
    SKELCAP_REQUIRE(walk_frames == -1 || subset_frames <= walk_frames,
                    "bench: --subset-frames (" << subset_frames << ") exceeds --walk-frames (" << walk_frames << ")");
    SKELCAP_REQUIRE(kick_frames == -1 || kick_frames >= 2, "bench: --kick-frames must be -1 or >= 2, got " << kick_frames);
    SKELCAP_REQUIRE(seeds >= 1, "bench: --seeds must be >= 1, got " << seeds);
    for (double e : size_errors)
      SKELCAP_REQUIRE(e > 0.0 && e <= 0.9, "bench: size errors must be in (0, 0.9], got " << e);
    SKELCAP_REQUIRE(jobs >= 1, "bench: --jobs must be >= 1, got " << jobs);
    SKELCAP_REQUIRE(deadline_min >= 0.0, "bench: --deadline-min must be >= 0, got " << deadline_min);
    for (const std::string& t : track_options) {
      const size_t eq = t.find('=');
      const size_t dot = t.find('.');
      SKELCAP_REQUIRE(eq != std::string::npos && dot != std::string::npos && dot > 0 && dot + 1 < eq &&
                          eq + 1 < t.size() && t.find_first_of(" \t") == std::string::npos,
                      "bench: --track-option must be section.key=value (a key of `skelcap track --print-config`), "
                      "got '" << t << "'");
    }
  }
};

// Mode presets; explicit flags given after them override.
void ApplyMode(BenchMode mode, BenchOptions* o) {
  o->mode = mode;
  switch (mode) {
    case BenchMode::kSmoke:  // the CTest test: seconds (2 runs of 4 frames)
      o->walk_frames = 4;
      o->subset_frames = 4;
      o->kick_frames = 6;
      o->seeds = 1;
      o->size_errors = {0.3};
      o->colour_images = false;
      o->predictions_on_walk = false;
      o->predictions_on_kick = false;
      o->noise_levels = 0;
      o->kick = false;
      break;
    case BenchMode::kQuick:  // minutes
      o->walk_frames = 30;
      o->subset_frames = 30;
      o->kick_frames = 30;
      o->seeds = 2;
      o->size_errors = {0.1, 0.2, 0.3};
      o->colour_images = true;
      o->predictions_on_walk = false;
      break;
    case BenchMode::kFull:  // ~3300 tracked frames: ~10 min on 2 idle cores, ~30 min loaded
      o->walk_frames = -1;
      o->subset_frames = 100;
      o->kick_frames = -1;
      o->seeds = 5;
      o->size_errors = {0.1, 0.2, 0.3};
      o->colour_images = true;
      o->predictions_on_walk = true;
      break;
  }
}

// ---------------------------------------------------------------- the plan

struct CaptureJob {
  std::string id;
  std::string what;  // one line for the tables
  std::vector<std::string> args;  // after "skelcap"
  fs::path dir;
};

struct RunJob {
  std::string id;
  std::string capture_id;
  std::vector<std::string> args;  // after "skelcap"
  fs::path dir;
  int first_frame = 0;
  int num_frames = -1;  // -1 = the whole capture
};

struct Plan {
  std::vector<CaptureJob> captures;
  std::vector<RunJob> runs;
  const CaptureJob& Capture(const std::string& id) const {
    for (const CaptureJob& c : captures)
      if (c.id == id) return c;
    SKELCAP_THROW("bench: no capture '" << id << "'");
  }
  const RunJob* Run(const std::string& id) const {
    for (const RunJob& r : runs)
      if (r.id == id) return &r;
    return nullptr;
  }
};

std::string Percent(double f) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.0f", f * 100.0);
  return buf;
}

// The noise levels of experiment 4 (synth/noise.h): holes carve the hull
// (a false negative in any view removes the volume), blobs are false
// positives that the intersection mostly filters, jitter moves the outline.
struct NoiseLevel {
  const char* id;
  const char* what;
  std::vector<std::string> synth_args;
};
const std::vector<NoiseLevel>& NoiseLevels() {
  static const std::vector<NoiseLevel> levels = {
      {"noise_moderate", "1 hole r 4 px, 2 blobs r 6 px per mask, jitter 1.5 px",
       {"--holes", "1", "--hole-radius", "4", "--blobs", "2", "--blob-radius", "6", "--jitter", "1.5"}},
      {"noise_strong", "3 holes r 6 px, 5 blobs r 10 px per mask, jitter 3 px, shadow blob r 0.3 m",
       {"--holes", "3", "--hole-radius", "6", "--blobs", "5", "--blob-radius", "10", "--jitter", "3",
        "--shadow-blob"}},
  };
  return levels;
}

const std::vector<std::string>& Predictions() {
  static const std::vector<std::string> p = {"previous", "constant_velocity", "particle_filter"};
  return p;
}

std::vector<NoiseLevel> ActiveNoise(const BenchOptions& o) {
  const auto& all = NoiseLevels();
  return {all.begin(), all.begin() + std::min<size_t>(all.size(), static_cast<size_t>(o.noise_levels))};
}

std::vector<std::string> KickPredictions(const BenchOptions& o) {
  return o.predictions_on_kick ? Predictions() : std::vector<std::string>{"previous"};
}

Plan MakePlan(const BenchOptions& o) {
  Plan plan;
  const fs::path root = o.cache / ModeName(o.mode);
  const fs::path data = DataDir();
  auto capture = [&](const std::string& id, const std::string& what, std::vector<std::string> extra) {
    CaptureJob c;
    c.id = id;
    c.what = what;
    c.dir = root / "captures" / id;
    c.args = {"synth", "--out", c.dir.string(), "--threads", "1"};
    c.args.insert(c.args.end(), extra.begin(), extra.end());
    plan.captures.push_back(std::move(c));
  };
  auto frames_arg = [](int n) { return std::vector<std::string>{"--frames", std::to_string(n)}; };
  auto cat = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };

  const std::string kick_bvh = (data / "motions" / "cmu" / "10_06.bvh").string();
  std::vector<std::string> walk_args = o.walk_frames > 0 ? frames_arg(o.walk_frames) : std::vector<std::string>{};
  if (!o.colour_images) walk_args.push_back("--no-images");
  capture("walk", "standard walk, CMU 104_22, 27 fps, 6 cameras 780x580, exact masks" +
                      std::string(o.colour_images ? " + colour images" : ""),
          walk_args);
  if (o.kick) {
    std::vector<std::string> kick_args = {"--motion", kick_bvh, "--no-images"};
    if (o.kick_frames > 0) kick_args = cat(kick_args, frames_arg(o.kick_frames));
    capture("kick27", "kick, CMU 10_06, 27 fps, exact masks", kick_args);
    // 13.5 fps samples the motion at t = 2k/27 s: exactly every other frame of
    // the 27 fps capture (synth/actor.h resamples the BVH at (first + i) / fps).
    std::vector<std::string> half_args = {"--motion", kick_bvh, "--no-images", "--fps", "13.5"};
    if (o.kick_frames > 0) half_args = cat(half_args, frames_arg((o.kick_frames + 1) / 2));
    capture("kick13", "kick, CMU 10_06, every other frame (13.5 fps), exact masks", half_args);
  }
  for (const NoiseLevel& n : ActiveNoise(o))
    capture(n.id, std::string("walk, frames 0-") + std::to_string(o.subset_frames - 1) + ", noisy masks: " + n.what,
            cat(cat({"--no-images", "--seed", "2"}, frames_arg(o.subset_frames)), n.synth_args));

  auto run = [&](const std::string& id, const std::string& capture_id, int first, int num,
                 std::vector<std::string> extra) {
    RunJob r;
    r.id = id;
    r.capture_id = capture_id;
    r.dir = root / "runs" / id;
    r.first_frame = first;
    r.num_frames = num;
    r.args = {"track", plan.Capture(capture_id).dir.string(), "--out", r.dir.string(), "--quiet",
              "--threads", "1"};
    if (num > 0) r.args = cat(r.args, {"--frames", std::to_string(first) + ":" + std::to_string(first + num)});
    r.args.insert(r.args.end(), extra.begin(), extra.end());
    for (const std::string& t : o.track_options) {
      const size_t eq = t.find('=');
      r.args.push_back("--" + t.substr(0, eq));
      r.args.push_back(t.substr(eq + 1));
    }
    plan.runs.push_back(std::move(r));
  };
  // Most important first, so that a --deadline cuts the least useful runs
  // (extra seeds, the predictions on the walk), never a whole experiment:
  // 1 + 6: the walk from exact masks (its report.json gives the stage times).
  run("walk", "walk", 0, -1, {});
  // 2: the kick at both rates (previous pose, the default).
  if (o.kick) {
    run("kick27_previous", "kick27", 0, -1, {"--tracker.prediction", "previous", "--tracker.fps", "27"});
    run("kick13_previous", "kick13", 0, -1, {"--tracker.prediction", "previous", "--tracker.fps", "13.5"});
  }
  // 3: model-size error on the walk subset, seed after seed over the levels.
  auto size_runs = [&](int s) {
    for (double e : o.size_errors) {
      char v[32];
      std::snprintf(v, sizeof v, "%g", e);
      run("size" + Percent(e) + "_seed" + std::to_string(s), "walk", 0, o.subset_frames,
          {"--track.segment_length_error", v, "--track.segment_length_seed", std::to_string(s)});
    }
  };
  size_runs(1);
  // 4: noisy masks; colour images through background subtraction (subset).
  for (const NoiseLevel& n : ActiveNoise(o)) run(n.id, n.id, 0, -1, {});
  if (o.colour_images) run("walk_images", "walk", 0, o.subset_frames, {"--silhouettes.use_masks", "false"});
  // 5: the other predictions on the kick.
  if (o.kick)
    for (const std::string& p : KickPredictions(o)) {
      if (p == "previous") continue;
      run("kick27_" + p, "kick27", 0, -1, {"--tracker.prediction", p, "--tracker.fps", "27"});
      run("kick13_" + p, "kick13", 0, -1, {"--tracker.prediction", p, "--tracker.fps", "13.5"});
    }
  for (int s = 2; s <= o.seeds; ++s) size_runs(s);
  // 5: the predictions on the walk subset.
  if (o.predictions_on_walk)
    for (const std::string& p : {std::string("constant_velocity"), std::string("particle_filter")})
      run("walk_" + p, "walk", 0, o.subset_frames, {"--tracker.prediction", p});
  return plan;
}

// ---------------------------------------------------------------- processes

std::string Quote(const std::string& a) {
  if (!a.empty() && a.find_first_of(" \t\"'\\$`*?[]{}()<>|&;#~") == std::string::npos) return a;
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string CommandText(const std::vector<std::string>& args) {
  std::string s = "skelcap";
  for (const std::string& a : args) s += " " + Quote(a);
  return s;
}

std::string ReadText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "";
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path SelfExe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  SKELCAP_REQUIRE(!ec, "bench: cannot find the skelcap binary (/proc/self/exe): " << ec.message());
  return p;
}

// Identifies the binary that made a run: a rebuilt skelcap redoes the runs.
std::string BinaryIdentity() {
  struct stat st {};
  const fs::path exe = SelfExe();
  SKELCAP_REQUIRE(::stat(exe.c_str(), &st) == 0, "bench: cannot stat " << exe.string());
  std::ostringstream os;
  os << exe.string() << " size " << st.st_size << " mtime " << st.st_mtim.tv_sec;
  return os.str();
}

struct Job {
  std::string id;
  std::vector<std::string> args;
  fs::path dir;
  std::string stamp;  // written to dir/bench_stamp.txt after success
  bool cached = false;
  bool ok = false;
  double wall_s = 0.0;
  std::string error;
};

Job MakeJob(const std::string& id, const std::vector<std::string>& args, const fs::path& dir,
            const std::string& stamp) {
  Job j;
  j.id = id;
  j.args = args;
  j.dir = dir;
  j.stamp = stamp;
  return j;
}

constexpr const char* kStampFile = "bench_stamp.txt";
// Everything after this line of the markdown file is kept when it is rewritten.
constexpr const char* kNotesMarker = "<!-- skelcap bench: end of the generated tables; notes below are kept -->";

// Runs the jobs, at most `parallel` at once, each `skelcap <args>` with
// stdout and stderr in dir/log.txt. A job whose stamp matches is skipped.
void RunJobs(std::vector<Job>* jobs, int parallel, bool fresh, const char* what,
             std::chrono::steady_clock::time_point deadline) {
  const fs::path exe = SelfExe();
  struct Running {
    size_t index;
    std::chrono::steady_clock::time_point start;
  };
  std::map<pid_t, Running> running;
  size_t next = 0;
  int done = 0, to_do = 0;
  for (Job& j : *jobs) {
    j.cached = !fresh && ReadText(j.dir / kStampFile) == j.stamp;
    j.ok = j.cached;
    if (!j.cached) ++to_do;
  }
  if (to_do < static_cast<int>(jobs->size()))
    std::fprintf(stderr, "bench: %zu %s cached\n", jobs->size() - to_do, what);
  auto launch = [&](size_t i) {
    Job& j = (*jobs)[i];
    // A fresh folder: files of an earlier run with other options (more
    // frames, say) must not survive into this one.
    std::error_code ec;
    fs::remove_all(j.dir, ec);
    SKELCAP_REQUIRE(!ec, j.dir.string() << ": cannot clear the folder: " << ec.message());
    fs::create_directories(j.dir, ec);
    SKELCAP_REQUIRE(!ec, j.dir.string() << ": cannot create the folder: " << ec.message());
    const fs::path log = j.dir / "log.txt";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    std::vector<std::string> argv_s = {exe.string()};
    argv_s.insert(argv_s.end(), j.args.begin(), j.args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    SKELCAP_REQUIRE(rc == 0, "bench: cannot start " << exe.string() << " for " << j.id << ": " << std::strerror(rc));
    running[pid] = {i, std::chrono::steady_clock::now()};
  };
  while (true) {
    while (static_cast<int>(running.size()) < parallel && next < jobs->size()) {
      Job& j = (*jobs)[next];
      if (!j.cached && std::chrono::steady_clock::now() > deadline) {
        j.error = "not run (deadline)";
        std::fprintf(stderr, "bench: %s %s not started: deadline\n", what, j.id.c_str());
      } else if (!j.cached) {
        launch(next);
      }
      ++next;
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      SKELCAP_THROW("bench: waitpid failed: " << std::strerror(errno));
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    Job& j = (*jobs)[it->second.index];
    j.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.start).count();
    running.erase(it);
    ++done;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      j.ok = true;
      WriteFileAtomic(j.dir / kStampFile, j.stamp);
      std::fprintf(stderr, "bench: %s %d/%d %s done in %.0f s\n", what, done, to_do, j.id.c_str(), j.wall_s);
    } else {
      std::string log = ReadText(j.dir / "log.txt");
      if (log.size() > 600) log = "..." + log.substr(log.size() - 600);
      j.error = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                  : "killed by signal " + std::to_string(WTERMSIG(status));
      j.error += ": " + log;
      std::fprintf(stderr, "bench: %s %s FAILED (%s)\n", what, j.id.c_str(), j.error.c_str());
    }
  }
}

// ---------------------------------------------------------------- results

// The rows of `table` with frame numbers in [lo, hi).
JointTable FrameRange(const JointTable& table, int lo, int hi) {
  JointTable out;
  for (const JointTable::Row& r : table.rows)
    if (r.frame >= lo && r.frame < hi) out.rows.push_back(r);
  return out;
}

struct RunResult {
  bool ok = false;
  std::string error;
  json report;         // report.json
  EvalResult eval;     // over the run's frames
  double wall_s = 0.0;  // of the process; 0 when cached
  bool cached = false;
};

// Evaluates the run's joints3d.csv on the frames [lo, hi) of the truth
// (hi = -1: every frame the run tracked).
EvalResult EvaluateRun(const RunJob& run, const CaptureJob& capture, int lo, int hi) {
  const JointTable pred = ReadJointTable(run.dir / "joints3d.csv");
  const JointTable truth = ReadJointTable(capture.dir / "gt" / "joints3d.csv");
  if (hi < 0) {
    hi = run.num_frames > 0 ? run.first_frame + run.num_frames : std::numeric_limits<int>::max();
  }
  const JointTable p = FrameRange(pred, lo, hi), t = FrameRange(truth, lo, hi);
  return EvaluateJoints(p, t);
}

std::string Mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", m * 1e3);
  return buf;
}
std::string Fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string Pct(double f) { return Fixed(100.0 * f, 1) + " %"; }

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string Shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return "";
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  ::pclose(p);
  return Trim(out);
}

std::string LoadAverage() { return Trim(ReadText("/proc/loadavg")); }

std::string CpuModel() {
  std::istringstream in(ReadText("/proc/cpuinfo"));
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return Trim(line.substr(line.find(':') + 2));
  return "unknown CPU";
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

class Report {
 public:
  Report(const BenchOptions& o, const Plan& plan, const std::map<std::string, RunResult>& results)
      : o_(o), plan_(plan), results_(results) {}

  const RunResult* Get(const std::string& id) const {
    auto it = results_.find(id);
    return it == results_.end() || !it->second.ok ? nullptr : &it->second;
  }
  // "failed" / "not run" cells for a missing run.
  std::string Missing(const std::string& id) const {
    auto it = results_.find(id);
    if (it == results_.end()) return "not run";
    return it->second.error.rfind("not run", 0) == 0 ? it->second.error : "failed";
  }
  static std::string Mistracked(const EvalResult& e) {
    return std::to_string(e.mistracked_frames) + " / " + std::to_string(e.truth_frames);
  }
  static int Lost(const RunResult& r) { return r.report.value("lost_frames", 0); }
  static int Reinit(const RunResult& r) { return r.report.value("reinitialized_frames", 0); }
  static int HullFailed(const RunResult& r) { return r.report.value("hull_failed_frames", 0); }
  static double StageMs(const RunResult& r, const char* stage, const char* stat) {
    return r.report["stage_times"][stage].value(stat, 0.0);
  }

  std::string RowOf(const std::string& label, const std::string& id) const {
    const RunResult* r = Get(id);
    if (r == nullptr) return "| " + label + " | " + Missing(id) + " | | | | | | | |\n";
    const EvalResult& e = r->eval;
    return "| " + label + " | " + std::to_string(e.truth_frames) + " | " + Mm(e.mpjpe_m) + " | " + Mm(e.median_m) +
           " | " + Pct(e.pck.size() > 1 ? e.pck[1] : 0.0) + " | " + Mistracked(e) + " | " +
           Off(e) + " | " + std::to_string(Lost(*r)) + " / " + std::to_string(Reinit(*r)) + " | " +
           std::to_string(HullFailed(*r)) + " |\n";
  }
  // Frames with a bone more than 30° off the truth's direction (eval/metrics.h:
  // independent of the model's lengths, the closest to the paper's by-eye
  // "partially mistracked"), or without a pose.
  static std::string Off(const EvalResult& e) {
    return std::to_string(e.bone_off_frames) + " / " + std::to_string(e.truth_frames) + " (mean " +
           Fixed(e.mean_bone_rad * 180.0 / M_PI, 1) + "°)";
  }
  static std::string RowHeader(const std::string& first) {
    return "| " + first +
           " | frames | MPJPE mm | median mm | PCK@100 mm | mistracked (a joint > 100 mm) | a bone > 30° off "
           "(mean bone error) | lost / re-init | hull mesh failed |\n|---|---|---|---|---|---|---|---|---|\n";
  }

  std::string Markdown() const {
    std::ostringstream md;
    md << "# The paper's experiments on synthetic captures (issue 8)\n\n";
    md << "Written by `skelcap bench` (src/skelcap/cli/cmd_bench.cc); do not edit by hand, re-run it:\n\n";
    md << "```bash\n" << o_.command_line << "\n```\n\n";
    md << "- mode **" << ModeName(o_.mode) << "**, finished " << UtcNow() << ", commit " << commit_ << "\n";
    md << "- machine: " << CpuModel() << ", " << std::thread::hardware_concurrency()
       << " cores; load average (1/5/15 min, runnable/total, last pid) at the start `" << load_start_
       << "`, at the end `" << LoadAverage() << "`\n";
    md << "- " << o_.jobs << " run(s) at once, each `--threads 1`; bench wall time " << Fixed(wall_s_ / 60.0, 1)
       << " min (" << cached_runs_ << " of " << plan_.runs.size() << " runs reused from the cache "
       << (o_.cache / ModeName(o_.mode)).string() << ")\n";
    if (!o_.track_options.empty()) {
      md << "- **not the defaults**: every track run also has";
      for (const std::string& t : o_.track_options) md << " `--" << t.substr(0, t.find('=')) << " " << t.substr(t.find('=') + 1) << "`";
      md << "\n";
    }
    md << "- truth: the synthetic captures' gt/joints3d.csv (exact). Mistracked: a frame with any of the 15 joints "
          "more than 100 mm from the truth, or without a pose (the paper judged by eye). Times are wall-clock ms per "
          "frame of one process on one thread, while the other runs (and, on a shared machine, other work) used the "
          "other core.\n\n";
    md << "Captures (`skelcap synth`, made once and reused):\n\n| id | what | command |\n|---|---|---|\n";
    for (const CaptureJob& c : plan_.captures) md << "| " << c.id << " | " << c.what << " | `" << CommandText(c.args) << "` |\n";
    md << "\n";

    Walk(md);
    Kick(md);
    ModelSize(md);
    Noise(md);
    PredictionTable(md);
    Timing(md);

    md << "## Every run\n\n| run | frames | wall s | fps | command |\n|---|---|---|---|---|\n";
    for (const RunJob& run : plan_.runs) {
      const RunResult* r = Get(run.id);
      md << "| " << run.id << " | ";
      if (r == nullptr) {
        md << Missing(run.id) << " | | | `" << CommandText(run.args) << "` |\n";
        continue;
      }
      md << r->report.value("frames", 0) << " | " << Fixed(r->report.value("wall_s", 0.0), 1) << " | "
         << Fixed(r->report.value("fps", 0.0), 2) << " | `" << CommandText(run.args) << "` |\n";
    }
    md << "\nEvaluate any run by hand: `skelcap eval <cache>/runs/<run>/joints3d.csv <capture>/gt/joints3d.csv` "
          "(for a partial run, only its frames count here).\n";
    return md.str();
  }

  void Walk(std::ostringstream& md) const {
    md << "## 1. Walk (paper: 6 of 400 frames partially mistracked, judged by eye)\n\n";
    md << RowHeader("input");
    md << RowOf("exact masks", "walk");
    md << "\nPer joint (MPJPE, mm, exact masks):\n\n| joint | MPJPE mm | joint | MPJPE mm | joint | MPJPE mm |\n"
          "|---|---|---|---|---|---|\n";
    const RunResult* m = Get("walk");
    for (int k = 0; k < kNumJoints; k += 3) {
      md << "|";
      for (int c = k; c < std::min(k + 3, static_cast<int>(kNumJoints)); ++c)
        md << " " << kJointNames[c] << " | " << (m ? Mm(m->eval.per_joint_mpjpe_m[c]) : Missing("walk")) << " |";
      md << "\n";
    }
    if (m != nullptr && !m->eval.worst_frames.empty()) {
      md << "\nWorst frames (exact masks): ";
      for (size_t i = 0; i < std::min<size_t>(5, m->eval.worst_frames.size()); ++i) {
        const FrameError& f = m->eval.worst_frames[i];
        md << (i ? ", " : "") << f.frame << " (mean " << Mm(f.mean_m) << " mm, max " << Mm(f.max_m) << " mm at "
           << (f.worst_joint >= 0 ? kJointNames[f.worst_joint] : "?") << ")";
      }
      md << "; estimated height " << Fixed(m->report.value("height_m", 0.0), 3) << " m (truth 1.750).\n";
    }
    md << "\n";
  }

  void Kick(std::ostringstream& md) const {
    md << "## 2. Fast kick (paper: \"behaves well\", even without prediction)\n\n";
    if (!o_.kick) {
      md << "Not in this mode.\n\n";
      return;
    }
    md << RowHeader("capture, prediction");
    for (const std::string& p : KickPredictions(o_)) md << RowOf("27 fps, " + p, "kick27_" + p);
    for (const std::string& p : KickPredictions(o_)) md << RowOf("13.5 fps (every other frame), " + p, "kick13_" + p);
    md << "\n";
  }

  void ModelSize(std::ostringstream& md) const {
    md << "## 3. Model-size error (paper: few mistracked frames up to 20 %, 30 of 400 at 30 %)\n\n";
    md << "Every one of the 12 segment lengths of the model made too long or too short by the error "
          "(random sign per segment and seed: `--track.segment_length_error E --track.segment_length_seed S`, "
          "body/model_perturbation.h); walk frames 0-"
       << o_.subset_frames - 1 << ", exact masks, estimated height.\n\n";
    md << "A joint position is off by the length error even when the pose is right (a 20 % shorter thigh and shin "
          "move the ankle by up to 17 cm), so the bone-direction count (a bone more than 30° off, or no pose) is "
          "the one to compare with the paper's by-eye judgement.\n\n";
    md << "| size error | seeds | frames with a bone > 30° off, per seed | mean | frames with a joint > 100 mm, per "
          "seed | MPJPE mm (mean over seeds) | lost per seed |\n|---|---|---|---|---|---|---|\n";
    // 0 %: the walk run on the same frames.
    if (const RunResult* w = Get("walk")) {
      const EvalResult e = EvaluateRun(*plan_.Run("walk"), plan_.Capture("walk"), 0, o_.subset_frames);
      md << "| 0 % | - | " << e.bone_off_frames << " (of " << e.truth_frames << ") | " << e.bone_off_frames << " | "
         << Mistracked(e) << " | " << Mm(e.mpjpe_m) << " | (whole walk: " << Lost(*w) << ") |\n";
    } else {
      md << "| 0 % | " << Missing("walk") << " | | | | | |\n";
    }
    for (double err : o_.size_errors) {
      std::string per_seed, per_seed_dir, lost;
      double sum_mis = 0.0, sum_off = 0.0, sum_mpjpe = 0.0;
      int n = 0, total = 0;
      for (int s = 1; s <= o_.seeds; ++s) {
        const std::string id = "size" + Percent(err) + "_seed" + std::to_string(s);
        const RunResult* r = Get(id);
        per_seed += (s > 1 ? ", " : "") + (r ? std::to_string(r->eval.mistracked_frames) : Missing(id));
        per_seed_dir += (s > 1 ? ", " : "") + (r ? std::to_string(r->eval.bone_off_frames) : Missing(id));
        if (r) sum_off += r->eval.bone_off_frames;
        lost += (s > 1 ? ", " : "") + (r ? std::to_string(Lost(*r)) : std::string("-"));
        if (r) {
          sum_mis += r->eval.mistracked_frames;
          sum_mpjpe += r->eval.mpjpe_m;
          total = r->eval.truth_frames;
          ++n;
        }
      }
      md << "| " << Percent(err) << " % | " << n << " | " << per_seed_dir << " (of " << total << ") | "
         << (n ? Fixed(sum_off / n, 1) : "-") << " | " << per_seed << " (mean " << (n ? Fixed(sum_mis / n, 1) : "-")
         << ") | " << (n ? Mm(sum_mpjpe / n) : "-") << " | " << lost << " |\n";
    }
    md << "\n";
  }

  void Noise(std::ostringstream& md) const {
    md << "## 4. Noisy silhouettes and colour images\n\n";
    md << RowHeader("input");
    if (Get("walk")) {
      const EvalResult e = EvaluateRun(*plan_.Run("walk"), plan_.Capture("walk"), 0, o_.subset_frames);
      const RunResult* w = Get("walk");
      md << "| exact masks, frames 0-" << o_.subset_frames - 1 << " | " << e.truth_frames << " | " << Mm(e.mpjpe_m)
         << " | " << Mm(e.median_m) << " | " << Pct(e.pck.size() > 1 ? e.pck[1] : 0.0) << " | " << Mistracked(e)
         << " | " << Off(e) << " | (whole walk: " << Lost(*w) << " / " << Reinit(*w) << ") | (whole walk: " << HullFailed(*w) << ") |\n";
    }
    for (const NoiseLevel& n : ActiveNoise(o_)) md << RowOf(std::string("noisy masks: ") + n.what, n.id);
    if (plan_.Run("walk_images"))
      md << RowOf("colour images (Horprasert background subtraction of the plates), frames 0-" +
                      std::to_string(o_.subset_frames - 1),
                  "walk_images");
    md << "\n";
  }

  void PredictionTable(std::ostringstream& md) const {
    md << "## 5. Previous pose vs constant velocity vs particle filter (paper: no prediction is best for limbs; "
          "1000 particles did not help)\n\n";
    md << "| capture | prediction | frames | MPJPE mm | a joint > 100 mm | a bone > 30° off | lost / re-init | fit ms "
          "median | fit ms p95 |\n|---|---|---|---|---|---|---|---|---|\n";
    auto row = [&](const std::string& cap, const std::string& pred, const std::string& id, const EvalResult* e_over) {
      const RunResult* r = Get(id);
      if (r == nullptr) {
        md << "| " << cap << " | " << pred << " | " << Missing(id) << " | | | | | | |\n";
        return;
      }
      const EvalResult& e = e_over ? *e_over : r->eval;
      md << "| " << cap << " | " << pred << " | " << e.truth_frames << " | " << Mm(e.mpjpe_m) << " | "
         << Mistracked(e) << " | " << Off(e) << " | " << Lost(*r) << " / " << Reinit(*r) << " | " << Fixed(StageMs(*r, "fit", "median_ms"), 1)
         << " | " << Fixed(StageMs(*r, "fit", "p95_ms"), 1) << " |\n";
    };
    if (o_.kick) {
      for (const std::string& p : KickPredictions(o_)) row("kick 27 fps", p, "kick27_" + p, nullptr);
      for (const std::string& p : KickPredictions(o_)) row("kick 13.5 fps", p, "kick13_" + p, nullptr);
    }
    if (o_.predictions_on_walk) {
      const std::string range = "walk 0-" + std::to_string(o_.subset_frames - 1);
      if (Get("walk")) {
        const EvalResult e = EvaluateRun(*plan_.Run("walk"), plan_.Capture("walk"), 0, o_.subset_frames);
        row(range, "previous", "walk", &e);
      }
      for (const std::string& p : {std::string("constant_velocity"), std::string("particle_filter")})
        row(range, p, "walk_" + p, nullptr);
    }
    md << "\nfit times of the previous-pose rows on the walk are over the whole walk run.\n\n";
  }

  void Timing(std::ostringstream& md) const {
    md << "## 6. Time per stage (paper: hull 70 ms latency, skeleton data 60 ms for 2000 points, tracking about "
          "1 s per frame, Opteron 2 GHz)\n\n";
    const RunResult* w = Get("walk");
    if (w == nullptr) {
      md << "The walk run " << Missing("walk") << ".\n\n";
      return;
    }
    md << "From the walk run's report.json (exact masks, one thread, " << w->report.value("frames", 0)
       << " frames):\n\n| stage | paper ms | median ms | p95 ms | mean ms |\n|---|---|---|---|---|\n";
    const std::vector<std::pair<const char*, const char*>> stages = {
        {"silhouettes", "- (read masks, contours)"}, {"hull", "70"}, {"medial", "60"}, {"fit", "~1000"}, {"total", "~1130"}};
    for (const auto& [stage, paper] : stages)
      md << "| " << stage << " | " << paper << " | " << Fixed(StageMs(*w, stage, "median_ms"), 1) << " | "
         << Fixed(StageMs(*w, stage, "p95_ms"), 1) << " | " << Fixed(StageMs(*w, stage, "mean_ms"), 1) << " |\n";
    md << "\nEnd to end " << Fixed(w->report.value("fps", 0.0), 2) << " fps (wall " << Fixed(w->report.value("wall_s", 0.0), 1)
       << " s, including reading and writing).";
    if (const RunResult* c = Get("walk_images"))
      md << " From colour images: silhouettes " << Fixed(StageMs(*c, "silhouettes", "median_ms"), 1)
         << " ms median (background subtraction of 6 views), total " << Fixed(StageMs(*c, "total", "median_ms"), 1)
         << " ms.";
    md << " Target (issue 8): 10 ms per frame end to end on one core.\n\n";
  }

  std::string commit_;
  std::string load_start_;
  double wall_s_ = 0.0;
  int cached_runs_ = 0;

 private:
  const BenchOptions& o_;
  const Plan& plan_;
  const std::map<std::string, RunResult>& results_;
};

// ---------------------------------------------------------------- the command

int RunBench(const BenchOptions& o) {
  o.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string load_start = LoadAverage();
  const Plan plan = MakePlan(o);
  const std::string binary = BinaryIdentity();

  // A capture's stamp names the cache and the data folder by placeholders, so
  // that a cache whose captures/ is a link to another checkout's (or another
  // cache's) captures finds them current instead of synthesizing them again
  // over the shared folder.
  const std::string cache_root = (o.cache / ModeName(o.mode)).string();
  const std::string data_root = DataDir().string();
  auto portable = [&](std::string text) {
    for (const auto& [from, to] : {std::pair{cache_root, std::string("<cache>")}, std::pair{data_root, std::string("<data>")}}) {
      if (from.empty()) continue;
      for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
        text.replace(at, from.size(), to);
    }
    return text;
  };
  std::vector<Job> capture_jobs;
  for (const CaptureJob& c : plan.captures)
    capture_jobs.push_back(MakeJob(c.id, c.args, c.dir, portable(CommandText(c.args)) + "\n"));
  const auto deadline = o.deadline_min > 0.0
                            ? t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(60.0 * o.deadline_min))
                            : std::chrono::steady_clock::time_point::max();
  RunJobs(&capture_jobs, o.jobs, o.fresh, "capture", std::chrono::steady_clock::time_point::max());
  std::set<std::string> bad_captures;
  for (const Job& j : capture_jobs)
    if (!j.ok) bad_captures.insert(j.id);

  std::vector<Job> run_jobs;
  std::vector<const RunJob*> run_of_job;
  for (const RunJob& r : plan.runs) {
    if (bad_captures.count(r.capture_id)) continue;
    run_jobs.push_back(MakeJob(r.id, r.args, r.dir, CommandText(r.args) + "\n" + binary + "\n"));
    run_of_job.push_back(&r);
  }
  RunJobs(&run_jobs, o.jobs, o.fresh, "run", deadline);

  std::map<std::string, RunResult> results;
  int failures = static_cast<int>(bad_captures.size()), cached = 0;
  for (size_t i = 0; i < run_jobs.size(); ++i) {
    const Job& j = run_jobs[i];
    const RunJob& r = *run_of_job[i];
    RunResult& res = results[r.id];
    res.cached = j.cached;
    res.wall_s = j.wall_s;
    cached += j.cached ? 1 : 0;
    if (!j.ok) {
      res.error = j.error;
      if (j.error.rfind("not run", 0) != 0) ++failures;  // a deadline skip is not a failure
      continue;
    }
    try {
      res.report = json::parse(ReadText(r.dir / "report.json"));
      SKELCAP_REQUIRE(res.report.value("format", "") == "skelcap-track-report",
                      (r.dir / "report.json").string() << ": not a skelcap track report");
      res.eval = EvaluateRun(r, plan.Capture(r.capture_id), r.first_frame, -1);
      WriteFileAtomic(r.dir / "eval.json", res.eval.ToJson().dump(2) + "\n");
      const int expected = r.num_frames > 0 ? r.num_frames : res.report.value("frames", -1);
      SKELCAP_REQUIRE(res.eval.truth_frames == expected && res.report.value("frames", -1) == expected,
                      r.id << ": evaluated " << res.eval.truth_frames << " truth frames, the run tracked "
                           << res.report.value("frames", -1) << ", expected " << expected);
      res.ok = true;
    } catch (const std::exception& e) {
      res.error = e.what();
      ++failures;
      std::fprintf(stderr, "bench: run %s: %s\n", r.id.c_str(), e.what());
    }
  }
  for (const std::string& id : bad_captures)
    for (const RunJob& r : plan.runs)
      if (r.capture_id == id) results[r.id].error = "capture " + id + " failed";

  Report report(o, plan, results);
  report.commit_ = Shell("git -C '" + DataDir().parent_path().string() + "' log -1 --format=%h 2>/dev/null");
  if (report.commit_.empty()) report.commit_ = "unknown";
  if (!Shell("git -C '" + DataDir().parent_path().string() + "' status --porcelain --untracked-files=no -- src 2>/dev/null")
           .empty())
    report.commit_ += " (with uncommitted changes in src/)";
  report.load_start_ = load_start;
  report.cached_runs_ = cached;
  report.wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Hand-written notes below the marker in an existing file are kept.
  std::string md = report.Markdown() + "\n" + kNotesMarker + "\n";
  const std::string previous = ReadText(o.out);
  const size_t marker = previous.find(kNotesMarker);
  if (marker != std::string::npos) md += previous.substr(marker + std::strlen(kNotesMarker) + 1);
  if (o.out.has_parent_path()) fs::create_directories(o.out.parent_path());
  WriteFileAtomic(o.out, md);

  json summary;
  summary["format"] = "skelcap-bench";
  summary["version"] = 1;
  summary["mode"] = ModeName(o.mode);
  for (const RunJob& r : plan.runs) {
    auto it = results.find(r.id);
    json j;
    j["command"] = CommandText(r.args);
    if (it != results.end() && it->second.ok) {
      j["eval"] = it->second.eval.ToJson();
      j["report"] = it->second.report;
    } else {
      j["error"] = it == results.end() ? "not run" : it->second.error;
    }
    summary["runs"][r.id] = j;
  }
  WriteFileAtomic(o.cache / ModeName(o.mode) / "bench.json", summary.dump(2) + "\n");
  std::printf("bench: %zu runs (%d reused), %d failed; tables in %s, all results in %s\n", plan.runs.size(), cached,
              failures, o.out.string().c_str(), (o.cache / ModeName(o.mode) / "bench.json").string().c_str());
  return failures;
}

void Setup(CLI::App& app) {
  auto opts = std::make_shared<BenchOptions>();
  auto flags = std::make_shared<std::map<std::string, std::string>>();
  auto* cmd = app.add_subcommand(
      "bench",
      "Run the paper's experiments (full mode: ~3300 tracked frames, 10-30 min on 2 cores; walk, fast kick, model-size error, noisy silhouettes and colour images, "
      "predictions, time per stage) on synthetic captures and write the markdown tables");
  auto mode_flags = std::make_shared<std::array<bool, 2>>();  // quick, smoke
  auto* quick = cmd->add_flag("--quick", (*mode_flags)[0], "Few frames and seeds (minutes)");
  cmd->add_flag("--smoke", (*mode_flags)[1], "A few frames, one run per experiment (seconds; the CTest test)")
      ->excludes(quick);
  cmd->add_option("--out,-o", opts->out, "Markdown file to write")->capture_default_str();
  cmd->add_option("--cache", opts->cache, "Cache folder for the captures and runs (<cache>/<mode>/)")
      ->capture_default_str();
  cmd->add_option("--jobs,-j", opts->jobs, "Processes at once (each track run uses one thread)")->capture_default_str();
  cmd->add_flag("--fresh", opts->fresh, "Redo every capture and run, ignoring the cache");
  cmd->add_option("--track-option", opts->track_options,
                  "section.key=value added to every track run as --section.key value (repeatable; a key of "
                  "`skelcap track --print-config`); use another --cache (its captures/ may be a link to the default "
                  "cache's) to keep the default runs");
  cmd->add_option("--deadline-min", opts->deadline_min,
                  "Start no run after this many minutes (running ones finish; the tables say which were not run); "
                  "0 = no limit")
      ->capture_default_str();
  for (const char* name : {"--walk-frames", "--subset-frames", "--kick-frames", "--seeds"})
    cmd->add_option_function<int>(
        name, [flags, n = std::string(name)](const int& v) { (*flags)[n] = std::to_string(v); },
        "Override the mode's value (see the top of cmd_bench.cc)");
  cmd->callback([opts, flags, mode_flags] {
    BenchOptions o = *opts;
    const BenchMode m = (*mode_flags)[1] ? BenchMode::kSmoke : (*mode_flags)[0] ? BenchMode::kQuick : BenchMode::kFull;
    ApplyMode(m, &o);
    for (const auto& [name, value] : *flags) {
      const int v = std::stoi(value);
      if (name == "--walk-frames") o.walk_frames = v;
      if (name == "--subset-frames") o.subset_frames = v;
      if (name == "--kick-frames") o.kick_frames = v;
      if (name == "--seeds") o.seeds = v;
    }
    // The command as given (flags at their effective values).
    o.command_line = "skelcap bench";
    if (m != BenchMode::kFull) o.command_line += std::string(" --") + ModeName(m);
    for (const auto& [name, value] : *flags) o.command_line += " " + name + " " + value;
    if (o.deadline_min > 0.0) o.command_line += " --deadline-min " + Fixed(o.deadline_min, 0);
    for (const std::string& t : o.track_options) o.command_line += " --track-option " + Quote(t);
    o.command_line += " --jobs " + std::to_string(o.jobs) + " --cache " + Quote(o.cache.string()) + " --out " +
                      Quote(o.out.string()) + (o.fresh ? " --fresh" : "");
    const int failures = RunBench(o);
    SKELCAP_REQUIRE(failures == 0, "bench: " << failures << " capture(s) or run(s) failed (see above); the tables say which");
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(850, Setup);
}  // namespace skelcap::cli
