#include "skelcap/medial/medial_axis.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SKELCAP_MEDIAL_AVX 1
#endif

#include "skelcap/core/buckets.h"
#include "skelcap/core/error.h"
#include "skelcap/medial/simd_override.h"

namespace skelcap {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalDelaunay = CGAL::Delaunay_triangulation_3<K>;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

Vec3 ToVec3(const K::Point_3& p) { return Vec3(p.x(), p.y(), p.z()); }

// Lexicographic (x, y, z) a < b as 0 / 1, without branches.
inline int LexLessBranchFree(const Vec3& a, const Vec3& b) {
  const int xl = a.x() < b.x(), xe = a.x() == b.x();
  const int yl = a.y() < b.y(), ye = a.y() == b.y();
  const int zl = a.z() < b.z();
  return xl | (xe & (yl | (ye & zl)));
}

// The circumcentres of 4 tetrahedra at once (one per lane of 4 doubles),
// with exactly the operations of MedialAxisExtractor::AddCandidate in the
// same order and without contraction into FMAs: every IEEE operation (+, -,
// *, /, sqrt) is correctly rounded lane by lane, so the results are
// bit-identical to the scalar code's (medial_axis_test's own-vs-CGAL
// identity test compares this path with the scalar one used for CGAL's
// tetrahedra). AVX only (4-wide double arithmetic, no FMA), chosen at run
// time: the build is baseline x86-64.
struct CentreLanes {
  double px[4], py[4], pz[4];  // lexicographically first vertex
  double rx[4], ry[4], rz[4];  // circumcentre - first vertex
  double r2[4], min_cos[4];
  int not_degenerate, radius_ok, angle_ok;  // lane bit masks
};

#ifdef SKELCAP_MEDIAL_AVX
bool CpuHasAvx() {
  // __builtin_cpu_init: safe even if first called from a static initializer.
  // SKELCAP_MEDIAL_NO_AVX=1 in the environment forces the scalar fallback
  // (to run a whole test suite or the pipeline on the path of CPUs without AVX).
  static const bool has = [] {
    if (medial_internal::SimdDisabledByEnvironment()) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx") != 0;
  }();
  return has;
}

#define SKELCAP_AVX_INLINE __attribute__((target("avx"), always_inline)) inline
SKELCAP_AVX_INLINE __m256d Mul(__m256d a, __m256d b) { return _mm256_mul_pd(a, b); }
SKELCAP_AVX_INLINE __m256d Add(__m256d a, __m256d b) { return _mm256_add_pd(a, b); }
SKELCAP_AVX_INLINE __m256d Sub(__m256d a, __m256d b) { return _mm256_sub_pd(a, b); }
// (a . e) as Eigen's dot of two 3-vectors: (ax ex + ay ey) + az ez.
SKELCAP_AVX_INLINE __m256d Dot(__m256d ax, __m256d ay, __m256d az, __m256d ex, __m256d ey,
                               __m256d ez) {
  return Add(Add(Mul(ax, ex), Mul(ay, ey)), Mul(az, ez));
}
// v[0] where m0, else v[1] where m1, else v[2] where m2, else v[3].
// Bitwise selects (GCC 12 scalarizes _mm256_blendv_pd of a folded compare
// inside a target("avx") function).
SKELCAP_AVX_INLINE __m256d Select(__m256d m, __m256d a, __m256d b) {
  return _mm256_or_pd(_mm256_and_pd(m, a), _mm256_andnot_pd(m, b));
}
SKELCAP_AVX_INLINE __m256d Pick(const __m256d* v, __m256d m0, __m256d m1, __m256d m2) {
  return Select(m0, v[0], Select(m1, v[1], Select(m2, v[2], v[3])));
}
// std::min(m, e) as std::min({...}) takes it: e only when strictly smaller.
SKELCAP_AVX_INLINE __m256d Min(__m256d m, __m256d e) {
  return Select(_mm256_cmp_pd(e, m, _CMP_LT_OQ), e, m);
}

__attribute__((target("avx"))) void CentresAvx(const Vec3* const q[4][4], double ratio,
                                               double r2_min, double cos_min, CentreLanes* out) {
  __m256d x[4], y[4], z[4];
  for (int i = 0; i < 4; ++i) {
    x[i] = _mm256_set_pd(q[3][i]->x(), q[2][i]->x(), q[1][i]->x(), q[0][i]->x());
    y[i] = _mm256_set_pd(q[3][i]->y(), q[2][i]->y(), q[1][i]->y(), q[0][i]->y());
    z[i] = _mm256_set_pd(q[3][i]->z(), q[2][i]->z(), q[1][i]->z(), q[0][i]->z());
  }
  // Ranks from the 6 lexicographic comparisons, then the sorted vertices by
  // selects.
  const __m256d one = _mm256_set1_pd(1.0);
  __m256d rank[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(),
                     _mm256_setzero_pd()};
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const __m256d xl = _mm256_cmp_pd(x[i], x[j], _CMP_LT_OQ);
      const __m256d xe = _mm256_cmp_pd(x[i], x[j], _CMP_EQ_OQ);
      const __m256d yl = _mm256_cmp_pd(y[i], y[j], _CMP_LT_OQ);
      const __m256d ye = _mm256_cmp_pd(y[i], y[j], _CMP_EQ_OQ);
      const __m256d zl = _mm256_cmp_pd(z[i], z[j], _CMP_LT_OQ);
      const __m256d less =
          _mm256_or_pd(xl, _mm256_and_pd(xe, _mm256_or_pd(yl, _mm256_and_pd(ye, zl))));
      rank[j] = _mm256_add_pd(rank[j], _mm256_and_pd(less, one));
      rank[i] = _mm256_add_pd(rank[i], _mm256_andnot_pd(less, one));
    }
  __m256d sx[4], sy[4], sz[4];
  for (int r = 0; r < 4; ++r) {
    const __m256d rr = _mm256_set1_pd(r);
    const __m256d m0 = _mm256_cmp_pd(rank[0], rr, _CMP_EQ_OQ);
    const __m256d m1 = _mm256_cmp_pd(rank[1], rr, _CMP_EQ_OQ);
    const __m256d m2 = _mm256_cmp_pd(rank[2], rr, _CMP_EQ_OQ);
    sx[r] = Pick(x, m0, m1, m2);
    sy[r] = Pick(y, m0, m1, m2);
    sz[r] = Pick(z, m0, m1, m2);
  }
  const __m256d bx = _mm256_sub_pd(sx[1], sx[0]), by = _mm256_sub_pd(sy[1], sy[0]),
                bz = _mm256_sub_pd(sz[1], sz[0]);
  const __m256d cx = _mm256_sub_pd(sx[2], sx[0]), cy = _mm256_sub_pd(sy[2], sy[0]),
                cz = _mm256_sub_pd(sz[2], sz[0]);
  const __m256d dx = _mm256_sub_pd(sx[3], sx[0]), dy = _mm256_sub_pd(sy[3], sy[0]),
                dz = _mm256_sub_pd(sz[3], sz[0]);
  const __m256d ux = Sub(Mul(cy, dz), Mul(cz, dy)), uy = Sub(Mul(cz, dx), Mul(cx, dz)),
                uz = Sub(Mul(cx, dy), Mul(cy, dx));
  const __m256d vx = Sub(Mul(dy, bz), Mul(dz, by)), vy = Sub(Mul(dz, bx), Mul(dx, bz)),
                vz = Sub(Mul(dx, by), Mul(dy, bx));
  const __m256d wx = Sub(Mul(by, cz), Mul(bz, cy)), wy = Sub(Mul(bz, cx), Mul(bx, cz)),
                wz = Sub(Mul(bx, cy), Mul(by, cx));
  const __m256d det = Dot(bx, by, bz, ux, uy, uz);
  const __m256d b2 = Dot(bx, by, bz, bx, by, bz);
  const __m256d c2 = Dot(cx, cy, cz, cx, cy, cz);
  const __m256d d2 = Dot(dx, dy, dz, dx, dy, dz);
  const __m256d scale = _mm256_sqrt_pd(Mul(Mul(b2, c2), d2));
  const __m256d abs_det = _mm256_andnot_pd(_mm256_set1_pd(-0.0), det);
  out->not_degenerate =
      _mm256_movemask_pd(_mm256_cmp_pd(abs_det, Mul(_mm256_set1_pd(ratio), scale), _CMP_GT_OQ));
  const __m256d det2 = Mul(_mm256_set1_pd(2.0), det);
  const __m256d rx = _mm256_div_pd(Add(Add(Mul(b2, ux), Mul(c2, vx)), Mul(d2, wx)), det2);
  const __m256d ry = _mm256_div_pd(Add(Add(Mul(b2, uy), Mul(c2, vy)), Mul(d2, wy)), det2);
  const __m256d rz = _mm256_div_pd(Add(Add(Mul(b2, uz), Mul(c2, vz)), Mul(d2, wz)), det2);
  const __m256d r2 = Dot(rx, ry, rz, rx, ry, rz);
  out->radius_ok = _mm256_movemask_pd(_mm256_cmp_pd(r2, _mm256_set1_pd(r2_min), _CMP_GT_OQ));
  const __m256d zero = _mm256_setzero_pd();
  const __m256d v0x = Sub(zero, rx), v0y = Sub(zero, ry), v0z = Sub(zero, rz);
  const __m256d v1x = Sub(bx, rx), v1y = Sub(by, ry), v1z = Sub(bz, rz);
  const __m256d v2x = Sub(cx, rx), v2y = Sub(cy, ry), v2z = Sub(cz, rz);
  const __m256d v3x = Sub(dx, rx), v3y = Sub(dy, ry), v3z = Sub(dz, rz);
  __m256d m = Dot(v0x, v0y, v0z, v1x, v1y, v1z);
  m = Min(m, Dot(v0x, v0y, v0z, v2x, v2y, v2z));
  m = Min(m, Dot(v0x, v0y, v0z, v3x, v3y, v3z));
  m = Min(m, Dot(v1x, v1y, v1z, v2x, v2y, v2z));
  m = Min(m, Dot(v1x, v1y, v1z, v3x, v3y, v3z));
  m = Min(m, Dot(v2x, v2y, v2z, v3x, v3y, v3z));
  const __m256d min_cos = _mm256_div_pd(m, r2);
  out->angle_ok = _mm256_movemask_pd(_mm256_cmp_pd(min_cos, _mm256_set1_pd(cos_min), _CMP_LT_OQ));
  _mm256_storeu_pd(out->px, sx[0]);
  _mm256_storeu_pd(out->py, sy[0]);
  _mm256_storeu_pd(out->pz, sz[0]);
  _mm256_storeu_pd(out->rx, rx);
  _mm256_storeu_pd(out->ry, ry);
  _mm256_storeu_pd(out->rz, rz);
  _mm256_storeu_pd(out->r2, r2);
  _mm256_storeu_pd(out->min_cos, min_cos);
}
#endif

}  // namespace

