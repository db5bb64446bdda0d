#include "skelcap/medial/point_in_solid.h"

#include <gtest/gtest.h>

#include <random>

#include "skelcap/core/error.h"
#include "skelcap/medial/test_shapes.h"

namespace skelcap {
namespace {

using testing::MakeBoxHull;
using testing::MakeCapsuleHull;
using testing::MakeUvSphereHull;

TEST(MeshInsideTest, BoxMatchesAnalyticInside) {
  const Vec3 lo(-0.3, -0.2, 0.1), hi(0.5, 0.4, 1.9);
  const MeshInsideTest inside(MakeBoxHull(lo, hi));
  EXPECT_EQ(inside.ray_axis(), 1);  // thinnest extent: y
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.5, 2.0);
  int n_in = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const bool truth = (p.array() > lo.array()).all() && (p.array() < hi.array()).all();
    ASSERT_EQ(inside.Contains(p), truth) << p.transpose();
    n_in += truth;
  }
  EXPECT_GT(n_in, 100);
}

TEST(MeshInsideTest, GridAgreesWithBruteForceOnSphere) {
  const HullMesh sphere = MakeUvSphereHull(0.5, 12, 20, Vec3(0.1, -0.2, 1.0));
  const MeshInsideTest inside(sphere);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 p = Vec3(0.1, -0.2, 1.0) + Vec3(u(rng), u(rng), u(rng));
    const bool grid = inside.Contains(p);
    ASSERT_EQ(grid, inside.ContainsBruteForce(p)) << p.transpose();
    // Away from the faceted surface, the answer is the sphere's.
    const double r = (p - Vec3(0.1, -0.2, 1.0)).norm();
    if (r < 0.45) {
      EXPECT_TRUE(grid);
    }
    if (r > 0.5) {
      EXPECT_FALSE(grid);
    }
  }
}

// Rays through vertices and edges: the perturbation must count each once.
TEST(MeshInsideTest, RaysThroughVerticesAndEdgesCountOnce) {
  HullMesh octahedron;
  octahedron.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  // Faces CCW from outside: (x, y, z) octant signs.
  octahedron.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  const MeshInsideTest inside(octahedron);
  EXPECT_GT(octahedron.Volume(), 0.0);
  // All extents equal: the ray goes along x, through the vertices (+-1, 0, 0)
  // for every query on the x axis.
  EXPECT_EQ(inside.ray_axis(), 0);
  EXPECT_TRUE(inside.Contains(Vec3(-0.5, 0, 0)));
  EXPECT_TRUE(inside.Contains(Vec3(0, 0, 0)));
  EXPECT_TRUE(inside.Contains(Vec3(0.9, 0, 0)));
  EXPECT_FALSE(inside.Contains(Vec3(-2, 0, 0)));
  EXPECT_FALSE(inside.Contains(Vec3(2, 0, 0)));
  // Through the edges (x, y, 0) and (x, 0, z).
  EXPECT_TRUE(inside.Contains(Vec3(0, 0.5, 0)));
  EXPECT_TRUE(inside.Contains(Vec3(0, 0, -0.5)));
  EXPECT_FALSE(inside.Contains(Vec3(-3, 0.5, 0)));
  EXPECT_FALSE(inside.Contains(Vec3(-3, 0, -0.5)));
  // A box whose quads are fan-split along a diagonal: rays through the diagonals.
  const MeshInsideTest box(MakeBoxHull(Vec3(-1, -1, -2), Vec3(1, 1, 2)));
  EXPECT_TRUE(box.Contains(Vec3(0, 0, 0)));
  EXPECT_TRUE(box.Contains(Vec3(0.5, 0.5, 1.5)));
  EXPECT_TRUE(box.Contains(Vec3(-0.5, -0.5, 1.5)));
  EXPECT_FALSE(box.Contains(Vec3(0.5, 0.5, 2.5)));
}

// A union of disjoint closed meshes is classified part by part, and the
// orientation of the faces does not matter.
TEST(MeshInsideTest, DisjointPartsAndReversedOrientation) {
  HullMesh two;
  testing::AppendHull(MakeCapsuleHull(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.1, 0.03), &two);
  testing::AppendHull(MakeCapsuleHull(Vec3(0.5, 0, 0), Vec3(0.5, 0.4, 0.8), 0.08, 0.03), &two);
  HullMesh reversed = two;
  for (auto& f : reversed.faces) std::reverse(f.begin(), f.end());
  const MeshInsideTest a(two), b(reversed);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  int n_in = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 p(u(rng) * 0.7 - 0.1, u(rng) * 0.6 - 0.1, u(rng));
    const double d1 = PointSegmentDistance(p, Vec3(0, 0, 0), Vec3(0, 0, 1));
    const double d2 = PointSegmentDistance(p, Vec3(0.5, 0, 0), Vec3(0.5, 0.4, 0.8));
    const bool in = a.Contains(p);
    ASSERT_EQ(in, b.Contains(p));
    if (d1 < 0.095 || d2 < 0.075) {
      EXPECT_TRUE(in) << p.transpose();
    }
    if (d1 > 0.1 && d2 > 0.08) {
      EXPECT_FALSE(in) << p.transpose();
    }
    n_in += in;
  }
  EXPECT_GT(n_in, 50);
}

