// libFuzzer target: the Pose2Sim/anipose Calib.toml reader (io/calibration.h).
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/io/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto p = skelcap::fuzz::WriteInput("Calib.toml", skelcap::fuzz::AsText(data, size));
  try {
    (void)skelcap::ReadCalibToml(p);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
