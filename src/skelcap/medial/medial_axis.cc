#include "skelcap/medial/medial_axis.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skelcap/core/error.h"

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
  return buf;
}

struct MedialAxisExtractor::Delaunay {
  CgalDelaunay dt;
  std::vector<K::Point_3> points;
};

MedialAxisExtractor::MedialAxisExtractor(const MedialOptions& options)
    : options_(options), delaunay_(std::make_unique<Delaunay>()) {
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
  const auto t0 = Clock::now();
  sampler_.Sample(hull, options_.sampling, &surface_points_);
  const auto t1 = Clock::now();
  mesh_inside_.Build(hull);
  const auto t2 = Clock::now();
  MedialSummary summary = Extract(surface_points_, mesh_inside_, out);
  summary.sampling_s = Seconds(t0, t1);
  summary.inside_build_s = Seconds(t1, t2);
  summary.total_s += summary.sampling_s + summary.inside_build_s;
  return summary;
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
  const Vec3 b = q[1] - p0;
  const Vec3 cc = q[2] - p0;
  const Vec3 d = q[3] - p0;
  const Vec3 cxd = cc.cross(d);
  const double det = b.dot(cxd);
  const double scale = std::sqrt(b.squaredNorm() * cc.squaredNorm() * d.squaredNorm());
  if (!(std::abs(det) > options_.degenerate_volume_ratio * scale)) {
    ++s->num_degenerate;
    return;
  }
  // rho^2 > r_min^2 and, with unit vectors u_i = (P_i - C) / rho, theta >
  // theta_min <=> min_{i<j} u_i . u_j < cos(theta_min): no sqrt or acos for
  // the tetrahedra that are pruned.
  const Vec3 rel =
      (b.squaredNorm() * cxd + cc.squaredNorm() * d.cross(b) + d.squaredNorm() * b.cross(cc)) /
      (2.0 * det);
  const double r2 = rel.squaredNorm();
  if (!(r2 > r2_min)) return;
  ++s->num_after_radius;
  // Vectors from C to the four vertices.
  const Vec3 v[4] = {-rel, b - rel, cc - rel, d - rel};
  const double min_dot = std::min({v[0].dot(v[1]), v[0].dot(v[2]), v[0].dot(v[3]), v[1].dot(v[2]),
                                   v[1].dot(v[3]), v[2].dot(v[3])});
  const double min_cos = min_dot / r2;
  if (!(min_cos < cos_min)) return;
  ++s->num_after_angle;
  candidates_.push_back(p0 + rel);
  candidate_radius_.push_back(std::sqrt(r2));
  candidate_min_cos_.push_back(min_cos);
}

MedialSummary MedialAxisExtractor::Extract(std::span<const Vec3> surface_points,
                                           const InsideTest& inside, MedialPoints* out) {
  SKELCAP_CHECK(out != nullptr);
  out->clear();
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
    for (const auto& t : own_delaunay_.tetrahedra()) {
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
  s.total_s = Seconds(t0, t3);
  s.num_kept = static_cast<int>(out->size());
  s.status = s.num_kept > 0 ? MedialStatus::kOk : MedialStatus::kNoPointsKept;
  // Short literals only (small-string storage): the warm path allocates nothing.
  s.message = s.num_kept > 0 ? "ok" : "all pruned";
  return s;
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
