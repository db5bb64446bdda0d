#include "skelcap/medial/delaunay3.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "skelcap/core/error.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/simd_override.h"
#include "skelcap/medial/surface_sampling.h"
#include "skelcap/medial/test_shapes.h"

namespace skelcap {
namespace {

using Tet = std::array<int, 4>;

// Tetrahedra as sorted index tuples (orientation checked separately).
std::set<Tet> Canonical(const std::vector<Tet>& tets) {
  std::set<Tet> out;
  for (Tet t : tets) {
    std::sort(t.begin(), t.end());
    out.insert(t);
  }
  return out;
}

std::vector<Vec3> RandomPoints(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> p(n);
  for (Vec3& q : p) q = Vec3(u(rng), u(rng), u(rng));
  return p;
}

std::vector<Vec3> Grid(int n, double step) {
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) p.emplace_back(i * step, j * step, k * step);
  return p;
}

// Every integer point on the sphere x^2 + y^2 + z^2 = r2, scaled by 1/8 (exact
// in binary): exactly cospherical, and many 4-tuples exactly coplanar.
std::vector<Vec3> IntegerSphere(int r2) {
  std::vector<Vec3> p;
  const int r = static_cast<int>(std::sqrt(r2)) + 1;
  for (int x = -r; x <= r; ++x)
    for (int y = -r; y <= r; ++y)
      for (int z = -r; z <= r; ++z)
        if (x * x + y * y + z * z == r2) p.emplace_back(0.125 * x, 0.125 * y, 0.125 * z);
  return p;
}

double Volume(const std::vector<Vec3>& p, const Tet& t) {
  return (p[t[1]] - p[t[0]]).dot((p[t[2]] - p[t[0]]).cross(p[t[3]] - p[t[0]])) / 6.0;
}

// Faces seen once (the convex hull's); *bad counts faces seen more than twice
// or twice with the same orientation.
int BoundaryFaces(const std::vector<Tet>& tets, int* bad) {
  std::map<std::array<int, 3>, std::pair<int, int>> faces;  // sorted face -> (count, parity sum)
  for (const Tet& t : tets) {
    // Face i of (v0, v1, v2, v3), oriented outwards.
    static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    for (const auto& f : kFace) {
      std::array<int, 3> v = {t[f[0]], t[f[1]], t[f[2]]};
      int parity = 1;
      for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
          if (v[a] > v[b]) parity = -parity;
      std::sort(v.begin(), v.end());
      auto& [count, sum] = faces[v];
      ++count;
      sum += parity;
    }
  }
  int boundary = 0;
  *bad = 0;
  for (const auto& [f, cs] : faces) {
    if (cs.first == 1)
      ++boundary;
    else if (cs.first != 2 || cs.second != 0)
      ++*bad;
  }
  return boundary;
}

// The tetrahedra as sets of point coordinates (independent of indices).
std::set<std::array<std::array<double, 3>, 4>> AsPoints(const std::vector<Vec3>& pts,
                                                        const std::vector<Tet>& tets) {
  std::set<std::array<std::array<double, 3>, 4>> out;
  for (const Tet& t : tets) {
    std::array<std::array<double, 3>, 4> q;
    for (int i = 0; i < 4; ++i) q[i] = {pts[t[i]].x(), pts[t[i]].y(), pts[t[i]].z()};
    std::sort(q.begin(), q.end());
    out.insert(q);
  }
  return out;
}

// The properties that make a Delaunay triangulation, checked exactly:
// positive orientation, no point strictly inside any circumsphere, every
// interior face shared by two tetrahedra with opposite orientation, every
// distinct point a vertex, and the same total volume and boundary as CGAL's
// triangulation of the same points.
void ExpectDelaunay(const std::vector<Vec3>& p, const std::vector<Tet>& tets) {
  ASSERT_FALSE(tets.empty());
  int bad_orient = 0, not_empty = 0;
  for (const Tet& t : tets) {
    if (Delaunay3::Orient(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) <= 0) ++bad_orient;
    for (size_t i = 0; i < p.size(); ++i)
      if (Delaunay3::InSphere(p[t[0]], p[t[1]], p[t[2]], p[t[3]], p[i]) > 0) ++not_empty;
  }
  EXPECT_EQ(bad_orient, 0);
  EXPECT_EQ(not_empty, 0);
  int bad = 0;
  const int boundary = BoundaryFaces(tets, &bad);
  EXPECT_EQ(bad, 0) << "faces not shared by exactly two tetrahedra of opposite orientation";
  std::set<int> used;
  for (const Tet& t : tets) used.insert(t.begin(), t.end());
  std::set<std::array<double, 3>> distinct;
  for (const Vec3& q : p) distinct.insert({q.x(), q.y(), q.z()});
  EXPECT_EQ(used.size(), distinct.size()) << "every distinct point is a vertex";

  // Any triangulation of the convex hull with these vertices has the same
  // volume and the same number of hull facets.
  const std::vector<Tet> ref = CgalDelaunayTetrahedra(p);
  double vol = 0, ref_vol = 0;
  for (const Tet& t : tets) vol += Volume(p, t);
  for (const Tet& t : ref) ref_vol += Volume(p, t);
  EXPECT_NEAR(vol, ref_vol, 1e-9 * ref_vol);
  int ref_bad = 0;
  EXPECT_EQ(boundary, BoundaryFaces(ref, &ref_bad));
}

TEST(Delaunay3, PredicatesOnSimpleCases) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), d(0, 0, 1);
  EXPECT_EQ(Delaunay3::Orient(a, b, c, d), 1);
  EXPECT_EQ(Delaunay3::Orient(a, c, b, d), -1);
  EXPECT_EQ(Delaunay3::Orient(a, b, c, Vec3(0.3, 0.4, 0)), 0);
  EXPECT_EQ(Delaunay3::InSphere(a, b, c, d, Vec3(0.5, 0.5, 0.5)), 1);
  EXPECT_EQ(Delaunay3::InSphere(a, b, c, d, Vec3(1, 1, 1)), 0);  // cube corner: cospherical
  EXPECT_EQ(Delaunay3::InSphere(a, b, c, d, Vec3(1, 1, 1.0000001)), -1);
  EXPECT_EQ(Delaunay3::InSphere(a, b, c, d, Vec3(1, 1, 0.9999999)), 1);
}

