// `skelcap view`: writes the self-contained viewer page of a track output
// folder:
//
//   <out>/index.html          the page (web/src/index.html)
//   <out>/skelcap-viewer.js   the viewer, three.js included, one classic
//                             (IIFE) script bundled by esbuild at build time
//   <out>/data.js             window.SKELCAP_DATA = {...} (viewer_data.h)
//
// Nothing is fetched: both scripts are plain <script src> tags, which
// Chromium and Firefox load from file:// (ES modules and fetch() are blocked
// there), and the page works the same from any static server.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "skelcap/viewer/viewer_data.h"

namespace skelcap {

// The folder holding the built page (index.html + skelcap-viewer.js), in
// order: $SKELCAP_VIEWER_DIR if set; "viewer/" next to the running binary
// when it has both files; the build tree's web/dist recorded at build time.
// Throws skelcap::Error saying where it looked when none has both files.
std::filesystem::path ViewerBundleDir();

struct ViewerPageOptions {
  ViewerDataOptions data;
  // Folder with index.html and skelcap-viewer.js; empty = ViewerBundleDir().
  std::filesystem::path bundle_dir;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct ViewerPageSummary {
  bool written = false;  // default: not run
  std::filesystem::path index_html;
  int64_t data_bytes = 0;    // data.js
  int64_t bundle_bytes = 0;  // skelcap-viewer.js
  int64_t page_bytes = 0;    // the three files together
  ViewerDataSummary data;
  double seconds = 0.0;

  std::string Report() const;  // a few lines: where, sizes, the data summary
};

// Writes the page for `track_dir` into `out_dir` (created; existing files of
// the same names are replaced atomically). Throws skelcap::Error as
// BuildViewerData does, and naming the bundle folder when it lacks a file.
ViewerPageSummary WriteViewerPage(const std::filesystem::path& track_dir,
                                  const std::filesystem::path& out_dir,
                                  const ViewerPageOptions& options = {});

}  // namespace skelcap
