// Whole synthetic captures with exact ground truth (issue 3): a body moved by
// a motion (SyntheticActor, or any MeshSequence) filmed by a calibrated rig,
// written in the capture layout that the rest of skelcap reads
// (docs/FORMATS.md):
//
//   <out>/intri.yml, extri.yml      calibration (EasyMocap; with calibration noise
//                                   when asked: the rendering uses the true rig)
//   <out>/mask/<cam>/%06d.png       exact silhouettes, 8-bit 0/255 (pixel centre
//                                   inside the projected body), plus silhouette noise
//   <out>/images/<cam>/%06d.png     colour frames (scene.h), 8-bit BGR
//   <out>/background/<cam>.png      the empty plate of each camera
//   <out>/gt/joints3d.csv           the 15 truth joints per frame (io/joint_table.h)
//   <out>/gt/body.json              height and the 12 model segment lengths
//   <out>/gt/calibration/           the true intri.yml/extri.yml, only when the
//                                   written calibration is noisy
//
// Frame numbers are 0-based output frames. Frames are rendered in parallel
// (TBB); every random choice is seeded by (seed, frame, camera), so the files
// do not depend on the number of threads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "skelcap/synth/actor.h"
#include "skelcap/synth/camera_rig.h"
#include "skelcap/synth/mesh_sequence.h"
#include "skelcap/synth/noise.h"
#include "skelcap/synth/scene.h"

namespace skelcap {

// Format name and version written into gt/body.json.
inline constexpr const char* kBodyJsonFormat = "skelcap-body";
inline constexpr int kBodyJsonVersion = 1;

struct SynthOptions {
  // Body and motion (used by the overload that builds the actor).
  ActorOptions actor;
  // Cameras: read from this calibration (io ReadCalibration: an EasyMocap
  // folder, a Calib.toml, ...) when set; else a ring (rig) around the
  // capture volume.
  std::filesystem::path calibration;
  CameraRigOptions rig;
  // Capture volume for the ring: the box swept by the body over the whole
  // motion, grown by volume_margin_m (>= 0) on every side (the floor stays
  // at z = 0)... unless use_fixed_volume, then fixed_volume.
  double volume_margin_m = 0.25;
  bool use_fixed_volume = false;
  CaptureVolume fixed_volume;

  SceneOptions scene;
  SilhouetteNoiseOptions silhouette_noise;    // applied to the written masks
  CalibrationNoiseOptions calibration_noise;  // applied to the written calibration

  // Which outputs to write. Calibration is always written.
  bool write_masks = true;
  bool write_images = true;
  bool write_background = true;
  bool write_truth = true;

  uint64_t seed = 1;        // master seed of every random choice
  int threads = 0;          // worker threads; 0 = all available; >= 0
  int png_compression = 1;  // zlib level of the PNGs, [0, 9] (1: fast, large)
  // zlib strategy of the PNGs, [-1, 4]: 0 default, 1 filtered, 2 Huffman
  // only, 3 RLE; -1 = Huffman only for images, RLE for masks (the fastest
  // here, docs/results/render.md).
  int png_strategy = -1;

  // Throws skelcap::Error naming the first option that is out of range.
  void Check() const;
};

enum class SynthStatus {
  kNotRun,   // default
  kSuccess,  // every requested file written
};
const char* SynthStatusName(SynthStatus status);

struct SynthSummary {
  SynthStatus status = SynthStatus::kNotRun;
  std::string message;
  int frames = 0;
  int cameras = 0;
  int images_written = 0;  // colour frames
  int masks_written = 0;
  // Expected outcomes of the data, reported (never thrown): mask images in
  // which the body touches the image border (a truncated silhouette; 0 for
  // the automatic ring), and masks where the body is not visible at all.
  int masks_touching_border = 0;
  int masks_empty = 0;
  int64_t foreground_pixels = 0;     // total over the exact masks (before noise)
  int64_t noise_pixels_changed = 0;  // silhouette noise: pixels flipped
  CaptureVolume volume;              // the capture volume used for the rig
  // Timings (seconds). Stage times are CPU time of the threads that did the
  // work (thread CPU clock, summed over threads), so they stay meaningful on
  // a loaded machine; total_s is the wall time of the whole call.
  double setup_s = 0.0;   // cameras, plates, volume sweep
  double pose_s = 0.0;    // posing (skinning) and normals
  double raster_s = 0.0;  // body rasterization
  double shade_s = 0.0;   // shadow and shading
  double noise_s = 0.0;   // silhouette noise
  double encode_s = 0.0;  // PNG encoding and file writes
  double total_s = 0.0;
  // One line: status, frames x cameras, timings.
  std::string Report() const;
};

// Writes a capture of `body` into `out_dir` (created; existing files of the
// same names are replaced atomically). Throws skelcap::Error on invalid
// options or when a file cannot be written.
SynthSummary WriteSyntheticCapture(const MeshSequence& body, const SynthOptions& options,
                                   const std::filesystem::path& out_dir);

// Builds SyntheticActor(options.actor, data_dir) and writes its capture.
SynthSummary WriteSyntheticCapture(const SynthOptions& options,
                                   const std::filesystem::path& data_dir,
                                   const std::filesystem::path& out_dir);

// The capture volume swept by `body`: the bounding box of its vertices over
// (a subsample of at most max_samples) frames, grown by margin_m, with the
// floor (z = 0) included.
CaptureVolume SweptVolume(const MeshSequence& body, double margin_m, int max_samples = 200);

}  // namespace skelcap