void MedialOptions::Check() const {
  sampling.Check();
  SKELCAP_REQUIRE(std::isfinite(min_radius_m) && min_radius_m >= 0.0 && min_radius_m <= 10.0,
                  "MedialOptions.min_radius_m = " << min_radius_m << " must be in [0, 10] m");
  SKELCAP_REQUIRE(std::isfinite(min_bisector_angle_rad) && min_bisector_angle_rad >= 0.0 &&
                      min_bisector_angle_rad <= kPi,
                  "MedialOptions.min_bisector_angle_rad = " << min_bisector_angle_rad
                                                            << " must be in [0, pi] rad");
  SKELCAP_REQUIRE(degenerate_volume_ratio > 0.0 && degenerate_volume_ratio <= 1e-3,
                  "MedialOptions.degenerate_volume_ratio = " << degenerate_volume_ratio
                                                             << " must be in (0, 1e-3]");
  SKELCAP_REQUIRE(
      delaunay == DelaunayBackend::kOwn || delaunay == DelaunayBackend::kCgal,
      "MedialOptions.delaunay = " << static_cast<int>(delaunay) << " is not a DelaunayBackend");
}

const char* DelaunayBackendName(DelaunayBackend backend) {
  switch (backend) {
    case DelaunayBackend::kOwn:
      return "own";
    case DelaunayBackend::kCgal:
      return "cgal";
  }
  return "unknown";
}

