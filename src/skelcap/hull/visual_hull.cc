#include "skelcap/hull/visual_hull.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numeric>
#include <span>
#include <unordered_map>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include "skelcap/core/error.h"
#include "skelcap/hull/cone_set.h"
#include "skelcap/hull/epvh.h"
#include "skelcap/hull/plane_predicates.h"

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

const char* HullMethodName(HullMethod m) {
  switch (m) {
    case HullMethod::kFaceByFace: return "face_by_face";
    case HullMethod::kEpvh: return "epvh";
  }
  return "?";
}

void HullOptions::Check() const {
  SKELCAP_REQUIRE(method == HullMethod::kFaceByFace || method == HullMethod::kEpvh,
                  "HullOptions.method = " << static_cast<int>(method)
                                          << " is not a HullMethod");
  SKELCAP_REQUIRE(std::isfinite(near_plane_m) && near_plane_m > 0 && near_plane_m <= 1e3,
                  "HullOptions.near_plane_m = " << near_plane_m << " must be in (0, 1e3]");
  SKELCAP_REQUIRE(contour_epsilon_px >= 0 && contour_epsilon_px < 1,
                  "HullOptions.contour_epsilon_px = " << contour_epsilon_px
                                                      << " must be in [0, 1)");
  SKELCAP_REQUIRE(on_edge_tolerance_px >= 1e-11 && on_edge_tolerance_px <= 1e-2,
                  "HullOptions.on_edge_tolerance_px = " << on_edge_tolerance_px
                                                        << " must be in [1e-11, 1e-2]");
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
                "%d symbolic, %lld lines (%lld culled, %lld intervals, %lld segments), %lld det4, "
                "%lld exact; "
                "%.3f ms (setup %.3f, faces %.3f, weld %.3f)%s%s",
                HullStatusName(status), mesh.vertices.size(), mesh.faces.size(), num_parts,
                mesh.Volume(), num_cone_faces, num_coincident_pieces, num_lines,
                num_lines_culled, num_line_intervals, num_segments, num_det4, num_exact_predicates,
                time_total_s * 1e3, time_setup_s * 1e3, time_faces_s * 1e3, time_weld_s * 1e3,
                message.empty() ? "" : ": ", message.c_str());
  std::string out = buf;
  if (method == HullMethod::kEpvh) {
    std::snprintf(buf, sizeof(buf), " [epvh: %lld viewing edges, %lld walked edges, %lld candidates]",
                  num_viewing_edges, num_walked_edges, num_walk_candidates);
    out += buf;
  }
  return out;
}

namespace {

using hull_internal::AngleOf;
using hull_internal::CamData;
using hull_internal::ConeSet;
using hull_internal::Cross2;
using hull_internal::kHalfTurn;
using hull_internal::kTurn;
using hull_internal::LabelOf;
using hull_internal::PackKey;
using hull_internal::Plane;
using hull_internal::PlaneKind;
using hull_internal::PolarBins;
using hull_internal::UnpackKey;
using hull_internal::WrapPi;

using hull_internal::Clock;
using hull_internal::EmitLineEdge;
using hull_internal::FaceEdge;
using hull_internal::Seconds;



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

// Clips *poly to the half-plane; *scratch is reused storage (no allocation
// once the buffers have grown), swapped with *poly.
void ClipConvex(const HalfPlane2& hp, Poly2* poly, Poly2* scratch) {
  const size_t n = poly->v.size();
  if (n == 0) return;
  Poly2& out = *scratch;
  out.v.clear();
  out.label.clear();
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
  std::swap(*poly, out);
}

// A half-space constraint of a face's region W: inside (n.X + d < 0) or
// outside the plane.
struct Constraint {
  int plane;
  bool inside;
};

// A crossing of the current line with a cone plane of another camera.
struct Crossing {
  int plane;
  int camera;
  bool exit;  // leaving the cone when moving along u = nA x nB
  int s3;     // sign det3(nA, nB, n_plane)
  LinePredicates::Vertex v;  // the vertex (nA, nB, plane) for the filtered order
};

class Builder {
 public:
  Builder(const std::vector<Camera>& cameras, const std::vector<Silhouette>& sils,
          const HullOptions& opt, HullResult* res)
      : cameras_(cameras), sils_(sils), opt_(opt), res_(res) {}

  void Run();

 private:
  // Candidate contour edges of every other camera for face `pid` (edges whose
  // wedge may meet the face's region W), into cand_[camera].
  void FaceCandidates(int pid);
  // The kept edges of the line a n b (a < b), emitted to both faces;
  // [s0, s1] bounds the axis coordinate (in the current face's W) of the
  // line's points inside W and the partner's wedge.
  void ProcessLine(int a, int b, double s0, double s1);
  // Exact inside test of the vertex (a, b, c) against camera j's cone; x is
  // its position. Returns 1 inside, 0 outside, -1 undecidable (*problem set).
  int VertexInCone(int j, int a, int b, int c, const Vec3& x, int src) {
    hull_internal::PredicateCounters pc;
    const int r = cs_.VertexInCone(j, a, b, c, x, src, &pc, &problem_);
    res_->num_det4 += pc.det4;
    res_->num_coincident_pieces += pc.perturbed;
    return r;
  }
  int FloatInside(int j, const Vec3& x, int src, double tol) const {
    return cs_.FloatInside(j, x, src, tol);
  }
  // Predicates (plane_predicates.h), all on the stored coefficients.
  int S3(int a, int b, int c) const { return cs_.S3(a, b, c); }
  int S4(int a, int b, int c, int d) {
    hull_internal::PredicateCounters pc;
    const int s = cs_.S4(a, b, c, d, &pc);
    res_->num_coincident_pieces += pc.perturbed;
    return s;
  }
  // Side of vertex (a, b, x) w.r.t. plane y: -1 inside (n.X + d < 0), +1 outside.
  int Side(int a, int b, int x, int sx, int y) {
    ++res_->num_det4;
    return S4(a, b, x, y) * sx;
  }
  bool InsideSide(int f, int g) const { return cs_.InsideSide(f, g); }
  void Problem(const std::string& what) {
    if (problem_.empty()) problem_ = what;
  }

  const std::vector<Camera>& cameras_;
  const std::vector<Silhouette>& sils_;
  const HullOptions& opt_;
  HullResult* res_;

