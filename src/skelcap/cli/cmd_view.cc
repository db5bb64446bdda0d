// `skelcap view <track-dir> [--capture <capture>] [--out <dir>]`: writes the
// self-contained browser viewer page of a track output (viewer/viewer_page.h).
#include <cstdio>
#include <memory>
#include <string>

#include "skelcap/cli/command.h"
#include "skelcap/viewer/viewer_page.h"

namespace skelcap::cli {
namespace {

struct ViewArgs {
  std::string track_dir;
  std::string capture;
  std::string out;
  ViewerPageOptions options;
};

void Setup(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand(
      "view",
      "Write the browser viewer of a track output: index.html + scripts, opens from file://");
  cmd->add_option("track_dir", a->track_dir,
                  "Output folder of skelcap track (joints3d.csv, poses.jsonl, ...)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--capture", a->capture,
                  "The capture it tracked: cameras and truth (gt/joints3d.csv)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", a->out, "Folder for the page (default: <track_dir>/viewer)");
  cmd->add_option("--fps", a->options.data.fps, "Playback rate at speed 1 (frames per second)")
      ->capture_default_str();
  cmd->add_option("--max-hull-triangles", a->options.data.max_hull_triangles,
                  "Hull triangles over all frames; above it only every k-th frame's hull is kept")
      ->capture_default_str();
  cmd->add_option("--max-medial-points", a->options.data.max_medial_points,
                  "Medial points over all frames; above it only every k-th frame's are kept")
      ->capture_default_str();
  cmd->add_flag("!--no-hulls", a->options.data.include_hulls, "Leave the saved hull meshes out");
  cmd->add_flag("!--no-medial", a->options.data.include_medial,
                "Leave the saved medial points out");
  cmd->add_option(
      "--bundle-dir", a->options.bundle_dir,
      "Folder with the built index.html and skelcap-viewer.js (default: found automatically)");
  cmd->callback([a] {
    const std::filesystem::path track = a->track_dir;
    const std::filesystem::path out =
        a->out.empty() ? track / "viewer" : std::filesystem::path(a->out);
    a->options.data.capture_dir = a->capture;
    const ViewerPageSummary s = WriteViewerPage(track, out, a->options);
    std::printf("%s", s.Report().c_str());
    std::printf("open it: file://%s\n",
                std::filesystem::absolute(s.index_html).lexically_normal().c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(750, Setup);
}  // namespace skelcap::cli
