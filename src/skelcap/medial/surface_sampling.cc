#include "skelcap/medial/surface_sampling.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "skelcap/core/buckets.h"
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
  SKELCAP_REQUIRE(std::isfinite(thickness_cap_m) &&
                      (thickness_cap_m == 0.0 ||
                       (thickness_cap_m >= 0.01 && thickness_cap_m <= 1.0)),
                  "SurfaceSamplingOptions.thickness_cap_m = "
                      << thickness_cap_m << " must be 0 (off) or in [0.01, 1] m");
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
  const bool by_thickness = options.max_points > 0 && options.thickness_cap_m > 0.0;
  const double area = options.max_points > 0 ? mesh.Area() : 0.0;
  if (by_thickness && EstimatedCount(mesh, options, area) > options.max_points) {
    SampleByThickness(mesh, options, points, &summary);
  } else {
    SampleUniform(mesh, options, area, /*apply_budget=*/!by_thickness, points, &summary);
    // Within the budget by the estimate but not by the count: sampled again.
    if (by_thickness && points->size() > static_cast<size_t>(options.max_points)) {
      summary = SurfaceSamplingSummary();
      SampleByThickness(mesh, options, points, &summary);
    }
  }
  summary.points = static_cast<int>(points->size());
  return summary;
}

double SurfaceSampler::EstimatedCount(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                                      double area_m2) {
  // A grid node per h^2 of face (edges included, roughly).
  const double h = options.spacing_m;
  return (options.include_vertices ? static_cast<double>(mesh.vertices.size()) : 0.0) +
         (h > 0.0 ? area_m2 / (h * h) : 0.0);
}

void SurfaceSampler::SampleUniform(const HullMesh& mesh, const SurfaceSamplingOptions& options,
                                   double area_m2, bool apply_budget, std::vector<Vec3>* points,
                                   SurfaceSamplingSummary* summary) {
  points->clear();
  if (options.include_vertices)
    points->insert(points->end(), mesh.vertices.begin(), mesh.vertices.end());
  double h = options.spacing_m;
  if (apply_budget && options.max_points > 0 && h > 0.0) {
    // Only a hull well over the budget is resampled coarser, so one within it
    // keeps exactly its unbudgeted points.
    const double budget_h = 0.7 * std::sqrt(area_m2 / options.max_points);
    if (EstimatedCount(mesh, options, area_m2) > options.max_points && budget_h > h) h = budget_h;
  }
  summary->spacing_m = h;
  if (h > 0.0) Resample(mesh, h, points);
  if (options.min_separation_m > 0.0) Thin(options.min_separation_m, points);
  summary->candidates = static_cast<int>(points->size());
  if (apply_budget && options.max_points > 0 &&
      points->size() > static_cast<size_t>(options.max_points))
    ApplyBudget(area_m2, options.max_points, points, summary);
}