const char* MedialStatusName(MedialStatus status) {
  switch (status) {
    case MedialStatus::kNotRun:
      return "not_run";
    case MedialStatus::kOk:
      return "ok";
    case MedialStatus::kNoPointsKept:
      return "no_points_kept";
    case MedialStatus::kTooFewSurfacePoints:
      return "too_few_surface_points";
  }
  return "unknown";
}

std::string MedialSummary::BriefReport() const {
  char buf[512];
  std::snprintf(
      buf, sizeof(buf),
      "medial %s (%s delaunay): %d surface pts, %d tets (%d flat), %d after rho, %d after theta, "
      "%d kept; %.2f ms (sample %.2f, inside build %.2f, delaunay %.2f, centres %.2f, "
      "inside %.2f)",
      MedialStatusName(status), DelaunayBackendName(delaunay), num_surface_points, num_tetrahedra,
      num_degenerate, num_after_radius, num_after_angle, num_kept, 1e3 * total_s, 1e3 * sampling_s,
      1e3 * inside_build_s, 1e3 * delaunay_s, 1e3 * centres_s, 1e3 * inside_s);
  std::string line = buf;
  if (num_left_out_vertices > 0)
    line += "; " + std::to_string(num_left_out_vertices) + " convex vertices left out, " +
            std::to_string(num_dropped_by_left_out) + " centres dropped for them";
  if (small_parts.small_parts > 0)
    line += "; " + std::to_string(small_parts.small_parts) + " of " +
            std::to_string(small_parts.parts) + " hull parts left out as small";
  return line;
}

