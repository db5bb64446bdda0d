#include "skelcap/hull/visual_hull.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numeric>
#include <unordered_map>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include "skelcap/core/error.h"

namespace skelcap {

const char* HullStatusName(HullStatus s) {
  switch (s) {
    case HullStatus::kNotRun: return "not_run";
    case HullStatus::kOk: return "ok";
    case HullStatus::kSplit: return "split";
    case HullStatus::kEmpty: return "empty";
    case HullStatus::kFailed: return "failed";
  }
  return "?";
}

void HullOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(near_plane_m) && near_plane_m > 0 && near_plane_m <= 1e3,
                  "HullOptions.near_plane_m = " << near_plane_m << " must be in (0, 1e3]");
  SKELCAP_REQUIRE(contour_epsilon_px >= 0 && contour_epsilon_px < 1,
                  "HullOptions.contour_epsilon_px = " << contour_epsilon_px
                                                      << " must be in [0, 1)");
  SKELCAP_REQUIRE(on_edge_tolerance_px >= 0 && on_edge_tolerance_px <= 1e-2,
                  "HullOptions.on_edge_tolerance_px = " << on_edge_tolerance_px
                                                        << " must be in [0, 1e-2]");
  SKELCAP_REQUIRE(merge_tolerance >= 0 && merge_tolerance <= 1e-3,
                  "HullOptions.merge_tolerance = " << merge_tolerance << " must be in [0, 1e-3]");
  SKELCAP_REQUIRE(polar_bins >= 1 && polar_bins <= (1 << 16),
                  "HullOptions.polar_bins = " << polar_bins << " must be in [1, 65536]");
  if (!bounding_box.IsEmpty()) {
    SKELCAP_REQUIRE(bounding_box.min.allFinite() && bounding_box.max.allFinite() &&
                        (bounding_box.max - bounding_box.min).minCoeff() > 0,
                    "HullOptions.bounding_box must be finite with max > min on every axis");
  }
}

std::string HullResult::Report() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "hull: %s, %zu vertices, %zu faces, %d part(s), volume %.6g m^3, %d cone faces, "
                "%d merged, %d coincident; %.3f ms (setup %.3f, faces %.3f, weld %.3f)%s%s",
                HullStatusName(status), mesh.vertices.size(), mesh.faces.size(), num_parts,
                mesh.Volume(), num_cone_faces, num_merged_vertices, num_coincident_pieces,
                time_total_s * 1e3, time_setup_s * 1e3, time_faces_s * 1e3, time_weld_s * 1e3,
                message.empty() ? "" : ": ", message.c_str());
  return buf;
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double Cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

enum class PlaneKind : uint8_t { kCone, kBox, kNear };

// A plane n.X + d = 0 with n the unit outward normal of the solid it bounds.
struct Plane {
  Vec3 n = Vec3::Zero();
  double d = 0;
  PlaneKind kind = PlaneKind::kCone;
  int camera = -1, contour = -1, edge = -1;
  // Cone faces: the neighbouring cone faces of the same contour (the planes of
  // the wedge's side rays at p and q).
  int prev = -1, next = -1;
  Vec3 dir_p = Vec3::Zero(), dir_q = Vec3::Zero();  // cone faces: unit ray directions through p and q
  double Eval(const Vec3& x) const { return n.dot(x) + d; }
};

struct CamData {
  Mat34 P;
  Vec3 centre;
  Vec3 axis;
  std::vector<std::vector<Vec2>> contours;  // cleaned
  std::vector<int> first_plane;             // per contour: plane id of edge 0
  // Labels refer to the caller's Silhouette: contour index and the index of
  // each kept point there.
  std::vector<int> orig_contour;
  std::vector<std::vector<int>> orig_index;
  // Flattened edges for bins: (contour, edge).
  std::vector<std::pair<int, int>> edges;
  // y-slab bins over all edges, for inside tests without an epipole.
  double slab_y0 = 0, slab_h = 1;
  std::vector<std::vector<int>> slabs;
  int near_plane = -1;
};

// Edges of camera k binned by angle around the epipole of camera i, over the
// angular range the silhouette covers seen from the epipole (the whole circle
// when a contour winds around it). CSR layout: bin b holds
// items[start[b] .. start[b+1]).
struct PolarBins {
  bool valid = false;
  Vec2 e;           // epipole (finite)
  double a0 = 0;    // angle of the range start
  double span = 0;  // range width, (0, 2 pi]
  int nbins = 0;
  std::vector<int> start, items;
  // Bin of an absolute angle, or -1 outside the range.
  int Bin(double angle) const {
    double r = angle - a0;
    r -= 2 * M_PI * std::floor(r / (2 * M_PI));
    if (r > span) return -1;
    return std::min(nbins - 1, static_cast<int>(r / span * nbins));
  }
};

double WrapPi(double a) {
  a -= 2 * M_PI * std::floor((a + M_PI) / (2 * M_PI));
  return a;
}

double AngleOf(const Vec2& v) { return std::atan2(v.y(), v.x()); }


// Removes duplicate points, collinear points and zero-width spikes (a point
// within eps of the line through its neighbours); `orig` follows the points
// (their index in the input contour). Returns false when < 3 remain.
bool CleanContour(std::vector<Vec2>* pts, std::vector<int>* orig, double eps) {
  auto& p = *pts;
  auto& o = *orig;
  bool changed = true;
  while (changed && p.size() >= 3) {
    changed = false;
    std::vector<Vec2> out;
    std::vector<int> out_o;
    out.reserve(p.size());
    const size_t n = p.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2& a = out.empty() ? p[n - 1] : out.back();
      const Vec2& b = p[i];
      const Vec2& c = p[(i + 1) % n];
      const double len = (c - a).norm();
      const bool dup = (b - a).norm() <= eps;
      const bool collinear = len > 0 && std::abs(Cross2(b - a, c - a)) / len <= eps;
      if (dup || collinear || len == 0) {
        changed = true;
        continue;
      }
      out.push_back(b);
      out_o.push_back(o[i]);
    }
    p.swap(out);
    o.swap(out_o);
  }
  return p.size() >= 3 && SignedArea(p) != 0.0;
}

// Crack contours may touch at a pixel corner (two contours, or one contour
// passing twice through a corner). Touching cones would make the hull
// non-manifold along the common viewing ray, so every copy of a repeated
// point is moved inwards by kSeparationPx along its angle bisector: the
// silhouettes change by ~1e-7 px^2 and the cones no longer touch.
constexpr double kSeparationPx = 1e-7;
void SeparateTouchingVertices(std::vector<std::vector<Vec2>>* contours, double eps) {
  std::map<std::pair<double, double>, int> count;
  auto key = [eps](const Vec2& p) {
    const double q = std::max(eps, 1e-12);
    return std::make_pair(std::round(p.x() / q), std::round(p.y() / q));
  };
  for (const auto& c : *contours)
    for (const Vec2& p : c) ++count[key(p)];
  for (auto& c : *contours) {
    const size_t n = c.size();
    std::vector<Vec2> moved = c;
    for (size_t i = 0; i < n; ++i) {
      if (count[key(c[i])] < 2) continue;
      const Vec2 a = (c[i] - c[(i + n - 1) % n]).normalized();
      const Vec2 b = (c[(i + 1) % n] - c[i]).normalized();
      // Inside is on the left, (-dy, dx), of every edge.
      Vec2 dir = Vec2(-a.y(), a.x()) + Vec2(-b.y(), b.x());
      if (dir.norm() < 1e-6) dir = Vec2(-a.y(), a.x());
      moved[i] = c[i] + kSeparationPx * dir.normalized();
    }
    c.swap(moved);
  }
}

