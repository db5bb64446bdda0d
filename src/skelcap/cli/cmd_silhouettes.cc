// `skelcap silhouettes <capture> [--frames a:b] [--out dir] [--overlays]`:
// computes (or reads, when the capture has mask/) the silhouette of every
// camera at every chosen frame (silhouette/capture_silhouettes.h) and writes
//   <out>/mask/<cam>/NNNNNN.png      0/255 masks (NNNNNN = frame number)
//   <out>/overlay/<cam>/NNNNNN.jpg   with --overlays: the contour polygons
//                                    (outer green, holes magenta) on the image
// With --compare (computed silhouettes of a capture that has mask/) it also
// prints the IoU of every computed mask against the capture's mask.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/capture.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/silhouette/toy_scene.h"

namespace skelcap::cli {
namespace {

namespace fs = std::filesystem;

struct SilhouettesArgs {
  std::string capture;
  std::string frames;  // "a:b"
  std::string out = "silhouettes";
  std::string method = "horprasert";
  bool overlays = false;
  bool compute = false;
  bool compare = false;
  bool no_masks = false;
  CaptureSilhouetteOptions options;
};

// "a:b" -> [a, b) frame indices; "a:" to the end, ":b" from 0, "a" one frame.
void ParseFrames(const std::string& s, int num_frames, int* first, int* last) {
  *first = 0;
  *last = num_frames;
  if (s.empty()) return;
  try {
    const size_t colon = s.find(':');
    if (colon == std::string::npos) {
      *first = std::stoi(s);
      *last = *first + 1;
    } else {
      if (colon > 0) *first = std::stoi(s.substr(0, colon));
      if (colon + 1 < s.size()) *last = std::stoi(s.substr(colon + 1));
    }
  } catch (const std::exception&) {
    SKELCAP_THROW("--frames '" << s << "': expected a:b (frame indices, b excluded)");
  }
  SKELCAP_REQUIRE(*first >= 0 && *first < *last && *last <= num_frames,
                  "--frames '" << s << "': the capture has frames 0:" << num_frames);
}

void DrawOverlay(const Silhouette& s, cv::Mat* image) {
  constexpr int kShift = 3;  // sub-pixel drawing, 1/8 px
  for (const Contour& c : s.contours) {
    std::vector<cv::Point> pts;
    pts.reserve(c.points.size());
    for (const Vec2& p : c.points)
      pts.emplace_back(cvRound(p.x() * (1 << kShift)), cvRound(p.y() * (1 << kShift)));
    cv::polylines(*image, pts, true, c.is_hole ? cv::Scalar(255, 0, 255) : cv::Scalar(0, 255, 0), 1,
                  cv::LINE_AA, kShift);
  }
}

void Run(SilhouettesArgs& a) {
  CaptureSilhouetteOptions& o = a.options;
  o.silhouette.foreground.method = ParseForegroundMethod(a.method);
  o.use_masks = !a.compute;
  o.Check();
  Capture capture = Capture::Open(a.capture);
  std::printf("%s\n", capture.summary().Report().c_str());
  SKELCAP_REQUIRE(!a.compare || (a.compute && capture.has_masks()),
                  "--compare needs --compute and a capture with mask/");
  SKELCAP_REQUIRE(!a.overlays || capture.has_images(),
                  "--overlays needs colour frames (images/ or videos/)");
  CaptureSilhouettes silhouettes(&capture, o);
  std::printf("silhouettes: %s\n", silhouettes.reads_masks()
                                       ? "read from mask/"
                                       : ForegroundMethodName(o.silhouette.foreground.method));
  int first = 0, last = 0;
  ParseFrames(a.frames, capture.num_frames(), &first, &last);
  const fs::path out(a.out);

  struct CamStats {
    int ok = 0, empty = 0, full = 0;
    double ms = 0.0, iou_sum = 0.0, iou_min = 1.0;
    int iou_n = 0, iou_min_frame = -1;
    int64_t truth_px = 0, computed_px = 0, both_px = 0;  // for recall and precision
  };
  std::vector<CamStats> stats(capture.num_cameras());
  SilhouetteResult r;
  cv::Mat both;
  char name[32];
  for (int f = first; f < last; ++f) {
    for (int c = 0; c < capture.num_cameras(); ++c) {
      const std::string& cam = capture.cameras()[c].name;
      silhouettes.Get(f, c, &r);
      CamStats& st = stats[c];
      (r.status == SilhouetteStatus::kOk ? st.ok : r.empty() ? st.empty : st.full)++;
      st.ms += r.total_ms;
      if (r.status != SilhouetteStatus::kOk) std::printf("note: %s\n", r.message.c_str());
      std::snprintf(name, sizeof(name), "%06d", capture.FrameNumber(f));
      if (!a.no_masks) {
        WriteFileAtomicWith(out / "mask" / cam / (std::string(name) + ".png"),
                            [&](const fs::path& tmp) { cv::imwrite(tmp.string(), r.mask); });
      }
      if (a.overlays) {
        cv::Mat image = capture.Image(f, c);
        DrawOverlay(r.silhouette, &image);
        WriteFileAtomicWith(out / "overlay" / cam / (std::string(name) + ".jpg"),
                            [&](const fs::path& tmp) { cv::imwrite(tmp.string(), image); });
      }
      if (a.compare) {
        const cv::Mat truth = capture.Mask(f, c);
        const double iou = MaskIoU(r.mask, truth);
        st.truth_px += cv::countNonZero(truth);
        st.computed_px += cv::countNonZero(r.mask);
        cv::bitwise_and(r.mask, truth, both);
        st.both_px += cv::countNonZero(both);
        st.iou_sum += iou;
        ++st.iou_n;
        if (iou < st.iou_min) {
          st.iou_min = iou;
          st.iou_min_frame = capture.FrameNumber(f);
        }
      }
    }
  }
  for (const std::string& w : silhouettes.warnings()) std::printf("warning: %s\n", w.c_str());
  double iou_sum = 0.0, iou_min = 1.0;
  int iou_n = 0;
  int64_t truth_px = 0, computed_px = 0, both_px = 0;
  for (int c = 0; c < capture.num_cameras(); ++c) {
    const CamStats& st = stats[c];
    const int n = st.ok + st.empty + st.full;
    std::printf("camera %s: %d frames: %d ok, %d empty, %d full; %.2f ms/frame",
                capture.cameras()[c].name.c_str(), n, st.ok, st.empty, st.full,
                n ? st.ms / n : 0.0);
    if (!silhouettes.reads_masks())
      std::printf("; background: %s", silhouettes.background_source(c).c_str());
    if (st.iou_n) {
      std::printf("; IoU mean %.4f, min %.4f (frame %d)", st.iou_sum / st.iou_n, st.iou_min,
                  st.iou_min_frame);
      // Pixel totals over the frames: missed (1 - recall) and added (1 - precision) area.
      std::printf("; recall %.4f, precision %.4f",
                  static_cast<double>(st.both_px) / std::max<int64_t>(st.truth_px, 1),
                  static_cast<double>(st.both_px) / std::max<int64_t>(st.computed_px, 1));
    }
    std::printf("\n");
    iou_sum += st.iou_sum;
    iou_n += st.iou_n;
    iou_min = std::min(iou_min, st.iou_min);
    truth_px += st.truth_px;
    computed_px += st.computed_px;
    both_px += st.both_px;
  }
  if (iou_n)
    std::printf("IoU over %d camera frames: mean %.4f, worst %.4f; recall %.4f, precision %.4f\n",
                iou_n, iou_sum / iou_n, iou_min,
                static_cast<double>(both_px) / std::max<int64_t>(truth_px, 1),
                static_cast<double>(both_px) / std::max<int64_t>(computed_px, 1));
  if (!a.no_masks || a.overlays) std::printf("wrote %s\n", out.string().c_str());
}

void Setup(CLI::App& app) {
  auto args = std::make_shared<SilhouettesArgs>();
  SilhouetteOptions& s = args->options.silhouette;
  auto* cmd = app.add_subcommand(
      "silhouettes",
      "Compute (or read from mask/) the silhouettes of a capture; write masks and overlays");
  cmd->add_option("capture", args->capture, "Capture folder (docs/FORMATS.md)")->required();
  cmd->add_option("--frames", args->frames, "Frame indices a:b (b excluded; default: all)");
  cmd->add_option("--out", args->out, "Output folder")->capture_default_str();
  cmd->add_flag("--overlays", args->overlays, "Also write the contours drawn on the images");
  cmd->add_flag("--no-masks", args->no_masks, "Do not write the masks");
  cmd->add_flag("--compute", args->compute,
                "Compute the silhouettes from the images even when the capture has mask/");
  cmd->add_flag("--compare", args->compare,
                "With --compute: IoU of the computed masks against the capture's mask/");

  auto* g = cmd->add_option_group("Background model");
  g->add_option("--plate-frames", args->options.plate_frames,
                "Plate video frames used for the model")
      ->capture_default_str();
  g->add_option("--median-frames", args->options.median_frames,
                "Frames of the median background of a camera without a plate")
      ->capture_default_str();
  g->add_option("--min-spread", s.background.min_spread, "Noise spread floor (levels)")
      ->capture_default_str();
  g->add_option("--relative-spread", s.background.relative_spread,
                "Spread allowance proportional to the intensity (fraction)")
      ->capture_default_str();
  g->add_option("--max-spread", s.background.max_spread, "Noise spread ceiling (levels)")
      ->capture_default_str();
  g->add_option("--update-rate", s.update_rate,
                "Slow model update rate per frame at background pixels (0 = off)")
      ->capture_default_str();

  g = cmd->add_option_group("Classification");
  g->add_option("--method", args->method, "horprasert, mog2 or knn")->capture_default_str();
  g->add_option("--chroma-threshold", s.foreground.chroma_threshold,
                "Horprasert: chromaticity distortion threshold (noise spreads)")
      ->capture_default_str();
  g->add_option("--chroma-threshold-low", s.foreground.chroma_threshold_low,
                "Horprasert: lower (hysteresis) chromaticity threshold; pixels above it count "
                "when connected to foreground (noise spreads; = --chroma-threshold: off)")
      ->capture_default_str();
  g->add_option("--brightness-min", s.foreground.brightness_min,
                "Horprasert: darkest background brightness ratio (shadows)")
      ->capture_default_str();
  g->add_option("--brightness-max", s.foreground.brightness_max,
                "Horprasert: brightest background brightness ratio (highlights)")
      ->capture_default_str();
  g->add_option("--brightness-threshold", s.foreground.brightness_threshold,
                "Horprasert: minimum brightness change of a dark/bright foreground pixel (noise "
                "spreads)")
      ->capture_default_str();
  g->add_option("--mog2-threshold", s.foreground.mog2_var_threshold,
                "MOG2: squared Mahalanobis distance threshold")
      ->capture_default_str();
  g->add_option("--knn-threshold", s.foreground.knn_dist2_threshold,
                "KNN: squared distance threshold")
      ->capture_default_str();
  g->add_option("--shadow-threshold", s.foreground.shadow_threshold,
                "MOG2/KNN: darkest shadow brightness ratio")
      ->capture_default_str();

  g = cmd->add_option_group("Clean-up and contours");
  g->add_option("--open-radius", s.cleanup.open_radius_px, "Opening radius (px, 0 = off)")
      ->capture_default_str();
  g->add_option("--close-radius", s.cleanup.close_radius_px, "Closing radius (px, 0 = off)")
      ->capture_default_str();
  g->add_option("--min-component", s.cleanup.min_component_fraction,
                "Remove components smaller than this fraction of the largest")
      ->capture_default_str();
  g->add_option("--max-hole", s.cleanup.max_hole_fraction,
                "Fill holes smaller than this fraction of the largest component")
      ->capture_default_str();
  g->add_option("--simplify", s.simplify_tolerance_px,
                "Douglas-Peucker tolerance (px, 0 = exact crack polygons)")
      ->capture_default_str();
  g->add_option("--full-fraction", s.full_fraction,
                "Flag silhouettes covering at least this fraction of the image")
      ->capture_default_str();

  cmd->callback([args] { Run(*args); });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(40, Setup);
}  // namespace skelcap::cli
