// libFuzzer target: the medial-points PLY reader (medial/medial_ply.h).
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/medial/medial_ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto p = skelcap::fuzz::WriteInput("medial.ply", skelcap::fuzz::AsText(data, size));
  try {
    (void)skelcap::ReadMedialPly(p);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