// A half-plane g.x + h <= 0 in plane coordinates, with the id of its plane.
struct HalfPlane2 {
  Vec2 g;
  double h;
  int plane;
};

// Convex polygon with a plane id per edge (edge k from v[k] to v[k+1]).
struct Poly2 {
  std::vector<Vec2> v;
  std::vector<int> label;
};

void ClipConvex(const HalfPlane2& hp, Poly2* poly) {
  const size_t n = poly->v.size();
  if (n == 0) return;
  Poly2 out;
  out.v.reserve(n + 1);
  out.label.reserve(n + 1);
  for (size_t k = 0; k < n; ++k) {
    const Vec2& a = poly->v[k];
    const Vec2& b = poly->v[(k + 1) % n];
    const double fa = hp.g.dot(a) + hp.h;
    const double fb = hp.g.dot(b) + hp.h;
    if (fa <= 0) {
      out.v.push_back(a);
      out.label.push_back(poly->label[k]);
    }
    if ((fa <= 0) != (fb <= 0)) {
      const double t = fa / (fa - fb);
      out.v.push_back(a + t * (b - a));
      // Entering: the edge from here on is the rest of the old edge; leaving:
      // the new edge lies on the clipping line.
      out.label.push_back(fa <= 0 ? hp.plane : poly->label[k]);
    }
  }
  if (out.v.size() < 3) out.v.clear(), out.label.clear();
  *poly = std::move(out);
}

// A boundary piece on the current plane: a segment of another plane's trace,
// directed so that the solid of that plane is on its left.
struct Piece {
  Vec2 a, b;
  int plane;           // plane id of the piece
  int camera;          // camera of the plane (-1: box), to skip its own test
  int key_a, key_b;    // the third plane at each end
  Vec2 grad;           // outward gradient of the plane's trace in 2D
  std::vector<std::pair<double, int>> splits;  // (t, third plane)
};

uint64_t PackKey(int a, int b, int c) {
  int s[3] = {a, b, c};
  std::sort(s, s + 3);
  return (static_cast<uint64_t>(s[0]) << 42) | (static_cast<uint64_t>(s[1]) << 21) |
         static_cast<uint64_t>(s[2]);
}
void UnpackKey(uint64_t key, int out[3]) {
  out[0] = static_cast<int>(key >> 42);
  out[1] = static_cast<int>((key >> 21) & ((1u << 21) - 1));
  out[2] = static_cast<int>(key & ((1u << 21) - 1));
}

struct FaceEdge {
  uint64_t a, b;  // vertex keys
};
struct PlaneFace {
  int plane;
  Vec3 origin, ax, ay;  // 2D basis
  std::vector<FaceEdge> edges;
  std::vector<std::pair<uint64_t, Vec2>> points;  // 2D positions of keys
};

class Builder {
 public:
  Builder(const std::vector<Camera>& cameras, const std::vector<Silhouette>& sils,
          const HullOptions& opt, HullResult* res)
      : cameras_(cameras), sils_(sils), opt_(opt), res_(res) {}

  void Run();

 private:
  bool Setup();
  bool ComputeBox();
  void BuildPlaneFace(int pid, PlaneFace* face);
  // Inside test of world point x against camera k: 1 inside, 0 outside,
  // 2 on the edge (*edge_plane receives its plane id).
  int Classify(int k, int source_camera, const Vec3& x, int* edge_plane) const;
  void Weld(std::vector<PlaneFace>& faces);

  const std::vector<Camera>& cameras_;
  const std::vector<Silhouette>& sils_;
  const HullOptions& opt_;
  HullResult* res_;

  std::vector<CamData> cams_;
  std::vector<Plane> planes_;
  std::vector<PolarBins> polar_;  // [k * n + i]
  std::vector<int> cand_;                 // scratch: candidate edges
  std::vector<std::vector<int>> stamp_;   // per camera, per edge: last visit
  int stamp_id_ = 0;
  Box3 box_;
  int box_plane0_ = -1;
  std::vector<bool> active_;  // per plane: may carry a face
  double tol_m_ = 0;
};

bool Builder::Setup() {
  const int n = static_cast<int>(cameras_.size());
  cams_.resize(n);
  for (int k = 0; k < n; ++k) {
    const Camera& cam = cameras_[k];
    CamData& cd = cams_[k];
    cd.P = cam.ProjectionMatrix();
    cd.centre = cam.Centre();
    cd.axis = cam.ViewDirection();
    for (size_t c = 0; c < sils_[k].contours.size(); ++c) {
      std::vector<Vec2> pts = sils_[k].contours[c].points;
      for (const Vec2& p : pts)
        SKELCAP_REQUIRE(p.allFinite(), "camera '" << cam.name << "': contour " << c
                                                  << " has a non-finite point");
      std::vector<int> orig(pts.size());
      std::iota(orig.begin(), orig.end(), 0);
      if (!CleanContour(&pts, &orig, opt_.contour_epsilon_px)) continue;
      cd.contours.push_back(std::move(pts));
      cd.orig_contour.push_back(static_cast<int>(c));
      cd.orig_index.push_back(std::move(orig));
    }
    if (cd.contours.empty()) return false;
    SeparateTouchingVertices(&cd.contours, opt_.contour_epsilon_px);
  }
  // Cone planes.
  for (int k = 0; k < n; ++k) {
    CamData& cd = cams_[k];
    for (size_t c = 0; c < cd.contours.size(); ++c) {
      const auto& pts = cd.contours[c];
      const int m = static_cast<int>(pts.size());
      const int base = static_cast<int>(planes_.size());
      cd.first_plane.push_back(base);
      for (int e = 0; e < m; ++e) {
        Plane pl;
        pl.kind = PlaneKind::kCone;
        pl.camera = k;
        pl.contour = cd.orig_contour[c];
        pl.edge = cd.orig_index[c][e];
        pl.dir_p = cameras_[k].RayDirectionIdeal(pts[e]);
        pl.dir_q = cameras_[k].RayDirectionIdeal(pts[(e + 1) % m]);
        // d(p) x d(q) points into the silhouette side (contour inside on the left).
        pl.n = pl.dir_q.cross(pl.dir_p).normalized();
        pl.d = -pl.n.dot(cd.centre);
        pl.prev = base + (e + m - 1) % m;
        pl.next = base + (e + 1) % m;
        planes_.push_back(pl);
        cd.edges.push_back({static_cast<int>(c), e});
      }
    }
  }
  res_->num_cone_faces = static_cast<int>(planes_.size());
  // Near planes: depth >= near  <=>  -axis.X + axis.C + near <= 0.
  for (int k = 0; k < n; ++k) {
    Plane pl;
    pl.kind = PlaneKind::kNear;
    pl.camera = k;
    pl.n = -cams_[k].axis;
    pl.d = cams_[k].axis.dot(cams_[k].centre) + opt_.near_plane_m;
    cams_[k].near_plane = static_cast<int>(planes_.size());
    planes_.push_back(pl);
  }
  SKELCAP_REQUIRE(planes_.size() + 6 < (1u << 21),
                  "the silhouettes have " << planes_.size()
                                          << " contour edges; simplify the contours");
  return true;
}

