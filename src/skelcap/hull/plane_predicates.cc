#include "skelcap/hull/plane_predicates.h"

#include <cmath>

#include <Eigen/LU>

#include <CGAL/Mpzf.h>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

using Ex = CGAL::Mpzf;

// The forward error of a sum of products of doubles with k factors and at
// most 24 terms is below (k + 5) * 2^-53 of the sum of the terms' absolute
// values (Higham, "Accuracy and Stability", 3.1); the bounds below keep a
// factor of ~4 on top.
constexpr double kDet3Bound = 4e-15;
constexpr double kDet4Bound = 8e-15;

double Det3(const Vec3& a, const Vec3& b, const Vec3& c, double* perm) {
  const double m0 = b.y() * c.z() - b.z() * c.y();
  const double m1 = b.x() * c.z() - b.z() * c.x();
  const double m2 = b.x() * c.y() - b.y() * c.x();
  *perm = std::abs(a.x()) * (std::abs(b.y() * c.z()) + std::abs(b.z() * c.y())) +
          std::abs(a.y()) * (std::abs(b.x() * c.z()) + std::abs(b.z() * c.x())) +
          std::abs(a.z()) * (std::abs(b.x() * c.y()) + std::abs(b.y() * c.x()));
  return a.x() * m0 - a.y() * m1 + a.z() * m2;
}

Ex ExDet3(const Ex a[3], const Ex b[3], const Ex c[3]) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

thread_local long long exact_count = 0;

int SignOf(const Ex& x) { return static_cast<int>(x.sign()); }
int SignOf(double x) { return (x > 0) - (x < 0); }

}  // namespace

int SignDet3(const Vec3& r0, const Vec3& r1, const Vec3& r2) {
  double perm = 0;
  const double v = Det3(r0, r1, r2, &perm);
  if (std::abs(v) > kDet3Bound * perm) return SignOf(v);
  ++exact_count;
  const Ex a[3] = {Ex(r0.x()), Ex(r0.y()), Ex(r0.z())};
  const Ex b[3] = {Ex(r1.x()), Ex(r1.y()), Ex(r1.z())};
  const Ex c[3] = {Ex(r2.x()), Ex(r2.y()), Ex(r2.z())};
  return SignOf(ExDet3(a, b, c));
}

int SignDet4(const Vec4& p0, const Vec4& p1, const Vec4& p2, const Vec4& p3) {
  const Vec4* p[4] = {&p0, &p1, &p2, &p3};
  // Expansion along the d column: det4 = sum_r (-1)^(r+3) d_r M_r, with M_r the
  // det3 of the normals of the other three rows.
  double v = 0, bound = 0;
  for (int r = 0; r < 4; ++r) {
    Vec3 rows[3];
    for (int k = 0, m = 0; k < 4; ++k)
      if (k != r) rows[m++] = p[k]->head<3>();
    double perm = 0;
    const double m_r = Det3(rows[0], rows[1], rows[2], &perm);
    const double d = (*p[r])[3];
    v += ((r % 2 == 1) ? 1.0 : -1.0) * d * m_r;
    bound += std::abs(d) * perm;
  }
  if (std::abs(v) > kDet4Bound * bound) return SignOf(v);
  ++exact_count;
  Ex e[4][4];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e[r][c] = Ex((*p[r])[c]);
  Ex sum(0);
  for (int r = 0; r < 4; ++r) {
    const Ex* rows[3];
    for (int k = 0, m = 0; k < 4; ++k)
      if (k != r) rows[m++] = e[k];
    const Ex m_r = ExDet3(rows[0], rows[1], rows[2]);
    if (r % 2 == 1)
      sum = sum + e[r][3] * m_r;
    else
      sum = sum - e[r][3] * m_r;
  }
  return SignOf(sum);
}

int SignDet4Perturbed(const std::array<const Vec4*, 4>& planes, const std::array<int, 4>& id,
                      bool* perturbed) {
  if (perturbed) *perturbed = false;
  const int s = SignDet4(*planes[0], *planes[1], *planes[2], *planes[3]);
  if (s != 0) return s;
  if (perturbed) *perturbed = true;
  // Rows by increasing id: the first with a non-zero cofactor decides.
  std::array<int, 4> order{0, 1, 2, 3};
  for (int i = 1; i < 4; ++i)
    for (int j = i; j > 0 && id[order[j]] < id[order[j - 1]]; --j) std::swap(order[j], order[j - 1]);
  for (int r : order) {
    Vec3 rows[3];
    for (int k = 0, m = 0; k < 4; ++k)
      if (k != r) rows[m++] = planes[k]->head<3>();
    const int m_r = SignDet3(rows[0], rows[1], rows[2]);
    if (m_r != 0) return (r % 2 == 1) ? m_r : -m_r;
  }
  return 0;
}

bool NormalsParallel(const Vec4& p, const Vec4& q) {
  const Vec3 a = p.head<3>(), b = q.head<3>();
  const double c[3] = {a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(),
                       a.x() * b.y() - a.y() * b.x()};
  const double m[3] = {std::abs(a.y() * b.z()) + std::abs(a.z() * b.y()),
                       std::abs(a.z() * b.x()) + std::abs(a.x() * b.z()),
                       std::abs(a.x() * b.y()) + std::abs(a.y() * b.x())};
  for (int k = 0; k < 3; ++k)
    if (std::abs(c[k]) > 4e-16 * m[k]) return false;
  ++exact_count;
  const Ex ax(a.x()), ay(a.y()), az(a.z()), bx(b.x()), by(b.y()), bz(b.z());
  return SignOf(ay * bz - az * by) == 0 && SignOf(az * bx - ax * bz) == 0 &&
         SignOf(ax * by - ay * bx) == 0;
}

