#include "skelcap/medial/medial_axis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <map>
#include <set>
#include <tuple>

#include "skelcap/core/error.h"
#include "skelcap/medial/simd_override.h"
#include "skelcap/medial/test_shapes.h"

namespace skelcap {
namespace {

using testing::Capsule;
using testing::kTestPi;

constexpr double kDeg = kTestPi / 180.0;

// Union of capsules, exact up to rounding (analytic distance to each axis).
class CapsuleUnionInside : public InsideTest {
 public:
  explicit CapsuleUnionInside(std::vector<Capsule> caps) : caps_(std::move(caps)) {}
  void Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const override {
    for (size_t i = 0; i < points.size(); ++i) {
      inside[i] = 0;
      for (const Capsule& c : caps_)
        if (PointSegmentDistance(points[i], c.a, c.b) < c.radius_m) inside[i] = 1;
    }
  }

 private:
  std::vector<Capsule> caps_;
};

// Points on the boundary of the union: each capsule sampled at ~spacing, minus
// the points inside another capsule.
std::vector<Vec3> SampleCapsuleUnion(const std::vector<Capsule>& caps, double spacing) {
  std::vector<Vec3> out;
  for (size_t k = 0; k < caps.size(); ++k) {
    const HullMesh m = testing::MakeCapsuleHull(caps[k].a, caps[k].b, caps[k].radius_m, spacing);
    for (const Vec3& p : m.vertices) {
      bool covered = false;
      for (size_t j = 0; j < caps.size() && !covered; ++j)
        covered = j != k && PointSegmentDistance(p, caps[j].a, caps[j].b) < caps[j].radius_m;
      if (!covered) out.push_back(p);
    }
  }
  return out;
}

TEST(MedialAxis, CylinderGivesPointsOnItsAxisWithRadiusR) {
  const double R = 0.1, H = 0.8;
  const HullMesh cylinder = testing::MakeCylinderHull(R, H, 48);
  MedialOptions options;
  options.sampling.spacing_m = 0.01;
  MedialPoints medial;
  const MedialSummary s = ExtractMedialPoints(cylinder, options, &medial);
  std::printf("%s\n", s.BriefReport().c_str());
  ASSERT_EQ(s.status, MedialStatus::kOk) << s.message;
  ASSERT_GT(medial.size(), 50u);
  EXPECT_EQ(s.num_kept, static_cast<int>(medial.size()));
  double zmin = 1e9, zmax = -1e9, max_off_axis = 0.0;
  for (size_t i = 0; i < medial.size(); ++i) {
    const Vec3& c = medial.points[i];
    max_off_axis = std::max(max_off_axis, c.head<2>().norm());
    EXPECT_LT(c.head<2>().norm(), 0.02 * R) << c.transpose();
    EXPECT_GT(medial.bisector_angle_rad[i], 160 * kDeg);
    EXPECT_GT(medial.radius_m[i], 0.04);
    if (std::abs(c.z()) < 0.5 * H - R) {
      EXPECT_NEAR(medial.radius_m[i], R, 0.02 * R) << c.transpose();
    }
    zmin = std::min(zmin, c.z());
    zmax = std::max(zmax, c.z());
  }
  std::printf("cylinder: max distance to axis %.5f m (R = %.2f)\n", max_off_axis, R);
  // The axis is covered from cap to cap (the medial axis ends R from a cap).
  EXPECT_LT(zmin, -(0.5 * H - R) + 0.05);
  EXPECT_GT(zmax, (0.5 * H - R) - 0.05);
}

TEST(MedialAxis, SphereGivesPointsNearItsCentre) {
  const double R = 0.3;
  const Vec3 centre(0.2, -0.1, 1.2);
  const HullMesh sphere = testing::MakeUvSphereHull(R, 16, 24, centre);
  // Vertices only: all cospherical, every Voronoi centre is the centre. (The
  // bisector angle is not pruned: the medial axis of a sphere is one point,
  // and which 4 of the cospherical points span a tetrahedron, hence its
  // largest angle at C, is arbitrary.)
  MedialOptions options;
  options.sampling.spacing_m = 0.0;
  options.min_bisector_angle_rad = 0.0;
  MedialPoints medial;
  MedialSummary s = ExtractMedialPoints(sphere, options, &medial);
  ASSERT_EQ(s.status, MedialStatus::kOk) << s.message;
  for (size_t i = 0; i < medial.size(); ++i) {
    EXPECT_LT((medial.points[i] - centre).norm(), 1e-6 * R);
    EXPECT_NEAR(medial.radius_m[i], R, 1e-6 * R);
  }
  // In general position (vertices moved radially by up to +-1 %, as a hull's
  // vertices are), with the default pruning: the large, wide-angle Voronoi
  // balls are centred near the centre. The sampling must be finer than
  // min_radius_m: a sliver of 4 nearly cocircular surface points has its
  // circumcentre on the surface, a radius of half its diagonal and an angle of
  // ~180 degrees, so only the radius threshold removes it.
  HullMesh noisy = testing::MakeUvSphereHull(R, 32, 48, centre);
  for (size_t i = 0; i < noisy.vertices.size(); ++i) {
    const double f = 1.0 + 0.01 * std::sin(12.9898 * i + 78.233 * std::cos(1.7 * i));
    noisy.vertices[i] = centre + f * (noisy.vertices[i] - centre);
  }
  // This sphere's quads are ~4 cm wide (slivers of radius ~2.8 cm), coarser
  // than the 2 cm default radius threshold allows: prune at 4 cm (the paper's
  // value) here.
  MedialOptions coarse{{true, 0.0}};
  coarse.min_radius_m = 0.04;
  s = MedialAxisExtractor(coarse).Extract(noisy, &medial);
  std::printf("%s\n", s.BriefReport().c_str());
  ASSERT_EQ(s.status, MedialStatus::kOk) << s.message;
  double worst = 0.0;
  for (size_t i = 0; i < medial.size(); ++i) {
    worst = std::max(worst, (medial.points[i] - centre).norm());
    EXPECT_NEAR(medial.radius_m[i], R, 0.1 * R);
  }
  std::printf("sphere (noisy): %zu points, farthest %.4f m from the centre\n", medial.size(),
              worst);
  // The medial axis of a sphere is a single point: few centres survive.
  EXPECT_GE(medial.size(), 1u);
  EXPECT_LT(worst, 0.1 * R);
}

TEST(MedialAxis, FlatBoxGivesItsMidSheet) {
  const double a = 0.3, b = 0.2, c = 0.06;  // half extents
  const HullMesh box = testing::MakeBoxHull(Vec3(-a, -b, -c), Vec3(a, b, c));
  MedialOptions options;
  options.sampling.spacing_m = 0.015;
  MedialPoints medial;
  const MedialSummary s = ExtractMedialPoints(box, options, &medial);
  std::printf("%s\n", s.BriefReport().c_str());
  ASSERT_EQ(s.status, MedialStatus::kOk) << s.message;
  Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
  for (size_t i = 0; i < medial.size(); ++i) {
    const Vec3& p = medial.points[i];
    EXPECT_LT(std::abs(p.z()), 0.05 * c) << p.transpose();
    // The mid sheet is the rectangle |x| <= a - c, |y| <= b - c.
    EXPECT_LT(std::abs(p.x()), a - c + 0.01) << p.transpose();
    EXPECT_LT(std::abs(p.y()), b - c + 0.01) << p.transpose();
    EXPECT_NEAR(medial.radius_m[i], c, 0.1 * c);
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  // It is a sheet, not a line: the points cover most of the rectangle.
  EXPECT_GT(hi.x() - lo.x(), 0.8 * 2 * (a - c));
  EXPECT_GT(hi.y() - lo.y(), 0.8 * 2 * (b - c));
}

// Runs the stick figure with the given thresholds.
std::pair<MedialSummary, MedialPoints> RunFigure(double r_min, double theta_min) {
  const auto caps = testing::StickFigureCapsules();
  const std::vector<Vec3> surface = SampleCapsuleUnion(caps, 0.025);
  MedialOptions options;
  options.min_radius_m = r_min;
  options.min_bisector_angle_rad = theta_min;
  MedialAxisExtractor extractor(options);
  MedialPoints medial;
  const MedialSummary s = extractor.Extract(surface, CapsuleUnionInside(caps), &medial);
  return {s, medial};
}

std::set<std::tuple<double, double, double>> AsSet(const MedialPoints& m) {
  std::set<std::tuple<double, double, double>> out;
  for (const Vec3& p : m.points) out.insert({p.x(), p.y(), p.z()});
  return out;
}

TEST(MedialAxis, StickFigurePointsLieOnTheBones) {
  const auto caps = testing::StickFigureCapsules();
  const auto [s, medial] = RunFigure(0.04, 160 * kDeg);
  std::printf("%s\n", s.BriefReport().c_str());
  ASSERT_EQ(s.status, MedialStatus::kOk) << s.message;
  std::map<std::string, std::pair<int, int>> per_part;  // within 3 cm, total
  int within = 0;
  for (const Vec3& p : medial.points) {
    double best = 1e9;
    size_t part = 0;
    for (size_t k = 0; k < caps.size(); ++k) {
      const double d = PointSegmentDistance(p, caps[k].a, caps[k].b);
      if (d < best) {
        best = d;
        part = k;
      }
    }
    auto& e = per_part[caps[part].name];
    e.second++;
    if (best < 0.03) {
      e.first++;
      ++within;
    }
  }
  for (const auto& [name, e] : per_part)
    std::printf("  %-12s %4d points, %5.1f %% within 3 cm\n", name.c_str(), e.second,
                100.0 * e.first / e.second);
  const double frac = double(within) / medial.size();
  std::printf("stick figure: %zu points, %.1f %% within 3 cm of the bones\n", medial.size(),
              100 * frac);
  EXPECT_GE(frac, 0.95);
  // Every limb segment gets data (forearms, 5 cm radius, are the thinnest).
  for (const char* limb : {"l_forearm", "r_forearm", "l_shin", "r_shin", "l_thigh", "spine"})
    EXPECT_GE(per_part[limb].second, 5) << limb;
}

TEST(MedialAxis, PruningIsMonotoneInItsThresholds) {
  const double radii[] = {0.0, 0.02, 0.04, 0.06};
  const double angles[] = {0.0, 120 * kDeg, 160 * kDeg, 170 * kDeg};
  std::vector<std::vector<std::set<std::tuple<double, double, double>>>> sets(4);
  std::vector<std::vector<MedialSummary>> sums(4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      auto [s, m] = RunFigure(radii[i], angles[j]);
      sets[i].push_back(AsSet(m));
      sums[i].push_back(s);
      EXPECT_GE(s.num_tetrahedra, s.num_after_radius + 0);
      EXPECT_GE(s.num_after_radius, s.num_after_angle);
      EXPECT_GE(s.num_after_angle, s.num_kept);
    }
  auto subset = [](const auto& small, const auto& big) {
    for (const auto& p : small)
      if (!big.count(p)) return false;
    return true;
  };
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (i + 1 < 4) {
        EXPECT_TRUE(subset(sets[i + 1][j], sets[i][j])) << i << " " << j;
        EXPECT_LE(sums[i + 1][j].num_after_radius, sums[i][j].num_after_radius);
      }
      if (j + 1 < 4) {
        EXPECT_TRUE(subset(sets[i][j + 1], sets[i][j])) << i << " " << j;
      }
    }
  // The thresholds do bite: the unpruned set is much larger than the default.
  EXPECT_GT(sets[0][0].size(), 3 * sets[2][2].size());
  EXPECT_GT(sets[2][2].size(), sets[3][3].size());
}

TEST(MedialAxis, EmptyAndCoplanarInputAreReportedNotThrown) {
  MedialAxisExtractor extractor;
  MedialPoints medial;
  const CapsuleUnionInside nothing({});
  MedialSummary s = extractor.Extract(std::vector<Vec3>{}, nothing, &medial);
  EXPECT_EQ(s.status, MedialStatus::kTooFewSurfacePoints);
  const std::vector<Vec3> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.2, 0}};
  s = extractor.Extract(flat, nothing, &medial);
  EXPECT_EQ(s.status, MedialStatus::kTooFewSurfacePoints);
  EXPECT_TRUE(medial.empty());
  s = extractor.Extract(HullMesh{}, &medial);
  EXPECT_EQ(s.status, MedialStatus::kTooFewSurfacePoints);
  EXPECT_EQ(std::string(MedialStatusName(s.status)), "too_few_surface_points");
  // Everything outside the solid: ran, nothing kept.
  s = extractor.Extract(SampleCapsuleUnion(testing::StickFigureCapsules(), 0.03), nothing, &medial);
  EXPECT_EQ(s.status, MedialStatus::kNoPointsKept);
  EXPECT_GT(s.num_after_angle, 0);
  EXPECT_EQ(s.num_kept, 0);
}

