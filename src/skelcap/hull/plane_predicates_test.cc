#include "skelcap/hull/plane_predicates.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/LU>

namespace skelcap {
namespace {

TEST(PlanePredicates, Det3SignsOfGeneralAndSingularMatrices) {
  EXPECT_EQ(SignDet3(Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)), 1);
  EXPECT_EQ(SignDet3(Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)), -1);
  EXPECT_EQ(SignDet3(Vec3(1, 2, 3), Vec3(4, 5, 6), Vec3(7, 8, 9)), 0);
  // det = 2^-104 exactly: far below the rounding of the terms (~1).
  const double e = std::ldexp(1.0, -52);
  EXPECT_EQ(SignDet3(Vec3(1, 1, 1), Vec3(1, 1 + e, 1), Vec3(1, 1, 1 + e)), 1);
  EXPECT_EQ(SignDet3(Vec3(1, 1, 1), Vec3(1, 1, 1 + e), Vec3(1, 1 + e, 1)), -1);
}

TEST(PlanePredicates, Det4ExactZeroAndFilteredSigns) {
  // x = 0, y = 0, z = 0 and x + y + z = 0 meet at the origin.
  const Vec4 px(1, 0, 0, 0), py(0, 1, 0, 0), pz(0, 0, 1, 0), pw(1, 1, 1, 0);
  EXPECT_EQ(SignDet4(px, py, pz, pw), 0);
  // Moving the last plane to x + y + z = -1 puts the origin... off it.
  const Vec4 pw1(1, 1, 1, 1);
  EXPECT_EQ(SignDet4(px, py, pz, pw1), 1);
  EXPECT_EQ(SignDet4(py, px, pz, pw1), -1);
  // Tiny offsets (1e-300) are still decided exactly.
  const Vec4 pt(1, 1, 1, 1e-300), pt2(1, 1, 1, -1e-300);
  EXPECT_EQ(SignDet4(px, py, pz, pt), 1);
  EXPECT_EQ(SignDet4(px, py, pz, pt2), -1);
}

TEST(PlanePredicates, PerturbedSignIsAntisymmetricAndNeverZeroForIndependentNormals) {
  const Vec4 p[4] = {Vec4(1, 0, 0, 0), Vec4(0, 1, 0, 0), Vec4(0, 0, 1, 0), Vec4(1, 1, 1, 0)};
  const int ids[4] = {7, 3, 11, 5};
  bool perturbed = false;
  const int s = SignDet4Perturbed({&p[0], &p[1], &p[2], &p[3]}, {ids[0], ids[1], ids[2], ids[3]},
                                  &perturbed);
  EXPECT_TRUE(perturbed);
  EXPECT_NE(s, 0);
  // Swapping two rows (with their ids) flips the sign, for every pair.
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int o[4] = {0, 1, 2, 3};
      std::swap(o[i], o[j]);
      const int t = SignDet4Perturbed({&p[o[0]], &p[o[1]], &p[o[2]], &p[o[3]]},
                                      {ids[o[0]], ids[o[1]], ids[o[2]], ids[o[3]]});
      EXPECT_EQ(t, -s) << i << " " << j;
    }
  // A real (unperturbed) sign is returned as is.
  const Vec4 q(1, 1, 1, 1);
  EXPECT_EQ(SignDet4Perturbed({&p[0], &p[1], &p[2], &q}, {0, 1, 2, 3}, &perturbed), 1);
  EXPECT_FALSE(perturbed);
  // Four planes whose normals are coplanar (all contain the z direction) and
  // which share a line: the perturbation of d cannot separate them.
  const Vec4 a(1, 0, 0, 0), b(0, 1, 0, 0), c(1, 1, 0, 0), d(1, -1, 0, 0);
  EXPECT_EQ(SignDet4Perturbed({&a, &b, &c, &d}, {0, 1, 2, 3}), 0);
}

