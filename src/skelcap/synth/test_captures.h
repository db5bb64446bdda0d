// Synthetic walk captures for the tests of the stages above synth (header
// only, for tests: no library depends on it).
#pragma once

#include <filesystem>
#include <string>

#include "skelcap/synth/synth.h"

namespace skelcap::synth_test {

// Frames first_frame.. of a bundled CMU clip (`motion`, e.g. "104_22.bvh",
// under SKELCAP_TEST_DATA_DIR/motions/cmu) seen by the default 6-camera
// 780x580 ring, exact masks only (no colour images, no background plates).
inline SynthOptions MotionMasks(const std::string& motion, int frames, int first_frame,
                                int threads) {
  SynthOptions o;
  o.actor.motion_bvh = std::filesystem::path(SKELCAP_TEST_DATA_DIR) / "motions/cmu" / motion;
  o.actor.first_frame = first_frame;
  o.actor.num_frames = frames;
  o.write_images = false;
  o.write_background = false;
  o.threads = threads;
  return o;
}

// The same for the standard walk (CMU 104_22).
inline SynthOptions WalkMasks(int frames, int first_frame = 40, int threads = 2) {
  return MotionMasks("104_22.bvh", frames, first_frame, threads);
}

}  // namespace skelcap::synth_test
