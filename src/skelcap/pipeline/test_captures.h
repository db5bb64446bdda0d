// Small synthetic walk captures shared by the pipeline tests (header only,
// used by tests: the pipeline library itself does not depend on synth/).
#pragma once

#include <filesystem>

#include "skelcap/synth/synth.h"

namespace skelcap::pipeline_test {

// Frames 40.. of the standard walk (CMU 104_22) seen by `cameras` cameras of
// 390x290 pixels, exact masks only (no colour images, no plates): small
// enough for a test to synthesize and track in a few seconds.
inline SynthOptions SmallWalk(int frames, int cameras = 4, int threads = 2) {
  SynthOptions o;
  o.actor.motion_bvh = std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "motions/cmu/104_22.bvh";
  o.actor.first_frame = 40;
  o.actor.num_frames = frames;
  o.rig.num_cameras = cameras;
  o.rig.width = 390;
  o.rig.height = 290;
  o.write_images = false;
  o.write_background = false;
  o.threads = threads;
  return o;
}

}  // namespace skelcap::pipeline_test
