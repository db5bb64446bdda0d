// Exact predicates on plane coefficients for the visual hull (visual_hull.h).
//
// A plane is stored once as (a, b, c, d): the points X with a x + b y + c z
// + d = 0; n = (a, b, c) is its outward normal (the solid it bounds is
// n.X + d < 0). Every combinatorial decision of the hull is the sign of one of
// the determinants below, evaluated on the stored doubles with a floating
// point filter and, when the filter cannot decide, exactly (CGAL::Mpzf, exact
// sums and products of doubles). The result is the sign of the true
// determinant of the stored numbers: two callers asking the same question get
// the same answer, whatever order or frame they ask it in.
//
// The vertex of three planes A, B, C is, in homogeneous coordinates, the
// vector V of signed 3x3 minors of the 3x4 matrix [A; B; C] with
// P.V = det[A; B; C; P] for every plane P and V_w = det3(nA, nB, nC). Hence
//   side of vertex(A,B,C) w.r.t. P = sign det4(A,B,C,P) * sign det3(A,B,C),
// and on the line A n B, with direction u = nA x nB, the order of the
// vertices with C and D is
//   sign(t_C - t_D) = sign det4(A,B,C,D) * sign det3(A,B,C) * sign det3(A,B,D).
//
// Exact zeros (four planes through one point) are broken by simulation of
// simplicity: plane i is moved to d_i + eps_i with eps_0 >> eps_1 >> ... > 0
// (its id orders the perturbations). det4 is linear in the d column, so the
// perturbed sign is the sign of the cofactor of the first (lowest id) row
// whose cofactor is not zero; det3 of the normals is not perturbed.
#pragma once

#include <array>

#include "skelcap/core/types.h"

namespace skelcap {

// Exact sign (-1, 0, +1) of det[r0; r1; r2] (rows).
int SignDet3(const Vec3& r0, const Vec3& r1, const Vec3& r2);

// Exact sign of det[p0; p1; p2; p3] (rows of plane coefficients a, b, c, d).
int SignDet4(const Vec4& p0, const Vec4& p1, const Vec4& p2, const Vec4& p3);

// Sign of det4 under the symbolic perturbation above; `id` are the planes'
// ids (distinct). Returns 0 only when the perturbation cannot decide: every
// cofactor of the d column is zero (the four normals are coplanar).
int SignDet4Perturbed(const std::array<const Vec4*, 4>& planes, const std::array<int, 4>& id,
                      bool* perturbed = nullptr);

// Exact test that the normals of p and q are parallel (nA x nB = 0).
bool NormalsParallel(const Vec4& p, const Vec4& q);

// The point common to three planes, accurate to a few ulps of its
// coordinates even when the planes are nearly dependent (the minors are then
// computed exactly and rounded once). Precondition: SignDet3 of the normals
// is not zero.
Vec3 IntersectPlanes(const Vec4& p0, const Vec4& p1, const Vec4& p2);

// Filtered predicates along the line of two planes a and b, for many third
// and fourth planes: the 2x2 minors of [a; b] (Plücker coordinates of the
// line) are computed once, the homogeneous vertex V(x) of a, b and a third
// plane x once per x (4 dot products of 3 terms), and then
//   det4(a, b, x, y) = y . V(x),   det3(na, nb, nx) = V(x)_w,
// so a det4 sign costs 4 products. Each sign is certified by the same
// forward-error bound as SignDet4 (on the permanent of the Laplace
// expansion); kUnsure (0) means the filter cannot decide and the caller must
// ask SignDet4Perturbed / SignDet3 (an exact zero is never returned here).
class LinePredicates {
 public:
  static constexpr int kUnsure = 0;
  struct Vertex {
    Vec4 v;    // homogeneous vertex (x, y, z, w), w = det3(na, nb, nx)
    Vec4 mag;  // bound on the magnitude of each term sum (permanent)
  };
  LinePredicates(const Vec4& a, const Vec4& b);
  Vertex Meet(const Vec4& x) const;
  // Sign of det4(a, b, x, y), or kUnsure.
  static int Det4Sign(const Vertex& vx, const Vec4& y);
  // Sign of det3(na, nb, nx), or kUnsure.
  static int Det3Sign(const Vertex& vx);

 private:
  double p_[6], m_[6];  // minors p01 p02 p03 p12 p13 p23 and |a_i b_j| + |a_j b_i|
};

// Number of predicate evaluations on this thread that the floating-point
// filter could not decide and that were evaluated exactly (CGAL::Mpzf), since
// the thread started (monotonic; callers take differences).
long long ExactPredicateCount();

}  // namespace skelcap
