// Atomic file writes: every file skelcap writes goes through these functions,
// so an interrupted run never leaves a half-written output behind. The data is
// written to a temporary file in the same folder as the target (same file
// system, so the final rename is atomic on POSIX), flushed to disk, then
// renamed over the target. Missing parent folders are created.
//
// The temporary name is "<folder>/.<name>.tmp-<pid>-<counter><ext>": hidden,
// unique per process and call, and it keeps the target's extension so that
// writers which pick the format from the file name (cv::imwrite,
// cv::VideoWriter, cv::FileStorage) write the right format.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace skelcap {

// Writes `contents` to `path` atomically. Throws skelcap::Error naming the
// path when the folder cannot be created or the file cannot be written or
// renamed; the target is then left as it was and no temporary remains.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents);

// For writers that need a file name (cv::imwrite, cv::VideoWriter ...):
// calls write(temporary_path), which must create that file, then renames it
// over `path`. If `write` throws, or returns without creating the file, the
// temporary is removed, the target is untouched and the exception propagates
// (a skelcap::Error naming `path` when the file is missing).
void WriteFileAtomicWith(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write);

// The temporary name used for `path` (exposed for tests).
std::filesystem::path AtomicTempPath(const std::filesystem::path& path);

}  // namespace skelcap