TEST(Delaunay3, PredicatesAreConsistentOnNearDegenerateInput) {
  // Nearly coplanar / cospherical points, where rounding decides a naive
  // evaluation: an exact predicate changes sign with every odd permutation
  // of its arguments and agrees with itself under even ones.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int zeros = 0, checked = 0;
  // Odd trials: dyadic coordinates, so that d is exactly on the plane.
  auto r = [&](int trial) {
    const double x = u(rng);
    return trial % 2 ? std::floor(16 * x) / 8 : x;
  };
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 a(r(trial), r(trial), r(trial)), b(r(trial), r(trial), r(trial)),
        c(r(trial), r(trial), r(trial));
    const double s = trial % 2 ? std::floor(4 * u(rng)) / 4 : u(rng);
    const double t = trial % 2 ? std::floor(4 * u(rng)) / 4 : u(rng);
    const Vec3 d = a + s * (b - a) + t * (c - a);  // on the plane up to rounding
    Vec3 q[4] = {a, b, c, d};
    int idx[4] = {0, 1, 2, 3};
    const int o = Delaunay3::Orient(a, b, c, d);
    zeros += o == 0;
    int parity = 1;
    do {
      EXPECT_EQ(Delaunay3::Orient(q[idx[0]], q[idx[1]], q[idx[2]], q[idx[3]]), parity * o);
      ++checked;
      // Next permutation with parity tracking: recompute it directly.
      std::next_permutation(idx, idx + 4);
      parity = 1;
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j)
          if (idx[i] > idx[j]) parity = -parity;
    } while (!(idx[0] == 0 && idx[1] == 1 && idx[2] == 2 && idx[3] == 3));
    // A fifth point on the circumsphere up to rounding: the circumcentre
    // plus rho times a unit vector.
    if (o != 0) {
      const Vec3 bb = b - a, cc = c - a, dd = d - a;
      const double det = bb.dot(cc.cross(dd));
      const Vec3 rel = (bb.squaredNorm() * cc.cross(dd) + cc.squaredNorm() * dd.cross(bb) +
                        dd.squaredNorm() * bb.cross(cc)) /
                       (2 * det);
      const Vec3 e = a + rel + rel.norm() * Vec3(u(rng), u(rng), u(rng)).normalized();
      const Vec3* pos[4] = {o > 0 ? &a : &b, o > 0 ? &b : &a, &c, &d};
      const int in = Delaunay3::InSphere(*pos[0], *pos[1], *pos[2], *pos[3], e);
      // Even permutations of a positive tetrahedron give the same answer.
      EXPECT_EQ(Delaunay3::InSphere(*pos[1], *pos[2], *pos[0], *pos[3], e), in);
      EXPECT_EQ(Delaunay3::InSphere(*pos[2], *pos[3], *pos[0], *pos[1], e), in);
      EXPECT_EQ(Delaunay3::InSphere(*pos[3], *pos[2], *pos[1], *pos[0], e), in);
    }
  }
  EXPECT_EQ(checked, 3000 * 24);
  EXPECT_GT(zeros, 0);  // some are exactly coplanar: the exact path decided them
}