// Vertices of the convex polytope {x : A x + b <= 0} by brute force over plane
// triples (few planes).
std::vector<Vec3> PolytopeVertices(const std::vector<Vec4>& hs, double tol) {
  std::vector<Vec3> out;
  const size_t m = hs.size();
  for (size_t a = 0; a < m; ++a)
    for (size_t b = a + 1; b < m; ++b)
      for (size_t c = b + 1; c < m; ++c) {
        Mat3 A;
        A.row(0) = hs[a].head<3>();
        A.row(1) = hs[b].head<3>();
        A.row(2) = hs[c].head<3>();
        const double det = A.determinant();
        if (std::abs(det) < 1e-12) continue;
        const Vec3 x = A.inverse() * Vec3(-hs[a][3], -hs[b][3], -hs[c][3]);
        bool ok = true;
        for (size_t j = 0; j < m && ok; ++j) ok = hs[j].head<3>().dot(x) + hs[j][3] <= tol;
        if (ok) out.push_back(x);
      }
  return out;
}

bool Builder::ComputeBox() {
  const int n = static_cast<int>(cams_.size());
  // A big box around the cameras so that the pyramids' intersection is bounded.
  Vec3 lo = cams_[0].centre, hi = cams_[0].centre;
  for (const CamData& cd : cams_) lo = lo.cwiseMin(cd.centre), hi = hi.cwiseMax(cd.centre);
  const double span = std::max(1.0, (hi - lo).norm());
  std::vector<Vec4> hs;
  auto add_box = [&hs](const Vec3& mn, const Vec3& mx) {
    for (int a = 0; a < 3; ++a) {
      Vec4 h = Vec4::Zero();
      h[a] = -1, h[3] = mn[a];
      hs.push_back(h);
      h[a] = 1, h[3] = -mx[a];
      hs.push_back(h);
    }
  };
  add_box(lo - Vec3::Constant(10 * span), hi + Vec3::Constant(10 * span));
  for (int k = 0; k < n; ++k) {
    Vec2 mn = cams_[k].contours[0][0], mx = mn;
    for (const auto& c : cams_[k].contours)
      for (const Vec2& p : c) mn = mn.cwiseMin(p), mx = mx.cwiseMax(p);
    const Vec2 corner[4] = {mn, Vec2(mx.x(), mn.y()), mx, Vec2(mn.x(), mx.y())};
    Vec3 dir[4];
    for (int j = 0; j < 4; ++j) dir[j] = cameras_[k].RayDirectionIdeal(corner[j]);
    for (int j = 0; j < 4; ++j) {
      Vec3 nrm = dir[(j + 1) % 4].cross(dir[j]);
      if (nrm.norm() == 0) continue;
      nrm.normalize();
      hs.push_back(Vec4(nrm.x(), nrm.y(), nrm.z(), -nrm.dot(cams_[k].centre)));
    }
    const Plane& np = planes_[cams_[k].near_plane];
    hs.push_back(Vec4(np.n.x(), np.n.y(), np.n.z(), np.d));
  }
  const std::vector<Vec3> verts = PolytopeVertices(hs, 1e-9 * span);
  if (verts.empty()) return false;
  Box3 autobox;
  autobox.min = autobox.max = verts[0];
  for (const Vec3& v : verts) autobox.min = autobox.min.cwiseMin(v), autobox.max = autobox.max.cwiseMax(v);
  const double pad = 0.01 * std::max(autobox.Diagonal(), 1e-9);
  autobox.min.array() -= pad;
  autobox.max.array() += pad;
  // Box planes; a user box side that is tighter than the automatic one may
  // carry faces.
  box_ = autobox;
  std::array<bool, 6> user_side{};
  if (!opt_.bounding_box.IsEmpty()) {
    for (int a = 0; a < 3; ++a) {
      if (opt_.bounding_box.min[a] > box_.min[a]) box_.min[a] = opt_.bounding_box.min[a], user_side[2 * a] = true;
      if (opt_.bounding_box.max[a] < box_.max[a]) box_.max[a] = opt_.bounding_box.max[a], user_side[2 * a + 1] = true;
    }
    if (box_.IsEmpty()) return false;
  }
  box_plane0_ = static_cast<int>(planes_.size());
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) {
      Plane pl;
      pl.kind = PlaneKind::kBox;
      pl.edge = 2 * a + s;
      pl.n = Vec3::Zero();
      pl.n[a] = s == 0 ? -1 : 1;
      pl.d = s == 0 ? box_.min[a] : -box_.max[a];
      planes_.push_back(pl);
    }
  res_->box = box_;
  active_.assign(planes_.size(), true);
  for (int b = 0; b < 6; ++b) active_[box_plane0_ + b] = user_side[b];
  // A near plane can carry a face only if the polytope reaches it.
  for (int k = 0; k < n; ++k) {
    double min_depth = 1e300;
    for (const Vec3& v : verts) min_depth = std::min(min_depth, cams_[k].axis.dot(v - cams_[k].centre));
    active_[cams_[k].near_plane] = min_depth <= opt_.near_plane_m * (1 + 1e-6) + 1e-9 * span;
  }
  tol_m_ = opt_.merge_tolerance * box_.Diagonal();
  return true;
}

int Builder::Classify(int k, int source_camera, const Vec3& x, int* edge_plane) const {
  const CamData& cd = cams_[k];
  const Vec3 h = cd.P * x.homogeneous();
  if (!(h.z() > 0)) return 0;
  const Vec2 p(h.x() / h.z(), h.y() / h.z());
  const PolarBins* pb = nullptr;
  if (source_camera >= 0) {
    pb = &polar_[k * cams_.size() + source_camera];
    if (!pb->valid) pb = nullptr;
  }
  Vec2 dir;
  const int* cbeg;
  const int* cend;
  if (pb) {
    dir = p - pb->e;
    if (dir.squaredNorm() == 0) return 0;
    const int b = pb->Bin(AngleOf(dir));
    if (b < 0) return 0;  // no contour edge in that direction
    cbeg = pb->items.data() + pb->start[b];
    cend = pb->items.data() + pb->start[b + 1];
  } else {
    dir = Vec2(1, 0);
    int s = static_cast<int>(std::floor((p.y() - cd.slab_y0) / cd.slab_h));
    if (s < 0 || s >= static_cast<int>(cd.slabs.size())) return 0;
    cbeg = cd.slabs[s].data();
    cend = cbeg + cd.slabs[s].size();
  }
  dir.normalize();
  const double tol = opt_.on_edge_tolerance_px;
  bool inside = false;
  double best = tol;
  int on = -1;
  for (const int* it = cbeg; it != cend; ++it) {
    const auto [c, e] = cd.edges[*it];
    const auto& pts = cd.contours[c];
    const Vec2& a = pts[e];
    const Vec2& b = pts[(e + 1) % pts.size()];
    // Distance to the segment, for the on-edge rule.
    const Vec2 ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
    const double dist = (a + t * ab - p).norm();
    if (dist <= best) best = dist, on = cd.first_plane[c] + e;
    const double sa = Cross2(dir, a - p), sb = Cross2(dir, b - p);
    if ((sa > 0) != (sb > 0)) {
      const Vec2 y = a + (sa / (sa - sb)) * ab;
      if ((y - p).dot(dir) > 0) inside = !inside;
    }
  }
  if (on >= 0) {
    *edge_plane = on;
    return 2;
  }
  return inside ? 1 : 0;
}

