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
#include <string>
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

// A file written piece by piece and made visible atomically: the pieces go
// to the temporary file (buffered, flushed every buffer_bytes), Commit()
// syncs it and renames it over `path`. Destroyed without Commit() (an
// exception, an early return), the temporary is removed and the target is
// untouched. For outputs too large to hold in memory (`skelcap track` writes
// its exports frame by frame). Not thread-safe. Errors throw skelcap::Error
// naming `path`.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::filesystem::path& path, size_t buffer_bytes = 1 << 16);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void Append(std::string_view text);
  // Flushes, syncs and renames; afterwards Append() and Commit() throw.
  void Commit();
  // Bytes appended so far.
  size_t bytes() const { return bytes_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void Flush();
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  size_t buffer_bytes_;
  std::string buffer_;
  size_t bytes_ = 0;
};

// The temporary name used for `path` (exposed for tests).
std::filesystem::path AtomicTempPath(const std::filesystem::path& path);

}  // namespace skelcap