  // The planes, cameras, box and bins (cone_set.h), under the names the
  // builder has always used.
  ConeSet cs_;
  std::vector<CamData>& cams_ = cs_.cams;
  std::vector<Plane>& planes_ = cs_.planes;
  std::vector<PolarBins>& polar_ = cs_.polar;  // [k * n + i]
  Box3& box_ = cs_.box;
  int& box_plane0_ = cs_.box_plane0;
  std::vector<bool>& active_ = cs_.active;  // per plane: may carry a face
  std::vector<int>& shared_ = cs_.shared;   // box and near planes (constraints of every W)
  std::vector<std::vector<int>> cand_;   // per camera: candidate edges of the current face
  std::vector<bool> cand_all_;           // per camera: cand_ is every edge
  std::vector<std::vector<int>> stamp_;  // per camera, per edge: last visit
  int stamp_id_ = 0;
  std::vector<char> complete_;  // per plane: its face searched every partner
  bool w_empty_ = false;         // the current face's W is empty (FaceCandidates)
  int w_face_ = -1;              // the current face (FaceCandidates)
  // The edges every face received, in emission order.
  std::vector<FaceEdge> face_edges_;
  std::string problem_;
  // Scratch of ProcessLine.
  std::vector<Constraint> cons_;
  std::vector<Crossing> cross_;
  std::vector<int> status_;
  std::vector<Constraint> par_;
  std::vector<Vec3> w3_;
  std::vector<double> lens_;
  std::vector<int> cam_order_;
  std::vector<int> cull_order_;
  // W of the current face in its 2D frame (FaceCandidates), for MayMeet.
  bool w_valid_ = false;
  Poly2 w_poly_, w_scratch_;
  Vec3 w_origin_, w_ax_, w_ay_;
  // Float pre-test: can the wedge of cone plane q meet W of the current
  // face? False only when it misses by far more than rounding.
  // On true, [*s0, *s1] bounds the axis coordinate (w_axis3_) of the points
  // of q's wedge inside W (the whole line when unbounded).
  bool MayMeet(int q, double* s0, double* s1) const;
  // The face's candidates per camera by their axis range, for the crossing
  // search of its lines: short ranges sorted by start (with the longest short
  // length), long ones apart.
  struct CandRange {
    double s0, s1;
    int ei;
  };
  std::vector<std::vector<CandRange>> crng_;
  std::vector<std::vector<int>> clong_;
  std::vector<double> cmaxlen_;
  Vec2 w_axis2_;
  Vec3 w_axis3_;
  std::vector<Vec2> w_go_;
  std::vector<double> w_goff_;
  // Per camera j, the parts of the current face's W that camera j's cone
  // boundary cannot reach: the axis ranges of j's candidates (MayMeet bounds
  // the axis coordinate of every point of a candidate's wedge inside W) are
  // merged into disjoint ranges [lo, hi]; between two of them (a gap) the
  // slab of W meets no wedge of camera j, so it is entirely inside or
  // entirely outside j's cone, and one float even-odd test at a point of the
  // slab far from every edge says which.
  struct Gaps {
    bool valid = false;
    std::vector<double> lo, hi;       // merged ranges, sorted, disjoint
    std::vector<signed char> status;  // per gap: kGapUnknown, or -1/0/1 as GapStatus
  };
  static constexpr signed char kGapUnknown = -2;
  std::vector<Gaps> gaps_;
  double w_s0_ = 0, w_s1_ = 0;  // axis range of W
  double w_margin_ = 0;         // MayMeet's margin, 1e-7 of the box diagonal
  double line_margin_ = 0;      // axis margin of lines and gaps, 1e-6 of the box diagonal
  // Camera j on the axis range [s0, s1] of the current face's W (margins
  // included by the caller): 1 the slab is certainly inside j's cone, 0
  // certainly outside, -1 not known (it meets a candidate's range).
  int GapStatus(int j, double s0, double s1);
  int ComputeGapStatus(int j, size_t gap);
  void BuildGaps(int j, const std::vector<CandRange>& ranges);
};


void Builder::FaceCandidates(int pid) {
  const Plane& pl = planes_[pid];
  const int ncam = static_cast<int>(cams_.size());
  const int src = pl.ConeCamera();
  for (int k = 0; k < ncam; ++k) {
    cand_[k].clear();
    cand_all_[k] = true;
  }
  w_valid_ = false;
  w_empty_ = false;
  w_face_ = pid;
  for (Gaps& g : gaps_) g.valid = false;
  if (src < 0) return;  // box and near faces: every edge (rare: user box sides, near cuts)
  // W: a big square in the face's 2D frame clipped to the wedge, the box and
  // every near half-space; its image in camera k bounds the angular sector
  // (around the epipole of src) where k's edges can meet the face.
  const Vec3 centre = 0.5 * (box_.min + box_.max);
  const Vec3 n = pl.n();
  const Vec3 O = centre - pl.Eval(centre) * n;
  const Vec3 t = std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 A = (t - t.dot(n) * n).normalized();
  const Vec3 B = n.cross(A);
  auto trace = [&](const Plane& q, int id) -> HalfPlane2 {
    return {Vec2(q.n().dot(A), q.n().dot(B)), q.n().dot(O) + q.c[3], id};
  };
  const double R = 2 * box_.Diagonal() + (O - centre).norm();
  Poly2& W = w_poly_;
  W.v.assign({Vec2(-R, -R), Vec2(R, -R), Vec2(R, R), Vec2(-R, R)});
  W.label.assign({-1, -1, -1, -1});
  {
    const Vec3& C = cams_[src].centre;
    const Vec2 c2((C - O).dot(A), (C - O).dot(B));
    const Vec2 dp(pl.dir_p.dot(A), pl.dir_p.dot(B)), dq(pl.dir_q.dot(A), pl.dir_q.dot(B));
    w_axis2_ = (dp.normalized() + dq.normalized()).normalized();
    if (!w_axis2_.allFinite()) w_axis2_ = Vec2(1, 0);
    Vec2 gp(-dp.y(), dp.x());
    if (gp.dot(dq) > 0) gp = -gp;
    ClipConvex({gp, -gp.dot(c2), pl.prev}, &W, &w_scratch_);
    Vec2 gq(-dq.y(), dq.x());
    if (gq.dot(dp) > 0) gq = -gq;
    ClipConvex({gq, -gq.dot(c2), pl.next}, &W, &w_scratch_);
  }
  for (int q : shared_) {
    if (W.v.empty()) break;
    const HalfPlane2 hp = trace(planes_[q], q);
    if (hp.g.norm() < 1e-12) {
      if (hp.h > 0) W.v.clear();
      continue;
    }
    // Slightly enlarged (1e-9 of the box) so that the sector stays conservative.
    ClipConvex({hp.g, hp.h - 1e-9 * box_.Diagonal() * hp.g.norm(), q}, &W, &w_scratch_);
  }
  if (W.v.empty()) {
    // The wedge misses the box (up to rounding): no edge on this face is
    // found from here; a neighbour that meets it still emits its edges.
    w_empty_ = true;
    for (int k = 0; k < ncam; ++k) cand_all_[k] = false;
    return;
  }
  const int nw = static_cast<int>(W.v.size());
  w_origin_ = O, w_ax_ = A, w_ay_ = B;
  w_axis3_ = w_axis2_.x() * A + w_axis2_.y() * B;
  w_valid_ = true;
  w_margin_ = 1e-7 * box_.Diagonal();
  w_s0_ = 1e300, w_s1_ = -1e300;
  for (const Vec2& v : W.v) {
    const double sv = w_axis2_.dot(v);
    w_s0_ = std::min(w_s0_, sv), w_s1_ = std::max(w_s1_, sv);
  }
  // Outward unit normals of W's (CCW) edges: go.x <= goff inside.
  w_go_.clear();
  w_goff_.clear();
  for (int j = 0; j < nw; ++j) {
    const Vec2 ej = W.v[(j + 1) % nw] - W.v[j];
    const double le = ej.norm();
    if (le == 0) continue;
    w_go_.push_back(Vec2(ej.y(), -ej.x()) / le);
    w_goff_.push_back(w_go_.back().dot(W.v[j]));
  }
  std::vector<Vec3>& W3 = w3_;
  W3.resize(nw);
  for (int k = 0; k < nw; ++k) W3[k] = O + W.v[k].x() * A + W.v[k].y() * B;
  for (int k = 0; k < ncam; ++k) {
    if (k == src) continue;
    const CamData& cd = cams_[k];
    const PolarBins* pb = &polar_[k * ncam + src];
    if (!pb->valid) continue;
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
    if (!okp || hi - lo >= kHalfTurn - 1e-3) continue;
    cand_all_[k] = false;
    // Range relative to the bins' start, padded by a bin.
    const double w = pb->span / pb->nbins;
    double r0 = a0 + lo - pb->a0;
    r0 -= kTurn * std::floor(r0 / kTurn);
    const double r1 = r0 + (hi - lo);
    ++stamp_id_;
    auto visit = [&](double from, double to) {
      const int b0 = std::max(0, static_cast<int>(std::floor(from / w)) - 1);
      const int b1 = std::min(pb->nbins - 1, static_cast<int>(std::floor(to / w)) + 1);
      for (int bb = b0; bb <= b1; ++bb)
        for (int it = pb->start[bb]; it < pb->start[bb + 1]; ++it) {
          const int ei = pb->items[it];
          if (stamp_[k][ei] != stamp_id_) stamp_[k][ei] = stamp_id_, cand_[k].push_back(ei);
        }
    };
    if (r0 <= pb->span + w || r1 >= kTurn) {
      visit(r0, r1);
      if (r1 >= kTurn) visit(0, r1 - kTurn);
    }
  }
}


bool Builder::MayMeet(int q, double* s0, double* s1) const {
  *s0 = -1e300, *s1 = 1e300;
  if (!w_valid_) return true;
  const Plane& qp = planes_[q];
  const Vec3& O = w_origin_;
  const Vec3& A = w_ax_;
  const Vec3& B = w_ay_;
  const double margin = w_margin_;
  // The trace of plane q in W's frame: q.Eval(O + x A + y B) = g.(x, y) + h.
  const Vec2 g(qp.n().dot(A), qp.n().dot(B));
  const double h = qp.n().dot(O) + qp.c[3];
  {
    // Plane q leaves every vertex of W on one side: its wedge cannot meet W.
    // (Rounding of g.v + h against q.Eval(x) is ~1e-16 m, far below the
    // 1e-7 box-diagonal margin of this conservative test.)
    int below = 0, above = 0;
    for (const Vec2& v : w_poly_.v) {
      const double f = g.dot(v) + h;
      below += f < margin;
      above += f > -margin;
    }
    if (below == 0 || above == 0) return false;
  }
  const double gn = g.norm();
  if (gn < 1e-6) return true;  // nearly parallel planes: the exact test decides
  const Vec2 dir = Vec2(-g.y(), g.x()) / gn;
  const Vec2 p0 = -h * g / (gn * gn);
  double t0 = -1e300, t1 = 1e300;
  // f0 + f1 t <= margin.
  auto clip = [&](double f0, double f1) -> bool {
    if (std::abs(f1) < 1e-300) return f0 <= margin;
    const double tc = (margin - f0) / f1;
    if (f1 > 0)
      t1 = std::min(t1, tc);
    else
      t0 = std::max(t0, tc);
    return t0 <= t1;
  };
  // q's wedge sides first (two clips that reject most misses), then W's
  // edges; the clipped range is the same in any order (max/min of the same
  // bounds).
  const Vec3 P0 = O + p0.x() * A + p0.y() * B, D = dir.x() * A + dir.y() * B;
  const Vec3& Ck = cams_[qp.camera].centre;
  const Vec3& mp = qp.side_p;
  const Vec3& mq = qp.side_q;
  if (!clip(-mp.dot(P0 - Ck), -mp.dot(D)) || !clip(-mq.dot(P0 - Ck), -mq.dot(D))) return false;
  for (size_t j = 0; j < w_go_.size(); ++j)
    if (!clip(w_go_[j].dot(p0) - w_goff_[j], w_go_[j].dot(dir))) return false;
  // W is bounded, so t0 and t1 are finite here.
  const double a0 = w_axis2_.dot(p0), ad = w_axis2_.dot(dir);
  *s0 = std::min(a0 + t0 * ad, a0 + t1 * ad);
  *s1 = std::max(a0 + t0 * ad, a0 + t1 * ad);
  return true;
}

void Builder::BuildGaps(int j, const std::vector<CandRange>& ranges) {
  Gaps& g = gaps_[j];
  g.valid = true;
  g.lo.clear();
  g.hi.clear();
  // Ranges sorted by start (the caller's order), widened by the interval
  // margin of ProcessLine, merged into their union.
  const double m = line_margin_;
  for (const CandRange& r : ranges) {
    if (!g.hi.empty() && r.s0 - m <= g.hi.back()) {
      g.hi.back() = std::max(g.hi.back(), r.s1 + m);
    } else {
      g.lo.push_back(r.s0 - m);
      g.hi.push_back(r.s1 + m);
    }
  }
  g.status.assign(g.lo.size() + 1, kGapUnknown);
}

int Builder::GapStatus(int j, double s0, double s1) {
  Gaps& g = gaps_[j];
  if (!g.valid) return -1;
  // The first merged range that ends at or after s0 (std::lower_bound on hi;
  // a linear scan for the few ranges of a face).
  const size_t n = g.hi.size();
  size_t k = 0;
  if (n <= 16) {
    while (k < n && g.hi[k] < s0) ++k;
  } else {
    k = std::lower_bound(g.hi.begin(), g.hi.end(), s0) - g.hi.begin();
  }
  if (k < n && g.lo[k] <= s1) return -1;
  signed char& st = g.status[k];
  if (st == kGapUnknown) st = static_cast<signed char>(ComputeGapStatus(j, k));
  return st;
}

int Builder::ComputeGapStatus(int j, size_t gap) {
  const Gaps& g = gaps_[j];
  const double left = gap == 0 ? w_s0_ : g.hi[gap - 1];
  const double right = gap == g.lo.size() ? w_s1_ : g.lo[gap];
  if (!(left < right)) return -1;
  // The middle of W's cross-section at the gap's middle axis coordinate.
  const double s = 0.5 * (left + right);
  const Vec2 perp(-w_axis2_.y(), w_axis2_.x());
  double t0 = 1e300, t1 = -1e300;
  const auto& v = w_poly_.v;
  const size_t nw = v.size();
  for (size_t k = 0; k < nw; ++k) {
    const Vec2& pa = v[k];
    const Vec2& pb = v[(k + 1) % nw];
    const double fa = w_axis2_.dot(pa) - s, fb = w_axis2_.dot(pb) - s;
    if ((fa <= 0) == (fb <= 0)) continue;
    const double t = perp.dot(pa + (fa / (fa - fb)) * (pb - pa));
    t0 = std::min(t0, t), t1 = std::max(t1, t);
  }
  if (!(t0 <= t1)) return -1;
  const Vec2 p = s * w_axis2_ + 0.5 * (t0 + t1) * perp;
  const Vec3 x = w_origin_ + p.x() * w_ax_ + p.y() * w_ay_;
  // Far from every edge of camera j (the slab meets none of their wedges),
  // so the float even-odd count is exact; a point within 1e-6 px of an
  // edge means the bounds above were not conservative: no decision.
  return FloatInside(j, x, planes_[w_face_].camera, 1e-6);
}

void Builder::ProcessLine(int a, int b, double s0, double s1) {
  const int ncam = static_cast<int>(cams_.size());
  const int ca = planes_[a].ConeCamera(), cb = planes_[b].ConeCamera();
  // A camera whose cone holds the whole range outside (a gap of W, see
  // Gaps): nothing on this line is kept.
  // Cameras in the order of cull_order_ (the camera that culled the last
  // line first): the set of culled lines does not depend on the order.
  if (w_valid_ && s1 < 1e299) {
    const double m = line_margin_;
    for (int oj = 0; oj < ncam; ++oj) {
      const int j = cull_order_[oj];
      if (j != ca && j != cb && GapStatus(j, s0 - m, s1 + m) == 0) {
        std::rotate(cull_order_.begin(), cull_order_.begin() + oj, cull_order_.begin() + oj + 1);
        ++res_->num_lines_culled;
        return;
      }
    }
  }
  ++res_->num_lines;
  if (NormalsParallel(planes_[a].c, planes_[b].c)) return;
  cons_.clear();
  auto add = [&](int plane, bool inside) -> bool {
    for (const Constraint& c : cons_)
      if (c.plane == plane) return c.inside == inside;
    cons_.push_back({plane, inside});
    return true;
  };
  auto add_wedge = [&](int f, int other) -> bool {
    const Plane& p = planes_[f];
    if (p.kind != PlaneKind::kCone) return true;
    if (p.prev != other && !add(p.prev, p.convex_p)) return false;
    if (p.next != other && !add(p.next, p.convex_q)) return false;
    return true;
  };
  // The viewing ray of a contour vertex (two neighbouring faces of one
  // camera): the wedge sides left are planes of the same camera, so they all
  // meet the ray at the camera centre (exact ties) and only keep its front
  // half, which the camera's near plane (a shared constraint) keeps too.
  const bool ray = planes_[a].ConeCamera() >= 0 &&
                   planes_[a].ConeCamera() == planes_[b].ConeCamera();
  if (!ray && (!add_wedge(a, b) || !add_wedge(b, a))) return;
  const size_t num_wedge = cons_.size();
  for (int s : shared_)
    if (s != a && s != b && !add(s, true)) return;
  // Predicates along the line (plane_predicates.h LinePredicates): the
  // filtered sign from the line's minors, the exact one when it is unsure.
  const LinePredicates line(planes_[a].c, planes_[b].c);
  using LV = LinePredicates::Vertex;
  auto s3 = [&](const LV& vx, int x) { return cs_.LineS3(vx, a, b, x); };
  auto s4 = [&](const LV& vx, int x, int y) {  // sign det4(a, b, x, y)
    ++res_->num_det4;
    const int s = LinePredicates::Det4Sign(vx, planes_[y].c);
    return s != LinePredicates::kUnsure ? s : S4(a, b, x, y);
  };
  // The interval of the line inside W_a and W_b: [vertex (a,b,lo), vertex (a,b,hi)].
  int lo = -1, hi = -1, slo = 0, shi = 0;
  LV vlo, vhi;
  par_.clear();
  auto consider = [&](const Constraint& c) {
    const LV vc = line.Meet(planes_[c.plane].c);
    const int s = s3(vc, c.plane);
    if (s == 0) {
      par_.push_back(c);
      return;
    }
    // Along u, n_c.X + d_c grows when s > 0: inside means below the vertex.
    // Order(c, hi) = sign det4(a, b, c, hi) * s * shi.
    if (c.inside == (s > 0)) {
      if (hi < 0 || s4(vc, c.plane, hi) * s * shi < 0) hi = c.plane, shi = s, vhi = vc;
    } else {
      if (lo < 0 || s4(vc, c.plane, lo) * s * slo > 0) lo = c.plane, slo = s, vlo = vc;
    }
  };
  // The wedge sides first. When they bound the line and both ends lie
  // strictly inside every box and near half-space (certified signs; by
  // convexity the whole interval then does), those cannot bind and are
  // skipped; an empty wedge interval is empty whatever they do.
  for (size_t i = 0; i < num_wedge; ++i) consider(cons_[i]);
  bool need_shared = true;
  if (lo >= 0 && hi >= 0) {
    if (s4(vlo, lo, hi) * slo * shi >= 0) return;
    need_shared = false;
    for (size_t i = num_wedge; i < cons_.size() && !need_shared; ++i) {
      const Vec4& sc = planes_[cons_[i].plane].c;
      res_->num_det4 += 2;
      const int t0 = LinePredicates::Det4Sign(vlo, sc), t1 = LinePredicates::Det4Sign(vhi, sc);
      need_shared = t0 == LinePredicates::kUnsure || t1 == LinePredicates::kUnsure ||
                    t0 * slo >= 0 || t1 * shi >= 0;
    }
  }
  if (need_shared)
    for (size_t i = num_wedge; i < cons_.size(); ++i) consider(cons_[i]);
  SKELCAP_CHECK(lo >= 0 && hi >= 0);  // the box bounds every line
  if (s4(vlo, lo, hi) * slo * shi >= 0) return;
  for (const Constraint& c : par_)
    if ((s4(vlo, lo, c.plane) * slo < 0) != c.inside) return;
  ++res_->num_line_intervals;

  // Crossings with the other cameras' cone faces inside the interval, and
  // the inside status of every other camera at the interval's start.
  const int src = ca >= 0 ? ca : cb;
  // The interval's ends from their homogeneous vertices when well
  // conditioned (|w| above a tenth of its magnitude bound: a few 1e-14 m),
  // else from IntersectPlanes (exact minors when nearly dependent).
  auto position = [&](const LV& v, int x) -> Vec3 {
    if (std::abs(v.v[3]) > 0.1 * v.mag[3]) return v.v.head<3>() / v.v[3];
    return IntersectPlanes(planes_[a].c, planes_[b].c, planes_[x].c);
  };
  const Vec3 xlo = position(vlo, lo);
  const Vec3 xhi = position(vhi, hi);
  cross_.clear();
  status_.assign(ncam, 1);
  int outside = 0;
  // Axis coordinates of the interval's ends in the current face's frame.
  const double sx_lo = w_valid_ ? (xlo - w_origin_).dot(w_axis3_) : 0.0;
  const double sx_hi = w_valid_ ? (xhi - w_origin_).dot(w_axis3_) : 0.0;
  const double smargin = line_margin_;
  const double margin = 1e-6;  // px: candidates farther than this cannot cross
  // Cameras in the order of cam_order_ (the camera that last rejected a
  // whole line first): a line that lies outside one camera with no crossing
  // there emits nothing, and most lines do.
  for (int oj = 0; oj < ncam; ++oj) {
    const int j = cam_order_[oj];
    if (j == ca || j == cb) continue;
    if (w_valid_) {
      // The interval in a gap of camera j: no crossing, and the status known.
      const int gs = GapStatus(j, std::min(sx_lo, sx_hi) - smargin, std::max(sx_lo, sx_hi) + smargin);
      if (gs == 0) {
        std::rotate(cam_order_.begin(), cam_order_.begin() + oj, cam_order_.begin() + oj + 1);
        return;
      }
      if (gs == 1) continue;  // status_[j] is 1 already
    }
    const size_t cross_before = cross_.size();
    const CamData& cd = cams_[j];
    const Vec3 h0 = cd.P * xlo.homogeneous(), h1 = cd.P * xhi.homogeneous();
    const Vec2 p0(h0.x() / h0.z(), h0.y() / h0.z()), p1(h1.x() / h1.z(), h1.y() / h1.z());
    const Vec2 d01 = p1 - p0;
    const double l01 = d01.norm();
    auto test = [&](int ei) {
      const CamData::Seg& sg = cd.segs[ei];
      const Vec2& ea = sg.a;
      const Vec2& eb = sg.b;
      // Signed distances of p0, p1 to the edge's line (left positive).
      const double q0 = sg.nrm.dot(p0) - sg.off, q1 = sg.nrm.dot(p1) - sg.off;
      if ((q0 > margin && q1 > margin) || (q0 < -margin && q1 < -margin)) return;
      if (l01 > margin) {
        const double r0 = Cross2(d01, ea - p0) / l01, r1 = Cross2(d01, eb - p0) / l01;
        if ((r0 > margin && r1 > margin) || (r0 < -margin && r1 < -margin)) return;
        // Beyond the ends of the segment.
        const double u0 = d01.dot(ea - p0) / l01, u1 = d01.dot(eb - p0) / l01;
        if ((u0 < -margin && u1 < -margin) || (u0 > l01 + margin && u1 > l01 + margin)) return;
      }
      const int q = sg.plane;
      const LV vq = line.Meet(planes_[q].c);
      const int sq = s3(vq, q);
      if (sq == 0) return;  // parallel to the line: no crossing
      // Strictly between lo and hi: Order(lo, q) < 0 and Order(q, hi) < 0.
      if (s4(vlo, lo, q) * slo * sq >= 0 || s4(vq, q, hi) * sq * shi >= 0) return;
      const Plane& Q = planes_[q];
      if ((s4(vq, q, Q.prev) * sq < 0) != Q.convex_p) return;
      if ((s4(vq, q, Q.next) * sq < 0) != Q.convex_q) return;
      cross_.push_back({q, j, sq > 0, sq, vq});
    };
    if (cand_all_[j]) {
      for (int ei = 0; ei < static_cast<int>(cd.edges.size()); ++ei) test(ei);
    } else if (!w_valid_) {
      for (int ei : cand_[j]) test(ei);
    } else {
      // Only the candidates whose axis range (MayMeet) overlaps the interval's.
      const std::vector<CandRange>& rng = crng_[j];
      const double from = std::min(sx_lo, sx_hi) - smargin, to = std::max(sx_lo, sx_hi) + smargin;
      auto it = std::lower_bound(rng.begin(), rng.end(), from - cmaxlen_[j],
                                 [](const CandRange& r, double v) { return r.s0 < v; });
      for (; it != rng.end() && it->s0 <= to; ++it)
        if (it->s1 >= from) test(it->ei);
      for (int ei : clong_[j]) test(ei);
    }
    // The status at the interval's start: from a gap of camera j when the
    // start lies in one (the slab is entirely inside or outside j's cone,
    // the same test that culls lines), else the vertex's own inside test.
    int st = w_valid_ ? GapStatus(j, sx_lo - smargin, sx_lo + smargin) : -1;
    if (st < 0) st = VertexInCone(j, a, b, lo, xlo, src);
    if (st < 0) return;
    if (st == 0 && cross_.size() == cross_before) {
      // Outside camera j on the whole interval.
      std::rotate(cam_order_.begin(), cam_order_.begin() + oj, cam_order_.begin() + oj + 1);
      return;
    }
    status_[j] = st;
    outside += st == 0;
  }
  std::sort(cross_.begin(), cross_.end(), [&](const Crossing& x, const Crossing& y) {
    return s4(x.v, x.plane, y.plane) * x.s3 * y.s3 < 0;
  });
  const bool in_a = InsideSide(a, b), in_b = InsideSide(b, a);
  auto emit = [&](int x, int y) {  // vertex (a,b,x) before (a,b,y) along u
    ++res_->num_segments;
    EmitLineEdge(PackKey(a, b, x), PackKey(a, b, y), a, b, in_a, in_b, 0, 0, &face_edges_);
  };
  int from = lo;
  for (const Crossing& c : cross_) {
    if (outside == 0) emit(from, c.plane);
    int& st = status_[c.camera];
    if (st == (c.exit ? 0 : 1)) {
      char buf[200];
      std::snprintf(buf, sizeof(buf),
                    "planes %d/%d: crossing camera %d's cone at plane %d disagrees with its "
                    "inside test",
                    a, b, c.camera, c.plane);
      Problem(buf);
      return;
    }
    st = c.exit ? 0 : 1;
    outside += c.exit ? 1 : -1;
    from = c.plane;
  }
  if (outside == 0) emit(from, hi);
}



}  // namespace

