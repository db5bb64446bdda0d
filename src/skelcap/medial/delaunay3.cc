#include "skelcap/medial/delaunay3.h"

#include <CGAL/Mpzf.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#if SKELCAP_DELAUNAY3_AVX2
#include <immintrin.h>
#endif

#include "skelcap/core/error.h"
#include "skelcap/medial/simd_override.h"

namespace skelcap {
namespace {

using Ex = CGAL::Mpzf;

// Forward error bounds of the double evaluations below, relative to the
// permanent (the same expression with every term made non-negative). A sum
// of products evaluated with depth k of roundings is within gamma_k =
// k 2^-53 / (1 - k 2^-53) of the permanent (Higham, "Accuracy and
// Stability", 3.1); orientation has k <= 7 (8e-16), in-sphere k <= 12
// (1.4e-15). The bounds keep a factor of >= 5 on top.
constexpr double kOrientBound = 4e-15;
constexpr double kInSphereBound = 1e-14;
// Below this permanent the products may have lost bits to underflow: go exact.
constexpr double kTinyPermanent = 1e-250;

int OrientExact(const double* a, const double* b, const double* c, const double* d) {
  const Ex ax(a[0]), ay(a[1]), az(a[2]);
  const Ex bx = Ex(b[0]) - ax, by = Ex(b[1]) - ay, bz = Ex(b[2]) - az;
  const Ex cx = Ex(c[0]) - ax, cy = Ex(c[1]) - ay, cz = Ex(c[2]) - az;
  const Ex dx = Ex(d[0]) - ax, dy = Ex(d[1]) - ay, dz = Ex(d[2]) - az;
  const Ex det = bx * (cy * dz - cz * dy) + by * (cz * dx - cx * dz) + bz * (cx * dy - cy * dx);
  return static_cast<int>(det.sign());
}

// Filtered orientation in precision T: the sign of the determinant when the
// evaluation in T decides it (|det| > bound_factor x its permanent, the
// forward error bound), else 0 (undecided).
template <typename T>
inline int OrientFilter(const double* a, const double* b, const double* c, const double* d,
                        T bound_factor) {
  const T bx = T(b[0]) - a[0], by = T(b[1]) - a[1], bz = T(b[2]) - a[2];
  const T cx = T(c[0]) - a[0], cy = T(c[1]) - a[1], cz = T(c[2]) - a[2];
  const T dx = T(d[0]) - a[0], dy = T(d[1]) - a[1], dz = T(d[2]) - a[2];
  const T cydz = cy * dz, czdy = cz * dy, czdx = cz * dx, cxdz = cx * dz, cxdy = cx * dy,
          cydx = cy * dx;
  const T det = bx * (cydz - czdy) + by * (czdx - cxdz) + bz * (cxdy - cydx);
  const T perm = std::abs(bx) * (std::abs(cydz) + std::abs(czdy)) +
                 std::abs(by) * (std::abs(czdx) + std::abs(cxdz)) +
                 std::abs(bz) * (std::abs(cxdy) + std::abs(cydx));
  if (perm > T(kTinyPermanent)) {
    const T bound = bound_factor * perm;
    if (det > bound) return 1;
    if (det < -bound) return -1;
  }
  return 0;
}

// The stages after an undecided double filter (counted in `exact`), as in
// OrientF below.
inline int OrientLater(const double* a, const double* b, const double* c, const double* d,
                       long long* exact) {
  ++*exact;  // counts the tests the double filter leaves undecided
  using L = long double;
  if (const int s = OrientFilter<L>(a, b, c, d, 20 * std::numeric_limits<L>::epsilon())) return s;
  return OrientExact(a, b, c, d);
}

// Sign of (b - a) . ((c - a) x (d - a)): the double filter, then the same
// determinant in long double (x87: 64-bit significands on x86-64 Linux),
// then Mpzf. The resampled surface points lie within rounding of their
// face's plane, so ~2500 orientation tests per frame (5871 points) are below
// the double filter's bound, and Mpzf costs ~0.5 us each. The same forward
// error analysis with u = 2^-64 gives 7u (4e-19) of the permanent; the bound
// 20 LDBL_EPSILON (2.2e-18) keeps a factor of > 5. Where long double is
// double, that stage is as undecided as the double filter and everything
// goes to Mpzf.
inline int OrientF(const double* a, const double* b, const double* c, const double* d,
                   long long* exact) {
  if (const int s = OrientFilter<double>(a, b, c, d, kOrientBound)) return s;
  return OrientLater(a, b, c, d, exact);
}

#if SKELCAP_DELAUNAY3_AVX2
// OrientFilter<double> of the four faces of (q0, q1, q2, q3), face i with p
// in place of vertex i, in lane i (the walk's tests of one tetrahedron): bit i
// of *neg set when it says -1, of *und when it is undecided (0), neither when
// +1. Per lane the same IEEE operations in the same order (no FMA in the
// target, no contraction in the ISO build), so the same decisions as the
// scalar filter.
#define SKELCAP_D3_AVX2_INLINE __attribute__((target("avx2,bmi,bmi2"), always_inline)) inline
SKELCAP_D3_AVX2_INLINE __m256d AbsPd(__m256d x) {
  return _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
}
// x broadcast to every lane but lane k, which takes y.
template <int k>
SKELCAP_D3_AVX2_INLINE __m256d BroadcastBut(const double* x, const double* y) {
  return _mm256_blend_pd(_mm256_broadcast_sd(x), _mm256_broadcast_sd(y), 1 << k);
}
SKELCAP_D3_AVX2_INLINE void OrientFilterBits4(const double* const q[4], const double* p,
                                              unsigned* neg, unsigned* und) {
  // Lane i: (a, b, c, d) = (q0, q1, q2, q3) with p in place of q_i.
  __m256d a[3], b[3], c[3], d[3];
  for (int j = 0; j < 3; ++j) {
    a[j] = BroadcastBut<0>(q[0] + j, p + j);
    b[j] = BroadcastBut<1>(q[1] + j, p + j);
    c[j] = BroadcastBut<2>(q[2] + j, p + j);
    d[j] = BroadcastBut<3>(q[3] + j, p + j);
  }
  // OrientFilter<double>'s expressions, in its order.
  const __m256d bx = _mm256_sub_pd(b[0], a[0]), by = _mm256_sub_pd(b[1], a[1]),
                bz = _mm256_sub_pd(b[2], a[2]);
  const __m256d cx = _mm256_sub_pd(c[0], a[0]), cy = _mm256_sub_pd(c[1], a[1]),
                cz = _mm256_sub_pd(c[2], a[2]);
  const __m256d dx = _mm256_sub_pd(d[0], a[0]), dy = _mm256_sub_pd(d[1], a[1]),
                dz = _mm256_sub_pd(d[2], a[2]);
  const __m256d cydz = _mm256_mul_pd(cy, dz), czdy = _mm256_mul_pd(cz, dy),
                czdx = _mm256_mul_pd(cz, dx), cxdz = _mm256_mul_pd(cx, dz),
                cxdy = _mm256_mul_pd(cx, dy), cydx = _mm256_mul_pd(cy, dx);
  const __m256d det = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(bx, _mm256_sub_pd(cydz, czdy)),
                                                  _mm256_mul_pd(by, _mm256_sub_pd(czdx, cxdz))),
                                    _mm256_mul_pd(bz, _mm256_sub_pd(cxdy, cydx)));
  const __m256d perm = _mm256_add_pd(
      _mm256_add_pd(_mm256_mul_pd(AbsPd(bx), _mm256_add_pd(AbsPd(cydz), AbsPd(czdy))),
                    _mm256_mul_pd(AbsPd(by), _mm256_add_pd(AbsPd(czdx), AbsPd(cxdz)))),
      _mm256_mul_pd(AbsPd(bz), _mm256_add_pd(AbsPd(cxdy), AbsPd(cydx))));
  const __m256d bound = _mm256_mul_pd(_mm256_set1_pd(kOrientBound), perm);
  const unsigned ok =
      _mm256_movemask_pd(_mm256_cmp_pd(perm, _mm256_set1_pd(kTinyPermanent), _CMP_GT_OQ));
  const unsigned pos = ok & _mm256_movemask_pd(_mm256_cmp_pd(det, bound, _CMP_GT_OQ));
  const unsigned negative =
      ok & _mm256_movemask_pd(_mm256_cmp_pd(det, _mm256_xor_pd(bound, _mm256_set1_pd(-0.0)),
                                            _CMP_LT_OQ));  // -bound
  *neg = negative;
  *und = 15u & ~(pos | negative);
}
#undef SKELCAP_D3_AVX2_INLINE
#endif