struct MedialAxisExtractor::Delaunay {
  CgalDelaunay dt;
  std::vector<K::Point_3> points;
};

MedialAxisExtractor::MedialAxisExtractor(const MedialOptions& options)
    : options_(options),
      delaunay_(std::make_unique<Delaunay>()),
      own_delaunay_(Delaunay3Options{.use_avx2 = options.use_avx}) {
  options_.Check();
}

MedialAxisExtractor::~MedialAxisExtractor() = default;

size_t MedialAxisExtractor::BufferCapacityBytes() const {
  return surface_points_.capacity() * sizeof(Vec3) + candidates_.capacity() * sizeof(Vec3) +
         candidate_radius_.capacity() * sizeof(double) +
         candidate_min_cos_.capacity() * sizeof(double) + candidate_inside_.capacity() +
         delaunay_->points.capacity() * sizeof(K::Point_3) + own_delaunay_.BufferCapacityBytes();
}

MedialSummary MedialAxisExtractor::Extract(const HullMesh& hull, MedialPoints* out) {
  SKELCAP_CHECK(out != nullptr);
  out->clear();
  const auto t0 = Clock::now();
  const HullMesh* mesh = &hull;
  SmallPartsSummary small;
  if (options_.drop_small_parts) {
    // The proof (small_parts.h) needs every vertex of the part as a surface
    // point, or one within the thinning's separation of it.
    const double radius = options_.sampling.include_vertices
                              ? options_.min_radius_m - options_.sampling.min_separation_m
                              : -1.0;
    small = part_filter_.Filter(hull, radius, &without_small_parts_);
    if (small.small_parts > 0) mesh = &without_small_parts_;
  }
  const SurfaceSamplingSummary sampling = sampler_.Sample(*mesh, options_.sampling, &surface_points_);
  // The convex vertices out (the plain sampling only: there the vertices are
  // the first points, in order).
  left_out_.clear();
  const SurfaceSamplingOptions& so = options_.sampling;
  if (options_.leave_out_convex_vertices && so.include_vertices && so.min_separation_m == 0.0 &&
      so.max_points == 0 && surface_points_.size() >= mesh->vertices.size())
    LeaveOutConvexVertices(*mesh);
  const auto t1 = Clock::now();
  MedialSummary s = Candidates(surface_points_);
  s.sampling = sampling;
  s.small_parts = small;
  s.sampling_s = Seconds(t0, t1);
  s.num_left_out_vertices = static_cast<int>(left_out_.size());
  if (!left_out_.empty() && options_.drop_centres_holding_left_out &&
      s.status != MedialStatus::kTooFewSurfacePoints) {
    const auto t = Clock::now();
    DropCandidatesHoldingLeftOut(&s);
    const double dt = Seconds(t, Clock::now());
    s.centres_s += dt;
    s.total_s += dt;
  }
  // The inside test is built after the triangulation, just before its
  // queries: its triangles and grid (~1.3 MB for a walk frame's hull) are then
  // still in the cache, where the triangulation's cells (~1.5 MB at 7 000
  // surface points) would have evicted them (walk frame 0: queries 0.55-0.58
  // instead of 0.74-0.80 ms; docs/results/medial.md, session 13).
  const auto t2 = Clock::now();
  mesh_inside_.Build(*mesh);
  s.inside_build_s = Seconds(t2, Clock::now());
  if (s.status != MedialStatus::kTooFewSurfacePoints) Keep(mesh_inside_, &s, out);
  s.total_s += s.sampling_s + s.inside_build_s;
  return s;
}