namespace hull_internal {
namespace {

using CdtK = CGAL::Exact_predicates_inexact_constructions_kernel;
struct CdtFaceInfo {
  int nesting = -1;
};
using CdtVb = CGAL::Triangulation_vertex_base_with_info_2<int, CdtK>;
using CdtFb = CGAL::Constrained_triangulation_face_base_2<
    CdtK, CGAL::Triangulation_face_base_with_info_2<CdtFaceInfo, CdtK>>;
using CdtTds = CGAL::Triangulation_data_structure_2<CdtVb, CdtFb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<CdtK, CdtTds,
                                                       CGAL::No_constraint_intersection_requiring_constructions_tag>;

// Triangulates one face with holes (loops of vertex ids, 2D positions `uv`);
// appends CCW triangles. Returns nullptr, or what went wrong (nothing
// appended): two constraints cross, or two vertices coincide in 2D.
const char* TriangulateWithHoles(const std::vector<std::vector<int>>& loops,
                                 const std::unordered_map<int, Vec2>& uv,
                                 std::vector<std::array<int, 3>>* tris) {
  Cdt cdt;
  try {
    for (const auto& loop : loops) {
      std::vector<Cdt::Vertex_handle> vh;
      for (int v : loop) {
        const Vec2& p = uv.at(v);
        const size_t before = cdt.number_of_vertices();
        auto h = cdt.insert(CdtK::Point_2(p.x(), p.y()));
        // Two vertices of the face at the same rounded 2D position: their
        // edge would be a constraint from a vertex to itself.
        if (cdt.number_of_vertices() == before) return "two vertices of a face coincide in its plane";
        h->info() = v;
        vh.push_back(h);
      }
      for (size_t k = 0; k < vh.size(); ++k) cdt.insert_constraint(vh[k], vh[(k + 1) % vh.size()]);
    }
  } catch (const Cdt::Intersection_of_constraints_exception&) {
    return "the loops of a face cross";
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
  return nullptr;
}

}  // namespace

void AssembleFaces(const ConeSet& cs, const std::vector<FaceEdge>& face_edges, int num_ids,
                   HullResult* res, std::string* problem) {
  const std::vector<Plane>& planes = cs.planes;
  auto Problem = [&](const std::string& what) {
    if (problem->empty()) *problem = what;
  };
  HullMesh& mesh = res->mesh;
  // Mesh vertex id + 1 per key (0: not emitted yet): by the builder's dense
  // id when the edges carry one (an array: no hashing, no 0.5 MB table to
  // clear per frame), else by key.
  KeyMap<int> out_id;
  std::vector<int> out_of_id(static_cast<size_t>(num_ids) + 1, 0);
  if (num_ids == 0) out_id.Reserve(2 * res->num_segments + 16);
  auto emit_vertex = [&](const FaceEdge& e) {
    const uint64_t key = e.a;
    int& slot = e.id_a > 0 ? out_of_id[e.id_a] : out_id.At(key);
    if (slot > 0) return slot - 1;
    const int id = static_cast<int>(mesh.vertices.size());
    slot = id + 1;
    int q[3];
    UnpackKey(key, q);
    mesh.vertices.push_back(IntersectPlanes(planes[q[0]].c, planes[q[1]].c, planes[q[2]].c));
    int p[3];
    UnpackKey(key, p);
    mesh.vertex_generators.push_back(
        {LabelOf(planes[p[0]]), LabelOf(planes[p[1]]), LabelOf(planes[p[2]])});
    return id;
  };
  const Vec3 centre = 0.5 * (cs.box.min + cs.box.max);
  std::vector<uint64_t> heads;
  std::vector<char> used;
  std::vector<int> lv, owner;
  std::vector<size_t> ls;
  std::vector<double> area;
  std::vector<Vec2> poly;
  Vec3 origin, ax, ay;
  // Position of mesh vertex v in the current face's 2D frame.
  auto UV = [&](int v) {
    const Vec3 d = mesh.vertices[v] - origin;
    return Vec2(d.dot(ax), d.dot(ay));
  };
  auto SignedLoopArea = [&](size_t l) {
    poly.clear();
    for (size_t k = ls[l]; k < ls[l + 1]; ++k) poly.push_back(UV(lv[k]));
    return SignedArea(poly);
  };
  // The received edges grouped by plane (counting sort, CSR):
  // plane p has edges[first[p] .. first[p+1]).
  std::vector<int> first(planes.size() + 1, 0);
  for (const FaceEdge& pe : face_edges) ++first[pe.plane + 1];
  size_t num_faces = 0;  // planes with edges: about one face each
  for (size_t p = 0; p < planes.size(); ++p) num_faces += first[p + 1] > 0, first[p + 1] += first[p];
  // The mesh's arrays reserved (hints: the vertices are the distinct tails).
  mesh.faces.reserve(num_faces), mesh.face_labels.reserve(num_faces);
  if (num_ids > 0) mesh.vertices.reserve(num_ids), mesh.vertex_generators.reserve(num_ids);
  std::vector<FaceEdge> edges(face_edges.size());
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (const FaceEdge& pe : face_edges) edges[fill[pe.plane]++] = pe;
  }
  for (int pid = 0; pid < static_cast<int>(planes.size()); ++pid) {
    if (first[pid] == first[pid + 1]) continue;
    const Plane& pl = planes[pid];
    {
      // 2D frame of the plane (ax x ay = n) for areas and triangulation.
      const Vec3 n = pl.n();
      origin = centre - pl.Eval(centre) * n;
      const Vec3 t = std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
      ax = (t - t.dot(n) * n).normalized();
      ay = n.cross(ax);
    }
    char buf[200];
    bool bad = false;
    // The face's edges sorted by their tail; every vertex must have one
    // edge out and one edge in.
    // (Sorted in place in the grouped copy: the tails are distinct when
    // the face is valid, so the order is the same as a sorted copy's.)
    const std::span<FaceEdge> es(edges.data() + first[pid], edges.data() + first[pid + 1]);
    std::sort(es.begin(), es.end(), [](const FaceEdge& x, const FaceEdge& y) { return x.a < y.a; });
    heads.clear();
    for (const FaceEdge& e : es) heads.push_back(e.b);
    std::sort(heads.begin(), heads.end());
    for (size_t k = 1; k < es.size() && !bad; ++k)
      bad = es[k].a == es[k - 1].a || heads[k] == heads[k - 1];
    if (bad) {
      std::snprintf(buf, sizeof(buf), "plane %d: a vertex has two edges in the same direction",
                    pid);
      Problem(buf);
      continue;
    }
    // Loops of vertex ids, flat: loop l is lv[ls[l] .. ls[l+1]).
    used.assign(es.size(), 0);
    lv.clear();
    ls.assign(1, 0);
    for (size_t first = 0; first < es.size() && !bad; ++first) {
      if (used[first]) continue;
      const uint64_t start = es[first].a;
      size_t cur = first;
      bool closed = false;
      while (true) {
        used[cur] = 1;
        lv.push_back(emit_vertex(es[cur]));
        const uint64_t to = es[cur].b;
        if (to == start) {
          closed = true;
          break;
        }
        auto it = std::lower_bound(es.begin(), es.end(), to,
                                   [](const FaceEdge& e, uint64_t v) { return e.a < v; });
        if (it == es.end() || it->a != to || used[it - es.begin()]) break;
        cur = static_cast<size_t>(it - es.begin());
      }
      if (!closed) {
        std::snprintf(buf, sizeof(buf), "plane %d: a face boundary does not close", pid);
        Problem(buf);
        bad = true;
        break;
      }
      ls.push_back(lv.size());
    }
    if (bad) continue;
    const size_t num_loops = ls.size() - 1;
    ++res->num_planes_with_faces;
    const ConeFaceLabel label = LabelOf(pl);
    if (pl.kind != PlaneKind::kCone) ++res->num_box_faces;
    if (num_loops == 1) {
      // One loop (nearly every face): no hole to assign, emitted as it is
      // whatever the sign of its float area (a sliver face's may be wrong).
      if (SignedLoopArea(0) < 0) ++res->num_sliver_faces;
      mesh.faces.emplace_back(lv.begin(), lv.end());
      mesh.face_labels.push_back(label);
      continue;
    }
    // Outer loops (positive area) and holes.
    area.resize(num_loops);
    for (size_t l = 0; l < num_loops; ++l) area[l] = SignedLoopArea(l);
    owner.assign(num_loops, -1);
    for (size_t h = 0; h < num_loops; ++h) {
      if (area[h] >= 0) continue;
      const Vec2 probe = 0.5 * (UV(lv[ls[h]]) + UV(lv[ls[h] + 1]));
      double best = 1e300;
      for (size_t o = 0; o < num_loops; ++o) {
        if (area[o] <= 0 || area[o] >= best) continue;
        Silhouette sil;
        sil.contours.resize(1);
        for (size_t k = ls[o]; k < ls[o + 1]; ++k) sil.contours[0].points.push_back(UV(lv[k]));
        if (Contains(sil, probe)) best = area[o], owner[h] = static_cast<int>(o);
      }
      // A negative loop in no outer loop is a sliver face (exact planes that
      // nearly coincide) whose float area has the wrong sign: its vertex
      // order comes from the exact topology, so it is emitted as it is.
      if (owner[h] < 0) area[h] = 0, ++res->num_sliver_faces;
    }
    for (size_t o = 0; o < num_loops; ++o) {
      if (area[o] < 0) continue;
      auto loop = [&](size_t l) { return std::vector<int>(lv.begin() + ls[l], lv.begin() + ls[l + 1]); };
      std::vector<std::vector<int>> group{loop(o)};
      for (size_t h = 0; h < num_loops; ++h)
        if (owner[h] == static_cast<int>(o)) group.push_back(loop(h));
      if (group.size() == 1) {
        mesh.faces.push_back(std::move(group[0]));
        mesh.face_labels.push_back(label);
        continue;
      }
      ++res->num_holed_faces;
      std::unordered_map<int, Vec2> uv;
      for (const auto& l : group)
        for (int v : l) uv.emplace(v, UV(v));
      std::vector<std::array<int, 3>> tris;
      if (const char* why = TriangulateWithHoles(group, uv, &tris)) {
        std::snprintf(buf, sizeof(buf), "plane %d: %s", pid, why);
        Problem(buf);
        continue;
      }
      // Every triangle corner is a hull vertex: the triangulation adds no
      // vertex (crossing constraints throw, coincident vertices are refused).
      for (const auto& tr : tris) {
        mesh.faces.push_back({tr[0], tr[1], tr[2]});
        mesh.face_labels.push_back(label);
      }
    }
  }
}

void AssembleHull(const ConeSet& cs, const std::vector<FaceEdge>& face_edges, int num_ids,
                  std::string problem, HullResult* res) {
  res->status = HullStatus::kOk;
  res->message.clear();
  if (problem.empty()) AssembleFaces(cs, face_edges, num_ids, res, &problem);
  if (!problem.empty()) {
    res->status = HullStatus::kFailed;
    res->message = problem;
    return;
  }
  if (res->mesh.faces.empty()) {
    res->status = HullStatus::kEmpty;
    res->message = "the silhouettes have no common volume";
  } else if (cs.opt.validate) {
    int parts = 0;
    const std::string why = CheckClosedManifold(res->mesh, &parts);
    res->num_parts = parts;
    if (!why.empty()) {
      res->status = HullStatus::kFailed;
      res->message = why;
    } else if (parts > 1) {
      res->status = HullStatus::kSplit;
      res->message = std::to_string(parts) + " parts";
    }
  }
}

}  // namespace hull_internal