TEST(MedialAxis, ConvexVertexFlagsOfABoxAndAnLPrism) {
  std::vector<uint8_t> convex;
  ConvexVertexFlags(testing::MakeBoxHull(Vec3(0, 0, 0), Vec3(1, 2, 3)), &convex);
  EXPECT_EQ(convex, std::vector<uint8_t>(8, 1));
  // An L-shaped prism: its one reflex edge is the vertical edge at (1, 1).
  HullMesh l;
  const double xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (int z = 0; z < 2; ++z)
    for (const auto& p : xy) l.vertices.emplace_back(p[0], p[1], z);
  l.faces = {{5, 4, 3, 2, 1, 0}, {6, 7, 8, 9, 10, 11}};
  for (int i = 0; i < 6; ++i) l.faces.push_back({i, (i + 1) % 6, 6 + (i + 1) % 6, 6 + i});
  ConvexVertexFlags(l, &convex);
  std::vector<uint8_t> expected(12, 1);
  expected[3] = expected[9] = 0;
  EXPECT_EQ(convex, expected);
  // The same prism inside out (every face reversed): every edge turns the
  // other way, so no vertex is convex.
  for (auto& f : l.faces) std::reverse(f.begin(), f.end());
  ConvexVertexFlags(l, &convex);
  EXPECT_EQ(convex, std::vector<uint8_t>(12, 0));
}