TEST(Delaunay3, OrientAgreesWithCgalOnPointsWithinRoundingOfAPlane) {
  // Points on a triangle of a body-sized mesh, off its plane by rounding only
  // (as the resampled surface points): the double filter leaves these to the
  // long double stage and, when that is undecided too, to Mpzf. Every sign
  // must be CGAL's exact one, and all three outcomes must occur.
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  auto cgal = [](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return static_cast<int>(
        K::Orientation_3()(K::Point_3(a.x(), a.y(), a.z()), K::Point_3(b.x(), b.y(), b.z()),
                           K::Point_3(c.x(), c.y(), c.z()), K::Point_3(d.x(), d.y(), d.z())));
  };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.9, 0.9), w(0.0, 1.0);
  int count[3] = {0, 0, 0};
  for (int trial = 0; trial < 20000; ++trial) {
    // Odd trials: coordinates on a 2^-40 grid and integer weights, so that d
    // is exactly on the plane (the 0 outcome) while the products need more
    // than long double's 64 bits: a stage trusted beyond its error bound
    // would give a sign here.
    const bool exact = trial % 2 == 1;
    auto r = [&](double x) { return exact ? std::round(0x1p40 * x) / 0x1p40 : x; };
    const Vec3 a = Vec3(u(rng), u(rng), 0.9 + u(rng)).unaryExpr(r);
    const Vec3 b = (a + 0.05 * Vec3(u(rng), u(rng), u(rng))).unaryExpr(r);
    const Vec3 c = (a + 0.05 * Vec3(u(rng), u(rng), u(rng))).unaryExpr(r);
    double s = w(rng), t = (1.0 - s) * w(rng);
    if (exact) {
      s = std::floor(5 * s) - 2;
      t = std::floor(5 * w(rng)) - 2;
    }
    const Vec3 d = a + s * (b - a) + t * (c - a);
    const int o = Delaunay3::Orient(a, b, c, d);
    ASSERT_EQ(o, cgal(a, b, c, d)) << "trial " << trial;
    ASSERT_EQ(Delaunay3::Orient(d, a, b, c), -o) << "trial " << trial;
    ++count[o + 1];
  }
  EXPECT_GT(count[0], 100);
  EXPECT_GT(count[1], 100);
  EXPECT_GT(count[2], 100);
}

