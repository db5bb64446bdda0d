// libFuzzer target: the BVH reader (io/bvh.h) and forward kinematics of what it accepts.
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/io/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const skelcap::BvhMotion m = skelcap::ParseBvh(skelcap::fuzz::AsText(data, size), "fuzz.bvh");
    if (m.NumFrames() > 0) (void)m.GlobalPositions(m.NumFrames() - 1);
    (void)m.ZeroPosePositions();
    (void)skelcap::FormatBvh(m);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