void SurfaceSampler::SampleByThickness(const HullMesh& mesh,
                                       const SurfaceSamplingOptions& options,
                                       std::vector<Vec3>* points, SurfaceSamplingSummary* summary) {
  summary->budget_applied = true;  // entered only for a hull over the budget
  const double budget = static_cast<double>(options.max_points);
  const double cap_m = options.thickness_cap_m;
  // A sheet thinner than twice the medial stage's default min_radius_m (2 cm)
  // has no Voronoi centre the stage keeps: sampled as coarsely as a part at
  // the cap.
  constexpr double sheet_m = 0.04;
  thickness_.Compute(mesh, cap_m, &face_thickness_);
  // Thickness levels: half octaves below the cap, level 0 = the cap (or no
  // surface within it); a face's level is that of its thickness, a vertex's
  // the thinnest of its faces', an edge sample's the thicker end's.
  constexpr int kLevels = 12;
  auto level_of = [&](double t) {
    if (!(t < cap_m) || t < sheet_m) return 0;
    const int l = static_cast<int>(std::floor(2.0 * std::log2(cap_m / std::max(t, 1e-4))));
    return std::clamp(l, 0, kLevels - 1);
  };
  const size_t nf = mesh.faces.size();
  face_level_.assign(nf, 0);
  vertex_level_.assign(mesh.vertices.size(), 0);
  double level_area[kLevels] = {};
  for (size_t f = 0; f < nf; ++f) {
    const int l = level_of(face_thickness_[f]);
    face_level_[f] = static_cast<uint8_t>(l);
    if (l > 0) ++summary->graded_faces;
    level_area[l] += thickness_.face_area_m2(f);
    for (int v : mesh.faces[f]) vertex_level_[v] = std::max<uint8_t>(vertex_level_[v], face_level_[f]);
  }
  const double h = options.spacing_m;
  summary->spacing_m = h;
  points->clear();
  point_level_.clear();
  if (options.include_vertices) {
    points->insert(points->end(), mesh.vertices.begin(), mesh.vertices.end());
    point_level_.insert(point_level_.end(), vertex_level_.begin(), vertex_level_.end());
  }
  if (h > 0.0) Resample(mesh, h, points, &face_level_, &point_level_);
  if (options.min_separation_m > 0.0) Thin(options.min_separation_m, points, &point_level_);
  summary->candidates = static_cast<int>(points->size());
  if (points->size() <= static_cast<size_t>(options.max_points)) return;
  // The points by level, in order.
  level_points_.resize(kLevels);
  for (auto& v : level_points_) v.clear();
  for (size_t i = 0; i < points->size(); ++i) level_points_[point_level_[i]].push_back((*points)[i]);
  // Separation c * t at level thickness t = cap 2^(-l/2); c from the packing
  // estimate sum 0.7 A_l / (c t_l)^2 = budget, then corrected as ApplyBudget.
  // The separation grows as the square root of the thickness: proportional
  // (alpha 1) starved the limbs on the walk (frame 100: 750 medial points for
  // 952 with the uniform budget), 0.5 kept them (1009).
  constexpr double alpha = 0.5;
  auto level_t = [&](int l) { return cap_m * std::pow(2.0, -0.5 * alpha * (l + 0.5 * (l > 0))); };
  double sum = 0.0;
  for (int l = 0; l < kLevels; ++l) sum += 0.7 * level_area[l] / (level_t(l) * level_t(l));
  double c = std::sqrt(std::max(sum, 1e-12) / budget);
  best_.clear();
  constexpr int kMaxThinnings = 5;
  for (int pass = 0; pass < kMaxThinnings; ++pass) {
    candidates_.clear();
    for (int l = 0; l < kLevels; ++l) {
      thick_points_.assign(level_points_[l].begin(), level_points_[l].end());
      const double d = c * level_t(l);
      if (d >= 1e-5 && !thick_points_.empty()) Thin(d, &thick_points_);
      candidates_.insert(candidates_.end(), thick_points_.begin(), thick_points_.end());
    }
    ++summary->thinnings;
    const double kept = static_cast<double>(candidates_.size());
    if (kept <= budget) {
      if (candidates_.size() > best_.size()) {
        best_.swap(candidates_);
        summary->separation_m = c * level_t(0);
        summary->separation_scale = c;
      }
      if (kept >= 0.9 * budget) break;
      c *= std::sqrt(std::max(kept, 1.0) / budget);
    } else {
      c *= 1.02 * std::sqrt(kept / budget);
    }
  }
  if (best_.empty()) {  // the last pass kept the fewest: an even share of it
    summary->strided = true;
    best_.clear();
    const size_t n = candidates_.size();
    for (int k = 0; k < options.max_points; ++k)
      best_.push_back(candidates_[static_cast<size_t>(static_cast<double>(k) * n / budget)]);
  }
  points->swap(best_);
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

void SurfaceSampler::Resample(const HullMesh& mesh, double h, std::vector<Vec3>* points,
                              const std::vector<uint8_t>* face_level,
                              std::vector<uint8_t>* point_level) {
  const bool by_face = face_level != nullptr;
  SKELCAP_CHECK(!by_face || (point_level != nullptr && face_level->size() == mesh.faces.size()));

  // Edges: each undirected edge of a closed oriented mesh appears once in each
  // direction, so sampling only a < b visits it once. (An open boundary edge
  // traversed b -> a only is skipped; hull meshes are closed.)
  // With levels: an edge sample takes the lower (thicker) of its ends'
  // levels.
  for (const auto& face : mesh.faces) {
    const size_t n = face.size();
    for (size_t i = 0; i < n; ++i) {
      const int a = face[i];
      const int b = face[(i + 1) % n];
      if (a >= b) continue;
      const uint8_t level = by_face ? std::min(vertex_level_[a], vertex_level_[b]) : 0;
      const Vec3& pa = mesh.vertices[a];
      const Vec3& pb = mesh.vertices[b];
      const int steps = static_cast<int>(std::ceil((pb - pa).norm() / h));
      for (int k = 1; k < steps; ++k) points->push_back(pa + (pb - pa) * (double(k) / steps));
      if (by_face && steps > 1) point_level->insert(point_level->end(), steps - 1, level);
    }
  }

  const double min_d2 = 0.25 * h * h;
  // Interiors: a square grid in the face plane, aligned with the longest edge
  // so that strip-like cone faces are covered with few rejected nodes.
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    const size_t n = face.size();
    if (n < 3) continue;
    const uint8_t level = by_face ? (*face_level)[f] : 0;
    Vec3 normal = NewellVector(mesh.vertices, face);  // robust for any planar polygon
    int longest = 0;
    double longest2 = -1.0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3& p = mesh.vertices[face[i]];
      const Vec3& q = mesh.vertices[face[(i + 1) % n]];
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
        if (by_face) point_level->push_back(level);
      }
    }
  }
}

