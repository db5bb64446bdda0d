// Helpers of the fuzz targets (fuzz/README.md): a target calls a parser on
// the input and accepts exactly one outcome besides success, a
// skelcap::Error (bad input, named). Anything else (a crash, a sanitizer
// report, another exception escaping, an abort) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace skelcap::fuzz {

// A private scratch folder of this process (parsers that read files).
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("skelcap-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes `bytes` to ScratchDir()/relative and returns the path.
inline std::filesystem::path WriteInput(const std::string& relative, std::string_view bytes) {
  const std::filesystem::path p = ScratchDir() / relative;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

// Splits an input in two at the first "\n===\n" (or gives the whole input twice).
inline std::pair<std::string_view, std::string_view> SplitTwo(std::string_view s) {
  const size_t k = s.find("\n===\n");
  if (k == std::string_view::npos) return {s, s};
  return {s.substr(0, k + 1), s.substr(k + 5)};
}

}  // namespace skelcap::fuzz
