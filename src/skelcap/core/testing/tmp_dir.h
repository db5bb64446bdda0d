// A fresh, empty scratch folder for a test (header only, for tests: the build
// defines SKELCAP_TEST_TMP_DIR for every test target, cmake/SkelcapHelpers.cmake).
#pragma once

#include <filesystem>
#include <string>

namespace skelcap::test_util {

// <SKELCAP_TEST_TMP_DIR>/<suite>/<name>, emptied and created: a test that ran
// before leaves nothing behind that a new run could mistake for its output.
inline std::filesystem::path FreshTmpDir(const std::string& suite, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / suite / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace skelcap::test_util
