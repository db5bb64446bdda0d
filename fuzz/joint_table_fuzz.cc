// libFuzzer target: the joints3d.csv reader (io/joint_table.h).
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/io/joint_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto p = skelcap::fuzz::WriteInput("joints3d.csv", skelcap::fuzz::AsText(data, size));
  try {
    (void)skelcap::ReadJointTable(p);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