TEST(MedialAxis, OptionsCheckNamesTheField) {
  MedialOptions o;
  EXPECT_NO_THROW(o.Check());
  o.min_radius_m = -1;
  try {
    o.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_radius_m"), std::string::npos);
  }
  o = MedialOptions();
  o.min_bisector_angle_rad = 4.0;
  EXPECT_THROW(o.Check(), Error);
  o = MedialOptions();
  o.sampling.spacing_m = 1e-5;
  EXPECT_THROW(MedialAxisExtractor{o}, Error);
  o = MedialOptions();
  o.degenerate_volume_ratio = 0;
  EXPECT_THROW(o.Check(), Error);
}

TEST(MedialAxis, WarmExtractorKeepsItsBuffersAndResult) {
  const HullMesh cylinder = testing::MakeCylinderHull(0.1, 0.6, 32);
  MedialOptions options;
  options.sampling.spacing_m = 0.02;
  MedialAxisExtractor extractor(options);
  MedialPoints first, again;
  extractor.Extract(cylinder, &first);
  const size_t bytes = extractor.BufferCapacityBytes();
  for (int i = 0; i < 3; ++i) extractor.Extract(cylinder, &again);
  EXPECT_EQ(extractor.BufferCapacityBytes(), bytes);
  ASSERT_EQ(first.size(), again.size());
  for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first.points[i], again.points[i]);
  EXPECT_GT(extractor.surface_points().size(), cylinder.vertices.size());
}

