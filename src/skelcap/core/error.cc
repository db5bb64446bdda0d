#include "skelcap/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace skelcap::internal {

void Fail(const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "skelcap internal error at %s:%d: %s\n", file, line, message.c_str());
  std::abort();
}

void ThrowError(const char* /*file*/, int /*line*/, const std::string& message) {
  // The message is for users; the source location is not part of it. Keep the
  // parameters so that a debugger break here shows where the throw came from.
  throw Error(message);
}

}  // namespace skelcap::internal
