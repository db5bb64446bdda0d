#include "skelcap/body/model_perturbation.h"

#include <cmath>
#include <random>

#include "skelcap/core/error.h"

namespace skelcap {

ModelSpec PerturbSegmentLengths(const ModelSpec& spec, double fraction, uint64_t seed,
                                std::array<double, kNumSegments>* factors) {
  SKELCAP_REQUIRE(std::isfinite(fraction) && fraction >= 0.0 && fraction <= 0.9,
                  "segment length error must be in [0, 0.9], got " << fraction);
  // The engine's output sequence is fixed by the standard (unlike the
  // distributions), so the signs do not depend on the standard library.
  std::mt19937_64 rng(seed);
  ModelSpec out = spec;
  for (int s = 0; s < kNumSegments; ++s) {
    const bool longer = (rng() >> 63) != 0;
    const double factor = fraction == 0.0 ? 1.0 : (longer ? 1.0 + fraction : 1.0 - fraction);
    out.segments[s].length_fraction *= factor;
    if (factors != nullptr) (*factors)[s] = factor;
  }
  out.Check();
  return out;
}

}  // namespace skelcap