// The lifted determinant: rows (q_i - e, |q_i - e|^2), i = 0..3, expanded by
// the 2x2 minors of columns (x, y) and (z, w). For a positively oriented
// (q0, q1, q2, q3) it is negative when e is inside the sphere.
int InSphereExact(const double* const q[4], const double* e) {
  Ex x[4], y[4], z[4], w[4];
  const Ex ex(e[0]), ey(e[1]), ez(e[2]);
  for (int i = 0; i < 4; ++i) {
    x[i] = Ex(q[i][0]) - ex;
    y[i] = Ex(q[i][1]) - ey;
    z[i] = Ex(q[i][2]) - ez;
    w[i] = x[i] * x[i] + y[i] * y[i] + z[i] * z[i];
  }
  auto m = [&](int i, int j) { return x[i] * y[j] - x[j] * y[i]; };
  auto n = [&](int i, int j) { return z[i] * w[j] - z[j] * w[i]; };
  const Ex det = m(0, 1) * n(2, 3) - m(0, 2) * n(1, 3) + m(0, 3) * n(1, 2) + m(1, 2) * n(0, 3) -
                 m(1, 3) * n(0, 2) + m(2, 3) * n(0, 1);
  return -static_cast<int>(det.sign());
}

// Second and third stages of the in-sphere filter: the bound from the
// permanent of the 2x2-minor expansion (tighter than the first stage's for
// skinny tetrahedra), evaluated in precision T: -1 / +1 when decided (e
// outside / inside), else 0. The expansion has a depth of <= 12 roundings
// (differences 1, products 2, lifts 4, z w 5, minus 6, the product 7, the
// sum of 6 terms 12): within gamma_12 of the permanent, 1.4e-15 in double
// (kInSphereBound 1e-14 keeps a factor of 7) and 6.5e-19 with long double's
// u = 2^-64 (100 LDBL_EPSILON = 1.1e-17 keeps a factor of 16).
template <typename T>
inline int InSphereMinors(const double* const q[4], const double* e, T bound_factor) {
  T x[4], y[4], z[4], w[4];
  for (int i = 0; i < 4; ++i) {
    x[i] = T(q[i][0]) - e[0];
    y[i] = T(q[i][1]) - e[1];
    z[i] = T(q[i][2]) - e[2];
    w[i] = x[i] * x[i] + y[i] * y[i] + z[i] * z[i];
  }
  T det = 0, perm = 0;
  // (i, j) with complement (k, l) and the Laplace sign.
  static constexpr int kPairs[6][5] = {{0, 1, 2, 3, 1}, {0, 2, 1, 3, -1}, {0, 3, 1, 2, 1},
                                       {1, 2, 0, 3, 1}, {1, 3, 0, 2, -1}, {2, 3, 0, 1, 1}};
  for (const auto& pr : kPairs) {
    const int i = pr[0], j = pr[1], k = pr[2], l = pr[3];
    const T xy1 = x[i] * y[j], xy2 = x[j] * y[i];
    const T zw1 = z[k] * w[l], zw2 = z[l] * w[k];
    det += T(pr[4]) * ((xy1 - xy2) * (zw1 - zw2));
    perm += (std::abs(xy1) + std::abs(xy2)) * (std::abs(zw1) + std::abs(zw2));
  }
  const T bound = bound_factor * perm;
  if (perm > T(kTinyPermanent)) {
    if (det > bound) return -1;
    if (det < -bound) return 1;
  }
  return 0;
}