namespace {

void Builder::Run() {
  const auto t0 = Clock::now();
  const long long exact0 = ExactPredicateCount();
  const int n = static_cast<int>(cameras_.size());
  res_->num_cameras = n;
  const bool built = cs_.Build(cameras_, sils_, opt_);
  res_->num_cone_faces = cs_.num_cone_faces;
  if (built) res_->box = box_;
  if (!built) {
    res_->status = HullStatus::kEmpty;
    res_->message = "the silhouettes have no common volume";
    res_->time_total_s = res_->time_setup_s = Seconds(t0, Clock::now());
    return;
  }
  stamp_.resize(n);
  for (int k = 0; k < n; ++k) stamp_[k].assign(cams_[k].edges.size(), 0);
  cand_.assign(n, {});
  cand_all_.assign(n, true);
  crng_.assign(n, {});
  cam_order_.resize(n);
  std::iota(cam_order_.begin(), cam_order_.end(), 0);
  cull_order_ = cam_order_;
  line_margin_ = 1e-6 * box_.Diagonal();
  clong_.assign(n, {});
  cmaxlen_.assign(n, 0.0);
  gaps_.assign(n, {});
  face_edges_.clear();
  complete_.assign(planes_.size(), 0);
  const auto t1 = Clock::now();
  res_->time_setup_s = Seconds(t0, t1);

  // Every face finds its candidate partner planes; every line (pair) is
  // computed once and hands its kept edges to both of its faces.
  // A partner plane and the axis range of its wedge inside W (MayMeet), or
  // the whole line.
  struct Partner {
    int plane;
    double s0, s1;
  };
  std::vector<Partner> partners;
  for (int pid = 0; pid < static_cast<int>(planes_.size()) && problem_.empty(); ++pid) {
    if (!active_[pid]) continue;
    FaceCandidates(pid);
    const Plane& pl = planes_[pid];
    partners.clear();
    if (pl.kind == PlaneKind::kCone) {
      partners.push_back({pl.prev, -1e300, 1e300});
      partners.push_back({pl.next, -1e300, 1e300});
    }
    for (int q : shared_)
      if (q != pid && active_[q]) partners.push_back({q, -1e300, 1e300});
    for (int k = 0; k < n; ++k) {
      if (k == pl.ConeCamera()) continue;
      const CamData& cd = cams_[k];
      auto plane_of = [&](int ei) { return cd.segs[ei].plane; };
      if (w_valid_) {
        // Keep the edges whose wedge can meet W: they are this face's
        // partners and the only crossings its lines can have in camera k.
        std::vector<int>& c = cand_[k];
        if (cand_all_[k]) {
          c.resize(cd.edges.size());
          std::iota(c.begin(), c.end(), 0);
          cand_all_[k] = false;
        }
        std::vector<CandRange>& rng = crng_[k];
        rng.clear();
        clong_[k].clear();
        size_t kept = 0;
        for (int ei : c) {
          double s0, s1;
          if (!MayMeet(plane_of(ei), &s0, &s1)) continue;
          c[kept++] = ei;
          rng.push_back({s0, s1, ei});
        }
        c.resize(kept);
        // Sorted by start once: for the gaps (their union) and the crossing
        // search (short ranges, the order kept when the long ones leave).
        std::sort(rng.begin(), rng.end(),
                  [](const CandRange& x, const CandRange& y) { return x.s0 < y.s0; });
        BuildGaps(k, rng);
        for (const CandRange& r : rng) partners.push_back({plane_of(r.ei), r.s0, r.s1});
        // Ranges longer than twice the 3rd quartile are searched linearly.
        double cap = 1e300;
        if (rng.size() >= 8) {
          lens_.clear();
          for (const CandRange& r : rng) lens_.push_back(r.s1 - r.s0);
          std::nth_element(lens_.begin(), lens_.begin() + lens_.size() * 3 / 4, lens_.end());
          cap = 2 * lens_[lens_.size() * 3 / 4];
        }
        double maxlen = 0;
        size_t short_n = 0;
        for (const CandRange& r : rng) {
          if (r.s1 - r.s0 > cap) {
            clong_[k].push_back(r.ei);
          } else {
            maxlen = std::max(maxlen, r.s1 - r.s0);
            rng[short_n++] = r;
          }
        }
        rng.resize(short_n);
        cmaxlen_[k] = maxlen;
      }
      if (w_valid_) continue;  // partners added above
      if (cand_all_[k]) {
        for (int ei = 0; ei < static_cast<int>(cd.edges.size()); ++ei)
          partners.push_back({plane_of(ei), -1e300, 1e300});
      } else {
        for (int ei : cand_[k]) partners.push_back({plane_of(ei), -1e300, 1e300});
      }
    }
    // Each line is computed by its lower face, unless that face (already
    // done) did not search its partners (its W was empty in floating point).
    // The partner tests of both faces are conservative (a pair whose exact
    // interval is not empty is a partner of both), so no line is missed.
    complete_[pid] = !w_empty_;
    for (const Partner& pt : partners) {
      const int q = pt.plane;
      if (q < pid && complete_[q]) continue;
      ProcessLine(std::min(pid, q), std::max(pid, q), pt.s0, pt.s1);
      if (!problem_.empty()) break;
    }
  }
  const auto t2 = Clock::now();
  res_->time_faces_s = Seconds(t1, t2);

  hull_internal::AssembleHull(cs_, face_edges_, 0, problem_, res_);
  const auto t3 = Clock::now();
  res_->num_exact_predicates = ExactPredicateCount() - exact0;
  res_->time_weld_s = Seconds(t2, t3);
  res_->time_total_s = Seconds(t0, t3);
}

}  // namespace