TEST(Delaunay3, InSphereAgreesWithCgalOnPointsWithinRoundingOfASphere) {
  // Body-sized tetrahedra and a fifth point on their circumsphere up to
  // rounding (as on the hull frames, where ~1 in 200 in-sphere tests is left
  // to the stages after the double filters), and exactly cospherical ones:
  // Pythagorean offsets (norm 7) on a 2^-40 grid, whose products need more
  // than long double's 64 bits, so a stage trusted beyond its error bound
  // would give a sign there. Every answer must be CGAL's exact one.
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  auto point = [](const Vec3& p) { return K::Point_3(p.x(), p.y(), p.z()); };
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  static constexpr int kOffsets[][3] = {{2, 3, 6},  {3, 6, 2},   {6, 2, 3},   {-2, 3, 6},
                                        {3, -6, 2}, {6, 2, -3},  {0, 0, 7},   {7, 0, 0},
                                        {0, -7, 0}, {-6, -3, 2}, {2, -6, -3}, {-3, 2, -6}};
  std::uniform_int_distribution<int> pick(0, 11);
  int count[3] = {0, 0, 0};
  for (int trial = 0; trial < 20000; ++trial) {
    Vec3 q[5];
    if (trial % 2 == 1) {
      auto g = [](double x) { return std::round(0x1p40 * x) / 0x1p40; };
      const Vec3 c = Vec3(u(rng), u(rng), 0.9 + u(rng)).unaryExpr(g);
      // A scale of ~2^30 grid steps (~1 mm .. 5 cm), odd so that it has 30 bits.
      const double step = (2 * std::floor(0x1p29 * (0.02 + 0.5 * (u(rng) + 0.9))) + 1) * 0x1p-40;
      int used[5];
      for (int i = 0; i < 5; ++i) {
        int k;
        do k = pick(rng);
        while (std::find(used, used + i, k) != used + i);
        used[i] = k;
        q[i] = c + step * Vec3(kOffsets[k][0], kOffsets[k][1], kOffsets[k][2]);
      }
    } else {
      q[0] = Vec3(u(rng), u(rng), 0.9 + u(rng));
      for (int i = 1; i < 4; ++i) q[i] = q[0] + 0.05 * Vec3(u(rng), u(rng), u(rng));
      const Vec3 b = q[1] - q[0], c = q[2] - q[0], d = q[3] - q[0];
      const double det = b.dot(c.cross(d));
      if (det == 0) continue;
      const Vec3 rel = (b.squaredNorm() * c.cross(d) + c.squaredNorm() * d.cross(b) +
                        d.squaredNorm() * b.cross(c)) /
                       (2 * det);
      q[4] = q[0] + rel + rel.norm() * Vec3(u(rng), u(rng), u(rng)).normalized();
    }
    const int o = Delaunay3::Orient(q[0], q[1], q[2], q[3]);
    if (o == 0) continue;
    if (o < 0) std::swap(q[0], q[1]);
    const int in = Delaunay3::InSphere(q[0], q[1], q[2], q[3], q[4]);
    const int cgal = static_cast<int>(K::Side_of_oriented_sphere_3()(
        point(q[0]), point(q[1]), point(q[2]), point(q[3]), point(q[4])));
    ASSERT_EQ(in, cgal) << "trial " << trial;
    // An even permutation gives the same answer.
    ASSERT_EQ(Delaunay3::InSphere(q[2], q[0], q[1], q[3], q[4]), in) << "trial " << trial;
    ++count[in + 1];
  }
  EXPECT_GT(count[0], 100);
  EXPECT_GT(count[1], 100);
  EXPECT_GT(count[2], 100);
}

TEST(Delaunay3, RandomPointsGiveCgalsTetrahedra) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<Vec3> p = RandomPoints(600, seed);
    Delaunay3 dt;
    const Delaunay3Summary s = dt.Build(p);
    EXPECT_EQ(s.dimension, 3);
    EXPECT_EQ(s.num_vertices, 600);
    EXPECT_EQ(s.num_duplicates, 0);
    const std::vector<Tet> ref = CgalDelaunayTetrahedra(p);
    EXPECT_EQ(s.num_tetrahedra, static_cast<int>(ref.size()));
    EXPECT_EQ(Canonical(dt.tetrahedra()), Canonical(ref)) << "seed " << seed;
    ExpectDelaunay(p, dt.tetrahedra());
  }
}

TEST(Delaunay3, GridIsDegenerateButExactlyDelaunay) {
  const std::vector<Vec3> p = Grid(6, 0.1);
  Delaunay3 dt;
  const Delaunay3Summary s = dt.Build(p);
  EXPECT_EQ(s.dimension, 3);
  EXPECT_GT(s.num_perturbed, 0);  // cospherical and coplanar configurations everywhere
  ExpectDelaunay(p, dt.tetrahedra());
  EXPECT_EQ(AsPoints(p, dt.tetrahedra()), AsPoints(p, CgalDelaunayTetrahedra(p)));
}