TEST(MedialAxis, BareDelaunayCountMatchesExtractor) {
  const auto caps = testing::StickFigureCapsules();
  const std::vector<Vec3> surface = SampleCapsuleUnion(caps, 0.03);
  MedialAxisExtractor extractor;
  MedialPoints medial;
  const MedialSummary s = extractor.Extract(surface, CapsuleUnionInside(caps), &medial);
  EXPECT_EQ(DelaunayTetrahedronCount(surface), s.num_tetrahedra);
  EXPECT_EQ(s.num_delaunay_vertices, static_cast<int>(surface.size()));
}

// Both Delaunay backends give the same medial points, bit for bit (as sets:
// the output order is each triangulation's cell order), on every shape above,
// including the degenerate ones (cospherical sphere vertices, box grids).
TEST(MedialAxis, OwnAndCgalDelaunayGiveIdenticalResults) {
  auto run = [](const HullMesh& mesh, MedialOptions options, DelaunayBackend backend) {
    options.delaunay = backend;
    MedialPoints m;
    const MedialSummary s = MedialAxisExtractor(options).Extract(mesh, &m);
    std::set<std::tuple<double, double, double, double, double>> out;
    for (size_t i = 0; i < m.size(); ++i)
      out.insert({m.points[i].x(), m.points[i].y(), m.points[i].z(), m.radius_m[i],
                  m.bisector_angle_rad[i]});
    return std::make_tuple(out, s.num_tetrahedra, s.num_degenerate, s.num_after_radius,
                           s.num_after_angle, s.num_delaunay_vertices);
  };
  struct Case {
    const char* name;
    HullMesh mesh;
    MedialOptions options;
  };
  std::vector<Case> cases;
  MedialOptions fine;
  fine.sampling.spacing_m = 0.01;
  cases.push_back({"cylinder", testing::MakeCylinderHull(0.1, 0.8, 48), fine});
  MedialOptions vertices_only;
  vertices_only.sampling.spacing_m = 0.0;
  vertices_only.min_bisector_angle_rad = 0.0;
  cases.push_back(
      {"sphere", testing::MakeUvSphereHull(0.3, 16, 24, Vec3(0.2, -0.1, 1.2)), vertices_only});
  MedialOptions box;
  box.sampling.spacing_m = 0.015;
  cases.push_back(
      {"box", testing::MakeBoxHull(Vec3(-0.3, -0.2, -0.06), Vec3(0.3, 0.2, 0.06)), box});
  cases.push_back(
      {"capsule", testing::MakeCapsuleHull(Vec3(0, 0, 0.2), Vec3(0, 0, 0.8), 0.1, 0.03), {}});
  for (const Case& c : cases) {
    const auto own = run(c.mesh, c.options, DelaunayBackend::kOwn);
    const auto cgal = run(c.mesh, c.options, DelaunayBackend::kCgal);
    EXPECT_FALSE(std::get<0>(own).empty()) << c.name;
    EXPECT_TRUE(own == cgal) << c.name << ": " << std::get<0>(own).size() << " vs "
                             << std::get<0>(cgal).size() << " points, " << std::get<1>(own)
                             << " vs " << std::get<1>(cgal) << " tetrahedra";
  }
  // The stick figure through the core entry point.
  const auto caps = testing::StickFigureCapsules();
  const std::vector<Vec3> surface = SampleCapsuleUnion(caps, 0.025);
  MedialOptions own_options, cgal_options;
  cgal_options.delaunay = DelaunayBackend::kCgal;
  MedialPoints own, cgal;
  MedialAxisExtractor(own_options).Extract(surface, CapsuleUnionInside(caps), &own);
  MedialAxisExtractor(cgal_options).Extract(surface, CapsuleUnionInside(caps), &cgal);
  EXPECT_GT(own.size(), 100u);
  EXPECT_EQ(AsSet(own), AsSet(cgal));
}

