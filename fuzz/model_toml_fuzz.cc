// libFuzzer target: the body model file (body/skeleton_model.h), then a model
// built from what it accepts and one forward-kinematics pass.
#include "fuzz/fuzz_input.h"
#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const skelcap::ModelSpec spec =
        skelcap::ModelSpec::FromTomlString(std::string(skelcap::fuzz::AsText(data, size)), "fuzz.toml");
    const skelcap::BodyModel model(spec, 1.75);
    skelcap::Kinematics kin;
    model.Forward(skelcap::Pose(), &kin);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