// The double stage, then (counted in `exact`, as before this stage existed)
// long double, then Mpzf. On the demo's hull frames ~1100-1500 in-sphere
// tests per frame reach this point (Mpzf ~1 us each); where long double is
// double, its stage is as undecided as the double one and Mpzf decides.
int InSpherePermanent(const double* const q[4], const double* e, long long* exact) {
  if (const int s = InSphereMinors<double>(q, e, kInSphereBound)) return s;
  ++*exact;
  using L = long double;
  if (const int s = InSphereMinors<L>(q, e, 100 * std::numeric_limits<L>::epsilon())) return s;
  return InSphereExact(q, e);
}

// First stage: the determinant by the minors of (x, y), then (x, y, z),
// weighted by the lifts; its permanent is at most 72 m^5 with m the largest
// coordinate difference (24 terms, each <= 3 m^2 * m^3), so its error is at
// most kInSphereBound * 72 m^5.
inline int InSphereF(const double* const q[4], const double* e, long long* exact) {
  const double ax = q[0][0] - e[0], ay = q[0][1] - e[1], az = q[0][2] - e[2];
  const double bx = q[1][0] - e[0], by = q[1][1] - e[1], bz = q[1][2] - e[2];
  const double cx = q[2][0] - e[0], cy = q[2][1] - e[1], cz = q[2][2] - e[2];
  const double dx = q[3][0] - e[0], dy = q[3][1] - e[1], dz = q[3][2] - e[2];
  const double ab = ax * by - bx * ay, bc = bx * cy - cx * by, cd = cx * dy - dx * cy;
  const double da = dx * ay - ax * dy, ac = ax * cy - cx * ay, bd = bx * dy - dx * by;
  const double abc = az * bc - bz * ac + cz * ab;
  const double bcd = bz * cd - cz * bd + dz * bc;
  const double cda = cz * da + dz * ac + az * cd;
  const double dab = dz * ab + az * bd + bz * da;
  const double alift = ax * ax + ay * ay + az * az, blift = bx * bx + by * by + bz * bz;
  const double clift = cx * cx + cy * cy + cz * cz, dlift = dx * dx + dy * dy + dz * dz;
  // Negative when e is inside the sphere of a positively oriented (a, b, c, d).
  const double det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
  // The bound from the largest lift L instead of the largest coordinate m:
  // m^2 <= L (up to L's 4 roundings, covered by the factor 1.01), so
  // 72 m^5 <= 72 L^2.5; compared squared, no square root. L in (1e-50, 1e50)
  // keeps L^5 and det^2 finite and far from underflow (det^2 <= 5184 L^5).
  const double lmax = std::max(std::max(alift, blift), std::max(clift, dlift));
  if (lmax > 1e-50 && lmax < 1e50) {
    constexpr double k = kInSphereBound * 72.0;
    const double l2 = lmax * lmax;
    if (det * det > (1.01 * k * k) * (l2 * l2 * lmax)) return det > 0 ? -1 : 1;
  }
  return InSpherePermanent(q, e, exact);
}

