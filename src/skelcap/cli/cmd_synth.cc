// `skelcap synth --out cap/ [--motion M.bvh] [--cameras 6] ...`: writes a
// synthetic capture with exact ground truth (synth/synth.h). Without
// --motion it makes the standard walk capture (data/motions/cmu/104_22.bvh).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "skelcap/cli/command.h"
#include "skelcap/core/data_dir.h"
#include "skelcap/core/error.h"
#include "skelcap/synth/synth.h"

namespace skelcap::cli {
namespace {

struct SynthArgs {
  std::string out;
  std::string motion;
  std::string calibration;
  std::vector<double> segment_scale;
  SynthOptions options;
};

void Setup(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  SynthOptions& o = args->options;
  auto* cmd = app.add_subcommand(
      "synth",
      "Render a synthetic capture (masks, colour images, empty plates, calibration, truth joints) "
      "of the MakeHuman body moved by a BVH motion");
  cmd->add_option("--out", args->out, "Output capture folder")->required();
  cmd->add_option("--motion", args->motion,
                  "BVH motion (default: the standard walk, data/motions/cmu/104_22.bvh)");
  cmd->add_option("--calibration", args->calibration,
                  "Read the cameras from this calibration instead of making a ring");

  auto* g = cmd->add_option_group("Body and motion");
  g->add_option("--body-height", o.actor.height_m, "Body height (m)")->capture_default_str();
  g->add_option("--segment-scale", args->segment_scale,
                "12 per-segment length factors (spine shoulders hips head l_upper_arm l_forearm "
                "r_upper_arm r_forearm l_thigh l_shin r_thigh r_shin)")
      ->expected(12);
  g->add_option("--fps", o.actor.fps, "Output frame rate (the BVH is resampled)")
      ->capture_default_str();
  g->add_option("--first-frame", o.actor.first_frame, "First output frame (after resampling)")
      ->capture_default_str();
  g->add_option("--frames", o.actor.num_frames, "Number of output frames (-1 = to the end)")
      ->capture_default_str();

  g = cmd->add_option_group("Cameras");
  g->add_option("--cameras", o.rig.num_cameras, "Number of cameras on the ring")
      ->capture_default_str();
  g->add_option("--width", o.rig.width, "Image width (pixels)")->capture_default_str();
  g->add_option("--height", o.rig.height, "Image height (pixels)")->capture_default_str();
  g->add_option("--cam-min-height", o.rig.min_height_m, "Lowest camera centre (m)")
      ->capture_default_str();
  g->add_option("--cam-max-height", o.rig.max_height_m, "Highest camera centre (m)")
      ->capture_default_str();
  g->add_option("--cam-distance", o.rig.distance_m,
                "Horizontal camera distance from the volume centre (m); 0 = automatic")
      ->capture_default_str();
  g->add_option("--margin-px", o.rig.margin_px, "Free image border around the capture volume (px)")
      ->capture_default_str();
  g->add_option("--volume-margin", o.volume_margin_m,
                "Margin around the body's swept box that forms the capture volume (m)")
      ->capture_default_str();
  g->add_option("--k1", o.rig.k1, "Radial distortion k1 of every camera")->capture_default_str();
  g->add_option("--k2", o.rig.k2, "Radial distortion k2")->capture_default_str();
  g->add_option("--p1", o.rig.p1, "Tangential distortion p1")->capture_default_str();
  g->add_option("--p2", o.rig.p2, "Tangential distortion p2")->capture_default_str();

  g = cmd->add_option_group("Images");
  g->add_option("--sensor-noise", o.scene.sensor_noise_sigma, "Sensor noise sigma (grey levels)")
      ->capture_default_str();
  g->add_option("--shadow", o.scene.shadow_strength,
                "Floor shadow strength (fraction of light removed, 0 = none)")
      ->capture_default_str();
  g->add_option("--shadow-blur", o.scene.shadow_blur_m, "Floor shadow blur sigma (m)")
      ->capture_default_str();
  g->add_option("--illumination", o.scene.illumination_amplitude,
                "Relative amplitude of the slow global illumination change")
      ->capture_default_str();
  g->add_option("--illumination-period", o.scene.illumination_period_s,
                "Period of the illumination change (s)")
      ->capture_default_str();

  g = cmd->add_option_group("Silhouette and calibration noise (robustness experiments)");
  g->add_option("--holes", o.silhouette_noise.hole_rate, "Mean false-negative holes per mask")
      ->capture_default_str();
  g->add_option("--hole-radius", o.silhouette_noise.hole_radius_px, "Mean hole radius (px)")
      ->capture_default_str();
  g->add_option("--blobs", o.silhouette_noise.blob_rate, "Mean false-positive blobs per mask")
      ->capture_default_str();
  g->add_option("--blob-radius", o.silhouette_noise.blob_radius_px, "Mean blob radius (px)")
      ->capture_default_str();
  g->add_option("--jitter", o.silhouette_noise.jitter_px, "Boundary jitter amplitude (px)")
      ->capture_default_str();
  g->add_option("--jitter-scale", o.silhouette_noise.jitter_scale_px,
                "Boundary jitter correlation length (px)")
      ->capture_default_str();
  g->add_flag("--shadow-blob", o.silhouette_noise.shadow_blob,
              "Add a shadow blob under the feet to every mask");
  g->add_option("--shadow-blob-radius", o.silhouette_noise.shadow_radius_m,
                "Radius of the shadow blob on the floor (m)")
      ->capture_default_str();
  g->add_option("--calib-rotation-noise", o.calibration_noise.rotation_sigma_rad,
                "Sigma of the rotation noise on the written calibration (rad)")
      ->capture_default_str();
  g->add_option("--calib-translation-noise", o.calibration_noise.translation_sigma_m,
                "Sigma of the camera centre noise on the written calibration (m)")
      ->capture_default_str();
  g->add_option("--calib-focal-noise", o.calibration_noise.focal_sigma,
                "Relative sigma of the focal length noise on the written calibration")
      ->capture_default_str();

  g = cmd->add_option_group("Outputs and run");
  g->add_flag("!--no-images", o.write_images, "Do not write colour images");
  g->add_flag("!--no-masks", o.write_masks, "Do not write masks");
  g->add_flag("!--no-background", o.write_background, "Do not write the empty plates");
  g->add_option("--seed", o.seed, "Seed of every random choice")->capture_default_str();
  g->add_option("--threads", o.threads, "Worker threads (0 = all)")->capture_default_str();
  g->add_option("--png-compression", o.png_compression, "PNG zlib level (0-9)")
      ->capture_default_str();
  g->add_option("--png-strategy", o.png_strategy,
                "PNG zlib strategy (0 default, 1 filtered, 2 Huffman only, 3 RLE, 4 fixed; "
                "-1 = Huffman for images, RLE for masks)")
      ->capture_default_str();

  cmd->callback([args] {
    SynthOptions options = args->options;
    const std::filesystem::path data = DataDir();
    options.actor.motion_bvh = args->motion.empty() ? data / "motions" / "cmu" / "104_22.bvh"
                                                    : std::filesystem::path(args->motion);
    options.calibration = args->calibration;
    if (!args->segment_scale.empty()) {
      SKELCAP_REQUIRE(args->segment_scale.size() == 12,
                      "--segment-scale takes 12 factors, got " << args->segment_scale.size());
      std::copy(args->segment_scale.begin(), args->segment_scale.end(),
                options.actor.segment_scale.begin());
    }
    const SynthSummary s = WriteSyntheticCapture(options, data, args->out);
    std::printf("%s\n", s.Report().c_str());
    std::printf("capture volume: [%.2f %.2f %.2f] - [%.2f %.2f %.2f] m; output: %s\n",
                s.volume.min_in_world.x(), s.volume.min_in_world.y(), s.volume.min_in_world.z(),
                s.volume.max_in_world.x(), s.volume.max_in_world.y(), s.volume.max_in_world.z(),
                args->out.c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(200, Setup);
}  // namespace skelcap::cli