void SurfaceSampler::Thin(double min_separation_m, std::vector<Vec3>* points,
                          std::vector<uint8_t>* flags) {
  std::vector<Vec3>& pts = *points;
  const size_t n = pts.size();
  SKELCAP_CHECK(flags == nullptr || flags->size() == n);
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
    if (flags != nullptr) (*flags)[kept] = (*flags)[i];
    next_in_cell_[kept] = cell_head_[s];
    cell_head_[s] = static_cast<int>(kept);
    ++kept;
  }
  pts.resize(kept);
  if (flags != nullptr) flags->resize(kept);
}

}  // namespace skelcap

namespace skelcap {

namespace {

// Even-odd test of a point in a face's plane, in the two coordinates other
// than drop_axis.
bool InsideFace(const HullMesh& mesh, const std::vector<int>& face, int drop_axis, const Vec3& x) {
  const int iu = (drop_axis + 1) % 3;
  const int iv = (drop_axis + 2) % 3;
  const double pu = x[iu], pv = x[iv];
  bool inside = false;
  const size_t n = face.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec3& a = mesh.vertices[face[j]];
    const Vec3& b = mesh.vertices[face[i]];
    if ((a[iv] > pv) != (b[iv] > pv)) {
      const double u = a[iu] + (pv - a[iv]) * (b[iu] - a[iu]) / (b[iv] - a[iv]);
      if (pu < u) inside = !inside;
    }
  }
  return inside;
}

}  // namespace

