#include "skelcap/medial/point_in_solid.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "skelcap/core/buckets.h"
#include "skelcap/core/error.h"

namespace skelcap {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

int Orient2Exact(double ax, double ay, double bx, double by, double px, double py) {
  return static_cast<int>(
      K::Orientation_2()(K::Point_2(ax, ay), K::Point_2(bx, by), K::Point_2(px, py)));
}

// Sign of (b - a) x (p - a), filtered: the double evaluation is within
// 3.4e-16 (|l| + |r|) of the exact value (Shewchuk's ccwerrboundA: the two
// differences of each product, the products and the subtraction each round
// once); the bound 1e-15 keeps a factor of ~3. Uncertain or tiny (possible
// underflow) cases go to CGAL's exact predicate. Inlined in the crossing
// test, it avoids a call into CGAL's static filter per edge.
inline int Orient2(double ax, double ay, double bx, double by, double px, double py) {
  const double l = (bx - ax) * (py - ay), r = (by - ay) * (px - ax);
  const double det = l - r, perm = std::abs(l) + std::abs(r);
  if (perm > 1e-250) {
    const double bound = 1e-15 * perm;
    if (det > bound) return 1;
    if (det < -bound) return -1;
  }
  return Orient2Exact(ax, ay, bx, by, px, py);
}

int Orient3(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p) {
  return static_cast<int>(
      K::Orientation_3()(K::Point_3(a.x(), a.y(), a.z()), K::Point_3(b.x(), b.y(), b.z()),
                         K::Point_3(c.x(), c.y(), c.z()), K::Point_3(p.x(), p.y(), p.z())));
}

// orient2d(a, b, q') for q' = q + (eps, eps^2), eps -> 0+. Never 0 for a != b.
// The extra terms are (b.u - a.u) eps^2 - (b.v - a.v) eps, so a tie is broken
// by the sign of a.v - b.v, then by b.u - a.u. Reversing the edge flips the
// result, so a point on a shared edge lies on exactly one of its two sides.
int PerturbedOrient2(const Vec3& a, const Vec3& b, const Vec3& q) {
  const int s = Orient2(a.x(), a.y(), b.x(), b.y(), q.x(), q.y());
  if (s != 0) return s;
  if (a.y() != b.y()) return a.y() > b.y() ? 1 : -1;
  return b.x() > a.x() ? 1 : -1;
}

// Floats that bound x from below / above (a box in floats rounded outwards
// rejects only what the exact box rejects): x moved down by 2^-22 |x| +
// 1e-30, then rounded to the nearest float, which is within 2^-24 |y| +
// 2^-149 of it, so below x (no branch on the rounding: the boxes grow by
// ~0.2 um per metre). Beyond the float range: the largest float or an
// infinity (the conversion itself would be undefined).
float FloatBelow(double x) {
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  if (x >= kFloatMax) [[unlikely]] return std::numeric_limits<float>::max();
  if (!(x > -kFloatMax / 2)) [[unlikely]] return -std::numeric_limits<float>::infinity();
  return static_cast<float>(x - (0x1p-22 * std::abs(x) + 1e-30));
}
float FloatAbove(double x) { return -FloatBelow(-x); }

}  // namespace

Vec3 MeshInsideTest::Permute(const Vec3& p) const {
  switch (axis_) {
    case 0:
      return Vec3(p.y(), p.z(), p.x());
    case 1:
      return Vec3(p.z(), p.x(), p.y());
    default:
      return p;
  }
}

void MeshInsideTest::Build(const HullMesh& mesh, double cells_per_triangle) {
  SKELCAP_REQUIRE(cells_per_triangle >= 0.1 && cells_per_triangle <= 16.0,
                  "MeshInsideTest::Build: cells_per_triangle = " << cells_per_triangle
                                                                 << " must be in [0.1, 16]");
  tris_.clear();
  boxes_.clear();
  nu_ = nv_ = 0;
  cell_start_.clear();
  cell_tris_.clear();
  if (mesh.vertices.empty() || mesh.faces.empty()) return;

  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const auto& face : mesh.faces)
    for (int v : face) {
      SKELCAP_REQUIRE(v >= 0 && v < static_cast<int>(mesh.vertices.size()),
                      "MeshInsideTest::Build: face vertex index " << v << " out of range [0, "
                                                                  << mesh.vertices.size() << ")");
      lo = lo.cwiseMin(mesh.vertices[v]);
      hi = hi.cwiseMax(mesh.vertices[v]);
    }
  const Vec3 extent = hi - lo;
  extent.minCoeff(&axis_);

  for (const auto& face : mesh.faces) {
    for (size_t k = 1; k + 1 < face.size(); ++k) {
      Tri t;
      t.a = Permute(mesh.vertices[face[0]]);
      t.b = Permute(mesh.vertices[face[k]]);
      t.c = Permute(mesh.vertices[face[k + 1]]);
      // A triangle seen edge-on from the ray axis can never be crossed by the
      // perturbed ray.
      t.orient_uv = Orient2(t.a.x(), t.a.y(), t.b.x(), t.b.y(), t.c.x(), t.c.y());
      if (t.orient_uv == 0) continue;
      t.umin = std::min({t.a.x(), t.b.x(), t.c.x()});
      t.umax = std::max({t.a.x(), t.b.x(), t.c.x()});
      t.vmin = std::min({t.a.y(), t.b.y(), t.c.y()});
      t.vmax = std::max({t.a.y(), t.b.y(), t.c.y()});
      t.wmin = std::min({t.a.z(), t.b.z(), t.c.z()});
      tris_.push_back(t);
      boxes_.push_back(TriBox{FloatBelow(t.umin), FloatAbove(t.umax), FloatBelow(t.vmin),
                              FloatAbove(t.vmax), FloatAbove(std::max({t.a.z(), t.b.z(), t.c.z()}))});
    }
  }
  if (tris_.empty()) return;

  const Vec3 plo = Permute(lo), phi = Permute(hi);
  const double su = std::max(phi.x() - plo.x(), 1e-9), sv = std::max(phi.y() - plo.y(), 1e-9);
  const double cells = std::max(1.0, cells_per_triangle * tris_.size());
  nu_ = std::clamp(static_cast<int>(std::round(std::sqrt(cells * su / sv))), 1, 4096);
  nv_ = std::clamp(static_cast<int>(std::round(cells / nu_)), 1, 4096);
  // Margins so that rounding in the cell index can never drop a triangle.
  const double mu = 1e-9 * su + 1e-12, mv = 1e-9 * sv + 1e-12;
  u0_ = plo.x() - mu;
  v0_ = plo.y() - mv;
  inv_du_ = nu_ / (su + 2 * mu);
  inv_dv_ = nv_ / (sv + 2 * mv);

  auto cell_range = [&](double a, double b, double origin, double inv, int n, int* first,
                        int* last) {
    *first = std::clamp(static_cast<int>(std::floor((a - origin) * inv)) - 0, 0, n - 1);
    *last = std::clamp(static_cast<int>(std::floor((b - origin) * inv)), 0, n - 1);
    // Expand by one cell where a bound sits within rounding of a cell edge.
    const double fa = (a - origin) * inv - *first, fb = (b - origin) * inv - *last;
    if (fa < 1e-6 && *first > 0) --*first;
    if (fb > 1.0 - 1e-6 && *last < n - 1) ++*last;
  };

  FillBuckets(
      nu_ * nv_,
      [&](auto&& put) {
        for (int ti = 0; ti < static_cast<int>(tris_.size()); ++ti) {
          const Tri& t = tris_[ti];
          int i0, i1, j0, j1;
          cell_range(t.umin, t.umax, u0_, inv_du_, nu_, &i0, &i1);
          cell_range(t.vmin, t.vmax, v0_, inv_dv_, nv_, &j0, &j1);
          for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) put(j * nu_ + i, ti);
        }
      },
      &cell_start_, &cell_tris_, &cell_fill_);
}

