// Small synthetic walk captures shared by the pipeline tests (header only,
// used by tests: the pipeline library itself does not depend on synth/).
#pragma once

#include <filesystem>

#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap::pipeline_test {

// Frames 40.. of the standard walk (CMU 104_22) seen by `cameras` cameras of
// 390x290 pixels, exact masks only (no colour images, no plates): small
// enough for a test to synthesize and track in a few seconds.
inline SynthOptions SmallWalk(int frames, int cameras = 4, int threads = 2) {
  SynthOptions o = synth_test::WalkMasks(frames, 40, threads);
  o.rig.num_cameras = cameras;
  o.rig.width = 390;
  o.rig.height = 290;
  return o;
}

}  // namespace skelcap::pipeline_test
