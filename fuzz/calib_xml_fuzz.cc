// libFuzzer target: the OpenCV XML <cam>/config.xml reader (io/calibration.h).
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/io/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto p = skelcap::fuzz::WriteInput("xml/cam1/config.xml", skelcap::fuzz::AsText(data, size));
  skelcap::CalibrationReadOptions o;
  o.fallback_width = 640;
  o.fallback_height = 480;
  try {
    (void)skelcap::ReadOpenCvXml(p, o);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