// The AVX circumcentre kernel and its scalar fallback (the path of CPUs
// without AVX) on the same own tetrahedra: every output bit-identical, in
// order, and the same counters. Pruning off and every centre inside, so each
// tetrahedron's centre, radius and angle is compared (not only the survivors).
TEST(MedialAxis, AvxCentresAndScalarFallbackAreBitIdentical) {
  class AllInside : public InsideTest {
   public:
    void Classify(std::span<const Vec3>, std::span<uint8_t> inside) const override {
      for (uint8_t& f : inside) f = 1;
    }
  };
  const auto caps = testing::StickFigureCapsules();
  std::vector<std::pair<const char*, std::vector<Vec3>>> sets;
  sets.push_back({"stick figure", SampleCapsuleUnion(caps, 0.025)});
  SurfaceSampler sampler;
  std::vector<Vec3> box;
  sampler.Sample(testing::MakeBoxHull(Vec3(-0.3, -0.2, -0.06), Vec3(0.3, 0.2, 0.06)),
                 SurfaceSamplingOptions{.spacing_m = 0.015}, &box);
  sets.push_back({"box", box});
  sets.push_back({"sphere", testing::MakeUvSphereHull(0.3, 16, 24, Vec3(0.2, -0.1, 1.2)).vertices});
  std::vector<Vec3> grid;  // many flat tetrahedra (the degenerate branch)
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) grid.emplace_back(0.1 * i, 0.1 * j, 0.1 * k);
  sets.push_back({"grid", grid});
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  const bool expect_avx =
      __builtin_cpu_supports("avx") && !medial_internal::SimdDisabledByEnvironment();
