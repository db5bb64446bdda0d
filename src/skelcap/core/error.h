// Errors in three tiers (see ARCHITECTURE.md):
//  1. A broken internal invariant aborts with a message: SKELCAP_CHECK.
//  2. Bad caller input or options throw skelcap::Error, whose message names the
//     file, camera, frame or key that is wrong: SKELCAP_THROW / SKELCAP_REQUIRE.
//  3. An expected outcome of the data (empty hull, LM not converged, lost
//     track) is reported in the stage's result struct, never thrown.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace skelcap {

// The one exception type of the project. what() is a complete sentence for a
// user: what is wrong and where (file, camera, frame, key).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {
[[noreturn]] void Fail(const char* file, int line, const std::string& message);
[[noreturn]] void ThrowError(const char* file, int line, const std::string& message);
}  // namespace internal

}  // namespace skelcap

// Throws skelcap::Error with a streamed message, e.g.
//   SKELCAP_THROW(path << ": camera '" << name << "': key K_" << name << " is missing");
#define SKELCAP_THROW(stream_expr)                                      \
  do {                                                                  \
    std::ostringstream skelcap_oss_;                                    \
    skelcap_oss_ << stream_expr;                                        \
    ::skelcap::internal::ThrowError(__FILE__, __LINE__, skelcap_oss_.str()); \
  } while (0)

// Throws skelcap::Error when cond is false (bad input or options).
#define SKELCAP_REQUIRE(cond, stream_expr) \
  do {                                     \
    if (!(cond)) SKELCAP_THROW(stream_expr); \
  } while (0)

// Aborts with file and line when an internal invariant is broken.
#define SKELCAP_CHECK(cond)                                                 \
  do {                                                                      \
    if (!(cond)) ::skelcap::internal::Fail(__FILE__, __LINE__, "check failed: " #cond); \
  } while (0)
