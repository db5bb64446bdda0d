#include "skelcap/core/data_dir.h"

#include <cstdlib>

#include "skelcap/core/error.h"

namespace skelcap {

std::filesystem::path DataDir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("SKELCAP_DATA_DIR"); env && *env) {
    dir = env;
  } else {
    dir = SKELCAP_DEFAULT_DATA_DIR;
  }
  SKELCAP_REQUIRE(std::filesystem::is_directory(dir),
                  "bundled data folder " << dir.string()
                                         << " does not exist (set SKELCAP_DATA_DIR to the repository's data/)");
  return dir;
}

}  // namespace skelcap