TEST(PlanePredicates, PerturbedOrderAlongALineIsATotalOrder) {
  // Line x = 0, y = 0 (the z axis), crossed by planes z = t_k, some equal.
  const Vec4 A(1, 0, 0, 0), B(0, 1, 0, 0);
  std::vector<Vec4> P{Vec4(0, 0, 1, -1), Vec4(0, 0, 2, -2), Vec4(0, 0, -1, 1),
                      Vec4(0, 0, 1, -0.5), Vec4(0.3, 0.2, 1, -1)};
  auto s3 = [&](int k) { return SignDet3(A.head<3>(), B.head<3>(), P[k].head<3>()); };
  auto order = [&](int x, int y) {  // sign(t_x - t_y) along u = nA x nB = +z
    return SignDet4Perturbed({&A, &B, &P[x], &P[y]}, {100, 101, x, y}) * s3(x) * s3(y);
  };
  const int n = static_cast<int>(P.size());
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y) {
      if (x == y) continue;
      EXPECT_NE(order(x, y), 0);
      EXPECT_EQ(order(x, y), -order(y, x));
      for (int z = 0; z < n; ++z)
        if (z != x && z != y && order(x, y) < 0 && order(y, z) < 0) {
          EXPECT_LT(order(x, z), 0);
        }
    }
  // The real order is kept where the points differ: z = 0.5 before z = 1.
  EXPECT_LT(order(3, 0), 0);
}

TEST(PlanePredicates, ParallelNormals) {
  EXPECT_TRUE(NormalsParallel(Vec4(1, 2, 3, 0), Vec4(2, 4, 6, 1)));
  EXPECT_TRUE(NormalsParallel(Vec4(1, 0, 0, 0), Vec4(-1, 0, 0, 5)));
  EXPECT_FALSE(NormalsParallel(Vec4(1, 2, 3, 0), Vec4(1, 2, 3 + 4e-15, 0)));
}

TEST(PlanePredicates, IntersectionIsAccurateForNearlyDependentPlanes) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int it = 0; it < 200; ++it) {
    const Vec3 x(u(rng), u(rng), u(rng) + 2);
    // Normals within ~1e-9 rad of a common plane in half the trials.
    const double eps = it % 2 ? 1e-9 : 1.0;
    Vec3 n[3] = {Vec3(1, u(rng), eps * u(rng)), Vec3(u(rng), 1, eps * u(rng)),
                 Vec3(u(rng), u(rng), eps * u(rng))};
    Vec4 p[3];
    for (int k = 0; k < 3; ++k) {
      n[k].normalize();
      p[k] << n[k], -n[k].dot(x);
    }
    if (SignDet3(n[0], n[1], n[2]) == 0) continue;
    const Vec3 y = IntersectPlanes(p[0], p[1], p[2]);
    // A few ulps of the coordinates (the point moves far off when the
    // normals are nearly dependent).
    for (int k = 0; k < 3; ++k)
      EXPECT_LT(std::abs(p[k].head<3>().dot(y) + p[k][3]), 1e-15 * (1 + y.lpNorm<Eigen::Infinity>()));
    if (eps == 1.0) {
      EXPECT_LT((y - x).norm(), 1e-12);
    }
  }
}

