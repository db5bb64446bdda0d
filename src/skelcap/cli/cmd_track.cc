// `skelcap track <capture> --out <dir>`: the whole pipeline on a capture.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/pipeline/track_config.h"

namespace skelcap::cli {
namespace {

struct TrackArgs {
  std::string capture;
  std::string out;
  std::string config;
  bool print_config = false;
  std::string frames;  // "a:b"
  bool quiet = false;
  bool resume = false;
  TrackOptions defaults;  // bound to the flag table for the help text only
  std::map<std::string, std::string> flag_values;  // key -> text given on the command line
};

// Parses "a:b" (b exclusive; either side may be empty) into first/num.
void ApplyFrameRange(const std::string& text, TrackOptions* o) {
  const auto colon = text.find(':');
  SKELCAP_REQUIRE(colon != std::string::npos, "--frames: '" << text << "' is not of the form a:b");
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  try {
    o->first_frame = a.empty() ? 0 : std::stoi(a);
    o->num_frames = b.empty() ? -1 : std::stoi(b) - o->first_frame;
  } catch (const std::exception&) {
    SKELCAP_THROW("--frames: '" << text << "' is not of the form a:b");
  }
  SKELCAP_REQUIRE(o->first_frame >= 0 && (o->num_frames == -1 || o->num_frames >= 1),
                  "--frames: '" << text << "' is an empty or negative range");
}

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(fileno(stderr)) != 0) {}
  void operator()(int done, int total, const FrameRecord& r) {
    if (quiet_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double fps = s > 0 ? done / s : 0.0;
    const double eta = fps > 0 ? (total - done) / fps : 0.0;
    if (tty_) {
      const int width = 30;
      const int filled = total > 0 ? width * done / total : width;
      std::fprintf(stderr, "\r[%.*s%*s] %d/%d  %.1f fps  ETA %.0f s  %-14s", filled,
                   "##############################", width - filled, "", done, total, fps, eta,
                   FrameStatusName(r.track.status));
      if (done == total) std::fprintf(stderr, "\n");
    } else if (done == total || done % 50 == 0 || done == 1) {
      std::fprintf(stderr, "track: frame %d/%d, %.1f fps, ETA %.0f s\n", done, total, fps, eta);
    }
  }

 private:
  bool quiet_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  auto* cmd = app.add_subcommand("track",
                                 "Track a capture: silhouettes, visual hull, medial points, skeleton fit "
                                 "-> joints3d.csv, motion.bvh, motion.trc, poses.jsonl, report.json");
  cmd->add_option("capture", args->capture, "Capture folder (docs/FORMATS.md)");
  cmd->add_option("--out,-o", args->out, "Output folder");
  cmd->add_option("--config,-c", args->config, "TOML config file (see --print-config); flags override it");
  cmd->add_flag("--print-config", args->print_config,
                "Print the effective configuration with every default and exit");
  cmd->add_option("--frames", args->frames, "Frame index range a:b (b exclusive)");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->add_flag("--resume", args->resume,
                "Continue the interrupted run whose checkpoint.json is in --out (same capture and "
                "options; only --threads may change)");
  for (const ConfigEntry& e : TrackConfigEntries(&args->defaults)) {
    const std::string key = e.Key();
    std::string help = e.help;
    if (!e.choices.empty()) {
      help += " (";
      for (size_t i = 0; i < e.choices.size(); ++i) help += (i ? ", " : "") + e.choices[i];
      help += ")";
    }
    cmd->add_option_function<std::string>(
           "--" + key, [args, key](const std::string& v) { args->flag_values[key] = v; }, help)
        ->default_str(e.get())
        ->group(e.section + " options");
  }
  // Short forms of the most used options.
  cmd->add_option_function<std::string>(
      "--height", [args](const std::string& v) { args->flag_values["track.height_m"] = v; },
      "Body height in metres (= --track.height_m; default: estimated)");
  cmd->add_option_function<std::string>(
      "--threads,-j", [args](const std::string& v) { args->flag_values["track.threads"] = v; },
      "Threads (= --track.threads)");
  cmd->add_flag_callback("--save-hulls", [args] { args->flag_values["track.save_hulls"] = "true"; },
                         "Write hulls/NNNNNN.ply (= --track.save_hulls true)");
  cmd->add_flag_callback("--save-medial", [args] { args->flag_values["track.save_medial"] = "true"; },
                         "Write medial/NNNNNN.ply (= --track.save_medial true)");

  cmd->callback([args] {
    TrackOptions options;
    if (!args->config.empty()) LoadTrackConfig(args->config, &options);
    std::vector<ConfigEntry> entries = TrackConfigEntries(&options);
    for (const auto& [key, value] : args->flag_values)
      for (ConfigEntry& e : entries)
        if (e.Key() == key) e.set(value);
    if (!args->frames.empty()) ApplyFrameRange(args->frames, &options);
    options.resume = args->resume;
    if (args->print_config) {
      options.Check();
      std::printf("%s", TrackConfigToml(options).c_str());
      return;
    }
    SKELCAP_REQUIRE(!args->capture.empty(), "track: give the capture folder");
    SKELCAP_REQUIRE(!args->out.empty(), "track: give the output folder (--out)");
    Progress progress(args->quiet);
    const TrackSummary s = TrackCapture(args->capture, args->out, options,
                                        [&](int d, int t, const FrameRecord& r) { progress(d, t, r); });
    for (const std::string& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (s.resumed_from >= 0) std::printf("resumed at frame index %d\n", s.resumed_from);
    std::printf("%s", s.Report().c_str());
    std::printf("outputs in %s: joints3d.csv motion.bvh motion.trc poses.jsonl report.json\n",
                args->out.c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(300, Setup);
}  // namespace skelcap::cli