// 3D Hilbert index of integer coordinates x[3] < 2^bits (Skilling's
// transposed-axes formulation, AIP Conf. Proc. 707, 2004).
uint64_t HilbertIndex(uint32_t x[3], int bits) {
  const uint32_t top = 1u << (bits - 1);
  // Branch-free (the bit tests are random: a branch mispredicts about every
  // other time). Per axis i: bit q set -> invert the low bits of x[0], else
  // exchange the low bits of x[0] and x[i] (a no-op for i = 0).
  for (uint32_t q = top; q > 1; q >>= 1) {
    const uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      const uint32_t set = 0u - ((x[i] & q) != 0);
      const uint32_t t = (x[0] ^ x[i]) & p & ~set;
      x[0] ^= (p & set) | t;
      x[i] ^= t;
    }
  }
  x[1] ^= x[0];
  x[2] ^= x[1];
  uint32_t t = 0;
  for (uint32_t q = top; q > 1; q >>= 1) t ^= (q - 1) & (0u - ((x[2] & q) != 0));
  for (int i = 0; i < 3; ++i) x[i] ^= t;
  uint64_t h = 0;
  for (int b = bits - 1; b >= 0; --b)
    for (int i = 0; i < 3; ++i) h = (h << 1) | ((x[i] >> b) & 1u);
  return h;
}

// The Hilbert keying of a point set (Build's and Insert's): the points' box,
// its longest side scaled to the 2^bits - 1 grid steps of HilbertIndex.
// Requires finite points; the message numbers them from first_id.
struct HilbertGrid {
  HilbertGrid(std::span<const Vec3> points, int bits_in, int first_id)
      : bits(bits_in), cells(static_cast<double>((1u << bits_in) - 1)) {
    for (size_t j = 0; j < points.size(); ++j) {
      const Vec3& p = points[j];
      SKELCAP_REQUIRE(p.allFinite(), "Delaunay3: point " << first_id + j << " is not finite");
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
    double extent = 0;
    for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[k] - lo[k]);
    scale = extent > 0 ? cells / extent : 0.0;
  }
  // The Hilbert index of p's grid cell (p in the box).
  uint64_t Index(const Vec3& p) const {
    uint32_t g[3];
    for (int k = 0; k < 3; ++k)
      g[k] = static_cast<uint32_t>(std::clamp((p[k] - lo[k]) * scale, 0.0, cells));
    return HilbertIndex(g, bits);
  }
  int bits;
  double cells;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double scale = 0.0;
};

uint32_t Mix32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

constexpr int kMaxRound = 15;
constexpr int kIndexBits = 24;

}  // namespace

void Delaunay3Options::Check() const {
  SKELCAP_REQUIRE(hilbert_bits >= 1 && hilbert_bits <= 12,
                  "Delaunay3Options.hilbert_bits = " << hilbert_bits << " must be in [1, 12]");
}

namespace {

#if SKELCAP_DELAUNAY3_AVX2
bool CpuHasAvx2() {
  // SKELCAP_MEDIAL_NO_AVX=1 in the environment forces the baseline kernel (as
  // it forces the medial stage's scalar circumcentres).
  static const bool has = [] {
    if (medial_internal::SimdDisabledByEnvironment()) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi") &&
           __builtin_cpu_supports("bmi2");
  }();
  return has;
}
#endif

}  // namespace

Delaunay3::Delaunay3(const Delaunay3Options& options) : options_(options) {
  options_.Check();
#if SKELCAP_DELAUNAY3_AVX2
  avx2_ = options_.use_avx2 && CpuHasAvx2();
#endif
}

int Delaunay3::Orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  long long exact = 0;
  return OrientF(a.data(), b.data(), c.data(), d.data(), &exact);
}

int Delaunay3::InSphere(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& e) {
  long long exact = 0;
  const double* q[4] = {a.data(), b.data(), c.data(), d.data()};
  return InSphereF(q, e.data(), &exact);
}

size_t Delaunay3::BufferCapacityBytes() const {
  return pts_.capacity() * sizeof(P3) + input_index_.capacity() * sizeof(int) +
         (keys_.capacity() + keys_scratch_.capacity()) * sizeof(uint64_t) +
         cells_.capacity() * sizeof(Cell) + mark_.capacity() +
         (free_.capacity() + stack_.capacity() + conflict_.capacity() + boundary_.capacity()) *
             sizeof(int) +
         star_.capacity() * sizeof(StarCell) + vertex_slot_.capacity() * sizeof(VertexSlot) +
         edge_face_.capacity() * sizeof(int) + inserted_.capacity() +
         tets_.capacity() * sizeof(std::array<int, 4>);
}

bool Delaunay3::LexLess(int a, int b) const {
  const P3& p = pts_[a];
  const P3& q = pts_[b];
  if (p.x != q.x) return p.x < q.x;
  if (p.y != q.y) return p.y < q.y;
  return p.z < q.z;
}

