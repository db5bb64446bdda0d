// libFuzzer target: the track config TOML (pipeline/track_config.h), then the
// printed config of what it accepts read back.
#include "fuzz/fuzz_input.h"
#include "skelcap/core/error.h"
#include "skelcap/pipeline/track_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    skelcap::TrackOptions o;
    skelcap::LoadTrackConfigString(std::string(skelcap::fuzz::AsText(data, size)), "fuzz.toml", &o);
    skelcap::TrackOptions back;
    skelcap::LoadTrackConfigString(skelcap::TrackConfigToml(o), "printed", &back);
  } catch (const skelcap::Error&) {
  }
  return 0;
}