void Builder::BuildPlaneFace(int pid, PlaneFace* face) {
  const Plane& pl = planes_[pid];
  const int ncam = static_cast<int>(cams_.size());
  face->plane = pid;
  // Basis with ax x ay = n, origin at the box centre's projection.
  const Vec3 centre = 0.5 * (box_.min + box_.max);
  const Vec3 n = pl.n;
  face->origin = centre - pl.Eval(centre) * n;
  Vec3 t = std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
  face->ax = (t - t.dot(n) * n).normalized();
  face->ay = n.cross(face->ax);
  const Vec3 O = face->origin, A = face->ax, B = face->ay;
  auto to3 = [&](const Vec2& q) -> Vec3 { return O + q.x() * A + q.y() * B; };
  auto trace = [&](const Plane& q) -> HalfPlane2 {
    return {Vec2(q.n.dot(A), q.n.dot(B)), q.n.dot(O) + q.d, -1};
  };

  // W: a big square clipped to the wedge, the box and every near half-space.
  const double R = 2 * box_.Diagonal() + (face->origin - centre).norm();
  Poly2 W;
  W.v = {Vec2(-R, -R), Vec2(R, -R), Vec2(R, R), Vec2(-R, R)};
  W.label = {-1, -1, -1, -1};
  if (pl.kind == PlaneKind::kCone) {
    const Vec3& C = cams_[pl.camera].centre;
    const Vec2 c2((C - O).dot(A), (C - O).dot(B));
    const Vec2 dp(pl.dir_p.dot(A), pl.dir_p.dot(B)), dq(pl.dir_q.dot(A), pl.dir_q.dot(B));
    // Side at p: the inside contains dq; g.x + h <= 0.
    Vec2 gp(-dp.y(), dp.x());
    if (gp.dot(dq) > 0) gp = -gp;
    ClipConvex({gp, -gp.dot(c2), pl.prev}, &W);
    Vec2 gq(-dq.y(), dq.x());
    if (gq.dot(dp) > 0) gq = -gq;
    ClipConvex({gq, -gq.dot(c2), pl.next}, &W);
  }
  for (int b = 0; b < 6 && !W.v.empty(); ++b) {
    const int q = box_plane0_ + b;
    if (q == pid) continue;
    HalfPlane2 hp = trace(planes_[q]);
    hp.plane = q;
    if (hp.g.norm() < 1e-12) {
      if (hp.h > 0) W.v.clear();
      continue;
    }
    ClipConvex(hp, &W);
  }
  for (int k = 0; k < ncam && !W.v.empty(); ++k) {
    const int q = cams_[k].near_plane;
    if (q == pid) continue;
    HalfPlane2 hp = trace(planes_[q]);
    hp.plane = q;
    if (hp.g.norm() < 1e-12) {
      if (hp.h > 0) W.v.clear();
      continue;
    }
    ClipConvex(hp, &W);
  }
  if (W.v.empty()) return;
  for (int l : W.label) SKELCAP_CHECK(l >= 0);

  // Pieces: W's edges, then the traces of the other cameras' cone faces.
  std::vector<Piece> pieces;
  const int nw = static_cast<int>(W.v.size());
  for (int k = 0; k < nw; ++k) {
    Piece pc;
    pc.a = W.v[k];
    pc.b = W.v[(k + 1) % nw];
    pc.plane = W.label[k];
    // A side ray of this cone face belongs to camera src (skipped anyway); a
    // box or near-plane edge must still be tested against every camera.
    pc.camera = planes_[pc.plane].kind == PlaneKind::kCone ? planes_[pc.plane].camera : -1;
    pc.key_a = W.label[(k + nw - 1) % nw];
    pc.key_b = W.label[(k + 1) % nw];
    pc.grad = trace(planes_[pc.plane]).g;
    pieces.push_back(pc);
  }
  const int src = pl.kind == PlaneKind::kCone ? pl.camera : -1;
  const double tol2 = std::max(tol_m_, 1e-13 * box_.Diagonal());
  std::vector<Vec3> W3(nw);
  std::vector<int>& cand = cand_;
  for (int k = 0; k < nw; ++k) W3[k] = to3(W.v[k]);
  for (int k = 0; k < ncam; ++k) {
    if (k == src) continue;
    const CamData& cd = cams_[k];
    // Candidate edges: polar bins over W's angular range around the epipole.
    cand.clear();
    const PolarBins* pb = src >= 0 ? &polar_[k * ncam + src] : nullptr;
    bool all = true;
    if (pb && pb->valid) {
      double lo = 0, hi = 0, a0 = 0;
      bool okp = true;
      for (int j = 0; j < nw; ++j) {
        const Vec3 h = cd.P * W3[j].homogeneous();
        if (!(h.z() > 0)) {
          okp = false;
          break;
        }
        const double ang = AngleOf(Vec2(h.x() / h.z(), h.y() / h.z()) - pb->e);
        if (j == 0) {
          a0 = ang;
          continue;
        }
        const double dlt = WrapPi(ang - a0);
        lo = std::min(lo, dlt), hi = std::max(hi, dlt);
      }
      if (okp && hi - lo < M_PI) {
        all = false;
        // Range relative to the bins' start, padded by a bin.
        const double w = pb->span / pb->nbins;
        double r0 = a0 + lo - pb->a0;
        r0 -= 2 * M_PI * std::floor(r0 / (2 * M_PI));
        const double r1 = r0 + (hi - lo);
        ++stamp_id_;
        auto visit = [&](double from, double to) {
          const int b0 = std::max(0, static_cast<int>(std::floor(from / w)) - 1);
          const int b1 = std::min(pb->nbins - 1, static_cast<int>(std::floor(to / w)) + 1);
          for (int bb = b0; bb <= b1; ++bb)
            for (int it = pb->start[bb]; it < pb->start[bb + 1]; ++it) {
              const int ei = pb->items[it];
              if (stamp_[k][ei] != stamp_id_) stamp_[k][ei] = stamp_id_, cand.push_back(ei);
            }
        };
        if (r0 <= pb->span + w || r1 >= 2 * M_PI) {
          visit(r0, r1);
          if (r1 >= 2 * M_PI) visit(0, r1 - 2 * M_PI);
        }
      }
    }
    if (all) {
      cand.resize(cd.edges.size());
      std::iota(cand.begin(), cand.end(), 0);
    }
    for (int ei : cand) {
      const int q = cd.first_plane[cd.edges[ei].first] + cd.edges[ei].second;
      const Plane& qp = planes_[q];
      const HalfPlane2 tr = trace(qp);
      const double gn = tr.g.norm();
      if (gn < 1e-12) continue;  // coplanar: settled by the on-edge rule
      // The trace line, directed with the cone's inside on the left.
      const Vec2 dir = Vec2(-tr.g.y(), tr.g.x()) / gn;
      const Vec2 p0 = -tr.h * tr.g / (gn * gn);
      // Clip to the wedge of (k, q): m.(X - C_k) >= 0 for the two side rays.
      double t0 = -1e300, t1 = 1e300;
      int k0 = -1, k1 = -1;
      auto clip = [&](double f0, double f1, int label) -> bool {
        // f(t) = f0 + f1 t <= 0 is inside.
        if (std::abs(f1) < 1e-300) return f0 <= 0;
        const double tc = -f0 / f1;
        if (f1 > 0) {
          if (tc < t1) t1 = tc, k1 = label;
        } else {
          if (tc > t0) t0 = tc, k0 = label;
        }
        return t0 < t1;
      };
      const Vec3 P0 = to3(p0), D = dir.x() * A + dir.y() * B;
      const Vec3& Ck = cd.centre;
      Vec3 mp = qp.n.cross(qp.dir_p);
      if (mp.dot(qp.dir_q) < 0) mp = -mp;
      Vec3 mq = qp.n.cross(qp.dir_q);
      if (mq.dot(qp.dir_p) < 0) mq = -mq;
      bool alive = clip(-mp.dot(P0 - Ck), -mp.dot(D), qp.prev) &&
                   clip(-mq.dot(P0 - Ck), -mq.dot(D), qp.next);
      for (int j = 0; j < nw && alive; ++j) {
        const Vec2 ej = W.v[(j + 1) % nw] - W.v[j];
        // Outward unit normal of the CCW edge j.
        const Vec2 go = Vec2(ej.y(), -ej.x()) / ej.norm();
        const double f0 = go.dot(p0 - W.v[j]), f1 = go.dot(dir);
        if (std::abs(f1) <= 1e-12 && std::abs(f0) <= tol2) {
          // The trace runs along W's edge j: the same symbolic rule as for
          // coincident pieces decides which of the two carries the boundary.
          ++res_->num_coincident_pieces;
          alive = dir.dot(ej) > 0 && q > W.label[j];
          continue;
        }
        alive = clip(f0, f1, W.label[j]);
      }
      if (!alive || t1 - t0 <= 0) continue;
      SKELCAP_CHECK(k0 >= 0 && k1 >= 0);
      Piece pc;
      pc.a = p0 + t0 * dir;
      pc.b = p0 + t1 * dir;
      pc.plane = q;
      pc.camera = k;
      pc.key_a = k0;
      pc.key_b = k1;
      pc.grad = tr.g;
      pieces.push_back(pc);
    }
  }
  // Split every pair of pieces where they meet, end points included (several
  // planes through one point are common: a vertex of a polyhedron seen by
  // several cameras). Collinear overlapping pieces split each other at their
  // end points.
  auto add_split = [&](Piece& P, double t, int key) {
    const double len = (P.b - P.a).norm();
    if (t * len <= tol2 || (1 - t) * len <= tol2) return;
    P.splits.push_back({t, key});
  };
  for (size_t i = 0; i < pieces.size(); ++i)
    for (size_t j = std::max<size_t>(i + 1, nw); j < pieces.size(); ++j) {
      Piece& P = pieces[i];
      Piece& Q = pieces[j];
      if (P.camera == Q.camera && P.camera >= 0 && i >= static_cast<size_t>(nw)) continue;
      const Vec2 r = P.b - P.a, sv = Q.b - Q.a;
      const double lr = r.norm(), ls = sv.norm();
      if (lr == 0 || ls == 0) continue;
      const double den = Cross2(r, sv);
      const Vec2 qp = Q.a - P.a;
      if (std::abs(den) <= 1e-12 * lr * ls) {
        if (std::abs(Cross2(r, qp)) / lr > tol2) continue;  // parallel, apart
        add_split(P, qp.dot(r) / (lr * lr), Q.key_a);
        add_split(P, (Q.b - P.a).dot(r) / (lr * lr), Q.key_b);
        add_split(Q, (P.a - Q.a).dot(sv) / (ls * ls), P.key_a);
        add_split(Q, (P.b - Q.a).dot(sv) / (ls * ls), P.key_b);
        continue;
      }
      const double tp = Cross2(qp, sv) / den, tq = Cross2(qp, r) / den;
      const double ep = tol2 / lr, eq = tol2 / ls;
      if (tp < -ep || tp > 1 + ep || tq < -eq || tq > 1 + eq) continue;
      add_split(P, tp, Q.plane);
      add_split(Q, tq, P.plane);
    }
  // Keep the sub-pieces inside every other cone.
  for (Piece& P : pieces) {
    std::sort(P.splits.begin(), P.splits.end());
    std::vector<std::pair<double, int>> pts;
    pts.push_back({0.0, P.key_a});
    pts.insert(pts.end(), P.splits.begin(), P.splits.end());
    pts.push_back({1.0, P.key_b});
    for (size_t s = 0; s + 1 < pts.size(); ++s) {
      const double ta = pts[s].first, tb = pts[s + 1].first;
      if (pts[s].second == pts[s + 1].second) continue;
      if (tb <= ta) continue;
      const Vec2 a2 = P.a + ta * (P.b - P.a), b2 = P.a + tb * (P.b - P.a);
      const Vec3 mid = to3(0.5 * (a2 + b2));
      bool keep = true;
      for (int k = 0; k < ncam && keep; ++k) {
        if (k == src || k == P.camera) continue;
        int ep = -1;
        const int c = Classify(k, src, mid, &ep);
        if (c == 0) keep = false;
        if (c == 2) {
          ++res_->num_coincident_pieces;
          const Plane& e = planes_[ep];
          const Vec2 ge(e.n.dot(A), e.n.dot(B));
          bool same;
          int mine;
          if (ge.norm() < 1e-9) {
            same = e.n.dot(pl.n) > 0;
            mine = pid;
          } else {
            same = ge.dot(P.grad) > 0;
            mine = P.plane;
          }
          keep = same && mine > ep;
        }
      }
      if (!keep) continue;
      const uint64_t ka = PackKey(pid, P.plane, pts[s].second);
      const uint64_t kb = PackKey(pid, P.plane, pts[s + 1].second);
      face->edges.push_back({ka, kb});
      face->points.push_back({ka, a2});
      face->points.push_back({kb, b2});
    }
  }
}


