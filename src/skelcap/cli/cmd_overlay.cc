// `skelcap overlay <capture> <track-dir> --camera <cam> --out overlay.mp4
// [--contour] [--truth]`: the tracked skeleton drawn over one camera's images
// (viewer/overlay.h).
#include <cstdio>
#include <memory>
#include <string>

#include "skelcap/cli/command.h"
#include "skelcap/viewer/overlay.h"

namespace skelcap::cli {
namespace {

struct OverlayArgs {
  std::string capture;
  std::string track_dir;
  std::string out = "overlay.mp4";
  std::string png;
  OverlayOptions options;
};

void Setup(CLI::App& app) {
  auto a = std::make_shared<OverlayArgs>();
  auto* cmd = app.add_subcommand("overlay",
                                 "Draw the tracked skeleton (and the silhouette contour) over one "
                                 "camera's images, as a video");
  cmd->add_option("capture", a->capture, "Capture folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("track_dir", a->track_dir, "Output folder of skelcap track (joints3d.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--camera", a->options.camera, "Camera name (skelcap info lists them)")
      ->required();
  cmd->add_option("--out,-o", a->out, "Video file (.mp4, .avi, .mkv)")->capture_default_str();
  cmd->add_flag("--contour", a->options.contour,
                "Also draw the silhouette contour (masks, or computed)");
  cmd->add_flag("--truth", a->options.truth, "Also draw the truth skeleton (gt/joints3d.csv)");
  cmd->add_flag("!--no-label", a->options.label, "No frame number and status in the corner");
  cmd->add_option("--fps", a->options.fps, "Video frame rate")->capture_default_str();
  cmd->add_option("--codec", a->options.codec,
                  "FourCC to use (default: by extension, avc1 then mp4v for .mp4)");
  cmd->add_option("--png", a->png, "Also write one frame as a PNG");
  cmd->add_option("--png-frame", a->options.png_frame,
                  "Which written frame goes to --png (0-based)")
      ->capture_default_str();
  cmd->callback([a] {
    a->options.png = a->png;
    const OverlaySummary s = WriteOverlayVideo(a->capture, a->track_dir, a->out, a->options);
    std::printf("%s\n", s.Report().c_str());
    std::printf("video: %s\n", a->out.c_str());
    if (!a->png.empty()) std::printf("frame: %s\n", a->png.c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(760, Setup);
}  // namespace skelcap::cli