void MedialAxisExtractor::LeaveOutConvexVertices(const HullMesh& mesh) {
  ConvexVertexFlags(mesh, &convex_, &edge_keys_, &edge_faces_, &face_normals_);
  const size_t nv = mesh.vertices.size();
  size_t w = 0;
  for (size_t i = 0; i < surface_points_.size(); ++i) {
    if (i < nv && convex_[i]) {
      left_out_.push_back(surface_points_[i]);
      continue;
    }
    surface_points_[w++] = surface_points_[i];
  }
  surface_points_.resize(w);
}

void MedialAxisExtractor::DropCandidatesHoldingLeftOut(MedialSummary* s) {
  if (candidates_.empty()) return;
  // A uniform grid over the left-out points: ~1 point per cell, cells of at
  // least min_radius_m (and at most 512 per axis).
  Vec3 lo = left_out_[0], hi = left_out_[0];
  for (const Vec3& p : left_out_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 extent = hi - lo;
  const double volume = std::max(extent.x(), 1e-3) * std::max(extent.y(), 1e-3) *
                        std::max(extent.z(), 1e-3);
  double h = std::max({options_.min_radius_m, 0.01,
                       std::cbrt(volume / static_cast<double>(left_out_.size())),
                       extent.maxCoeff() / 511.0});
  int n[3];
  for (int k = 0; k < 3; ++k) n[k] = static_cast<int>(extent[k] / h) + 1;
  const double inv_h = 1.0 / h;
  auto cell_of = [&](double x, int k) {
    return std::clamp(static_cast<int>(std::floor((x - lo[k]) * inv_h)), 0, n[k] - 1);
  };
  const size_t num_cells = static_cast<size_t>(n[0]) * n[1] * n[2];
  auto index = [&](const Vec3& p) {
    return (cell_of(p.z(), 2) * n[1] + cell_of(p.y(), 1)) * n[0] + cell_of(p.x(), 0);
  };
  FillBuckets(
      static_cast<int>(num_cells),
      [&](auto&& f) {
        for (size_t i = 0; i < left_out_.size(); ++i) f(index(left_out_[i]), static_cast<int>(i));
      },
      &grid_start_, &grid_points_, &grid_fill_);

  size_t w = 0;
  for (size_t i = 0; i < candidates_.size(); ++i) {
    const Vec3 c = candidates_[i];
    const double r = candidate_radius_[i];
    const double r2 = r * r;
    bool holds = false;
    if ((c.array() + r >= lo.array()).all() && (c.array() - r <= hi.array()).all()) {
      int a[3], b[3];
      for (int k = 0; k < 3; ++k) {
        a[k] = cell_of(c[k] - r, k);
        b[k] = cell_of(c[k] + r, k);
      }
      for (int z = a[2]; z <= b[2] && !holds; ++z)
        for (int y = a[1]; y <= b[1] && !holds; ++y) {
          const size_t row = (static_cast<size_t>(z) * n[1] + y) * n[0];
          for (int q = grid_start_[row + a[0]]; q < grid_start_[row + b[0] + 1]; ++q)
            if ((left_out_[grid_points_[q]] - c).squaredNorm() < r2) {
              holds = true;
              break;
            }
        }
    }
    if (holds) continue;
    candidates_[w] = c;
    candidate_radius_[w] = r;
    candidate_min_cos_[w] = candidate_min_cos_[i];
    ++w;
  }
  s->num_dropped_by_left_out = static_cast<int>(candidates_.size() - w);
  candidates_.resize(w);
  candidate_radius_.resize(w);
  candidate_min_cos_.resize(w);
}

void ConvexVertexFlags(const HullMesh& mesh, std::vector<uint8_t>* convex,
                       std::vector<int64_t>* scratch_keys, std::vector<int>* scratch_faces,
                       std::vector<Vec3>* scratch_normals) {
  SKELCAP_CHECK(convex != nullptr);
  std::vector<int64_t> own_keys;
  std::vector<int> own_faces;
  std::vector<Vec3> own_normals;
  std::vector<int64_t>& keys = scratch_keys != nullptr ? *scratch_keys : own_keys;
  std::vector<int>& faces = scratch_faces != nullptr ? *scratch_faces : own_faces;
  std::vector<Vec3>& normals = scratch_normals != nullptr ? *scratch_normals : own_normals;
  // Directed edges in an open-addressing table: key (a, b), value the face.
  size_t num_edges = 0;
  for (const auto& f : mesh.faces) num_edges += f.size();
  const size_t capacity = std::bit_ceil(std::max<size_t>(16, 2 * num_edges));
  const int shift = 64 - std::countr_zero(capacity);
  keys.assign(capacity, -1);
  faces.resize(capacity);
  auto key_of = [](int a, int b) {
    return static_cast<int64_t>((static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) |
                                static_cast<uint32_t>(b));
  };
  auto slot_of = [&](int64_t key) {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> shift);
  };
  normals.resize(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    normals[f] = face.size() >= 3 ? NewellVector(mesh.vertices, face) : Vec3::Zero();
    for (size_t i = 0; i < face.size(); ++i) {
      const int64_t key = key_of(face[i], face[(i + 1) % face.size()]);
      size_t h = slot_of(key);
      while (keys[h] != -1 && keys[h] != key) h = (h + 1) & (capacity - 1);
      if (keys[h] == -1) {
        keys[h] = key;
        faces[h] = static_cast<int>(f);
      }
    }
  }
  // Bit 0: the vertex has an edge; bit 1: one of its edges is reflex (or
  // open, or between degenerate faces).
  convex->assign(mesh.vertices.size(), 0);
  uint8_t* flag = convex->data();
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    for (size_t i = 0; i < face.size(); ++i) {
      const int a = face[i], b = face[(i + 1) % face.size()];
      const int64_t twin = key_of(b, a);
      size_t h = slot_of(twin);
      while (keys[h] != -1 && keys[h] != twin) h = (h + 1) & (capacity - 1);
      uint8_t bits = 1;
      if (keys[h] == -1) {
        bits |= 2;
      } else {
        const Vec3 d = mesh.vertices[b] - mesh.vertices[a];
        if (!(normals[f].cross(normals[faces[h]]).dot(d) > 0.0)) bits |= 2;
      }
      flag[a] |= bits;
      flag[b] |= bits;
    }
  }
  for (uint8_t& v : *convex) v = v == 1 ? 1 : 0;
}