void FaceThickness::Compute(const HullMesh& mesh, double max_m, std::vector<double>* thickness_m) {
  SKELCAP_CHECK(thickness_m != nullptr && max_m > 0.0 && std::isfinite(max_m));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const size_t nf = mesh.faces.size();
  thickness_m->assign(nf, kInf);
  if (nf == 0 || mesh.vertices.empty()) return;
  Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
  for (const Vec3& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  planes_.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    const auto& face = mesh.faces[f];
    FacePlane& pl = planes_[f];
    pl.drop_axis = -1;
    pl.area = 0.0;
    if (face.size() < 3) continue;
    const Vec3 normal = NewellVector(mesh.vertices, face);
    Vec3 sum = Vec3::Zero();
    for (const int v : face) sum += mesh.vertices[v];
    const double len = normal.norm();
    pl.area = 0.5 * len;
    if (!(len > 0.0)) continue;
    pl.normal = normal / len;
    pl.centroid = sum / static_cast<double>(face.size());
    pl.normal.cwiseAbs().maxCoeff(&pl.drop_axis);
  }

  // The grid: cells of max_m / 4 (a ray of max_m crosses ~12 of them), at
  // most 2^21 cells.
  const Vec3 extent = hi - lo;
  double g = 0.25 * max_m;
  int dims[3];
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      dims[k] = static_cast<int>(std::floor(extent[k] / g)) + 1;
      cells *= dims[k];
    }
    if (cells <= double(1 << 21)) break;
    g *= 1.25;
  }
  const int ncells = dims[0] * dims[1] * dims[2];
  auto cell_of = [&](int i, int j, int k) { return (k * dims[1] + j) * dims[0] + i; };
  auto index_of = [&](double x, int axis) {
    return std::clamp(static_cast<int>(std::floor((x - lo[axis]) / g)), 0, dims[axis] - 1);
  };
  // A face goes into the cells of its bounding box that its plane crosses.
  pairs_.clear();
  for (size_t f = 0; f < nf; ++f) {
    const FacePlane& pl = planes_[f];
    if (pl.drop_axis < 0) continue;
    Vec3 flo = Vec3::Constant(kInf), fhi = Vec3::Constant(-kInf);
    for (int v : mesh.faces[f]) {
      flo = flo.cwiseMin(mesh.vertices[v]);
      fhi = fhi.cwiseMax(mesh.vertices[v]);
    }
    int a[3], b[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = index_of(flo[k], k);
      b[k] = index_of(fhi[k], k);
    }
    const double reach = 0.5 * g * pl.normal.cwiseAbs().sum() * (1.0 + 1e-9) + 1e-12;
    const double offset = pl.normal.dot(pl.centroid);
    for (int k = a[2]; k <= b[2]; ++k)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int i = a[0]; i <= b[0]; ++i) {
          const Vec3 centre = lo + g * Vec3(i + 0.5, j + 0.5, k + 0.5);
          if (std::abs(pl.normal.dot(centre) - offset) <= reach)
            pairs_.emplace_back(cell_of(i, j, k), static_cast<int>(f));
        }
  }
  FillBuckets(
      ncells,
      [&](auto&& put) {
        for (const auto& [c, f] : pairs_) put(c, f);
      },
      &cell_start_, &cell_faces_, &stamp_);  // stamp_: the fill cursors first

  // One ray per face, cell by cell (Amanatides-Woo), stopping at the first
  // hit nearer than the next cell boundary.
  stamp_.assign(nf, -1);
  constexpr double kMinT = 1e-6;  // a hit nearer than 1 micron is the face's own edge
  for (size_t f = 0; f < nf; ++f) {
    const FacePlane& pl = planes_[f];
    if (pl.drop_axis < 0) continue;
    const Vec3 o = pl.centroid;
    const Vec3 d = -pl.normal;
    int idx[3], step[3];
    double t_max[3], t_delta[3];
    for (int k = 0; k < 3; ++k) {
      idx[k] = index_of(o[k], k);
      if (d[k] > 0.0) {
        step[k] = 1;
        t_max[k] = (lo[k] + (idx[k] + 1) * g - o[k]) / d[k];
        t_delta[k] = g / d[k];
      } else if (d[k] < 0.0) {
        step[k] = -1;
        t_max[k] = (lo[k] + idx[k] * g - o[k]) / d[k];
        t_delta[k] = -g / d[k];
      } else {
        step[k] = 0;
        t_max[k] = kInf;
        t_delta[k] = kInf;
      }
    }
    double best = kInf;
    for (;;) {
      const int c = cell_of(idx[0], idx[1], idx[2]);
      for (int s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
        const int other = cell_faces_[s];
        if (other == static_cast<int>(f) || stamp_[other] == static_cast<int>(f)) continue;
        stamp_[other] = static_cast<int>(f);
        const FacePlane& q = planes_[other];
        const double denom = q.normal.dot(d);
        if (std::abs(denom) < 1e-12) continue;
        const double t = q.normal.dot(q.centroid - o) / denom;
        if (!(t > kMinT && t < best && t <= max_m)) continue;
        if (InsideFace(mesh, mesh.faces[other], q.drop_axis, o + t * d)) best = t;
      }
      const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2)
                                           : (t_max[1] < t_max[2] ? 1 : 2);
      const double exit_t = t_max[axis];
      if (best <= exit_t || exit_t > max_m) break;
      idx[axis] += step[axis];
      if (idx[axis] < 0 || idx[axis] >= dims[axis]) break;
      t_max[axis] += t_delta[axis];
    }
    (*thickness_m)[f] = best;
  }
}

}  // namespace skelcap
