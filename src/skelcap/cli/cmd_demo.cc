// `skelcap demo`: the whole tool in one command. It describes the bundled
// real 4-camera capture, makes the standard synthetic walk (MakeHuman body,
// CMU 104_22 figure-8 walk, 6 cameras, exact masks and colour images), tracks
// it, evaluates the result against the exact truth and prints where
// everything is.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "skelcap/cli/command.h"
#include "skelcap/core/data_dir.h"
#include "skelcap/eval/metrics.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/synth/synth.h"
#include "skelcap/viewer/viewer_page.h"

namespace skelcap::cli {
namespace {

struct DemoOptions {
  std::string out = "skelcap-demo";  // everything the demo writes goes here
  int frames = -1;                   // frames of the walk; -1 = all (about 414)
  bool images = false;  // also render colour images and plates (about 4 MB per frame)
  int threads = 2;
};

void RunDemo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  const fs::path out = o.out;
  const fs::path data = DataDir();

  std::printf("== 1/4 the bundled real capture (data/real/uu-4cam)\n");
  CaptureOptions copts;
  copts.count_video_frames = false;
  const Capture real = Capture::Open(data / "real" / "uu-4cam", copts);
  std::printf("%s\n", DescribeCapture(real).c_str());

  std::printf("== 2/4 synthesizing the standard walk (CMU 104_22, 6 cameras, 780x580)\n");
  SynthOptions so;
  so.actor.motion_bvh = data / "motions" / "cmu" / "104_22.bvh";
  so.actor.num_frames = o.frames;
  so.write_images = o.images;
  so.write_background = o.images;
  so.threads = o.threads;
  const SynthSummary ss = WriteSyntheticCapture(so, data, out / "capture");
  std::printf("%s\n\n", ss.Report().c_str());

  std::printf("== 3/4 tracking it (exact masks -> hull -> medial points -> fit)\n");
  TrackOptions to;
  to.threads = o.threads;
  const TrackSummary ts = TrackCapture(out / "capture", out / "track", to,
                                       [](int done, int total, const FrameRecord&) {
                                         if (done == total || done % 100 == 0)
                                           std::fprintf(stderr, "  frame %d/%d\n", done, total);
                                       });
  std::printf("%s\n", ts.Report().c_str());

  std::printf("== 4/4 evaluating against the truth\n");
  const EvalResult er = EvaluateJoints(ReadJointTable(out / "track" / "joints3d.csv"),
                                       ReadJointTable(out / "capture" / "gt" / "joints3d.csv"));
  std::printf("%s", er.Report().c_str());
  WriteFileAtomic(out / "track" / "eval.json", er.ToJson().dump(2) + "\n");

  std::printf("\n== writes the viewer page (skelcap view)\n");
  ViewerPageOptions vo;
  vo.data.capture_dir = out / "capture";
  const ViewerPageSummary vs = WriteViewerPage(out / "track", out / "viewer", vo);
  std::printf("%s", vs.Report().c_str());

  std::printf("\nwhere everything is:\n");
  std::printf("  capture      %s  (skelcap info %s)\n", (out / "capture").c_str(), (out / "capture").c_str());
  std::printf("  animation    %s  (Blender: File > Import > Motion Capture (.bvh))\n",
              (out / "track" / "motion.bvh").c_str());
  std::printf("  joints       %s, %s\n", (out / "track" / "joints3d.csv").c_str(),
              (out / "track" / "motion.trc").c_str());
  std::printf("  per frame    %s\n", (out / "track" / "poses.jsonl").c_str());
  std::printf("  report       %s, %s\n", (out / "track" / "report.json").c_str(),
              (out / "track" / "eval.json").c_str());
  std::printf("  viewer       file://%s  (open in a browser)\n",
              fs::absolute(vs.index_html).lexically_normal().c_str());
}

void Setup(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo", "Synthesize the standard walk, track it, evaluate it and print where everything is");
  cmd->add_option("--out", options->out, "Folder for everything the demo writes")->capture_default_str();
  cmd->add_option("--frames", options->frames, "Frames of the walk (-1 = all)")->capture_default_str();
  cmd->add_option("--images", options->images, "Also render colour images and empty plates")
      ->capture_default_str();
  cmd->add_option("--threads,-j", options->threads, "Threads")->capture_default_str();
  cmd->callback([options] { RunDemo(*options); });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(10, Setup);
}  // namespace skelcap::cli