void MedialAxisExtractor::AddCandidate(const Vec3 (&q_any)[4], double r2_min, double cos_min,
                                       MedialSummary* s) {
  ++s->num_tetrahedra;
  // Lexicographic vertex order: the same tetrahedron gives the same bits
  // whichever backend (and vertex order) it came from.
  // Sorted by ranks (the number of smaller vertices) from the six pairwise
  // comparisons, without branches: the outcomes are random, and a branchy
  // 4-element sort mispredicts several times per tetrahedron. Equal points
  // (never in a triangulation) would be ordered by index, so the ranks are
  // always a permutation.
  int rank[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const int less = LexLessBranchFree(q_any[i], q_any[j]);
      rank[j] += less;
      rank[i] += 1 - less;
    }
  Vec3 q[4];
  for (int i = 0; i < 4; ++i) q[rank[i]] = q_any[i];
  const Vec3& p0 = q[0];
  const double bx = q[1].x() - p0.x(), by = q[1].y() - p0.y(), bz = q[1].z() - p0.z();
  const double cx = q[2].x() - p0.x(), cy = q[2].y() - p0.y(), cz = q[2].z() - p0.z();
  const double dx = q[3].x() - p0.x(), dy = q[3].y() - p0.y(), dz = q[3].z() - p0.z();
  // c x d, d x b, b x c (Eigen's order of operations, written out).
  const double ux = cy * dz - cz * dy, uy = cz * dx - cx * dz, uz = cx * dy - cy * dx;
  const double vx = dy * bz - dz * by, vy = dz * bx - dx * bz, vz = dx * by - dy * bx;
  const double wx = by * cz - bz * cy, wy = bz * cx - bx * cz, wz = bx * cy - by * cx;
  const double det = (bx * ux + by * uy) + bz * uz;
  const double b2 = (bx * bx + by * by) + bz * bz;
  const double c2 = (cx * cx + cy * cy) + cz * cz;
  const double d2 = (dx * dx + dy * dy) + dz * dz;
  const double scale = std::sqrt(b2 * c2 * d2);
  if (!(std::abs(det) > options_.degenerate_volume_ratio * scale)) {
    ++s->num_degenerate;
    return;
  }
  // rho^2 > r_min^2 and, with unit vectors u_i = (P_i - C) / rho, theta >
  // theta_min <=> min_{i<j} u_i . u_j < cos(theta_min): no sqrt or acos for
  // the tetrahedra that are pruned.
  const double det2 = 2.0 * det;
  const double rx = (b2 * ux + c2 * vx + d2 * wx) / det2;
  const double ry = (b2 * uy + c2 * vy + d2 * wy) / det2;
  const double rz = (b2 * uz + c2 * vz + d2 * wz) / det2;
  const double r2 = (rx * rx + ry * ry) + rz * rz;
  if (!(r2 > r2_min)) return;
  ++s->num_after_radius;
  // Vectors from C to the four vertices.
  const double v0x = -rx, v0y = -ry, v0z = -rz;
  const double v1x = bx - rx, v1y = by - ry, v1z = bz - rz;
  const double v2x = cx - rx, v2y = cy - ry, v2z = cz - rz;
  const double v3x = dx - rx, v3y = dy - ry, v3z = dz - rz;
  auto dot = [](double ax, double ay, double az, double bx, double by, double bz) {
    return (ax * bx + ay * by) + az * bz;
  };
  const double min_dot =
      std::min({dot(v0x, v0y, v0z, v1x, v1y, v1z), dot(v0x, v0y, v0z, v2x, v2y, v2z),
                dot(v0x, v0y, v0z, v3x, v3y, v3z), dot(v1x, v1y, v1z, v2x, v2y, v2z),
                dot(v1x, v1y, v1z, v3x, v3y, v3z), dot(v2x, v2y, v2z, v3x, v3y, v3z)});
  const double min_cos = min_dot / r2;
  if (!(min_cos < cos_min)) return;
  ++s->num_after_angle;
  const Vec3 rel(rx, ry, rz);
  candidates_.push_back(p0 + rel);
  candidate_radius_.push_back(std::sqrt(r2));
  candidate_min_cos_.push_back(min_cos);
}