// IntersectPlanes' well-conditioned branch is Gaussian elimination written
// out to repeat Eigen's PartialPivLU<Matrix3d> solve operation by operation:
// the same bits on random planes of every pivot order, on hull-like planes
// (unit normals, offsets of metres) and on planes near the 1e-3 condition
// limit where the exact branch takes over.
TEST(PlanePredicates, IntersectPlanesHasTheBitsOfEigensPartialPivLu) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0;
  for (int it = 0; it < 200000; ++it) {
    Vec4 p[3];
    const double squash = it % 3 == 0 ? 1.0 : it % 3 == 1 ? 0.05 : 0.004;
    for (int k = 0; k < 3; ++k) {
      Vec3 n(u(rng), u(rng), squash * u(rng));
      if (it % 2) n.normalize();
      p[k] << n, 3 * u(rng);
    }
    const Vec3 n0 = p[0].head<3>(), n1 = p[1].head<3>(), n2 = p[2].head<3>();
    const double det = n0.dot(n1.cross(n2));
    const double perm = std::abs(n0.x()) * (std::abs(n1.y() * n2.z()) + std::abs(n1.z() * n2.y())) +
                        std::abs(n0.y()) * (std::abs(n1.x() * n2.z()) + std::abs(n1.z() * n2.x())) +
                        std::abs(n0.z()) * (std::abs(n1.x() * n2.y()) + std::abs(n1.y() * n2.x()));
    if (!(std::abs(det) > 1.01e-3 * perm)) continue;  // the exact branch
    Mat3 m;
    m.row(0) = n0;
    m.row(1) = n1;
    m.row(2) = n2;
    const Vec3 want = m.partialPivLu().solve(Vec3(-p[0][3], -p[1][3], -p[2][3]));
    const Vec3 got = IntersectPlanes(p[0], p[1], p[2]);
    ASSERT_EQ(std::memcmp(want.data(), got.data(), sizeof(double) * 3), 0)
        << it << ": " << want.transpose() << " vs " << got.transpose();
    ++compared;
  }
  EXPECT_GT(compared, 100000);
}

TEST(PlanePredicates, LinePredicatesAgreeWithTheExactSignsAndDeferNearTies) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  auto plane = [&](const Vec3& through) {
    Vec3 n(u(rng), u(rng), u(rng));
    n.normalize();
    Vec4 p;
    p << n, -n.dot(through);
    return p;
  };
  int decided = 0, unsure = 0;
  for (int it = 0; it < 4000; ++it) {
    const Vec3 x0(u(rng), u(rng), u(rng) + 3);
    const Vec4 a = plane(x0), b = plane(x0), c = plane(x0);
    // In a quarter of the trials the fourth plane passes within 1e-17 m of
    // the vertex (a, b, c) or exactly through it: the filter must defer.
    Vec4 d = plane(x0 + Vec3(u(rng), u(rng), u(rng)));
    if (it % 4 == 0) {
      const Vec3 y = IntersectPlanes(a, b, c);
      d[3] = -d.head<3>().dot(y) + (it % 8 == 0 ? 0.0 : 1e-17 * u(rng));
    }
    const LinePredicates line(a, b);
    const LinePredicates::Vertex v = line.Meet(c);
    const int s4 = LinePredicates::Det4Sign(v, d);
    if (s4 == LinePredicates::kUnsure) {
      ++unsure;
    } else {
      ++decided;
      EXPECT_EQ(s4, SignDet4(a, b, c, d)) << it;
    }
    const int s3 = LinePredicates::Det3Sign(v);
    if (s3 != LinePredicates::kUnsure) {
      EXPECT_EQ(s3, SignDet3(a.head<3>(), b.head<3>(), c.head<3>())) << it;
    }
    // Antisymmetry through the other vertex: det4(a, b, d, c) = -det4(a, b, c, d).
    const int t4 = LinePredicates::Det4Sign(line.Meet(d), c);
    if (t4 != LinePredicates::kUnsure && s4 != LinePredicates::kUnsure) {
      EXPECT_EQ(t4, -s4) << it;
    }
  }
  EXPECT_GT(decided, 2900);
  EXPECT_GT(unsure, 400);  // the near-ties are left to the exact predicate
  // A sign far below the rounding of the terms is not guessed: 2^-104.
  const double e = std::ldexp(1.0, -52);
  const Vec4 p0(1, 1, 1, 0), p1(1, 1 + e, 1, 0), p2(1, 1, 1 + e, 0), p3(0, 0, 0, 1);
  const LinePredicates tiny(p0, p1);
  EXPECT_EQ(LinePredicates::Det3Sign(tiny.Meet(p2)), LinePredicates::kUnsure);
  EXPECT_EQ(SignDet3(p0.head<3>(), p1.head<3>(), p2.head<3>()), 1);
  EXPECT_EQ(SignDet4(p0, p1, p2, p3), 1);
}

}  // namespace
}  // namespace skelcap