TEST(Delaunay3, CosphericalPointsAreExactlyDelaunay) {
  std::vector<Vec3> p = IntegerSphere(81);  // 1.125 m radius, all exactly on the sphere
  ASSERT_GT(p.size(), 100u);
  Delaunay3 dt;
  const Delaunay3Summary s = dt.Build(p);
  EXPECT_EQ(s.dimension, 3);
  EXPECT_GT(s.num_perturbed, 0);
  ExpectDelaunay(p, dt.tetrahedra());
  EXPECT_EQ(AsPoints(p, dt.tetrahedra()), AsPoints(p, CgalDelaunayTetrahedra(p)));
  // Plus the centre: every tetrahedron then has it as a vertex.
  p.push_back(Vec3::Zero());
  dt.Build(p);
  ExpectDelaunay(p, dt.tetrahedra());
  const int centre = static_cast<int>(p.size()) - 1;
  for (const Tet& t : dt.tetrahedra())
    EXPECT_TRUE(std::find(t.begin(), t.end(), centre) != t.end());
}

TEST(Delaunay3, TessellatedCapsuleWithoutJitter) {
  // Every two adjacent rings of a tessellated capsule are cospherical: the
  // case that sends a triangulation to its perturbation on most insertions.
  const HullMesh capsule = testing::MakeCapsuleHull(Vec3(0, 0, 0.2), Vec3(0, 0, 0.8), 0.1, 0.03);
  Delaunay3 dt;
  const Delaunay3Summary s = dt.Build(capsule.vertices);
  EXPECT_EQ(s.dimension, 3);
  ExpectDelaunay(capsule.vertices, dt.tetrahedra());
  EXPECT_EQ(AsPoints(capsule.vertices, dt.tetrahedra()),
            AsPoints(capsule.vertices, CgalDelaunayTetrahedra(capsule.vertices)));
}

TEST(Delaunay3, ResultDependsOnThePointSetOnly) {
  // The perturbation makes the triangulation unique, also on degenerate
  // input: shuffling the points (and so the insertion order) changes nothing.
  std::vector<Vec3> p = Grid(5, 0.1);
  Delaunay3 dt;
  dt.Build(p);
  const auto first = AsPoints(p, dt.tetrahedra());
  std::mt19937 rng(5);
  for (int round = 0; round < 3; ++round) {
    std::shuffle(p.begin(), p.end(), rng);
    Delaunay3 other(Delaunay3Options{.seed = static_cast<uint32_t>(round + 11)});
    other.Build(p);
    EXPECT_EQ(AsPoints(p, other.tetrahedra()), first) << "shuffle " << round;
  }
}

TEST(Delaunay3, DuplicatesAreInsertedOnce) {
  std::vector<Vec3> p = RandomPoints(200, 9);
  const std::vector<Vec3> unique = p;
  for (int i = 0; i < 50; ++i) p.push_back(p[i * 3]);
  Delaunay3 dt;
  const Delaunay3Summary s = dt.Build(p);
  EXPECT_EQ(s.num_duplicates, 50);
  EXPECT_EQ(s.num_vertices, 200);
  Delaunay3 ref;
  ref.Build(unique);
  // Each tetrahedron names one of the copies: compare by coordinates.
  EXPECT_EQ(AsPoints(p, dt.tetrahedra()), AsPoints(unique, ref.tetrahedra()));
}