MedialSummary MedialAxisExtractor::Extract(std::span<const Vec3> surface_points,
                                           const InsideTest& inside, MedialPoints* out) {
  SKELCAP_CHECK(out != nullptr);
  out->clear();
  MedialSummary s = Candidates(surface_points);
  if (s.status != MedialStatus::kTooFewSurfacePoints) Keep(inside, &s, out);
  return s;
}

MedialSummary MedialAxisExtractor::Candidates(std::span<const Vec3> surface_points) {
  MedialSummary s;
  s.delaunay = options_.delaunay;
  s.num_surface_points = static_cast<int>(surface_points.size());
  const auto t0 = Clock::now();

  for (size_t i = 0; i < surface_points.size(); ++i)
    SKELCAP_REQUIRE(surface_points[i].allFinite(),
                    "medial: surface point " << i << " is not finite");
  const double r2_min = options_.min_radius_m * options_.min_radius_m;
  const double cos_min = std::cos(options_.min_bisector_angle_rad);
  candidates_.clear();
  candidate_radius_.clear();
  candidate_min_cos_.clear();
  Clock::time_point t1;
  int dimension = 3;
  if (options_.delaunay == DelaunayBackend::kOwn) {
    const Delaunay3Summary d = own_delaunay_.Build(surface_points);
    t1 = Clock::now();
    s.num_delaunay_vertices = d.num_vertices;
    dimension = d.dimension;
    const auto& tets = own_delaunay_.tetrahedra();
    size_t k = 0;
#ifdef SKELCAP_MEDIAL_AVX
    if (options_.use_avx && CpuHasAvx()) {
      s.centres_avx = true;
      for (; k + 4 <= tets.size(); k += 4) {
        const Vec3* q[4][4];
        for (int l = 0; l < 4; ++l)
          for (int i = 0; i < 4; ++i) q[l][i] = &surface_points[tets[k + l][i]];
        CentreLanes c;
        CentresAvx(q, options_.degenerate_volume_ratio, r2_min, cos_min, &c);
        // The counters and candidates lane by lane, in the scalar order.
        for (int l = 0; l < 4; ++l) {
          ++s.num_tetrahedra;
          if (!(c.not_degenerate >> l & 1)) {
            ++s.num_degenerate;
            continue;
          }
          if (!(c.radius_ok >> l & 1)) continue;
          ++s.num_after_radius;
          if (!(c.angle_ok >> l & 1)) continue;
          ++s.num_after_angle;
          candidates_.push_back(Vec3(c.px[l], c.py[l], c.pz[l]) + Vec3(c.rx[l], c.ry[l], c.rz[l]));
          candidate_radius_.push_back(std::sqrt(c.r2[l]));
          candidate_min_cos_.push_back(c.min_cos[l]);
        }
      }
    }
#endif
    for (; k < tets.size(); ++k) {
      const auto& t = tets[k];
      const Vec3 q[4] = {surface_points[t[0]], surface_points[t[1]], surface_points[t[2]],
                         surface_points[t[3]]};
      AddCandidate(q, r2_min, cos_min, &s);
    }
  } else {
    // Our own spatial sort into a reused buffer, then hinted insertion (what
    // CGAL's range insert does, minus its per-call copy).
    CgalDelaunay& dt = delaunay_->dt;
    dt.clear();
    auto& pts = delaunay_->points;
    pts.clear();
    for (const Vec3& p : surface_points) pts.emplace_back(p.x(), p.y(), p.z());
    CGAL::spatial_sort(pts.begin(), pts.end(), K());
    CgalDelaunay::Vertex_handle hint;
    for (const K::Point_3& p : pts) hint = dt.insert(p, hint);
    t1 = Clock::now();
    s.num_delaunay_vertices = static_cast<int>(dt.number_of_vertices());
    dimension = dt.dimension();
    if (dimension == 3) {
      for (auto c : dt.finite_cell_handles()) {
        const Vec3 q[4] = {ToVec3(c->vertex(0)->point()), ToVec3(c->vertex(1)->point()),
                           ToVec3(c->vertex(2)->point()), ToVec3(c->vertex(3)->point())};
        AddCandidate(q, r2_min, cos_min, &s);
      }
    }
  }
  s.delaunay_s = Seconds(t0, t1);
  if (dimension < 3) {
    s.status = MedialStatus::kTooFewSurfacePoints;
    s.message = "the " + std::to_string(s.num_surface_points) +
                " surface points span no volume (fewer than 4, or coplanar)";
    s.total_s = s.delaunay_s;
    return s;
  }
  const auto t2 = Clock::now();
  s.centres_s = Seconds(t1, t2);
  s.total_s = Seconds(t0, t2);
  return s;
}

