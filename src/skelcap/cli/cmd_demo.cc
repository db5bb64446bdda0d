// `skelcap demo`: runs what exists of the pipeline on the bundled real
// capture (data/real/uu-4cam). For now it loads the capture with the capture
// reader and prints its cameras and frame count.
#include <cstdio>
#include <memory>
#include <string>

#include "skelcap/cli/command.h"
#include "skelcap/core/data_dir.h"
#include "skelcap/io/capture.h"

namespace skelcap::cli {
namespace {

struct DemoOptions {
  // Capture folder; empty = the bundled <data>/real/uu-4cam.
  std::string capture;
};

void RunDemo(const DemoOptions& options) {
  const std::filesystem::path dir = options.capture.empty()
                                        ? DataDir() / "real" / "uu-4cam"
                                        : std::filesystem::path(options.capture);
  const Capture capture = Capture::Open(dir);
  std::printf("skelcap demo: loaded the capture with the capture reader\n%s",
              DescribeCapture(capture).c_str());
}

void Setup(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo", "Run what exists of the pipeline on the bundled real 4-camera capture");
  cmd->add_option("--capture", options->capture,
                  "Capture folder to use instead of the bundled data/real/uu-4cam");
  cmd->callback([options] { RunDemo(*options); });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(10, Setup);
}  // namespace skelcap::cli