// Union-find over vertex ids.
int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

ConeFaceLabel LabelOf(const Plane& p) {
  switch (p.kind) {
    case PlaneKind::kCone: return {p.camera, p.contour, p.edge};
    case PlaneKind::kBox: return {-1, -1, p.edge};
    case PlaneKind::kNear: return {p.camera, -1, -1};
  }
  return {};
}

using CdtK = CGAL::Exact_predicates_inexact_constructions_kernel;
struct CdtFaceInfo {
  int nesting = -1;
};
using CdtVb = CGAL::Triangulation_vertex_base_with_info_2<int, CdtK>;
using CdtFb = CGAL::Constrained_triangulation_face_base_2<
    CdtK, CGAL::Triangulation_face_base_with_info_2<CdtFaceInfo, CdtK>>;
using CdtTds = CGAL::Triangulation_data_structure_2<CdtVb, CdtFb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<CdtK, CdtTds, CGAL::Exact_predicates_tag>;

// Triangulates one face with holes (loops of vertex ids, 2D positions `uv`);
// appends CCW triangles.
void TriangulateWithHoles(const std::vector<std::vector<int>>& loops,
                          const std::unordered_map<int, Vec2>& uv,
                          std::vector<std::array<int, 3>>* tris) {
  Cdt cdt;
  for (const auto& loop : loops) {
    std::vector<Cdt::Vertex_handle> vh;
    for (int v : loop) {
      const Vec2& p = uv.at(v);
      auto h = cdt.insert(CdtK::Point_2(p.x(), p.y()));
      h->info() = v;
      vh.push_back(h);
    }
    for (size_t k = 0; k < vh.size(); ++k) cdt.insert_constraint(vh[k], vh[(k + 1) % vh.size()]);
  }
  // Nesting levels by flood fill from the infinite face.
  std::vector<Cdt::Face_handle> stack, border{cdt.infinite_face()};
  int level = 0;
  while (!border.empty()) {
    std::vector<Cdt::Face_handle> next;
    stack = border;
    while (!stack.empty()) {
      Cdt::Face_handle f = stack.back();
      stack.pop_back();
      if (f->info().nesting != -1) continue;
      f->info().nesting = level;
      for (int i = 0; i < 3; ++i) {
        Cdt::Face_handle g = f->neighbor(i);
        if (g->info().nesting != -1) continue;
        if (cdt.is_constrained({f, i}))
          next.push_back(g);
        else
          stack.push_back(g);
      }
    }
    border = next;
    ++level;
  }
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().nesting % 2 == 1)
      tris->push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  }
}

