// `skelcap medial <capture> --frame N --out medial.ply [--hull-out hull.ply]`:
// the medial-axis points of one frame (paper §3): silhouettes of every camera
// (read from mask/ or computed), the exact visual hull, then the Voronoi
// centres kept by the radius / bisector-angle pruning, written as a
// skelcap_medial_points PLY (medial/medial_ply.h, docs/FORMATS.md). When the
// capture has ground truth, prints the share of points within --truth-tolerance
// of the true bones, per bone (medial/bone_distance.h).
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/medial/bone_distance.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/silhouette/capture_silhouettes.h"

namespace skelcap::cli {
namespace {

struct MedialArgs {
  std::string capture;
  int frame = 0;
  std::string out = "medial.ply";
  std::string hull_out;
  bool compute_silhouettes = false;
  double min_angle_deg = 160.0;
  double truth_tolerance_m = 0.03;  // bound to the flag; copied into options in radians
  std::string delaunay = "own";     // "own" or "cgal": MedialOptions::delaunay
  MedialOptions options;
  HullOptions hull;
};

void Run(MedialArgs& a) {
  a.options.min_bisector_angle_rad = a.min_angle_deg * kPi / 180.0;
  a.options.delaunay = a.delaunay == "cgal" ? DelaunayBackend::kCgal : DelaunayBackend::kOwn;
  a.options.Check();
  a.hull.Check();
  Capture capture = Capture::Open(a.capture);
  SKELCAP_REQUIRE(a.frame >= 0 && a.frame < capture.num_frames(),
                  a.capture << ": --frame " << a.frame << " is out of range [0, "
                            << capture.num_frames() << ")");
  CaptureSilhouetteOptions so;
  so.use_masks = !a.compute_silhouettes;
  CaptureSilhouettes source(&capture, so);
  const std::vector<Camera>& cameras = capture.cameras();
  std::vector<Silhouette> silhouettes(cameras.size());
  SilhouetteResult r;
  for (size_t c = 0; c < cameras.size(); ++c) {
    source.Get(a.frame, static_cast<int>(c), &r);
    if (r.status != SilhouetteStatus::kOk) std::printf("note: %s\n", r.message.c_str());
    silhouettes[c] = UndistortSilhouette(r.silhouette, cameras[c]);
  }
  const HullResult hull = ComputeVisualHull(cameras, silhouettes, a.hull);
  std::printf("hull: %s\n", hull.Report().c_str());
  if (!a.hull_out.empty() && !hull.mesh.empty()) {
    WritePly(a.hull_out, hull.mesh);
    std::printf("wrote %s\n", a.hull_out.c_str());
  }
  // A mesh that failed its closed/manifold check still has exact surface
  // points (its vertices); its Voronoi centres are then tested against the
  // silhouettes, as `skelcap track` does (medial/silhouette_inside.h).
  const bool by_silhouettes = hull.status == HullStatus::kFailed && !hull.mesh.vertices.empty();
  SKELCAP_REQUIRE(hull.ok() || by_silhouettes, a.capture << ": frame " << a.frame
                                                         << ": no usable visual hull ("
                                                         << hull.message << ")");
  MedialAxisExtractor extractor(a.options);
  MedialPoints medial;
  const HullMedialResult hm = ExtractHullMedial(hull, cameras, silhouettes, &extractor, &medial);
  if (hm.source == HullMedialSource::kSilhouettes)
    std::printf("the hull mesh failed its check: inside test by the silhouettes\n");
  const MedialSummary& s = hm.summary;
  std::printf("%s\n", s.BriefReport().c_str());
  {
    const SurfaceSamplingSummary& ss = s.sampling;
    std::printf(
        "surface points: %d of %d candidates (hull area %.2f m^2, spacing %.1f mm); budget %s",
        ss.points, ss.candidates, hull.mesh.Area(), 1e3 * ss.spacing_m,
        ss.budget_applied ? "applied" : "not applied");
    if (ss.budget_applied) std::printf(", separation %.1f mm", 1e3 * ss.separation_m);
    if (a.options.sampling.thickness_cap_m > 0.0 && ss.budget_applied)
      std::printf("; graded faces %d of %zu, separation at the cap %.1f mm", ss.graded_faces,
                  hull.mesh.faces.size(), 1e3 * ss.separation_scale * a.options.sampling.thickness_cap_m);
    std::printf("\n");
  }
  WriteMedialPly(a.out, medial);
  std::printf("wrote %s (%zu points)\n", a.out.c_str(), medial.size());
  // With ground truth: how many points lie near the true bones.
  if (capture.has_gt()) {
    for (const auto& row : capture.GroundTruth().rows) {
      if (row.frame != capture.FrameNumber(a.frame) || !row.joints) continue;
      const BoneDistanceStats st = MedialDistanceToBones(medial, *row.joints, a.truth_tolerance_m);
      std::printf("against gt/joints3d.csv (nearest model bone):\n%s", st.Report().c_str());
    }
  }
}

void Setup(CLI::App& app) {
  auto args = std::make_shared<MedialArgs>();
  auto* cmd = app.add_subcommand(
      "medial",
      "Medial-axis points of one frame: silhouettes -> visual hull -> pruned Voronoi centres");
  cmd->add_option("capture", args->capture, "Capture folder (see docs/FORMATS.md)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--frame", args->frame, "Frame index, in [0, number of frames)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output PLY (x y z radius bisector_angle per point)")
      ->capture_default_str();
  cmd->add_option("--hull-out", args->hull_out, "Also write the visual hull mesh (PLY)");
  cmd->add_flag("--compute-silhouettes", args->compute_silhouettes,
                "Compute silhouettes from images even when the capture has mask/");
  cmd->add_option("--min-radius", args->options.min_radius_m,
                  "Keep a Voronoi centre when its radius exceeds this (metres, [0, 10])")
      ->capture_default_str();
  cmd->add_option("--min-angle", args->min_angle_deg,
                  "Keep a Voronoi centre when its bisector angle exceeds this (degrees, [0, 180])")
      ->capture_default_str();
  cmd->add_option("--spacing", args->options.sampling.spacing_m,
                  "Resample hull faces every this many metres (0 = hull vertices only)")
      ->capture_default_str();
  cmd->add_option("--max-surface-points", args->options.sampling.max_points,
                  "Surface-point budget (0 = off, else [64, 10^7])")
      ->capture_default_str();
  cmd->add_option("--budget-thickness-cap", args->options.sampling.thickness_cap_m,
                  "With a budget: thin at a separation growing with the square root of the local "
                  "thickness, up to this thickness (metres; 0 = off: an area-uniform budget)")
      ->capture_default_str();
  cmd->add_option("--include-vertices", args->options.sampling.include_vertices,
                  "Use the hull vertices as surface points")
      ->capture_default_str();
  cmd->add_option("--drop-small-parts", args->options.drop_small_parts,
                  "Leave out the hull parts whose vertices lie within a ball of --min-radius "
                  "(on in skelcap track)")
      ->capture_default_str();
  cmd->add_option("--hull-method", args->hull.method,
                  std::string("Hull algorithm: face_by_face or epvh (default ") +
                      HullMethodName(HullOptions{}.method) + "; skelcap track: epvh)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, HullMethod>{{"face_by_face", HullMethod::kFaceByFace},
                                            {"epvh", HullMethod::kEpvh}}));
  cmd->add_option("--delaunay", args->delaunay,
                  "3D Delaunay triangulation: own (skelcap's, default) or cgal (the reference)")
      ->check(CLI::IsMember({"own", "cgal"}))
      ->capture_default_str();
  cmd->add_option("--truth-tolerance", args->truth_tolerance_m,
                  "With gt/joints3d.csv: report the points within this distance of the true "
                  "bones (metres)")
      ->capture_default_str();
  cmd->callback([args] { Run(*args); });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(500, Setup);
}  // namespace skelcap::cli
