#include "skelcap/medial/surface_sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

// Largest distance from a random point of the box's surface to its nearest
// sample (600 queries, every face).
double BoxCoverageGap(const std::vector<Vec3>& pts, const Vec3& lo, const Vec3& hi) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 600; ++i) {
    Vec3 q = lo + (hi - lo).cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
    const int axis = i % 3;
    q[axis] = (i / 3) % 2 ? hi[axis] : lo[axis];
    double best = 1e9;
    for (const Vec3& p : pts) best = std::min(best, (p - q).squaredNorm());
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

TEST(SurfaceSampler, BudgetCapsALargeHullAndSpreadsItOverTheWholeSurface) {
  // A 20 m^2 box (the real capture's phantom-heavy hull has as much surface):
  // at 3 cm it gives ~22 000 points; the budget keeps at most 2000, spread
  // over every face (each within twice its area share, no gap larger than
  // two budget spacings), and the same points on a second call.
  const Vec3 lo(-1.0, -0.75, 0.0), hi(1.0, 0.75, 2.0);
  const HullMesh box = testing::MakeBoxHull(lo, hi);
  SurfaceSamplingOptions options;
  SurfaceSampler sampler;
  std::vector<Vec3> all, pts, again;
  const SurfaceSamplingSummary unbudgeted = sampler.Sample(box, options, &all);
  ASSERT_GT(all.size(), 15000u);
  EXPECT_FALSE(unbudgeted.budget_applied);
  options.max_points = 2000;
  const SurfaceSamplingSummary s = sampler.Sample(box, options, &pts);
  EXPECT_TRUE(s.budget_applied);
  EXPECT_EQ(s.points, static_cast<int>(pts.size()));
  EXPECT_LE(pts.size(), 2000u);
  EXPECT_GE(pts.size(), 1600u);
  EXPECT_GT(s.spacing_m, options.spacing_m);  // resampled coarser, not just thinned
  for (const Vec3& p : pts) ASSERT_LT(BoxSurfaceDistance(p, lo, hi), 1e-12) << p.transpose();
  const double area = box.Area();
  const double budget_spacing = std::sqrt(area / 2000.0);  // ~10 cm
  EXPECT_LT(BoxCoverageGap(pts, lo, hi), 2.0 * budget_spacing);
  // Per face (axis, side): its share of the points against its share of the area.
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3 ext = hi - lo;
    const double face_area = ext[(axis + 1) % 3] * ext[(axis + 2) % 3];
    for (const double plane : {lo[axis], hi[axis]}) {
      int on_face = 0;
      for (const Vec3& p : pts) on_face += std::abs(p[axis] - plane) < 1e-12;
      const double expected = pts.size() * face_area / area;
      EXPECT_GT(on_face, 0.5 * expected) << "axis " << axis << " plane " << plane;
      EXPECT_LT(on_face, 2.0 * expected) << "axis " << axis << " plane " << plane;
    }
  }
  SurfaceSampler other;
  other.Sample(box, options, &again);
  EXPECT_EQ(again, pts);
  sampler.Sample(box, options, &again);
  EXPECT_EQ(again, pts);
}

TEST(SurfaceSampler, BudgetLeavesAHullWithinItUntouched) {
  // A body-sized box (2.1 m^2, ~2300 points at 3 cm) under a 3000 budget:
  // exactly the unbudgeted points, full density.
  const HullMesh box = testing::MakeBoxHull(Vec3(-0.2, -0.1, 0.0), Vec3(0.2, 0.1, 1.6));
  SurfaceSamplingOptions options;
  SurfaceSampler sampler;
  std::vector<Vec3> all, pts;
  sampler.Sample(box, options, &all);
  ASSERT_GT(all.size(), 1000u);
  ASSERT_LT(all.size(), 3000u);
  options.max_points = 3000;
  const SurfaceSamplingSummary s = sampler.Sample(box, options, &pts);
  EXPECT_FALSE(s.budget_applied);
  EXPECT_EQ(s.spacing_m, options.spacing_m);
  EXPECT_EQ(pts, all);
  // Just over the budget: thinned to it, never below the resampling's density
  // by more than the cut.
  options.max_points = static_cast<int>(all.size()) - 100;
  sampler.Sample(box, options, &pts);
  EXPECT_LE(pts.size(), all.size() - 100);
  EXPECT_GE(pts.size(), 0.85 * (all.size() - 100));
  EXPECT_LT(BoxCoverageGap(pts, Vec3(-0.2, -0.1, 0.0), Vec3(0.2, 0.1, 1.6)), 0.05);
}

