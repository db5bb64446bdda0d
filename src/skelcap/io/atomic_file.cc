#include "skelcap/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "skelcap/core/error.h"

namespace skelcap {
namespace fs = std::filesystem;

namespace {

void CreateParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  SKELCAP_REQUIRE(!ec, path.string()
                           << ": cannot create folder " << parent.string() << ": " << ec.message());
}

// Makes the rename durable: fsync of the folder holding the new entry. Best
// effort (some file systems refuse to open folders); the data itself was
// already synced.
void SyncFolder(const fs::path& path) {
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  const int fd = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

void RenameOver(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    SKELCAP_THROW(path.string() << ": cannot rename the temporary file " << tmp.string()
                                << " over it: " << ec.message());
  }
  SyncFolder(path);
}

}  // namespace

fs::path AtomicTempPath(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  // Built with append: GCC 12 warns falsely (-Wrestrict) on chains of operator+.
  std::string name(1, '.');
  name.append(path.filename().string());
  name.append(".tmp-");
  name.append(std::to_string(static_cast<long>(::getpid())));
  name.push_back('-');
  name.append(std::to_string(counter.fetch_add(1)));
  name.append(path.extension().string());
  return path.parent_path() / name;
}

namespace {

// Creates the temporary of `path`; returns its descriptor.
int CreateTemp(const fs::path& path, const fs::path& tmp) {
  SKELCAP_REQUIRE(!path.filename().empty(),
                  "cannot write a file at '" << path.string() << "': no file name");
  CreateParent(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  SKELCAP_REQUIRE(fd >= 0, path.string() << ": cannot create the temporary file " << tmp.string()
                                         << ": " << std::strerror(errno));
  return fd;
}

// Writes all of `data`; on failure closes fd, removes tmp and throws.
void WriteAll(int fd, const fs::path& path, const fs::path& tmp, std::string_view data) {
  const char* p = data.data();
  size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      SKELCAP_THROW(path.string() << ": write failed: " << std::strerror(err));
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
}

// Syncs and closes fd, then renames tmp over path; on failure removes tmp and throws.
void SyncCloseRename(int fd, const fs::path& path, const fs::path& tmp) {
  const bool synced = ::fsync(fd) == 0;
  const int sync_err = errno;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) {
    ::unlink(tmp.c_str());
    SKELCAP_THROW(path.string() << ": cannot flush the file to disk: "
                                << std::strerror(synced ? errno : sync_err));
  }
  RenameOver(tmp, path);
}

}  // namespace

void WriteFileAtomic(const fs::path& path, std::string_view contents) {
  const fs::path tmp = AtomicTempPath(path);
  const int fd = CreateTemp(path, tmp);
  WriteAll(fd, path, tmp, contents);
  SyncCloseRename(fd, path, tmp);
}

AtomicFileWriter::AtomicFileWriter(const fs::path& path, size_t buffer_bytes)
    : path_(path), tmp_(AtomicTempPath(path)), buffer_bytes_(std::max<size_t>(buffer_bytes, 1)) {
  fd_ = CreateTemp(path_, tmp_);
  buffer_.reserve(buffer_bytes_);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void AtomicFileWriter::Flush() {
  const int fd = fd_;
  fd_ = -1;  // WriteAll closes it on failure
  WriteAll(fd, path_, tmp_, buffer_);
  fd_ = fd;
  buffer_.clear();
}

void AtomicFileWriter::Append(std::string_view text) {
  SKELCAP_REQUIRE(fd_ >= 0, path_.string() << ": append after the file was committed");
  bytes_ += text.size();
  if (buffer_.size() + text.size() > buffer_bytes_) {
    Flush();
    if (text.size() > buffer_bytes_) {
      const int fd = fd_;
      fd_ = -1;
      WriteAll(fd, path_, tmp_, text);
      fd_ = fd;
      return;
    }
  }
  buffer_.append(text);
}

void AtomicFileWriter::Commit() {
  SKELCAP_REQUIRE(fd_ >= 0, path_.string() << ": committed twice");
  Flush();
  const int fd = fd_;
  fd_ = -1;
  SyncCloseRename(fd, path_, tmp_);
}


void WriteFileAtomicWith(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  SKELCAP_REQUIRE(!path.filename().empty(),
                  "cannot write a file at '" << path.string() << "': no file name");
  CreateParent(path);
  const fs::path tmp = AtomicTempPath(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  SKELCAP_REQUIRE(fs::is_regular_file(tmp, ec),
                  path.string() << ": the writer did not create the file (temporary "
                                << tmp.string() << " is missing)");
  // Flush the writer's data before the rename makes it visible.
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  RenameOver(tmp, path);
}

}  // namespace skelcap