int Delaunay3::OrientIds(int a, int b, int c, int d, Delaunay3Summary* s) const {
  return OrientF(&pts_[a].x, &pts_[b].x, &pts_[c].x, &pts_[d].x, &s->num_orient_exact);
}

void Delaunay3::SortPoints(std::span<const Vec3> points) {
  const int n = static_cast<int>(points.size());
  const HilbertGrid grid(points, options_.hilbert_bits, 0);
  keys_.resize(n);
  for (int j = 0; j < n; ++j) {
    // BRIO: round kMaxRound (the last) with probability 1/2, the one before
    // with 1/4, ...: the number of trailing one bits of a hash.
    const int ones = std::countr_one(Mix32(static_cast<uint32_t>(j) ^ Mix32(options_.seed)));
    const uint64_t round = static_cast<uint64_t>(kMaxRound - std::min(ones, kMaxRound));
    keys_[j] = (((round << (3 * grid.bits)) | grid.Index(points[j])) << kIndexBits) |
               static_cast<uint64_t>(j);
  }
  // ~5x cheaper than std::sort's comparisons for a few thousand points, and
  // the same order (the keys are distinct).
  delaunay3_internal::RadixSortKeys(keys_, kIndexBits, 4 + 3 * grid.bits, &keys_scratch_);
  pts_.resize(n);
  input_index_.resize(n);
  const uint64_t index_mask = (uint64_t{1} << kIndexBits) - 1;
  for (int k = 0; k < n; ++k) {
    const int j = static_cast<int>(keys_[k] & index_mask);
    input_index_[k] = j;
    pts_[k] = P3{points[j].x(), points[j].y(), points[j].z()};
  }
}

namespace delaunay3_internal {

void RadixSortKeys(std::span<uint64_t> keys, int index_bits, int key_bits,
                   std::vector<uint64_t>* scratch) {
  SKELCAP_CHECK(index_bits >= 0 && key_bits >= 0 && index_bits + key_bits <= 64);
  const size_t n = keys.size();
  if (n < 256) {
    std::sort(keys.begin(), keys.end());
    return;
  }
  // LSD radix by 9-bit digits above the index: stable, and the keys are
  // ascending in the index as given, so equal digits keep the index order.
  constexpr int kDigitBits = 9, kBuckets = 1 << kDigitBits;
  const int passes = (key_bits + kDigitBits - 1) / kDigitBits;
  scratch->resize(n);
  uint64_t* src = keys.data();
  uint64_t* dst = scratch->data();
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = index_bits + pass * kDigitBits;
    uint32_t start[kBuckets] = {};
    for (size_t k = 0; k < n; ++k) ++start[(src[k] >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (uint32_t& c : start) {
      const uint32_t count = c;
      c = sum;
      sum += count;
    }
    for (size_t k = 0; k < n; ++k) dst[start[(src[k] >> shift) & (kBuckets - 1)]++] = src[k];
    std::swap(src, dst);
  }
  if (src != keys.data()) std::copy(src, src + n, keys.data());
}

}  // namespace delaunay3_internal

int Delaunay3::NewCell() {
  if (!free_.empty()) {
    const int c = free_.back();
    free_.pop_back();
    return c;
  }
  cells_.push_back(Cell{});
  mark_.push_back(0);
  return static_cast<int>(cells_.size()) - 1;
}

void Delaunay3::ReserveCells(size_t n) {
  const size_t need = cells_.size() + n;
  if (need > cells_.capacity()) {
    cells_.reserve(2 * need);
    mark_.reserve(2 * need);
  }
}

namespace {

// kOutward[k]: the vertex positions of face k (opposite vertex k) of a
// positively oriented tetrahedron, in the order whose normal points out.
constexpr int kOutward[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

// kEdge[i][k] (i != k): face k contains vertex i (the apex); rotated so that
// the apex comes first, the outward face is (apex, a, b): the directed edge
// a -> b. The neighbour across that face sees the edge as b -> a.
struct EdgeTable {
  int a[4][4], b[4][4];
  constexpr EdgeTable() : a(), b() {
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) {
        if (i == k) continue;
        const int* f = kOutward[k];
        const int r = f[0] == i ? 0 : (f[1] == i ? 1 : 2);
        a[i][k] = f[(r + 1) % 3];
        b[i][k] = f[(r + 2) % 3];
      }
  }
};
constexpr EdgeTable kEdge;

// kOthers[i]: the three positions other than i, ascending.
constexpr int kOthers[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};

// What StarLinker::Add relies on: face kOthers[i][t]'s directed edge is
// kOthers[i][t + 1] -> kOthers[i][t + 2] (mod 3) for an odd i, the reverse
// for an even one.
constexpr bool EdgesFollowTheApexParity() {
  for (int i = 0; i < 4; ++i)
    for (int t = 0; t < 3; ++t) {
      const int k = kOthers[i][t];
      const int u = kOthers[i][(t + 1) % 3], w = kOthers[i][(t + 2) % 3];
      const bool odd = i & 1;
      if (kEdge.a[i][k] != (odd ? u : w) || kEdge.b[i][k] != (odd ? w : u)) return false;
    }
  return true;
}
static_assert(EdgesFollowTheApexParity());

}  // namespace

struct Delaunay3::StarLinker {
  Cell* cells;
  VertexSlot* slot;
  uint32_t stamp;
  int num_local, max_local;
  int* edge;
  size_t dim;
  StarCell* star;
  int size;

