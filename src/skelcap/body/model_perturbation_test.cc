#include "skelcap/body/model_perturbation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

TEST(PerturbSegmentLengths, EverySegmentOffByTheFraction) {
  const ModelSpec spec = ModelSpec::Default();
  std::array<double, kNumSegments> factors{};
  const ModelSpec out = PerturbSegmentLengths(spec, 0.2, 7, &factors);
  int longer = 0;
  for (int s = 0; s < kNumSegments; ++s) {
    const double ratio = out.segments[s].length_fraction / spec.segments[s].length_fraction;
    EXPECT_NEAR(std::abs(ratio - 1.0), 0.2, 1e-12) << kSegmentNames[s];
    EXPECT_DOUBLE_EQ(ratio, factors[s]) << kSegmentNames[s];
    if (ratio > 1.0) ++longer;
    // Nothing but the length changes.
    EXPECT_EQ(out.segments[s].name, spec.segments[s].name);
    EXPECT_EQ(out.segments[s].parent, spec.segments[s].parent);
    EXPECT_EQ(out.segments[s].sigma_m, spec.segments[s].sigma_m);
    EXPECT_EQ(out.segments[s].extension_fraction, spec.segments[s].extension_fraction);
    EXPECT_TRUE(out.segments[s].rest_direction.isApprox(spec.segments[s].rest_direction));
  }
  // Random signs: with 12 segments neither sign is missing for this seed.
  EXPECT_GT(longer, 0);
  EXPECT_LT(longer, kNumSegments);
  // The perturbed model still builds.
  const BodyModel model(out, 1.75);
  EXPECT_NEAR(model.length_m(kSpine), 1.75 * out.segments[kSpine].length_fraction, 1e-12);
}

TEST(PerturbSegmentLengths, DeterministicPerSeedAndSeedsDiffer) {
  const ModelSpec spec = ModelSpec::Default();
  std::array<double, kNumSegments> a{}, b{};
  PerturbSegmentLengths(spec, 0.3, 1, &a);
  PerturbSegmentLengths(spec, 0.3, 1, &b);
  EXPECT_EQ(a, b);
  // Over seeds 1..5 the sign patterns are not all the same.
  int differing = 0;
  for (uint64_t seed = 2; seed <= 5; ++seed) {
    PerturbSegmentLengths(spec, 0.3, seed, &b);
    if (a != b) ++differing;
  }
  EXPECT_GT(differing, 0);
}

TEST(PerturbSegmentLengths, ZeroIsTheIdentity) {
  const ModelSpec spec = ModelSpec::Default();
  std::array<double, kNumSegments> factors{};
  const ModelSpec out = PerturbSegmentLengths(spec, 0.0, 3, &factors);
  for (int s = 0; s < kNumSegments; ++s) {
    EXPECT_EQ(out.segments[s].length_fraction, spec.segments[s].length_fraction);
    EXPECT_EQ(factors[s], 1.0);
  }
}

TEST(PerturbSegmentLengths, RejectsOutOfRangeFractions) {
  const ModelSpec spec = ModelSpec::Default();
  EXPECT_THROW(PerturbSegmentLengths(spec, -0.1, 1), Error);
  EXPECT_THROW(PerturbSegmentLengths(spec, 0.95, 1), Error);
  EXPECT_THROW(PerturbSegmentLengths(spec, std::nan(""), 1), Error);
}

}  // namespace
}  // namespace skelcap
