#include "skelcap/medial/surface_sampling.h"

#include <gtest/gtest.h>

#include <random>

#include "skelcap/core/error.h"
#include "skelcap/medial/test_shapes.h"

namespace skelcap {
namespace {

// Distance from p to the surface of the box [lo, hi].
double BoxSurfaceDistance(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const Vec3 c = p.cwiseMax(lo).cwiseMin(hi);
  if (c != p) return (c - p).norm();
  return std::min((p - lo).minCoeff(), (hi - p).minCoeff());
}

TEST(SurfaceSampler, BoxSamplesLieOnTheSurfaceAndCoverIt) {
  const Vec3 lo(-0.2, -0.1, 0.0), hi(0.3, 0.15, 0.8);
  const HullMesh box = testing::MakeBoxHull(lo, hi);
  SurfaceSamplingOptions options;
  options.spacing_m = 0.02;
  SurfaceSampler sampler;
  std::vector<Vec3> pts;
  sampler.Sample(box, options, &pts);
  // Vertices first, in mesh order.
  for (size_t i = 0; i < box.vertices.size(); ++i) EXPECT_EQ(pts[i], box.vertices[i]);
  for (const Vec3& p : pts) ASSERT_LT(BoxSurfaceDistance(p, lo, hi), 1e-12) << p.transpose();
  // About one point per spacing^2 of area.
  const double expected = box.Area() / (0.02 * 0.02);
  EXPECT_GT(pts.size(), 0.7 * expected);
  EXPECT_LT(pts.size(), 1.5 * expected);
  // Coverage: every surface point has a sample within one spacing.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    Vec3 q = lo + (hi - lo).cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
    const int axis = i % 3;
    q[axis] = (i / 3) % 2 ? hi[axis] : lo[axis];
    double best = 1e9;
    for (const Vec3& p : pts) best = std::min(best, (p - q).norm());
    EXPECT_LT(best, 0.02) << q.transpose();
  }
  // No duplicates: the minimum pairwise distance is a good fraction of h
  // (edge samples are visited once per undirected edge).
  double min_d = 1e9;
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j) min_d = std::min(min_d, (pts[i] - pts[j]).norm());
  EXPECT_GT(min_d, 0.2 * 0.02);
}

TEST(SurfaceSampler, VerticesOnlyAndResampledOnly) {
  const HullMesh cyl = testing::MakeCylinderHull(0.1, 0.5, 24);
  SurfaceSampler sampler;
  std::vector<Vec3> pts;
  SurfaceSamplingOptions options;
  options.spacing_m = 0.0;
  sampler.Sample(cyl, options, &pts);
  EXPECT_EQ(pts, cyl.vertices);
  options.spacing_m = 0.01;
  options.include_vertices = false;
  sampler.Sample(cyl, options, &pts);
  EXPECT_GT(pts.size(), 1000u);
  for (const Vec3& p : pts) {
    // On the faceted cylinder: between the inradius and R on the side, or on a cap.
    const double r = p.head<2>().norm();
    const bool on_cap = std::abs(std::abs(p.z()) - 0.25) < 1e-12;
    EXPECT_TRUE(on_cap || (r <= 0.1 + 1e-12 && r >= 0.1 * std::cos(3.14159265 / 24) - 1e-9))
        << p.transpose();
  }
}

TEST(SurfaceSampler, ThinningKeepsASubsequenceSeparatedAndCoveringTheRest) {
  // A box whose vertices come in clusters (each corner repeated with offsets
  // of 0.3-3 mm, as the visual hull's vertices where cone faces meet), plus
  // its 2 cm resampling.
  HullMesh box = testing::MakeBoxHull(Vec3(-0.2, -0.1, 0.0), Vec3(0.3, 0.15, 0.8));
  const size_t corners = box.vertices.size();
  for (size_t i = 0; i < corners; ++i)
    for (int k = 1; k <= 10; ++k)
      box.vertices.push_back(box.vertices[i] + 3e-4 * k * Vec3(1.0, (k % 3) - 1.0, 0.5));
  SurfaceSamplingOptions options;
  options.spacing_m = 0.02;
  SurfaceSampler sampler;
  std::vector<Vec3> all, thin;
  sampler.Sample(box, options, &all);
  for (const double sep : {0.005, 0.015}) {
    options.min_separation_m = sep;
    sampler.Sample(box, options, &thin);
    ASSERT_LT(thin.size(), all.size());
    // A subsequence of the unthinned points, in order, starting with the first.
    size_t j = 0;
    for (const Vec3& p : thin) {
      while (j < all.size() && all[j] != p) ++j;
      ASSERT_LT(j, all.size()) << "thinned point not in the unthinned output, in order";
      ++j;
    }
    EXPECT_EQ(thin.front(), all.front());
    // Separated: no two kept points closer than sep.
    for (size_t a = 0; a < thin.size(); ++a)
      for (size_t b = a + 1; b < thin.size(); ++b)
        ASSERT_GE((thin[a] - thin[b]).norm(), sep) << a << " " << b;
    // Covering: every dropped point is within sep of a kept one.
    for (const Vec3& p : all) {
      double best = 1e9;
      for (const Vec3& q : thin) best = std::min(best, (p - q).norm());
      ASSERT_LT(best, sep) << p.transpose();
    }
  }
  // 5 mm merges each corner's cluster (offsets up to 3 mm x 1.2) to one point
  // and keeps the 2 cm samples.
  options.min_separation_m = 0.005;
  sampler.Sample(box, options, &thin);
  EXPECT_EQ(all.size() - thin.size(), 10 * corners);
}

TEST(SurfaceSampler, BadOptionsThrowAndDegenerateFacesAreSkipped) {
  SurfaceSamplingOptions options;
  options.spacing_m = 2.0;
  EXPECT_THROW(options.Check(), Error);
  options.spacing_m = 0.0;
  options.include_vertices = false;
  EXPECT_THROW(options.Check(), Error);
  options = SurfaceSamplingOptions();
  options.min_separation_m = 0.1;
  EXPECT_THROW(options.Check(), Error);
  options.min_separation_m = -0.001;
  EXPECT_THROW(options.Check(), Error);
  HullMesh m = testing::MakeBoxHull(Vec3::Zero(), Vec3::Ones());
  m.faces.push_back({0, 1});     // a 2-gon: skipped
  m.faces.push_back({0, 0, 0});  // zero area: skipped
  SurfaceSampler sampler;
  std::vector<Vec3> pts;
  options = SurfaceSamplingOptions();
  options.spacing_m = 0.1;
  EXPECT_NO_THROW(sampler.Sample(m, options, &pts));
  for (const Vec3& p : pts) EXPECT_LT(BoxSurfaceDistance(p, Vec3::Zero(), Vec3::Ones()), 1e-12);
}

}  // namespace
}  // namespace skelcap
