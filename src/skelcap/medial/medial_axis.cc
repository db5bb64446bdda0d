#include "skelcap/medial/medial_axis.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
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
  std::snprintf(buf, sizeof(buf),
                "medial %s: %d surface pts, %d tets (%d flat), %d after rho, %d after theta, "
                "%d kept; %.2f ms (sample %.2f, inside build %.2f, delaunay %.2f, centres %.2f, "
                "inside %.2f)",
                MedialStatusName(status), num_surface_points, num_tetrahedra, num_degenerate,
                num_after_radius, num_after_angle, num_kept, 1e3 * total_s, 1e3 * sampling_s,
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
         delaunay_->points.capacity() * sizeof(K::Point_3);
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

MedialSummary MedialAxisExtractor::Extract(std::span<const Vec3> surface_points,
                                           const InsideTest& inside, MedialPoints* out) {
  SKELCAP_CHECK(out != nullptr);
  out->clear();
  MedialSummary s;
  s.num_surface_points = static_cast<int>(surface_points.size());
  const auto t0 = Clock::now();

  // Triangulation: our own spatial sort into a reused buffer, then hinted
  // insertion (what CGAL's range insert does, minus its per-call copy).
  CgalDelaunay& dt = delaunay_->dt;
  dt.clear();
  auto& pts = delaunay_->points;
  pts.clear();
  for (const Vec3& p : surface_points) {
    SKELCAP_REQUIRE(p.allFinite(),
                    "medial: surface point " << (&p - surface_points.data()) << " is not finite");
    pts.emplace_back(p.x(), p.y(), p.z());
  }
  CGAL::spatial_sort(pts.begin(), pts.end(), K());
  CgalDelaunay::Vertex_handle hint;
  for (const K::Point_3& p : pts) hint = dt.insert(p, hint);
  const auto t1 = Clock::now();
  s.delaunay_s = Seconds(t0, t1);
  s.num_delaunay_vertices = static_cast<int>(dt.number_of_vertices());
  if (dt.dimension() < 3) {
    s.status = MedialStatus::kTooFewSurfacePoints;
    s.message = "the " + std::to_string(s.num_surface_points) +
                " surface points span no volume (fewer than 4, or coplanar)";
    s.total_s = s.delaunay_s;
    return s;
  }

  // Voronoi centres. rho^2 > r_min^2 and, with unit vectors u_i = (P_i - C) /
  // rho, theta > theta_min <=> min_{i<j} u_i . u_j < cos(theta_min): no sqrt
  // or acos for the tetrahedra that are pruned.
  const double r2_min = options_.min_radius_m * options_.min_radius_m;
  const double cos_min = std::cos(options_.min_bisector_angle_rad);
  const double flat = options_.degenerate_volume_ratio;
  candidates_.clear();
  candidate_radius_.clear();
  candidate_min_cos_.clear();
  for (auto c : dt.finite_cell_handles()) {
    ++s.num_tetrahedra;
    const Vec3 p0 = ToVec3(c->vertex(0)->point());
    const Vec3 b = ToVec3(c->vertex(1)->point()) - p0;
    const Vec3 cc = ToVec3(c->vertex(2)->point()) - p0;
    const Vec3 d = ToVec3(c->vertex(3)->point()) - p0;
    const Vec3 cxd = cc.cross(d);
    const double det = b.dot(cxd);
    const double scale = std::sqrt(b.squaredNorm() * cc.squaredNorm() * d.squaredNorm());
    if (!(std::abs(det) > flat * scale)) {
      ++s.num_degenerate;
      continue;
    }
    const Vec3 rel =
        (b.squaredNorm() * cxd + cc.squaredNorm() * d.cross(b) + d.squaredNorm() * b.cross(cc)) /
        (2.0 * det);
    const double r2 = rel.squaredNorm();
    if (!(r2 > r2_min)) continue;
    ++s.num_after_radius;
    // Vectors from C to the four vertices.
    const Vec3 v[4] = {-rel, b - rel, cc - rel, d - rel};
    double min_dot = v[0].dot(v[1]);
    min_dot = std::min(
        {min_dot, v[0].dot(v[2]), v[0].dot(v[3]), v[1].dot(v[2]), v[1].dot(v[3]), v[2].dot(v[3])});
    const double min_cos = min_dot / r2;
    if (!(min_cos < cos_min)) continue;
    ++s.num_after_angle;
    candidates_.push_back(p0 + rel);
    candidate_radius_.push_back(std::sqrt(r2));
    candidate_min_cos_.push_back(min_cos);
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

}  // namespace skelcap