std::string CheckClosedManifold(const HullMesh& mesh, int* num_parts) {
  const int nv = static_cast<int>(mesh.vertices.size());
  // Directed half-edges a -> b with their face and the index of the next
  // half-edge of that face (b -> the vertex after b), grouped by their tail
  // a (CSR: out[first[a] .. first[a+1])).
  struct Half {
    int a, b, face, next;
  };
  std::vector<Half> half;
  {
    size_t total = 0;
    for (const auto& face : mesh.faces) total += face.size();
    half.reserve(total);
  }
  char buf[200];
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    if (face.size() < 3) {
      std::snprintf(buf, sizeof(buf), "face %zu has %zu vertices", f, face.size());
      return buf;
    }
    const int h0 = static_cast<int>(half.size());
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[k + 1 < face.size() ? k + 1 : 0];
      if (a < 0 || a >= nv || b < 0 || b >= nv || a == b) {
        std::snprintf(buf, sizeof(buf), "face %zu has a bad or repeated vertex index", f);
        return buf;
      }
      const int next = k + 1 < face.size() ? h0 + static_cast<int>(k) + 1 : h0;
      half.push_back({a, b, static_cast<int>(f), next});
    }
  }
  // out_b[i] = half[out[i]].b beside out[], so that find() scans one
  // contiguous range (the indirect reads were most of this function's time).
  std::vector<int> first(nv + 1, 0), out(half.size()), out_b(half.size());
  for (const Half& h : half) ++first[h.a + 1];
  for (int v = 0; v < nv; ++v) first[v + 1] += first[v];
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (size_t k = 0; k < half.size(); ++k) {
      const int i = fill[half[k].a]++;
      out[i] = static_cast<int>(k), out_b[i] = half[k].b;
    }
  }
  // The half-edge a -> b, or -1 (a vertex has few edges out: linear scan).
  auto find = [&](int a, int b) -> int {
    for (int i = first[a]; i < first[a + 1]; ++i)
      if (out_b[i] == b) return out[i];
    return -1;
  };
  for (int v = 0; v < nv; ++v)
    for (int i = first[v]; i < first[v + 1]; ++i)
      for (int j = first[v]; j < i; ++j)
        if (out_b[i] == out_b[j]) {
          std::snprintf(buf, sizeof(buf),
                        "edge %d->%d is used twice in the same direction (faces %d and %d)", v,
                        half[out[i]].b, std::min(half[out[i]].face, half[out[j]].face),
                        std::max(half[out[i]].face, half[out[j]].face));
          return buf;
        }
  std::vector<int> parent(mesh.faces.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int f) {
    while (parent[f] != f) f = parent[f] = parent[parent[f]];
    return f;
  };
  // opp[k]: the opposite of half-edge k (unique: no edge is used twice in
  // one direction), kept for the fans below.
  std::vector<int> opp(half.size());
  for (size_t k = 0; k < half.size(); ++k) {
    const Half& h = half[k];
    const int o = opp[k] = find(h.b, h.a);
    if (o < 0) {
      std::snprintf(buf, sizeof(buf), "edge %d->%d has no opposite edge (hole in the mesh)", h.a,
                    h.b);
      return buf;
    }
    const int fa = root(h.face), fb = root(half[o].face);
    if (fa != fb) parent[std::max(fa, fb)] = std::min(fa, fb);
  }
  // One fan per vertex: the incoming edge x -> b is followed in its face by
  // b -> next, whose opposite next -> b is the next incoming edge around b;
  // count the cycles of incoming edges at every vertex. (Every opposite
  // exists here, so cur never becomes -1.)
  std::vector<int> seen_cycles(nv, 0);
  std::vector<char> visited(half.size(), 0);
  for (size_t k = 0; k < half.size(); ++k) {
    if (visited[k]) continue;
    const int b = half[k].b;
    int cur = static_cast<int>(k);
    size_t guard = 0;
    while (cur >= 0 && !visited[cur]) {
      visited[cur] = 1;
      cur = opp[half[cur].next];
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
  res.method = options.method;
  if (options.method == HullMethod::kEpvh) {
    hull_internal::ComputeEpvhHull(cameras, silhouettes, options, &res);
  } else {
    Builder b(cameras, silhouettes, options, &res);
    b.Run();
  }
  return res;
}

}  // namespace skelcap

