// `skelcap hull <capture> [--frame N | --frames a:b] --out hull.ply`: the
// exact polyhedral visual hull (hull/visual_hull.h) of one frame or a range
// of frames. Silhouettes come from the capture's mask/ folder when it has one,
// else from its images and background plates (silhouette stage); they are
// undistorted to ideal pixels before the hull. With a range, --out must hold
// a printf pattern such as hull_%06d.ply (the frame number). .obj writes OBJ.
// A frame whose hull is empty or failed is reported and written nowhere; the
// command then exits with status 1 at the end.
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/silhouette/capture_silhouettes.h"

namespace skelcap::cli {
namespace {

struct HullArgs {
  std::string capture;
  int frame = 0;
  std::string frames;  // "a:b", frame indices, b excluded
  std::string out = "hull.ply";
  bool keep_failed = false;
  bool no_masks = false;
  CaptureSilhouetteOptions silhouettes;
  HullOptions hull;
};

std::string OutPath(const std::string& pattern, int frame_number) {
  if (pattern.find('%') == std::string::npos) return pattern;
  char buf[4096];
  std::snprintf(buf, sizeof(buf), pattern.c_str(), frame_number);
  return buf;
}

void Run(HullArgs& a) {
  a.silhouettes.use_masks = !a.no_masks;
  a.silhouettes.Check();
  a.hull.Check();
  Capture capture = Capture::Open(a.capture);
  SKELCAP_REQUIRE(capture.num_cameras() >= 2,
                  a.capture << ": the visual hull needs at least two cameras, the capture has "
                            << capture.num_cameras()
                            << (capture.num_cameras() == 1
                                    ? " (camera '" + capture.cameras()[0].name + "')"
                                    : std::string()));
  int first = a.frame, last = a.frame + 1;
  if (!a.frames.empty()) {
    const size_t colon = a.frames.find(':');
    try {
      first = colon == 0 ? 0 : std::stoi(a.frames.substr(0, colon));
      last = colon == std::string::npos ? first + 1
             : colon + 1 < a.frames.size() ? std::stoi(a.frames.substr(colon + 1))
                                           : capture.num_frames();
    } catch (const std::exception&) {
      SKELCAP_THROW("--frames '" << a.frames << "': expected a:b (frame indices, b excluded)");
    }
    SKELCAP_REQUIRE(last - first <= 1 || a.out.find('%') != std::string::npos,
                    "--out '" << a.out << "' needs a pattern such as hull_%06d.ply for a range");
  }
  SKELCAP_REQUIRE(first >= 0 && first < last && last <= capture.num_frames(),
                  a.capture << ": frames " << first << ":" << last << " requested, the capture has 0:"
                            << capture.num_frames());
  CaptureSilhouettes sil(&capture, a.silhouettes);
  const std::vector<Camera>& cams = capture.cameras();
  int bad = 0;
  for (int f = first; f < last; ++f) {
    std::vector<Silhouette> sils;
    for (int c = 0; c < capture.num_cameras(); ++c)
      sils.push_back(UndistortSilhouette(sil.Get(f, c).silhouette, cams[c]));
    const HullResult r = ComputeVisualHull(cams, sils, a.hull);
    const std::string path = OutPath(a.out, capture.FrameNumber(f));
    std::printf("frame %d: %s\n", capture.FrameNumber(f), r.Report().c_str());
    if (!r.ok() && !(a.keep_failed && !r.mesh.empty())) {
      ++bad;
      continue;
    }
    if (std::filesystem::path(path).extension() == ".obj")
      WriteObj(path, r.mesh);
    else
      WritePly(path, r.mesh);
  }
  SKELCAP_REQUIRE(bad == 0, bad << " of " << last - first << " frames gave no valid hull");
}

void Setup(CLI::App& app) {
  auto args = std::make_shared<HullArgs>();
  auto* cmd = app.add_subcommand("hull", "Exact polyhedral visual hull of a frame (PLY/OBJ)");
  cmd->add_option("capture", args->capture, "Capture folder")->required();
  cmd->add_option("--frame", args->frame, "Frame index")->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frame range a:b (indices, b excluded)");
  cmd->add_option("--out", args->out, "Output .ply/.obj (use %06d for a range)")
      ->capture_default_str();
  cmd->add_flag("--keep-failed", args->keep_failed,
                "Also write meshes that failed the closed/manifold check");
  cmd->add_option("--simplify-px", args->silhouettes.silhouette.simplify_tolerance_px,
                  "Contour simplification tolerance (pixels)")
      ->capture_default_str();
  cmd->add_flag("--no-masks", args->no_masks,
                "Compute silhouettes from the images even when mask/ exists");
  cmd->add_option("--near-m", args->hull.near_plane_m, "Near plane distance (m)")
      ->capture_default_str();
  cmd->add_option("--on-edge-px", args->hull.on_edge_tolerance_px,
                  "Inside tests closer than this to a contour edge are decided exactly (pixels)")
      ->capture_default_str();
  cmd->add_option("--polar-bins", args->hull.polar_bins, "Polar bins per camera pair")
      ->capture_default_str();
  cmd->add_option("--method", args->hull.method,
                  std::string("Hull algorithm: face_by_face or epvh (default ") +
                      HullMethodName(HullOptions{}.method) + ")")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, HullMethod>{{"face_by_face", HullMethod::kFaceByFace},
                                            {"epvh", HullMethod::kEpvh}}));
  cmd->callback([args] { Run(*args); });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(40, Setup);
}  // namespace skelcap::cli