  // Records new cell c, its apex (the new point) at position i: the local
  // ids of its other three vertices, the faces through the apex by their
  // directed edges in the table, and where Link reads each face's twin.
  inline void Add(int c, int i) {
    StarCell& sc = star[size++];
    sc.cell = c;
    sc.apex = i;
    const Cell& cell = cells[c];
    int l[3];
    for (int t = 0; t < 3; ++t) {
      VertexSlot& vs = slot[static_cast<size_t>(cell.v[kOthers[i][t]] + 1)];
      // Branch-free (a vertex is new to this star for ~1 in 6 of its visits):
      // the old local id is read either way and selected by a mask.
      const int fresh = vs.stamp != stamp;
      const int old = vs.local;
      const int local = old ^ ((old ^ num_local) & -fresh);
      num_local += fresh;
      vs.stamp = stamp;
      vs.local = local;
      l[t] = local;
    }
    // Face kOthers[i][t]'s edge joins the other two of the three vertices,
    // l[t + 1] -> l[t + 2] (indices mod 3) for an odd apex position, the
    // reverse for an even one (kEdge); its twin sees the edge reversed.
    // Computed from the ids in registers, not through kEdge and the star
    // record just written (a store-to-load chain per face).
    const int even = (i & 1) ^ 1;
    for (int t = 0; t < 3; ++t) {
      const int u = l[t == 2 ? 0 : t + 1], w = l[t == 0 ? 2 : t - 1];
      const size_t forward = static_cast<size_t>(u) * dim + static_cast<size_t>(w);
      const size_t backward = static_cast<size_t>(w) * dim + static_cast<size_t>(u);
      const size_t own = even ? backward : forward;
      sc.twin[t] = static_cast<int>(even ? forward : backward);
      edge[own] = c * 4 + kOthers[i][t];
    }
  }