TEST(Delaunay3, InsertAfterBuildGivesTheTetrahedraOfABuildOfAllThePoints) {
  // Random points, a degenerate grid and a capsule's cospherical rings: a
  // Build of a part, the rest inserted in one or several calls, against a
  // Build of all of them in the same order.
  const HullMesh capsule = testing::MakeCapsuleHull(Vec3(0, 0, 0.2), Vec3(0, 0, 0.8), 0.1, 0.03);
  const std::vector<std::vector<Vec3>> sets = {RandomPoints(800, 21), Grid(6, 0.1),
                                               capsule.vertices};
  for (size_t set = 0; set < sets.size(); ++set) {
    const std::vector<Vec3>& p = sets[set];
    Delaunay3 all;
    const Delaunay3Summary sa = all.Build(p);
    ASSERT_EQ(sa.dimension, 3);
    for (bool avx2 : {true, false}) {
      for (int calls : {1, 3}) {
        Delaunay3 dt(Delaunay3Options{.use_avx2 = avx2});
        const size_t first = p.size() * 3 / 4;
        dt.Build(std::span<const Vec3>(p.data(), first));
        Delaunay3Summary s;
        size_t done = first;
        for (int c = 0; c < calls; ++c) {
          const size_t end = c + 1 == calls ? p.size() : done + (p.size() - first) / calls;
          s = dt.Insert(std::span<const Vec3>(p.data() + done, end - done));
          done = end;
        }
        EXPECT_EQ(Canonical(dt.tetrahedra()), Canonical(all.tetrahedra()))
            << "set " << set << " avx2 " << avx2 << " calls " << calls;
        EXPECT_EQ(s.num_input_points, static_cast<int>(p.size()));
        EXPECT_EQ(s.num_vertices, sa.num_vertices);
        EXPECT_EQ(s.num_tetrahedra, sa.num_tetrahedra);
        EXPECT_EQ(s.dimension, 3);
        ExpectDelaunay(p, dt.tetrahedra());
      }
    }
  }
}

TEST(Delaunay3, InsertAfterAFlatBuildRebuildsWithAllThePoints) {
  std::vector<Vec3> plane;
  for (int i = 0; i < 20; ++i) plane.emplace_back(0.1 * (i % 5), 0.3 * (i / 5), 0.7);
  Delaunay3 dt;
  EXPECT_EQ(dt.Build(plane).dimension, 2);
  const std::vector<Vec3> above = {Vec3(0.2, 0.4, 0.9), Vec3(0.1, 0.5, 0.4)};
  const Delaunay3Summary s = dt.Insert(above);
  std::vector<Vec3> all = plane;
  all.insert(all.end(), above.begin(), above.end());
  Delaunay3 ref;
  ref.Build(all);
  EXPECT_EQ(s.dimension, 3);
  EXPECT_EQ(s.num_input_points, 22);
  EXPECT_EQ(Canonical(dt.tetrahedra()), Canonical(ref.tetrahedra()));
}

TEST(Delaunay3, FlatInputHasNoTetrahedra) {
  Delaunay3 dt;
  EXPECT_EQ(dt.Build({}).dimension, -1);
  EXPECT_EQ(dt.Build(std::vector<Vec3>{Vec3(0, 0, 0), Vec3(0, 0, 0)}).dimension, 0);
  std::vector<Vec3> line, plane;
  for (int i = 0; i < 20; ++i) line.emplace_back(0.1 * i, 0.2 * i, -0.05 * i);
  for (int i = 0; i < 20; ++i) plane.emplace_back(0.1 * (i % 5), 0.3 * (i / 5), 0.7);
  EXPECT_EQ(dt.Build(line).dimension, 1);
  EXPECT_EQ(dt.Build(plane).dimension, 2);
  EXPECT_TRUE(dt.tetrahedra().empty());
}

TEST(Delaunay3, BadInputThrows) {
  Delaunay3 dt;
  std::vector<Vec3> p = RandomPoints(10, 1);
  p[4].y() = std::nan("");
  EXPECT_THROW(dt.Build(p), Error);
  EXPECT_THROW(Delaunay3(Delaunay3Options{.hilbert_bits = 0}), Error);
}

