#include "skelcap/medial/surface_sampling.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "skelcap/core/error.h"

namespace skelcap {

void SurfaceSamplingOptions::Check() const {
  SKELCAP_REQUIRE(
      std::isfinite(spacing_m) && (spacing_m == 0.0 || (spacing_m >= 1e-3 && spacing_m <= 1.0)),
      "SurfaceSamplingOptions.spacing_m = " << spacing_m << " must be 0 (off) or in [0.001, 1] m");
  SKELCAP_REQUIRE(std::isfinite(min_separation_m) &&
                      (min_separation_m == 0.0 ||
                       (min_separation_m >= 1e-4 && min_separation_m <= 0.05)),
                  "SurfaceSamplingOptions.min_separation_m = "
                      << min_separation_m << " must be 0 (off) or in [0.0001, 0.05] m");
  SKELCAP_REQUIRE(max_points == 0 || (max_points >= 64 && max_points <= 10000000),
                  "SurfaceSamplingOptions.max_points = " << max_points
                                                         << " must be 0 (off) or in [64, 10^7]");
  SKELCAP_REQUIRE(include_vertices || spacing_m > 0.0,
                  "SurfaceSamplingOptions: include_vertices is false and spacing_m is 0, so no "
                  "surface point would be produced");
}

namespace {

// Even-odd test of a point against a simple polygon.
bool InsidePolygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool inside = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = poly[j];
    const Vec2& b = poly[i];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double SquaredDistanceToPolygonBoundary(const std::vector<Vec2>& poly, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 ab = poly[i] - poly[j];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - poly[j]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (poly[j] + t * ab - p).squaredNorm());
  }
  return best;
}

}  // namespace

SurfaceSamplingSummary SurfaceSampler::Sample(const HullMesh& mesh,
                                              const SurfaceSamplingOptions& options,
                                              std::vector<Vec3>* points) {
  options.Check();
  SKELCAP_CHECK(points != nullptr);
  SurfaceSamplingSummary summary;
  points->clear();
  if (options.include_vertices)
    points->insert(points->end(), mesh.vertices.begin(), mesh.vertices.end());
  double h = options.spacing_m;
  double area = 0.0;
  if (options.max_points > 0 && h > 0.0) {
    area = mesh.Area();
    // The count the resampling would give, roughly (a grid node per h^2 of
    // face): only a hull well over the budget is resampled coarser, so one
    // within it keeps exactly its unbudgeted points.
    const double budget_h = 0.7 * std::sqrt(area / options.max_points);
    if (static_cast<double>(points->size()) + area / (h * h) > options.max_points && budget_h > h)
      h = budget_h;
  }
  summary.spacing_m = h;
  if (h > 0.0) Resample(mesh, h, points);
  if (options.min_separation_m > 0.0) Thin(options.min_separation_m, points);
  summary.candidates = static_cast<int>(points->size());
  if (options.max_points > 0 && points->size() > static_cast<size_t>(options.max_points)) {
    if (area == 0.0) area = mesh.Area();
    ApplyBudget(area, options.max_points, points, &summary);
  }
  summary.points = static_cast<int>(points->size());
  return summary;
}

void SurfaceSampler::ApplyBudget(double area_m2, int max_points, std::vector<Vec3>* points,
                                 SurfaceSamplingSummary* summary) {
  summary->budget_applied = true;
  const double budget = static_cast<double>(max_points);
  candidates_.assign(points->begin(), points->end());
  best_.clear();
  // Random sequential packing of disks of diameter d on a surface of area A
  // keeps ~0.7 A / d^2 of them; the greedy thinning in output order is close.
  double d = std::sqrt(0.7 * std::max(area_m2, 1e-12) / budget);
  double last_d = d;
  constexpr int kMaxThinnings = 4;
  for (int pass = 0; pass < kMaxThinnings; ++pass) {
    points->assign(candidates_.begin(), candidates_.end());
    Thin(d, points);
    last_d = d;
    ++summary->thinnings;
    const double kept = static_cast<double>(points->size());
    if (kept <= budget) {
      if (points->size() > best_.size()) {
        best_.swap(*points);
        summary->separation_m = d;
      }
      if (kept >= 0.9 * budget) break;
      d *= std::sqrt(std::max(kept, 1.0) / budget);  // too few: a smaller separation
    } else {
      d *= 1.02 * std::sqrt(kept / budget);  // too many: a larger one
    }
  }
  if (!best_.empty()) {
    points->swap(best_);
    return;
  }
  // No pass met the budget (the last one was the largest separation, so the
  // smallest count): an even share of its points, which come in spatially
  // coherent runs (mesh order, then faces), so every region keeps its share.
  summary->separation_m = last_d;
  summary->strided = true;
  const size_t n = points->size();
  for (int k = 0; k < max_points; ++k)
    (*points)[k] = (*points)[static_cast<size_t>(static_cast<double>(k) * n / budget)];
  points->resize(max_points);
}