void MedialAxisExtractor::Keep(const InsideTest& inside, MedialSummary* summary,
                               MedialPoints* out) {
  MedialSummary& s = *summary;
  const auto t2 = Clock::now();
  candidate_inside_.resize(candidates_.size());
  inside.Classify(candidates_, candidate_inside_);
  for (size_t i = 0; i < candidates_.size(); ++i) {
    if (!candidate_inside_[i]) continue;
    out->points.push_back(candidates_[i]);
    out->radius_m.push_back(candidate_radius_[i]);
    out->bisector_angle_rad.push_back(std::acos(std::clamp(candidate_min_cos_[i], -1.0, 1.0)));
  }
  const auto t3 = Clock::now();
  s.inside_s = Seconds(t2, t3);
  s.total_s += s.inside_s;
  s.num_kept = static_cast<int>(out->size());
  s.status = s.num_kept > 0 ? MedialStatus::kOk : MedialStatus::kNoPointsKept;
  // Short literals only (small-string storage): the warm path allocates nothing.
  s.message = s.num_kept > 0 ? "ok" : "all pruned";
}

MedialSummary ExtractMedialPoints(const HullMesh& hull, const MedialOptions& options,
                                  MedialPoints* out) {
  MedialAxisExtractor extractor(options);
  return extractor.Extract(hull, out);
}

int DelaunayTetrahedronCount(std::span<const Vec3> points) {
  std::vector<K::Point_3> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  CgalDelaunay dt(pts.begin(), pts.end());
  return static_cast<int>(dt.number_of_finite_cells());
}

std::vector<std::array<int, 4>> CgalDelaunayTetrahedra(std::span<const Vec3> points) {
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb>;
  using Dt = CGAL::Delaunay_triangulation_3<K, Tds>;
  std::vector<std::pair<K::Point_3, int>> pts;
  pts.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    pts.emplace_back(K::Point_3(points[i].x(), points[i].y(), points[i].z()), static_cast<int>(i));
  // Insert one by one in input order, so that a duplicate keeps the index of
  // its first copy.
  Dt dt;
  for (const auto& [p, i] : pts) {
    const size_t before = dt.number_of_vertices();
    const auto v = dt.insert(p);
    if (dt.number_of_vertices() > before) v->info() = i;
  }
  std::vector<std::array<int, 4>> tets;
  if (dt.dimension() < 3) return tets;
  for (auto c : dt.finite_cell_handles())
    tets.push_back(
        {c->vertex(0)->info(), c->vertex(1)->info(), c->vertex(2)->info(), c->vertex(3)->info()});
  return tets;
}

}  // namespace skelcap
