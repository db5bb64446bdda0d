// Where the bundled assets (data/) are: $SKELCAP_DATA_DIR if set, else the
// source tree's data/ recorded at build time. Throws skelcap::Error when the
// folder does not exist.
#pragma once

#include <filesystem>

namespace skelcap {

std::filesystem::path DataDir();

}  // namespace skelcap