TEST(SurfaceSampler, BudgetHoldsWhenTheVerticesAloneExceedIt) {
  // 8 corners each in a cluster of 400 vertices within 1.2 mm (no thinning
  // at a budget's separation can split a cluster, so 8 clusters + faces),
  // and a budget of 64 on a box whose faces alone need ~100 points at the
  // budget spacing: the budget still holds, with every face sampled.
  HullMesh box = testing::MakeBoxHull(Vec3(0.0, 0.0, 0.0), Vec3(0.5, 0.5, 0.5));
  const size_t corners = box.vertices.size();
  for (size_t i = 0; i < corners; ++i)
    for (int k = 1; k < 400; ++k)
      box.vertices.push_back(box.vertices[i] + 3e-6 * k * Vec3(1.0, (k % 3) - 1.0, 0.5));
  SurfaceSamplingOptions options;
  options.max_points = 64;
  SurfaceSampler sampler;
  std::vector<Vec3> pts;
  const SurfaceSamplingSummary s = sampler.Sample(box, options, &pts);
  EXPECT_TRUE(s.budget_applied);
  EXPECT_LE(pts.size(), 64u);
  EXPECT_GE(pts.size(), 40u);
  EXPECT_LT(BoxCoverageGap(pts, Vec3::Zero(), Vec3::Constant(0.5)), 0.25);
}

TEST(FaceThickness, BoxAndCylinderFacesMeasureTheDistanceToTheOppositeSide) {
  // A box: each face's thickness is the box's size along its normal.
  const Vec3 lo(-0.1, 0.2, 0.0), hi(0.3, 0.5, 1.0);
  const HullMesh box = testing::MakeBoxHull(lo, hi);
  FaceThickness thickness;
  std::vector<double> t;
  thickness.Compute(box, 2.0, &t);
  ASSERT_EQ(t.size(), box.faces.size());
  auto normal_axis = [](const HullMesh& m, int f) {
    const auto& face = m.faces[f];
    const Vec3 n = (m.vertices[face[1]] - m.vertices[face[0]])
                       .cross(m.vertices[face[2]] - m.vertices[face[1]]);
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    return axis;
  };
  for (size_t f = 0; f < box.faces.size(); ++f)
    EXPECT_NEAR(t[f], (hi - lo)[normal_axis(box, f)], 1e-12) << "face " << f;
  // Nothing within max_m: +infinity.
  thickness.Compute(box, 0.35, &t);
  for (size_t f = 0; f < box.faces.size(); ++f) {
    if (normal_axis(box, f) == 1)
      EXPECT_NEAR(t[f], 0.3, 1e-12);
    else
      EXPECT_EQ(t[f], std::numeric_limits<double>::infinity()) << "face " << f;
  }
  // A 24-gon cylinder of circumradius 5 cm, 0.6 m high: a side face is
  // 2 r cos(pi / 24) from the opposite one, a cap the height from the other.
  HullMesh cylinder = testing::MakeCylinderHull(0.05, 0.6, 24);
  for (Vec3& v : cylinder.vertices) v += Vec3(1.0, -2.0, 0.5);  // off the origin
  cylinder.faces.push_back({0, 0, 0});  // zero area
  thickness.Compute(cylinder, 1.0, &t);
  ASSERT_EQ(t.size(), 27u);
  for (int f = 0; f < 24; ++f)
    EXPECT_NEAR(t[f], 2.0 * 0.05 * std::cos(testing::kTestPi / 24), 1e-9) << "face " << f;
  EXPECT_NEAR(t[24], 0.6, 1e-9);
  EXPECT_NEAR(t[25], 0.6, 1e-9);
  EXPECT_EQ(t[26], std::numeric_limits<double>::infinity());
}

// A thick 1 x 0.8 x 1.2 m box (5.9 m^2, ~6600 points at 3 cm) with a thin
// cylinder beside it (radius 4 cm, 0.8 m long, 32 sides, x > 0.7 m; ~900
// points at 3 cm, most on its side edges).
HullMesh BoxBesideCylinder() {
  HullMesh m = testing::MakeBoxHull(Vec3(-0.5, -0.4, 0.0), Vec3(0.5, 0.4, 1.2));
  HullMesh cylinder = testing::MakeCylinderHull(0.04, 0.8, 32);
  for (Vec3& v : cylinder.vertices) v += Vec3(0.8, 0.0, 0.6);
  testing::AppendHull(cylinder, &m);
  return m;
}

// Points on the cylinder's side (caps excluded), in order.
std::vector<Vec3> CylinderSidePoints(const std::vector<Vec3>& pts) {
  std::vector<Vec3> side;
  for (const Vec3& p : pts)
    if (p.x() > 0.7 && std::abs(p.z() - 0.6) < 0.4 - 1e-9) side.push_back(p);
  return side;
}