void SurfaceSampler::Resample(const HullMesh& mesh, double h, std::vector<Vec3>* points) {

  // Edges: each undirected edge of a closed oriented mesh appears once in each
  // direction, so sampling only a < b visits it once. (An open boundary edge
  // traversed b -> a only is skipped; hull meshes are closed.)
  for (const auto& face : mesh.faces) {
    const size_t n = face.size();
    for (size_t i = 0; i < n; ++i) {
      const int a = face[i];
      const int b = face[(i + 1) % n];
      if (a >= b) continue;
      const Vec3& pa = mesh.vertices[a];
      const Vec3& pb = mesh.vertices[b];
      const int steps = static_cast<int>(std::ceil((pb - pa).norm() / h));
      for (int k = 1; k < steps; ++k) points->push_back(pa + (pb - pa) * (double(k) / steps));
    }
  }

  // Interiors: a square grid in the face plane, aligned with the longest edge
  // so that strip-like cone faces are covered with few rejected nodes.
  const double min_d2 = 0.25 * h * h;
  for (const auto& face : mesh.faces) {
    const size_t n = face.size();
    if (n < 3) continue;
    Vec3 normal = Vec3::Zero();  // Newell's method: robust for any planar polygon
    int longest = 0;
    double longest2 = -1.0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3& p = mesh.vertices[face[i]];
      const Vec3& q = mesh.vertices[face[(i + 1) % n]];
      normal += p.cross(q);
      const double l2 = (q - p).squaredNorm();
      if (l2 > longest2) {
        longest2 = l2;
        longest = static_cast<int>(i);
      }
    }
    const double twice_area = normal.norm();
    if (twice_area <= 0.0 || longest2 <= 0.0) continue;
    // Faces smaller than one grid cell get no interior node at h/2 from the
    // boundary anyway.
    if (0.5 * twice_area < min_d2) continue;
    normal /= twice_area;
    const Vec3& origin = mesh.vertices[face[longest]];
    const Vec3 e1 = (mesh.vertices[face[(longest + 1) % n]] - origin).normalized();
    const Vec3 e2 = normal.cross(e1);
    face_2d_.resize(n);
    Vec2 lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
    Vec2 hi = -lo;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 d = mesh.vertices[face[i]] - origin;
      face_2d_[i] = Vec2(d.dot(e1), d.dot(e2));
      lo = lo.cwiseMin(face_2d_[i]);
      hi = hi.cwiseMax(face_2d_[i]);
    }
    // Grid nodes centred on the bounding box.
    const Vec2 centre = 0.5 * (lo + hi);
    const int ku = static_cast<int>(std::floor(0.5 * (hi.x() - lo.x()) / h));
    const int kv = static_cast<int>(std::floor(0.5 * (hi.y() - lo.y()) / h));
    for (int j = -kv; j <= kv; ++j) {
      for (int i = -ku; i <= ku; ++i) {
        const Vec2 q = centre + Vec2(i * h, j * h);
        if (!InsidePolygon(face_2d_, q)) continue;
        if (SquaredDistanceToPolygonBoundary(face_2d_, q) < min_d2) continue;
        points->push_back(origin + q.x() * e1 + q.y() * e2);
      }
    }
  }
}

void SurfaceSampler::Thin(double min_separation_m, std::vector<Vec3>* points) {
  std::vector<Vec3>& pts = *points;
  const size_t n = pts.size();
  if (n == 0) return;
  // Grid cells of side 2 min_separation_m: a point closer than
  // min_separation_m to p lies in p's cell or, per axis, in the neighbour on
  // the side of the half of the cell p lies in: 8 cells. Cell coordinates
  // are relative to the first point and clamped to 21 bits each (beyond
  // +-10^6 cells, >= 200 m at the smallest separation, a clamped cell only
  // costs extra distance checks, never a wrong answer).
  const double inv = 0.5 / min_separation_m;
  const Vec3 origin = pts[0];
  constexpr int64_t kHalf = int64_t{1} << 20;
  const size_t table = std::bit_ceil(2 * n);
  const uint64_t mask = table - 1;
  constexpr uint64_t kEmpty = ~uint64_t{0};
  cell_key_.assign(table, kEmpty);
  cell_head_.resize(table);
  next_in_cell_.resize(n);
  auto slot_of = [&](uint64_t key) {
    uint64_t s = ((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
    while (cell_key_[s] != kEmpty && cell_key_[s] != key) s = (s + 1) & mask;
    return s;
  };
  const double min2 = min_separation_m * min_separation_m;
  size_t kept = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 p = pts[i];
    uint64_t cell[3], side[3];
    for (int k = 0; k < 3; ++k) {
      const double u = (p[k] - origin[k]) * inv;
      const double f = std::floor(u);
      const int64_t c = std::clamp(static_cast<int64_t>(f), -kHalf + 1, kHalf - 2);
      cell[k] = static_cast<uint64_t>(c + kHalf);
      side[k] = u - f < 0.5 ? cell[k] - 1 : cell[k] + 1;
    }
    auto key_of = [](uint64_t x, uint64_t y, uint64_t z) { return (x << 42) | (y << 21) | z; };
    bool near = false;
    for (int m = 0; m < 8 && !near; ++m) {
      const uint64_t s = slot_of(key_of(m & 1 ? side[0] : cell[0], m & 2 ? side[1] : cell[1],
                                        m & 4 ? side[2] : cell[2]));
      if (cell_key_[s] == kEmpty) continue;
      for (int j = cell_head_[s]; j >= 0; j = next_in_cell_[j])
        if ((pts[j] - p).squaredNorm() < min2) {
          near = true;
          break;
        }
    }
    if (near) continue;
    const uint64_t key = key_of(cell[0], cell[1], cell[2]);
    const uint64_t s = slot_of(key);
    if (cell_key_[s] == kEmpty) {
      cell_key_[s] = key;
      cell_head_[s] = -1;
    }
    pts[kept] = p;
    next_in_cell_[kept] = cell_head_[s];
    cell_head_[s] = static_cast<int>(kept);
    ++kept;
  }
  pts.resize(kept);
}

}  // namespace skelcap