// The insertion kernel's AVX2 + BMI copy and the baseline one (the path of
// CPUs without them) on the same input: the same tetrahedra in the same order
// (vertex order included) and the same counters, on general-position input,
// exactly degenerate input (a grid, cospherical points, an unjittered
// capsule: the perturbation) and resampled box faces (near-coplanar: the long
// double and exact orientation stages). Delaunay3Summary::avx2 says which ran.
TEST(Delaunay3, Avx2AndBaselineKernelsAreIdentical) {
  bool expect_avx2 = false;
#if SKELCAP_DELAUNAY3_AVX2
  __builtin_cpu_init();
  expect_avx2 = !medial_internal::SimdDisabledByEnvironment() && __builtin_cpu_supports("avx2") &&
                __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
#endif
  std::vector<std::pair<const char*, std::vector<Vec3>>> sets;
  sets.emplace_back("random", RandomPoints(2000, 21));
  sets.emplace_back("grid", Grid(6, 0.1));
  sets.emplace_back("integer sphere", IntegerSphere(81));
  sets.emplace_back("capsule",
                    testing::MakeCapsuleHull(Vec3(0, 0, 0.2), Vec3(0, 0, 0.8), 0.1, 0.03).vertices);
  std::vector<Vec3> box;
  SurfaceSampler sampler;
  sampler.Sample(testing::MakeBoxHull(Vec3(-0.3, -0.2, -0.06), Vec3(0.3, 0.2, 0.06)),
                 SurfaceSamplingOptions{.spacing_m = 0.015}, &box);
  sets.emplace_back("resampled box", box);
  for (const auto& [name, p] : sets) {
    Delaunay3 fast;
    Delaunay3 base(Delaunay3Options{.use_avx2 = false});
    const Delaunay3Summary sf = fast.Build(p);
    const Delaunay3Summary sb = base.Build(p);
    EXPECT_EQ(sf.avx2, expect_avx2) << name;
    EXPECT_FALSE(sb.avx2) << name;
    EXPECT_EQ(sf.dimension, 3) << name;
    EXPECT_GT(sf.num_tetrahedra, 0) << name;
    EXPECT_TRUE(fast.tetrahedra() == base.tetrahedra()) << name;
    EXPECT_EQ(sf.num_vertices, sb.num_vertices) << name;
    EXPECT_EQ(sf.num_walk_steps, sb.num_walk_steps) << name;
    EXPECT_EQ(sf.num_cells_created, sb.num_cells_created) << name;
    EXPECT_EQ(sf.num_conflict_tests, sb.num_conflict_tests) << name;
    EXPECT_EQ(sf.num_orient_exact, sb.num_orient_exact) << name;
    EXPECT_EQ(sf.num_insphere_exact, sb.num_insphere_exact) << name;
    EXPECT_EQ(sf.num_perturbed, sb.num_perturbed) << name;
  }
}

// The insertion order's sort: the radix sort gives std::sort's order, for
// keys laid out as Delaunay3's (BRIO round and Hilbert index above the input
// index) and for keys with few distinct values above the index (long runs of
// equal digits, where only the stability keeps the index order).
TEST(Delaunay3, RadixSortOfKeysEqualsStdSort) {
  std::mt19937_64 rng(5);
  std::vector<uint64_t> scratch;
  for (const int key_bits : {7, 34, 40}) {
    for (const size_t n :
         {size_t{0}, size_t{5}, size_t{255}, size_t{256}, size_t{2060}, size_t{7449}}) {
      for (const uint64_t distinct : {uint64_t{0}, uint64_t{3}}) {
        std::vector<uint64_t> keys(n);
        for (size_t j = 0; j < n; ++j) {
          const uint64_t above = distinct == 0 ? rng() >> (64 - key_bits) : rng() % distinct;
          keys[j] = (above << 24) | j;
        }
        std::vector<uint64_t> expected = keys;
        std::sort(expected.begin(), expected.end());
        delaunay3_internal::RadixSortKeys(keys, 24, key_bits, &scratch);
        EXPECT_TRUE(keys == expected)
            << "key_bits " << key_bits << ", n " << n << ", distinct " << distinct;
      }
    }
  }
  // The scratch buffer is reused: no growth for a batch of the same size.
  const size_t capacity = scratch.capacity();
  std::vector<uint64_t> keys(7449);
  for (size_t j = 0; j < keys.size(); ++j) keys[j] = ((rng() >> 30) << 24) | j;
  delaunay3_internal::RadixSortKeys(keys, 24, 34, &scratch);
  EXPECT_EQ(scratch.capacity(), capacity);
  EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
}

TEST(Delaunay3, WarmBuildKeepsItsBuffers) {
  const std::vector<Vec3> p = RandomPoints(1500, 4);
  Delaunay3 dt;
  dt.Build(p);
  dt.Build(p);
  const size_t warm = dt.BufferCapacityBytes();
  const auto tets = dt.tetrahedra();
  for (int i = 0; i < 3; ++i) dt.Build(p);
  EXPECT_EQ(dt.BufferCapacityBytes(), warm);
  EXPECT_EQ(dt.tetrahedra(), tets);  // deterministic
}

}  // namespace
}  // namespace skelcap