inline bool MeshInsideTest::CrossesInBox(const Tri& t, const Vec3& q) {
  if (PerturbedOrient2(t.a, t.b, q) != t.orient_uv) return false;
  if (PerturbedOrient2(t.b, t.c, q) != t.orient_uv) return false;
  if (PerturbedOrient2(t.c, t.a, q) != t.orient_uv) return false;
  // q's (u, v) lies in the closed triangle, where the plane's w is a convex
  // combination of the vertices' w >= wmin: q.w < wmin is strictly below it,
  // which the exact orient3d below would say too.
  if (q.z() < t.wmin) return true;
  return Orient3(t.a, t.b, t.c, q) == -t.orient_uv;
}

bool MeshInsideTest::Crosses(const Tri& t, const Vec3& q) {
  // Conservative box reject; the exact predicates decide every borderline case.
  if (q.x() < t.umin || q.x() > t.umax || q.y() < t.vmin || q.y() > t.vmax) return false;
  if (PerturbedOrient2(t.a, t.b, q) != t.orient_uv) return false;
  if (PerturbedOrient2(t.b, t.c, q) != t.orient_uv) return false;
  if (PerturbedOrient2(t.c, t.a, q) != t.orient_uv) return false;
  // The ray q + s * w_axis (s > 0) hits the triangle iff q lies below its plane
  // as seen along w: orient3d(a, b, c, q) has the sign opposite to the (u, v)
  // orientation. A point on the plane (0) is on the surface: not counted.
  const int o3 = Orient3(t.a, t.b, t.c, q);
  return o3 == -t.orient_uv;
}

bool MeshInsideTest::Contains(const Vec3& point_in_world) const {
  if (nu_ == 0) return false;
  const Vec3 q = Permute(point_in_world);
  const double fu = (q.x() - u0_) * inv_du_, fv = (q.y() - v0_) * inv_dv_;
  if (!(fu >= 0.0 && fv >= 0.0 && fu < nu_ && fv < nv_)) return false;
  const size_t k = static_cast<size_t>(static_cast<int>(fv)) * nu_ + static_cast<int>(fu);
  // Exactly Crosses' parity: an entry is skipped only when q is outside the
  // triangle's (u, v) box or above all its vertices (then the ray misses it).
  // (The floats compare exactly as doubles.)
  const double qu = q.x(), qv = q.y(), qw = q.z();
  bool inside = false;
  const TriBox* const boxes = boxes_.data();
  for (int idx = cell_start_[k]; idx < cell_start_[k + 1]; ++idx) {
    const int ti = cell_tris_[idx];
    const TriBox& e = boxes[ti];
    // One branch (each comparison alone would mispredict often).
    if ((qu < e.umin) | (qu > e.umax) | (qv < e.vmin) | (qv > e.vmax) | (qw > e.wmax)) continue;
    const Tri& t = tris_[ti];
    if (q.x() < t.umin || q.x() > t.umax || q.y() < t.vmin || q.y() > t.vmax) continue;
    if (CrossesInBox(t, q)) inside = !inside;
  }
  return inside;
}

bool MeshInsideTest::ContainsBruteForce(const Vec3& point_in_world) const {
  const Vec3 q = Permute(point_in_world);
  bool inside = false;
  for (const Tri& t : tris_)
    if (Crosses(t, q)) inside = !inside;
  return inside;
}

void MeshInsideTest::Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const {
  SKELCAP_CHECK(points.size() == inside.size());
  for (size_t i = 0; i < points.size(); ++i) inside[i] = Contains(points[i]) ? 1 : 0;
}

}  // namespace skelcap
