#include "skelcap/viewer/viewer_page.h"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"

#ifndef SKELCAP_VIEWER_BUNDLE_DIR
#define SKELCAP_VIEWER_BUNDLE_DIR ""
#endif

namespace skelcap {
namespace fs = std::filesystem;

namespace {

constexpr const char* kPageFiles[] = {"index.html", "skelcap-viewer.js"};

bool HasPageFiles(const fs::path& dir) {
  for (const char* f : kPageFiles)
    if (!fs::is_regular_file(dir / f)) return false;
  return true;
}

std::string ReadWholeFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  SKELCAP_REQUIRE(in, path.string() << ": cannot read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

fs::path ViewerBundleDir() {
  std::string looked;
  if (const char* env = std::getenv("SKELCAP_VIEWER_DIR"); env && *env) {
    SKELCAP_REQUIRE(
        HasPageFiles(env),
        "SKELCAP_VIEWER_DIR=" << env << ": the folder lacks index.html or skelcap-viewer.js");
    return env;
  }
  if (const fs::path exe_dir = ExecutableDir(); !exe_dir.empty()) {
    if (HasPageFiles(exe_dir / "viewer")) return exe_dir / "viewer";
    looked += (exe_dir / "viewer").string() + ", ";
  }
  const fs::path built = SKELCAP_VIEWER_BUNDLE_DIR;
  if (!built.empty() && HasPageFiles(built)) return built;
  looked += built.string();
  SKELCAP_THROW("the viewer page (index.html, skelcap-viewer.js) was not found in "
                << looked
                << "; build it with `cmake --build <build-dir>` (target skelcap_web) or set "
                   "SKELCAP_VIEWER_DIR");
}

void ViewerPageOptions::Check() const {
  data.Check();
  if (!bundle_dir.empty())
    SKELCAP_REQUIRE(HasPageFiles(bundle_dir), "viewer: bundle_dir "
                                                  << bundle_dir.string()
                                                  << " lacks index.html or skelcap-viewer.js");
}

std::string ViewerPageSummary::Report() const {
  if (!written) return "viewer page: not written";
  std::ostringstream o;
  o << "viewer page: " << index_html.string() << "\n";
  o << "  data.js " << data_bytes / 1024 << " KiB, skelcap-viewer.js " << bundle_bytes / 1024
    << " KiB, page " << page_bytes / 1024 << " KiB in all, written in "
    << static_cast<int>(seconds * 1000) << " ms\n";
  o << "  " << data.Report() << "\n";
  for (const std::string& n : data.notes) o << "  note: " << n << "\n";
  return o.str();
}

ViewerPageSummary WriteViewerPage(const fs::path& track_dir, const fs::path& out_dir,
                                  const ViewerPageOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path bundle = options.bundle_dir.empty() ? ViewerBundleDir() : options.bundle_dir;
  ViewerData data = BuildViewerData(track_dir, options.data);

  ViewerPageSummary s;
  s.data = data.summary;
  std::string js =
      "// skelcap viewer data (format skelcap-viewer-data v1; docs/FORMATS.md)\n"
      "window.SKELCAP_DATA = ";
  js += data.json.dump();
  js += ";\n";
  WriteFileAtomic(out_dir / "data.js", js);
  s.data_bytes = static_cast<int64_t>(js.size());
  s.page_bytes = s.data_bytes;
  for (const char* f : kPageFiles) {
    const std::string contents = ReadWholeFile(bundle / f);
    WriteFileAtomic(out_dir / f, contents);
    s.page_bytes += static_cast<int64_t>(contents.size());
    if (std::string(f) == "skelcap-viewer.js")
      s.bundle_bytes = static_cast<int64_t>(contents.size());
  }
  s.index_html = out_dir / "index.html";
  s.written = true;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace skelcap
