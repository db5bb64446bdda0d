// `skelcap info <capture>`: the cameras (name, size, focal length, centre in
// world), the frame count and which inputs are present.
#include <cstdio>
#include <memory>

#include "skelcap/cli/command.h"
#include "skelcap/io/capture.h"

namespace skelcap::cli {
namespace {

struct InfoArgs {
  std::string capture;
  CaptureOptions options;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand(
      "info", "Describe a capture folder: cameras, frame count, which inputs are present");
  cmd->add_option("capture", args->capture,
                  "Capture folder (intri.yml + extri.yml or Calib.toml; images/ or videos/; "
                  "background/; mask/; gt/; see docs/FORMATS.md)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--count-video-frames", args->options.count_video_frames,
                  "Count video frames by decoding them (exact); false trusts the container")
      ->capture_default_str();
  cmd->add_option("--truncate-videos", args->options.truncate_videos_to_shortest,
                  "Videos of different lengths: use the shortest instead of failing")
      ->capture_default_str();
  cmd->add_option("--check-all-sizes", args->options.check_all_sizes,
                  "Check the size of every image and mask (reads them all)")
      ->capture_default_str();
  cmd->callback([args] {
    const Capture capture = Capture::Open(args->capture, args->options);
    std::printf("%s", DescribeCapture(capture).c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(100, Setup);
}  // namespace skelcap::cli
