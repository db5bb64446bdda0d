// libFuzzer target: the EasyMocap intri.yml + extri.yml reader (io/calibration.h).
// The input is intri.yml, a line "===", then extri.yml (or one text for both).
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/io/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto [intri, extri] = skelcap::fuzz::SplitTwo(skelcap::fuzz::AsText(data, size));
  const auto i = skelcap::fuzz::WriteInput("easymocap/intri.yml", intri);
  const auto e = skelcap::fuzz::WriteInput("easymocap/extri.yml", extri);
  try {
    (void)skelcap::ReadEasyMocap(i, e);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