  // Sets every new cell's neighbours through the apex: each face's twin.
  inline void Link() const {
    SKELCAP_CHECK(num_local <= max_local);
    for (int m = 0; m < size; ++m) {
      const StarCell& sc = star[m];
      Cell& cell = cells[sc.cell];
      const int* others = kOthers[sc.apex];
      for (int t = 0; t < 3; ++t) cell.n[others[t]] = edge[sc.twin[t]];
    }
  }
};

Delaunay3::StarLinker Delaunay3::BeginStar(size_t num_cells) {
  // The faces through the apex are named by their other, directed edge
  // (local ids of its two vertices in a small square table): first record
  // every face (Add), then read each face's twin (Link). No search, no branch
  // on whether the twin was seen yet.
  if (++vertex_stamp_ == 0) {
    for (VertexSlot& v : vertex_slot_) v.stamp = 0;
    vertex_stamp_ = 1;
  }
  // The star's cells correspond to the triangles of a closed surface (the
  // conflict region's boundary), which has #cells / 2 + 2 vertices.
  const int max_local = static_cast<int>(num_cells / 2) + 2;
  if (max_local > edge_dim_) {
    edge_dim_ = static_cast<int>(std::bit_ceil(static_cast<unsigned>(max_local)));
    edge_face_.assign(static_cast<size_t>(edge_dim_) * edge_dim_, -1);
  }
  if (star_.size() < num_cells) star_.resize(std::max(num_cells, 2 * star_.size()));
  return StarLinker{cells_.data(),
                    vertex_slot_.data(),
                    vertex_stamp_,
                    0,
                    max_local,
                    edge_face_.data(),
                    static_cast<size_t>(edge_dim_),
                    star_.data(),
                    0};
}

bool Delaunay3::MakeFirstTetrahedron(Delaunay3Summary* s) {
  const int n = static_cast<int>(pts_.size());
  if (n < 4) {
    s->dimension = n == 0 ? -1 : 0;
    return false;
  }
  auto same = [&](int a, int b) {
    return pts_[a].x == pts_[b].x && pts_[a].y == pts_[b].y && pts_[a].z == pts_[b].z;
  };
  int i1 = 1;
  while (i1 < n && same(0, i1)) ++i1;
  if (i1 == n) {
    s->dimension = 0;
    return false;
  }
  // Collinear with p0, p1 <=> coplanar with them and each of three points
  // p0 + (rounded) unit axes: near-orthonormal offsets, so a plane through
  // three non-collinear points misses at least one of them.
  auto collinear = [&](int j) {
    for (int k = 0; k < 3; ++k) {
      double q[3] = {pts_[0].x, pts_[0].y, pts_[0].z};
      q[k] += std::max(1.0, 2.0 * std::abs(q[k]));
      if (OrientF(&pts_[0].x, &pts_[i1].x, &pts_[j].x, q, &s->num_orient_exact) != 0) return false;
    }
    return true;
  };
  int i2 = i1 + 1;
  while (i2 < n && collinear(i2)) ++i2;
  if (i2 == n) {
    s->dimension = 1;
    return false;
  }
  int i3 = i2 + 1;
  while (i3 < n && OrientIds(0, i1, i2, i3, s) == 0) ++i3;
  if (i3 == n) {
    s->dimension = 2;
    return false;
  }
  s->dimension = 3;
  ReserveCells(5);
  const int f = NewCell();
  Cell& fc = cells_[f];
  fc = Cell{{0, i1, i2, i3}, {-1, -1, -1, -1}};
  if (OrientIds(0, i1, i2, i3, s) < 0) std::swap(cells_[f].v[0], cells_[f].v[1]);
  StarLinker star = BeginStar(4);
  for (int i = 0; i < 4; ++i) {
    const int g = NewCell();
    Cell gc = cells_[f];
    gc.v[i] = kInfinite;
    // The ghost lies on the other side of face i: flip the orientation.
    std::swap(gc.v[(i + 1) & 3], gc.v[(i + 2) & 3]);
    gc.n[0] = gc.n[1] = gc.n[2] = gc.n[3] = -1;
    gc.n[i] = f * 4 + i;
    cells_[g] = gc;
    cells_[f].n[i] = g * 4 + i;
    star.Add(g, i);
  }
  star.Link();
  inserted_[0] = inserted_[i1] = inserted_[i2] = inserted_[i3] = 1;
  last_cell_ = f;
  return true;
}

bool Delaunay3::PerturbedInSphere(const int v[4], int p, Delaunay3Summary* s) {
  ++s->num_perturbed;
  int ids[5] = {v[0], v[1], v[2], v[3], p};
  std::sort(ids, ids + 5, [&](int a, int b) { return LexLess(b, a); });
  for (int q : ids) {
    if (q == p) return false;
    int w[4] = {v[0], v[1], v[2], v[3]};
    for (int i = 0; i < 4; ++i)
      if (w[i] == q) w[i] = p;
    const int o = OrientIds(w[0], w[1], w[2], w[3], s);
    if (o != 0) return o > 0;
  }
  SKELCAP_CHECK(false);
  return false;
}

bool Delaunay3::CoplanarHullConflict(const int v[4], int inf_pos, int p, Delaunay3Summary* s) {
  ++s->num_perturbed;
  // p lies in the plane of the hull facet (the ghost's finite face). It is in
  // conflict when it is inside the facet's circumcircle; that circle is the
  // plane's section of any sphere through the facet and one point q off the
  // plane, so the 3D in-sphere test with q decides it.
  const double* f[4];
  for (int i = 0; i < 4; ++i) f[i] = i == inf_pos ? nullptr : &pts_[v[i]].x;
  const double* a = f[(inf_pos + 1) & 3];
  double q[3] = {a[0], a[1], a[2]};
  int oq = 0;
  for (int k = 0; k < 3 && oq == 0; ++k) {
    q[0] = a[0];
    q[1] = a[1];
    q[2] = a[2];
    q[k] += std::max(1.0, 2.0 * std::abs(q[k]));
    f[inf_pos] = q;
    oq = OrientF(f[0], f[1], f[2], f[3], &s->num_orient_exact);
  }
  SKELCAP_CHECK(oq != 0);
  const int inside = oq * InSphereF(f, &pts_[p].x, &s->num_insphere_exact);
  if (inside != 0) return inside > 0;
  // Cocircular: the perturbation of the lexicographically largest of the
  // facet's vertices and p decides (as in PerturbedInSphere, in the plane).
  int ids[4];
  for (int i = 0, m = 0; i < 4; ++i)
    if (i != inf_pos) ids[m++] = v[i];
  ids[3] = p;
  std::sort(ids, ids + 4, [&](int x, int y) { return LexLess(y, x); });
  for (int id : ids) {
    if (id == p) return false;
    const double* w[4] = {f[0], f[1], f[2], f[3]};
    for (int i = 0; i < 4; ++i)
      if (i != inf_pos && v[i] == id) w[i] = &pts_[p].x;
    const int o = OrientF(w[0], w[1], w[2], w[3], &s->num_orient_exact);
    if (o != 0) return o == oq;
  }
  SKELCAP_CHECK(false);
  return false;
}

// The insertion kernel, compiled twice: for baseline x86-64 (the build's
// target) and, on x86-64 with GCC or Clang, for AVX2 + BMI1/2 (VEX
// three-operand encoding, shlx / sarx / andn), chosen per Build at run time.
// Both copies perform the same IEEE operations in the same order: the kernel
// has no FMA in its target and the build is ISO C++ (-ffp-contract=off), and
// the long double stages are x87 in both. So they give identical tetrahedra
// in the same order and identical counters (delaunay3_test compares them).
#define SKELCAP_D3_KERNEL(name) name##Base
#define SKELCAP_D3_TARGET
#define SKELCAP_D3_WALK_LANES 0
#include "skelcap/medial/delaunay3_kernel.inc"
#undef SKELCAP_D3_KERNEL
#undef SKELCAP_D3_TARGET
#undef SKELCAP_D3_WALK_LANES
#if SKELCAP_DELAUNAY3_AVX2
#define SKELCAP_D3_KERNEL(name) name##Avx2
#define SKELCAP_D3_TARGET SKELCAP_DELAUNAY3_AVX2_TARGET
#define SKELCAP_D3_WALK_LANES 1
#include "skelcap/medial/delaunay3_kernel.inc"
#undef SKELCAP_D3_KERNEL
#undef SKELCAP_D3_TARGET
#undef SKELCAP_D3_WALK_LANES
#endif

Delaunay3Summary Delaunay3::Build(std::span<const Vec3> points) {
  Delaunay3Summary s;
  SKELCAP_REQUIRE(points.size() < (size_t{1} << kIndexBits),
                  "Delaunay3: " << points.size() << " points, at most " << (1 << kIndexBits)
                                << " are supported");
  s.num_input_points = static_cast<int>(points.size());
  tets_.clear();
  cells_.clear();
  mark_.clear();
  free_.clear();
  stamp_ = 0;
  rng_ = 1;
  SortPoints(points);
  const int n = static_cast<int>(pts_.size());
  inserted_.assign(n, 0);
  if (vertex_slot_.size() < static_cast<size_t>(n) + 1) {
    vertex_slot_.assign(n + 1, VertexSlot{0, 0});
    vertex_stamp_ = 0;
  }
  if (!MakeFirstTetrahedron(&s)) {
    // Fewer than 4 points or no volume: count the distinct points only.
    return s;
  }
#if SKELCAP_DELAUNAY3_AVX2
  s.avx2 = avx2_;
  if (avx2_)
    InsertAllAvx2(&s);
  else
    InsertAllBase(&s);
#else
  InsertAllBase(&s);
#endif
  CollectTetrahedra();
  s.num_tetrahedra = static_cast<int>(tets_.size());
  s.num_vertices = n - s.num_duplicates;
  summary_ = s;
  return s;
}

void Delaunay3::CollectTetrahedra() {
  tets_.clear();
  for (const Cell& c : cells_) {
    if (c.v[0] < 0 || c.v[1] < 0 || c.v[2] < 0 || c.v[3] < 0) continue;
    tets_.push_back(
        {input_index_[c.v[0]], input_index_[c.v[1]], input_index_[c.v[2]], input_index_[c.v[3]]});
  }
}

Delaunay3Summary Delaunay3::Insert(std::span<const Vec3> points) {
  if (points.empty()) return summary_;
  const int n0 = static_cast<int>(pts_.size());
  const size_t total = static_cast<size_t>(n0) + points.size();
  SKELCAP_REQUIRE(total < (size_t{1} << kIndexBits),
                  "Delaunay3: " << total << " points, at most " << (1 << kIndexBits)
                                << " are supported");
  if (summary_.dimension != 3) {
    // No volume yet: a Build of all the points (their input order kept).
    flat_points_.resize(total);
    for (int k = 0; k < n0; ++k)
      flat_points_[input_index_[k]] = Vec3(pts_[k].x, pts_[k].y, pts_[k].z);
    std::copy(points.begin(), points.end(), flat_points_.begin() + n0);
    return Build(flat_points_);
  }
  // The new points in Hilbert order over their own box (few points: a
  // std::sort of (index, position) keys), after the Build's.
  const HilbertGrid grid(points, options_.hilbert_bits, n0);
  insert_keys_.resize(points.size());
  for (size_t j = 0; j < points.size(); ++j)
    insert_keys_[j] = (grid.Index(points[j]) << kIndexBits) | static_cast<uint64_t>(j);
  std::sort(insert_keys_.begin(), insert_keys_.end());
  pts_.resize(total);
  input_index_.resize(total);
  inserted_.resize(total, 0);
  const uint64_t index_mask = (uint64_t{1} << kIndexBits) - 1;
  for (size_t k = 0; k < points.size(); ++k) {
    const int j = static_cast<int>(insert_keys_[k] & index_mask);
    pts_[n0 + k] = P3{points[j].x(), points[j].y(), points[j].z()};
    input_index_[n0 + k] = n0 + j;
  }
  if (vertex_slot_.size() < total + 1) vertex_slot_.resize(total + 1, VertexSlot{0, 0});
  Delaunay3Summary& s = summary_;
  s.num_input_points = static_cast<int>(total);
  const int n = static_cast<int>(total);
  for (int p = n0; p < n; ++p) {
#if SKELCAP_DELAUNAY3_AVX2
    if (avx2_)
      InsertAvx2(p, &s);
    else
      InsertBase(p, &s);
#else
    InsertBase(p, &s);
#endif
  }
  CollectTetrahedra();
  s.num_tetrahedra = static_cast<int>(tets_.size());
  s.num_vertices = n - s.num_duplicates;
  return s;
}

}  // namespace skelcap