// The grid's shortcuts (float boxes rounded outwards, "above every vertex:
// missed", "below every vertex: crossed") must give the brute force's exact
// parity also at the bounds themselves: queries sharing a coordinate with a
// vertex, one ulp either side of it, and on edges, with coordinates (0.1 m
// offsets, jitter) that floats cannot represent.
TEST(MeshInsideTest, GridShortcutsAgreeWithBruteForceAtVertexCoordinates) {
  HullMesh sphere = MakeUvSphereHull(0.3, 10, 14, Vec3(0.1, -0.2, 1.1));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  for (Vec3& v : sphere.vertices) v += Vec3(jitter(rng), jitter(rng), jitter(rng));
  const MeshInsideTest inside(sphere);
  std::vector<Vec3> queries;
  const auto& vs = sphere.vertices;
  std::uniform_int_distribution<size_t> pick(0, vs.size() - 1);
  for (size_t i = 0; i < vs.size(); ++i) {
    const Vec3& a = vs[i];
    const Vec3& b = vs[pick(rng)];
    const Vec3 c(0.1, -0.2, 1.1);  // the centre
    for (int k = 0; k < 3; ++k) {
      // a's coordinate k on a segment from the centre to b (so the others vary).
      for (double t : {0.25, 0.5, 0.9, 1.0}) {
        Vec3 q = c + t * (b - c);
        q[k] = a[k];
        queries.push_back(q);
        for (double dir : {-1.0, 1.0}) {
          Vec3 r = q;
          r[k] = std::nextafter(a[k], dir * 10.0);
          queries.push_back(r);
        }
      }
    }
    queries.push_back(a);
    queries.push_back(0.5 * (a + b));
  }
  int n_in = 0;
  for (const Vec3& q : queries) {
    const bool grid = inside.Contains(q);
    ASSERT_EQ(grid, inside.ContainsBruteForce(q)) << q.transpose();
    n_in += grid;
  }
  EXPECT_GT(n_in, static_cast<int>(queries.size()) / 4);
  EXPECT_LT(n_in, static_cast<int>(queries.size()));
}

TEST(MeshInsideTest, ClassifyMatchesContains) {
  const MeshInsideTest inside(MakeUvSphereHull(1.0, 8, 12));
  const std::vector<Vec3> pts = {{0, 0, 0}, {2, 0, 0}, {0.5, 0.5, 0.1}, {0, 0, -1.5}};
  std::vector<uint8_t> flags(pts.size());
  inside.Classify(pts, flags);
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(flags[i] != 0, inside.Contains(pts[i]));
  EXPECT_EQ(flags[0], 1);
  EXPECT_EQ(flags[1], 0);
}

TEST(MeshInsideTest, EmptyMeshContainsNothingAndBadOptionThrows) {
  MeshInsideTest inside;
  EXPECT_FALSE(inside.Contains(Vec3::Zero()));
  inside.Build(HullMesh{});
  EXPECT_FALSE(inside.Contains(Vec3::Zero()));
  EXPECT_EQ(inside.num_triangles(), 0);
  EXPECT_THROW(inside.Build(MakeBoxHull(Vec3::Zero(), Vec3::Ones()), 0.0), Error);
  HullMesh bad = MakeBoxHull(Vec3::Zero(), Vec3::Ones());
  bad.faces[0][0] = 99;
  EXPECT_THROW(inside.Build(bad), Error);
}

TEST(MeshInsideTest, RebuildReusesBuffers) {
  MeshInsideTest inside(MakeUvSphereHull(1.0, 10, 16));
  EXPECT_TRUE(inside.Contains(Vec3(0.2, 0.1, 0)));
  inside.Build(MakeBoxHull(Vec3(5, 5, 5), Vec3(6, 6, 6)));
  EXPECT_FALSE(inside.Contains(Vec3(0.2, 0.1, 0)));
  EXPECT_TRUE(inside.Contains(Vec3(5.5, 5.5, 5.5)));
  // 12 fan triangles, of which the 8 seen edge-on from the ray axis are dropped.
  EXPECT_EQ(inside.num_triangles(), 4);
}

}  // namespace
}  // namespace skelcap