#else
  const bool expect_avx = false;
#endif
  const AllInside all;
  for (const bool prune : {false, true}) {
    for (const auto& [name, points] : sets) {
      MedialOptions options;
      if (!prune) options.min_radius_m = options.min_bisector_angle_rad = 0.0;
      // Slivers (the surface samples give many) count as flat: the kernel's
      // degenerate lanes are compared too.
      if (prune) options.degenerate_volume_ratio = 1e-3;
      MedialOptions scalar = options;
      scalar.use_avx = false;
      MedialPoints a, b;
      const MedialSummary sa = MedialAxisExtractor(options).Extract(points, all, &a);
      const MedialSummary sb = MedialAxisExtractor(scalar).Extract(points, all, &b);
      EXPECT_EQ(sa.centres_avx, expect_avx) << name;
      EXPECT_FALSE(sb.centres_avx) << name;
      ASSERT_EQ(sa.num_tetrahedra, sb.num_tetrahedra) << name;
      EXPECT_GT(sa.num_tetrahedra, 100) << name;
      EXPECT_EQ(sa.num_degenerate, sb.num_degenerate) << name;
      EXPECT_EQ(sa.num_after_radius, sb.num_after_radius) << name;
      EXPECT_EQ(sa.num_after_angle, sb.num_after_angle) << name;
      ASSERT_EQ(a.size(), b.size()) << name;
      if (!prune) {
        EXPECT_EQ(static_cast<int>(a.size()), sa.num_tetrahedra - sa.num_degenerate) << name;
      } else if (std::string_view(name) != "grid") {
        EXPECT_GT(sa.num_degenerate, 0) << name;
      }
      size_t differ = 0;
      for (size_t i = 0; i < a.size(); ++i)
        differ += std::memcmp(a.points[i].data(), b.points[i].data(), sizeof(Vec3)) != 0 ||
                  std::memcmp(&a.radius_m[i], &b.radius_m[i], sizeof(double)) != 0 ||
                  std::memcmp(&a.bisector_angle_rad[i], &b.bisector_angle_rad[i],
                              sizeof(double)) != 0;
      EXPECT_EQ(differ, 0u) << name << (prune ? ", pruned" : ", all centres");
    }
  }
}

}  // namespace
}  // namespace skelcap