void Builder::Weld(std::vector<PlaneFace>& faces) {
  // 1. One vertex per label, positioned from its three planes.
  std::unordered_map<uint64_t, int> index;
  std::vector<uint64_t> keys;
  std::vector<Vec3> pos;
  for (const PlaneFace& f : faces)
    for (const auto& [key, p2] : f.points) {
      if (index.count(key)) continue;
      index.emplace(key, static_cast<int>(keys.size()));
      keys.push_back(key);
      int id[3];
      UnpackKey(key, id);
      Vec3 x = f.origin + p2.x() * f.ax + p2.y() * f.ay;
      if (id[0] != id[1] && id[1] != id[2]) {
        Mat3 M;
        Vec3 rhs;
        for (int r = 0; r < 3; ++r) M.row(r) = planes_[id[r]].n, rhs[r] = -planes_[id[r]].d;
        if (std::abs(M.determinant()) > 1e-6) x = M.partialPivLu().solve(rhs);
      }
      pos.push_back(x);
    }
  // 2. Merge vertices closer than the tolerance (grid hash).
  const int nv = static_cast<int>(keys.size());
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  if (tol_m_ > 0) {
    // Cells at least the tolerance, and few enough to index in 32 bits.
    const double cell = std::max(tol_m_, box_.Diagonal() * 1e-8);
    auto cell_of = [&](const Vec3& x) {
      return Eigen::Vector3i(static_cast<int>(std::floor((x.x() - box_.min.x()) / cell)),
                             static_cast<int>(std::floor((x.y() - box_.min.y()) / cell)),
                             static_cast<int>(std::floor((x.z() - box_.min.z()) / cell)));
    };
    auto hash = [](int x, int y, int z) {
      return (static_cast<uint64_t>(static_cast<uint32_t>(x)) * 73856093u) ^
             (static_cast<uint64_t>(static_cast<uint32_t>(y)) * 19349663u << 20) ^
             (static_cast<uint64_t>(static_cast<uint32_t>(z)) * 83492791u << 40);
    };
    std::unordered_multimap<uint64_t, int> grid;
    for (int v = 0; v < nv; ++v) {
      const Eigen::Vector3i c = cell_of(pos[v]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto range = grid.equal_range(hash(c.x() + dx, c.y() + dy, c.z() + dz));
            for (auto it = range.first; it != range.second; ++it) {
              const int u = it->second;
              if ((pos[u] - pos[v]).norm() <= tol_m_) {
                const int ru = Find(parent, u), rv = Find(parent, v);
                if (ru != rv) parent[std::max(ru, rv)] = std::min(ru, rv);
              }
            }
          }
      grid.emplace(hash(c.x(), c.y(), c.z()), v);
    }
  }
  // 3. Per plane: loops of merged vertices.
  HullMesh& mesh = res_->mesh;
  std::vector<int> out_id(nv, -1);
  auto emit_vertex = [&](int root) {
    if (out_id[root] < 0) {
      out_id[root] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.push_back(pos[root]);
      int id[3];
      UnpackKey(keys[root], id);
      mesh.vertex_generators.push_back(
          {LabelOf(planes_[id[0]]), LabelOf(planes_[id[1]]), LabelOf(planes_[id[2]])});
    }
    return out_id[root];
  };
  for (int v = 0; v < nv; ++v)
    if (Find(parent, v) != v) ++res_->num_merged_vertices;
  std::string problem;
  for (const PlaneFace& f : faces) {
    if (f.edges.empty()) continue;
    std::map<std::pair<int, int>, int> count;
    for (const FaceEdge& e : f.edges) {
      const int a = Find(parent, index.at(e.a)), b = Find(parent, index.at(e.b));
      if (a == b) continue;
      auto rev = count.find({b, a});
      if (rev != count.end() && rev->second > 0) {
        --rev->second;  // a zero-width spike: the two halves cancel
        continue;
      }
      ++count[{a, b}];
    }
    std::multimap<int, int> out;  // a -> b
    for (const auto& [ab, c] : count)
      for (int r = 0; r < c; ++r) out.emplace(ab.first, ab.second);
    if (out.empty()) continue;
    std::unordered_map<int, Vec2> uv;
    auto uv_of = [&](int v) -> const Vec2& {
      auto it = uv.find(v);
      if (it == uv.end()) {
        const Vec3 d = pos[v] - f.origin;
        it = uv.emplace(v, Vec2(d.dot(f.ax), d.dot(f.ay))).first;
      }
      return it->second;
    };
    std::vector<std::vector<int>> loops;
    while (!out.empty()) {
      auto it = out.begin();
      const int start = it->first;
      std::vector<int> loop{start};
      int prev = start, cur = it->second;
      out.erase(it);
      bool closed = false;
      for (size_t guard = 0; guard <= count.size() + 1; ++guard) {
        if (cur == start) {
          closed = true;
          break;
        }
        loop.push_back(cur);
        auto range = out.equal_range(cur);
        if (range.first == range.second) break;
        auto best = range.first;
        if (std::next(range.first) != range.second) {
          // Pinch vertex: take the outgoing edge first met turning clockwise
          // from the incoming edge's reverse, so loops stay simple.
          const Vec2 back = uv_of(prev) - uv_of(cur);
          double best_ang = 1e9;
          for (auto o = range.first; o != range.second; ++o) {
            const Vec2 d = uv_of(o->second) - uv_of(cur);
            double ang = std::atan2(Cross2(d, back), d.dot(back));  // cw angle back -> d
            if (ang <= 0) ang += 2 * M_PI;
            if (ang < best_ang) best_ang = ang, best = o;
          }
        }
        prev = cur;
        cur = best->second;
        out.erase(best);
      }
      if (!closed) {
        if (problem.empty()) {
          char buf[160];
          std::snprintf(buf, sizeof(buf), "plane %d: a face boundary does not close", f.plane);
          problem = buf;
        }
        continue;
      }
      if (loop.size() >= 3) loops.push_back(std::move(loop));
    }
    if (loops.empty()) continue;
    ++res_->num_planes_with_faces;
    const ConeFaceLabel label = LabelOf(planes_[f.plane]);
    if (planes_[f.plane].kind != PlaneKind::kCone) ++res_->num_box_faces;
    // Outer loops and holes by signed area.
    std::vector<double> area(loops.size());
    for (size_t l = 0; l < loops.size(); ++l) {
      std::vector<Vec2> poly;
      for (int v : loops[l]) poly.push_back(uv_of(v));
      area[l] = SignedArea(poly);
    }
    std::vector<int> owner(loops.size(), -1);
    bool any_hole = false;
    for (size_t h = 0; h < loops.size(); ++h) {
      if (area[h] >= 0) continue;
      any_hole = true;
      const Vec2 probe = 0.5 * (uv_of(loops[h][0]) + uv_of(loops[h][1]));
      double best = 1e300;
      for (size_t o = 0; o < loops.size(); ++o) {
        if (area[o] <= 0 || area[o] >= best) continue;
        Silhouette s;
        s.contours.resize(1);
        for (int v : loops[o]) s.contours[0].points.push_back(uv_of(v));
        if (Contains(s, probe)) best = area[o], owner[h] = static_cast<int>(o);
      }
      if (owner[h] < 0 && problem.empty()) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "plane %d: a hole loop lies in no outer loop", f.plane);
        problem = buf;
      }
    }
    for (size_t o = 0; o < loops.size(); ++o) {
      if (area[o] < 0) continue;
      std::vector<std::vector<int>> group{loops[o]};
      for (size_t h = 0; h < loops.size(); ++h)
        if (owner[h] == static_cast<int>(o)) group.push_back(loops[h]);
      if (group.size() == 1) {
        std::vector<int> face;
        for (int v : loops[o]) face.push_back(emit_vertex(v));
        mesh.faces.push_back(std::move(face));
        mesh.face_labels.push_back(label);
      } else {
        ++res_->num_holed_faces;
        std::vector<std::array<int, 3>> tris;
        for (const auto& l : group)
          for (int v : l) uv_of(v);
        TriangulateWithHoles(group, uv, &tris);
        for (const auto& t : tris) {
          // A vertex the triangulation added (loops crossing after rounding)
          // is not a hull vertex: report instead of emitting a broken face.
          if (!uv.count(t[0]) || !uv.count(t[1]) || !uv.count(t[2])) {
            if (problem.empty()) {
              char buf[160];
              std::snprintf(buf, sizeof(buf), "plane %d: the loops of a face cross", f.plane);
              problem = buf;
            }
            continue;
          }
          mesh.faces.push_back({emit_vertex(t[0]), emit_vertex(t[1]), emit_vertex(t[2])});
          mesh.face_labels.push_back(label);
        }
      }
    }
    (void)any_hole;
  }
  if (!problem.empty()) {
    res_->status = HullStatus::kFailed;
    res_->message = problem;
  }
}