TEST(SurfaceSampler, ThicknessBudgetKeepsAThinCylinderDenserThanAThickBox) {
  const HullMesh mesh = BoxBesideCylinder();
  SurfaceSamplingOptions options;
  SurfaceSampler sampler;
  std::vector<Vec3> all, pts, uniform, again;
  sampler.Sample(mesh, options, &all);
  ASSERT_GT(all.size(), 6000u);
  const std::vector<Vec3> side_all = CylinderSidePoints(all);
  ASSERT_GT(side_all.size(), 800u);

  options.max_points = 2000;
  sampler.Sample(mesh, options, &uniform);
  const size_t side_uniform = CylinderSidePoints(uniform).size();
  options.thickness_cap_m = 0.3;
  const SurfaceSamplingSummary s = sampler.Sample(mesh, options, &pts);
  EXPECT_TRUE(s.budget_applied);
  EXPECT_EQ(s.graded_faces, 32);  // the sides (8 cm); the caps (0.8 m) and the box are at the cap
  EXPECT_EQ(s.points, static_cast<int>(pts.size()));
  EXPECT_LE(pts.size(), 2000u);
  EXPECT_GE(pts.size(), 1600u);
  // The cylinder keeps a subset of its unbudgeted points, at least twice
  // as many as the area-uniform budget leaves it.
  const std::vector<Vec3> side = CylinderSidePoints(pts);
  EXPECT_GE(side.size(), 2 * side_uniform) << side_uniform << " " << side.size();
  for (const Vec3& p : side)
    EXPECT_NE(std::find(side_all.begin(), side_all.end(), p), side_all.end());
  // The box takes the rest, spread over its whole surface.
  std::vector<Vec3> box_pts;
  for (const Vec3& p : pts)
    if (p.x() < 0.6) box_pts.push_back(p);
  EXPECT_GE(box_pts.size(), 0.5 * pts.size());
  EXPECT_LT(BoxCoverageGap(box_pts, Vec3(-0.5, -0.4, 0.0), Vec3(0.5, 0.4, 1.2)),
            2.0 * std::sqrt(mesh.Area() / box_pts.size())) << s.separation_scale;
  // Deterministic, reused or fresh sampler.
  sampler.Sample(mesh, options, &again);
  EXPECT_EQ(again, pts);
  SurfaceSampler other;
  other.Sample(mesh, options, &again);
  EXPECT_EQ(again, pts);
  // Within the budget: the unbudgeted points exactly, no thickness pass.
  options.max_points = static_cast<int>(all.size()) + 500;
  const SurfaceSamplingSummary within = sampler.Sample(mesh, options, &again);
  EXPECT_EQ(again, all);
  EXPECT_FALSE(within.budget_applied);
  EXPECT_EQ(within.graded_faces, 0);
}

TEST(SurfaceSampler, ThicknessBudgetTreatsASheetAsThick) {
  // A 2 cm thick 1 x 1 m slab (no medial ball over 1 cm fits in it) beside
  // the same cylinder: the slab's faces are at the cap's level, so the
  // cylinder keeps more than the area-uniform budget leaves it.
  HullMesh mesh = testing::MakeBoxHull(Vec3(-0.5, -0.5, 0.0), Vec3(0.5, 0.5, 0.02));
  HullMesh cylinder = testing::MakeCylinderHull(0.04, 0.8, 32);
  for (Vec3& v : cylinder.vertices) v += Vec3(0.8, 0.0, 0.6);
  testing::AppendHull(cylinder, &mesh);
  SurfaceSamplingOptions options;
  options.max_points = 1000;
  SurfaceSampler sampler;
  std::vector<Vec3> uniform, pts;
  sampler.Sample(mesh, options, &uniform);
  options.thickness_cap_m = 0.3;
  const SurfaceSamplingSummary s = sampler.Sample(mesh, options, &pts);
  EXPECT_EQ(s.graded_faces, 32);
  EXPECT_LE(pts.size(), 1000u);
  EXPECT_GE(pts.size(), 800u);
  EXPECT_GE(CylinderSidePoints(pts).size(), 2 * CylinderSidePoints(uniform).size())
      << CylinderSidePoints(uniform).size() << " " << CylinderSidePoints(pts).size();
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
  options = SurfaceSamplingOptions();
  options.max_points = 10;
  EXPECT_THROW(options.Check(), Error);
  options.max_points = -1;
  EXPECT_THROW(options.Check(), Error);
  options = SurfaceSamplingOptions();
  options.thickness_cap_m = 0.005;
  EXPECT_THROW(options.Check(), Error);
  options.thickness_cap_m = 1.5;
  EXPECT_THROW(options.Check(), Error);
  options.thickness_cap_m = std::numeric_limits<double>::quiet_NaN();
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