Vec3 IntersectPlanes(const Vec4& p0, const Vec4& p1, const Vec4& p2) {
  // x = -(d0 (n1 x n2) + d1 (n2 x n0) + d2 (n0 x n1)) / det(n0, n1, n2).
  const Vec3 n0 = p0.head<3>(), n1 = p1.head<3>(), n2 = p2.head<3>();
  const double det = n0.dot(n1.cross(n2));
  double perm = 0;
  Det3(n0, n1, n2, &perm);
  if (std::abs(det) > 1e-3 * perm) {
    // Well conditioned: Gaussian elimination with partial pivoting (backward
    // stable: the residual is a few ulps), written out: the same operations
    // in the same order as Eigen's PartialPivLU<Matrix3d> and its solve
    // (Eigen 3.4: the first largest pivot, the column divided by it, the
    // rank-1 update, then the unrolled unit-lower and upper substitutions
    // with the products of a row summed before the subtraction), so the
    // same bits (plane_predicates_test compares them), without its generic
    // set-up (~3 % of the EPVH hull for its ~3.7 k vertices per frame).
    double m[3][3] = {{n0.x(), n0.y(), n0.z()}, {n1.x(), n1.y(), n1.z()}, {n2.x(), n2.y(), n2.z()}};
    double r[3] = {-p0[3], -p1[3], -p2[3]};
    for (int k = 0; k < 2; ++k) {
      int piv = k;
      double big = std::abs(m[k][k]);
      for (int i = k + 1; i < 3; ++i)
        if (std::abs(m[i][k]) > big) big = std::abs(m[i][k]), piv = i;
      if (big != 0) {
        if (piv != k) {
          for (int j = 0; j < 3; ++j) std::swap(m[k][j], m[piv][j]);
          std::swap(r[k], r[piv]);
        }
        for (int i = k + 1; i < 3; ++i) m[i][k] /= m[k][k];
      }
      for (int i = k + 1; i < 3; ++i)
        for (int j = k + 1; j < 3; ++j) m[i][j] -= m[i][k] * m[k][j];
    }
    r[1] -= m[1][0] * r[0];
    r[2] -= m[2][0] * r[0] + m[2][1] * r[1];
    r[2] /= m[2][2];
    r[1] -= m[1][2] * r[2];
    r[1] /= m[1][1];
    r[0] -= m[0][1] * r[1] + m[0][2] * r[2];
    r[0] /= m[0][0];
    return Vec3(r[0], r[1], r[2]);
  }
  // Nearly dependent normals (Cramer's rule would lose digits): exact minors,
  // rounded once.
  Ex e[3][4];
  const Vec4* p[3] = {&p0, &p1, &p2};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) e[r][c] = Ex((*p[r])[c]);
  auto cross = [](const Ex* a, const Ex* b, Ex out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
  };
  Ex x12[3], x20[3], x01[3];
  cross(e[1], e[2], x12);
  cross(e[2], e[0], x20);
  cross(e[0], e[1], x01);
  const Ex exdet = e[0][0] * x12[0] + e[0][1] * x12[1] + e[0][2] * x12[2];
  const double dd = exdet.to_double();
  SKELCAP_CHECK(dd != 0.0);
  Vec3 out;
  for (int k = 0; k < 3; ++k) {
    const Ex num = e[0][3] * x12[k] + e[1][3] * x20[k] + e[2][3] * x01[k];
    out[k] = -num.to_double() / dd;
  }
  return out;
}

long long ExactPredicateCount() { return exact_count; }

LinePredicates::LinePredicates(const Vec4& a, const Vec4& b) {
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j, ++k) {
      p_[k] = a[i] * b[j] - a[j] * b[i];
      m_[k] = std::abs(a[i] * b[j]) + std::abs(a[j] * b[i]);
    }
}

LinePredicates::Vertex LinePredicates::Meet(const Vec4& x) const {
  // V_l = (-1)^(l+3) * (3x3 minor of [a; b; x] without column l), each minor
  // expanded along its x row: det4(a, b, x, y) = sum_l y_l V_l.
  enum { k01, k02, k03, k12, k13, k23 };
  const double* p = p_;
  const double* m = m_;
  const Vec4 ax = x.cwiseAbs();
  Vertex r;
  r.v[0] = -(x[1] * p[k23] - x[2] * p[k13] + x[3] * p[k12]);
  r.v[1] = x[0] * p[k23] - x[2] * p[k03] + x[3] * p[k02];
  r.v[2] = -(x[0] * p[k13] - x[1] * p[k03] + x[3] * p[k01]);
  r.v[3] = x[0] * p[k12] - x[1] * p[k02] + x[2] * p[k01];
  r.mag[0] = ax[1] * m[k23] + ax[2] * m[k13] + ax[3] * m[k12];
  r.mag[1] = ax[0] * m[k23] + ax[2] * m[k03] + ax[3] * m[k02];
  r.mag[2] = ax[0] * m[k13] + ax[1] * m[k03] + ax[3] * m[k01];
  r.mag[3] = ax[0] * m[k12] + ax[1] * m[k02] + ax[2] * m[k01];
  return r;
}

int LinePredicates::Det4Sign(const Vertex& vx, const Vec4& y) {
  // At most 10 roundings on any path of the 24-term expansion: the error is
  // below 10 * 2^-53 of the permanent; kDet4Bound keeps a factor ~7.
  const double v = y.dot(vx.v);
  const double bound = y.cwiseAbs().dot(vx.mag);
  if (std::abs(v) > kDet4Bound * bound) return SignOf(v);
  return kUnsure;
}

int LinePredicates::Det3Sign(const Vertex& vx) {
  if (std::abs(vx.v[3]) > kDet3Bound * vx.mag[3]) return SignOf(vx.v[3]);
  return kUnsure;
}

}  // namespace skelcap