void Builder::Run() {
  const auto t0 = Clock::now();
  const int n = static_cast<int>(cameras_.size());
  res_->num_cameras = n;
  if (!Setup() || !ComputeBox()) {
    res_->status = HullStatus::kEmpty;
    res_->message = "the silhouettes have no common volume";
    res_->time_total_s = res_->time_setup_s = Seconds(t0, Clock::now());
    return;
  }
  // Slab bins per camera and polar bins per camera pair.
  for (int k = 0; k < n; ++k) {
    CamData& cd = cams_[k];
    double y0 = 1e300, y1 = -1e300;
    for (const auto& c : cd.contours)
      for (const Vec2& p : c) y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
    const int ns = std::clamp(static_cast<int>(cd.edges.size() / 4), 1, 4096);
    cd.slab_y0 = y0;
    cd.slab_h = std::max((y1 - y0) / ns, 1e-9);
    cd.slabs.assign(ns, {});
    for (size_t ei = 0; ei < cd.edges.size(); ++ei) {
      const auto& pts = cd.contours[cd.edges[ei].first];
      const Vec2& a = pts[cd.edges[ei].second];
      const Vec2& b = pts[(cd.edges[ei].second + 1) % pts.size()];
      const double lo = std::min(a.y(), b.y()) - opt_.on_edge_tolerance_px;
      const double hi = std::max(a.y(), b.y()) + opt_.on_edge_tolerance_px;
      const int s0 = std::clamp(static_cast<int>(std::floor((lo - y0) / cd.slab_h)), 0, ns - 1);
      const int s1 = std::clamp(static_cast<int>(std::floor((hi - y0) / cd.slab_h)), 0, ns - 1);
      for (int s = s0; s <= s1; ++s) cd.slabs[s].push_back(static_cast<int>(ei));
    }
  }
  polar_.assign(n * n, {});
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < n; ++i) {
      if (i == k) continue;
      PolarBins& pb = polar_[k * n + i];
      const Vec3 eh = cams_[k].P * cams_[i].centre.homogeneous();
      const double w = eh.z();
      const double scale = std::max(cameras_[k].width, cameras_[k].height) + 1.0;
      // An epipole at (or near) infinity: use the slabs instead.
      if (std::abs(w) * 1e6 * scale < std::abs(eh.x()) + std::abs(eh.y())) continue;
      pb.valid = true;
      pb.e = Vec2(eh.x() / w, eh.y() / w);
      const CamData& cd = cams_[k];
      // Angular range of the silhouette around the epipole: unwrapped along
      // every contour from a common reference.
      const double ref = AngleOf(cd.contours[0][0] - pb.e);
      double lo = 1e300, hi = -1e300;
      bool winds = false;
      for (const auto& c : cd.contours) {
        double ang = WrapPi(AngleOf(c[0] - pb.e) - ref), total = 0;
        for (size_t j = 0; j < c.size(); ++j) {
          lo = std::min(lo, ang), hi = std::max(hi, ang);
          const double d = WrapPi(AngleOf(c[(j + 1) % c.size()] - pb.e) - AngleOf(c[j] - pb.e));
          ang += d;
          total += d;
        }
        if (std::abs(total) > M_PI) winds = true;
      }
      const double pad = 1e-9;
      if (winds || hi - lo + 2 * pad >= 2 * M_PI - 1e-6) {
        pb.a0 = -M_PI;
        pb.span = 2 * M_PI;
      } else {
        pb.a0 = ref + lo - pad;
        pb.span = hi - lo + 2 * pad;
      }
      pb.nbins = std::clamp(static_cast<int>(cd.edges.size()), 16, opt_.polar_bins);
      // Two passes (count, fill) over the edges' arcs.
      std::vector<std::pair<int, int>> arcs(cd.edges.size());
      for (size_t ei = 0; ei < cd.edges.size(); ++ei) {
        const auto& pts = cd.contours[cd.edges[ei].first];
        const Vec2 a = pts[cd.edges[ei].second] - pb.e;
        const Vec2 b = pts[(cd.edges[ei].second + 1) % pts.size()] - pb.e;
        const double la = a.norm(), lb = b.norm();
        const Vec2 ab = b - a;
        const double dist = std::abs(Cross2(a, b)) / std::max(ab.norm(), 1e-300);
        if (dist <= 2 * opt_.on_edge_tolerance_px + 1e-12 * (la + lb) || la == 0 || lb == 0) {
          arcs[ei] = {0, pb.nbins - 1};  // through the epipole: every bin
          continue;
        }
        // Angular arc (< pi) from a to b, widened by the on-edge tolerance.
        double ra = AngleOf(a) - pb.a0;
        ra -= 2 * M_PI * std::floor(ra / (2 * M_PI));
        const double d = WrapPi(AngleOf(b) - AngleOf(a));
        const double epad = 2 * opt_.on_edge_tolerance_px / std::min(la, lb) + 1e-12;
        double r0 = ra + std::min(0.0, d) - epad, r1 = ra + std::max(0.0, d) + epad;
        if (pb.span < 2 * M_PI && r0 > pb.span + 1) r0 -= 2 * M_PI, r1 -= 2 * M_PI;
        const double wbin = pb.span / pb.nbins;
        int b0 = static_cast<int>(std::floor(r0 / wbin)), b1 = static_cast<int>(std::floor(r1 / wbin));
        if (pb.span < 2 * M_PI) {
          b0 = std::clamp(b0, 0, pb.nbins - 1), b1 = std::clamp(b1, 0, pb.nbins - 1);
        } else if (b1 - b0 >= pb.nbins) {
          b0 = 0, b1 = pb.nbins - 1;
        }
        arcs[ei] = {b0, b1};
      }
      pb.start.assign(pb.nbins + 1, 0);
      auto for_bins = [&](const std::pair<int, int>& arc, auto&& f) {
        for (int bb = arc.first; bb <= arc.second; ++bb) f(((bb % pb.nbins) + pb.nbins) % pb.nbins);
      };
      for (const auto& arc : arcs) for_bins(arc, [&](int bb) { ++pb.start[bb + 1]; });
      for (int bb = 0; bb < pb.nbins; ++bb) pb.start[bb + 1] += pb.start[bb];
      pb.items.resize(pb.start[pb.nbins]);
      std::vector<int> fill(pb.start.begin(), pb.start.end() - 1);
      for (size_t ei = 0; ei < arcs.size(); ++ei)
        for_bins(arcs[ei], [&](int bb) { pb.items[fill[bb]++] = static_cast<int>(ei); });
    }
  stamp_.resize(n);
  for (int k = 0; k < n; ++k) stamp_[k].assign(cams_[k].edges.size(), 0);
  const auto t1 = Clock::now();
  res_->time_setup_s = Seconds(t0, t1);

  std::vector<PlaneFace> faces;
  faces.reserve(planes_.size());
  for (int pid = 0; pid < static_cast<int>(planes_.size()); ++pid) {
    if (!active_[pid]) continue;
    faces.emplace_back();
    BuildPlaneFace(pid, &faces.back());
    if (faces.back().edges.empty()) faces.pop_back();
  }
  const auto t2 = Clock::now();
  res_->time_faces_s = Seconds(t1, t2);

  res_->status = HullStatus::kOk;
  res_->message.clear();
  Weld(faces);
  if (res_->status == HullStatus::kOk) {
    if (res_->mesh.faces.empty()) {
      res_->status = HullStatus::kEmpty;
      res_->message = "the silhouettes have no common volume";
    } else if (opt_.validate) {
      int parts = 0;
      const std::string why = CheckClosedManifold(res_->mesh, &parts);
      res_->num_parts = parts;
      if (!why.empty()) {
        res_->status = HullStatus::kFailed;
        res_->message = why;
      } else if (parts > 1) {
        res_->status = HullStatus::kSplit;
        res_->message = std::to_string(parts) + " parts";
      }
    }
  }
  const auto t3 = Clock::now();
  res_->time_weld_s = Seconds(t2, t3);
  res_->time_total_s = Seconds(t0, t3);
}

}  // namespace

