// The medial stage's SIMD paths (medial_axis.cc's AVX circumcentres,
// delaunay3.cc's AVX2 insertion kernel) are chosen at run time from the CPU;
// SKELCAP_MEDIAL_NO_AVX=1 in the environment forces the baseline code of
// both, e.g. to run a test suite or the pipeline on the path of CPUs without
// them. Internal to medial/.
#pragma once

#include <cstdlib>

namespace skelcap {
namespace medial_internal {

// True when SKELCAP_MEDIAL_NO_AVX is set to anything but "" or "0". Read
// once per call: callers cache their verdict.
inline bool SimdDisabledByEnvironment() {
  const char* no_avx = std::getenv("SKELCAP_MEDIAL_NO_AVX");
  return no_avx != nullptr && no_avx[0] != '\0' && no_avx[0] != '0';
}

}  // namespace medial_internal
}  // namespace skelcap