std::string CheckClosedManifold(const HullMesh& mesh, int* num_parts) {
  const int nv = static_cast<int>(mesh.vertices.size());
  // Directed half-edges a -> b, with the face that owns each.
  std::unordered_map<uint64_t, int> half;  // key a*nv+b -> next vertex after b in that face
  auto key = [nv](int a, int b) { return static_cast<uint64_t>(a) * nv + b; };
  std::vector<int> parent(mesh.faces.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::unordered_map<uint64_t, int> face_of;
  std::vector<int> valence(nv, 0);
  char buf[200];
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    if (face.size() < 3) {
      std::snprintf(buf, sizeof(buf), "face %zu has %zu vertices", f, face.size());
      return buf;
    }
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[(k + 1) % face.size()], c = face[(k + 2) % face.size()];
      if (a < 0 || a >= nv || a == b) {
        std::snprintf(buf, sizeof(buf), "face %zu has a bad or repeated vertex index", f);
        return buf;
      }
      if (!half.emplace(key(a, b), c).second) {
        std::snprintf(buf, sizeof(buf),
                      "edge %d->%d is used twice in the same direction (faces %d and %zu)", a, b,
                      face_of[key(a, b)], f);
        return buf;
      }
      face_of[key(a, b)] = static_cast<int>(f);
      ++valence[b];
    }
  }
  for (const auto& [k, c] : half) {
    (void)c;
    const int a = static_cast<int>(k / nv), b = static_cast<int>(k % nv);
    auto it = face_of.find(key(b, a));
    if (it == face_of.end()) {
      std::snprintf(buf, sizeof(buf), "edge %d->%d has no opposite edge (hole in the mesh)", a, b);
      return buf;
    }
    int fa = face_of[k], fb = it->second;
    while (parent[fa] != fa) fa = parent[fa];
    while (parent[fb] != fb) fb = parent[fb];
    if (fa != fb) parent[std::max(fa, fb)] = std::min(fa, fb);
  }
  // One fan per vertex: walking a -> b, b -> c, then the opposite c -> b is
  // followed by b -> next around b; count the cycles of incoming edges at b.
  std::vector<int> seen_cycles(nv, 0), in_count(nv, 0);
  std::unordered_map<uint64_t, bool> visited;
  for (const auto& [k, c] : half) {
    const int a = static_cast<int>(k / nv), b = static_cast<int>(k % nv);
    if (visited[key(a, b)]) continue;
    // Rotate around b: incoming a->b, the face continues b->c; the next
    // incoming edge around b is c->b.
    int x = a;
    size_t guard = 0;
    while (!visited[key(x, b)]) {
      visited[key(x, b)] = true;
      const int nx = half.at(key(x, b));
      x = nx;
      if (++guard > half.size()) break;
    }
    ++seen_cycles[b];
  }
  for (int v = 0; v < nv; ++v) {
    if (seen_cycles[v] > 1) {
      std::snprintf(buf, sizeof(buf), "vertex %d has %d separate fans (non-manifold)", v,
                    seen_cycles[v]);
      return buf;
    }
  }
  int parts = 0;
  for (size_t f = 0; f < parent.size(); ++f)
    if (parent[f] == static_cast<int>(f)) ++parts;
  if (num_parts) *num_parts = parts;
  return "";
}

HullResult ComputeVisualHull(const std::vector<Camera>& cameras,
                             const std::vector<Silhouette>& silhouettes,
                             const HullOptions& options) {
  options.Check();
  SKELCAP_REQUIRE(cameras.size() >= 2, "the visual hull needs at least two cameras, got "
                                           << cameras.size());
  SKELCAP_REQUIRE(cameras.size() == silhouettes.size(),
                  "got " << cameras.size() << " cameras but " << silhouettes.size()
                         << " silhouettes");
  for (const Camera& c : cameras) c.Check();
  HullResult res;
  Builder b(cameras, silhouettes, options, &res);
  b.Run();
  return res;
}

}  // namespace skelcap
