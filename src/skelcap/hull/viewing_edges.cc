#include "skelcap/hull/viewing_edges.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>

#include "skelcap/core/error.h"
#include "skelcap/hull/cone_set.h"
#include "skelcap/hull/epvh.h"
#include "skelcap/hull/plane_predicates.h"

namespace skelcap {

std::string ViewingEdgesResult::Report() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "viewing edges: %s, %zu edges on %d of %d rays, %lld candidates, %lld crossing "
                "tests, %lld crossings, %lld inside tests (%lld fused), %lld det4, %lld exact, %d symbolic; "
                "%.3f ms (setup %.3f, rays %.3f)%s%s",
                HullStatusName(status), edges.size(), num_rays_with_edges, num_rays,
                num_candidates, num_crossing_tests, num_crossings, num_inside_tests,
                num_fused_inside_tests, num_det4,
                num_exact_predicates, num_coincident_pieces, time_total_s * 1e3,
                time_setup_s * 1e3, time_rays_s * 1e3, message.empty() ? "" : ": ",
                message.c_str());
  return buf;
}

namespace {

using hull_internal::AngleOf;
using hull_internal::CamData;
using hull_internal::ConeSet;
using hull_internal::Cross2;
using hull_internal::kTurn;
using hull_internal::LabelOf;
using hull_internal::Plane;
using hull_internal::PolarBins;
using hull_internal::Clock;
using hull_internal::Seconds;

// An end of a part of the current ray: the vertex (a, b, plane), with
// s3 = sign det3(nA, nB, n_plane) and the filtered vertex.
struct RayEnd {
  int plane;
  int s3;
  LinePredicates::Vertex v;
};
using RayPiece = std::pair<RayEnd, RayEnd>;

// A crossing of the current ray with a cone plane of another camera.
struct RayCrossing {
  int plane;
  int camera;
  bool exit;  // leaving the cone when moving along u = nA x nB
  int s3;     // sign det3(nA, nB, n_plane)
  LinePredicates::Vertex v;
};

class RayClipper {
 public:
  RayClipper(const ConeSet& cs, bool make_records, ViewingEdgesResult* res,
             std::vector<hull_internal::LineEdge>* planes)
      : cs_(cs), make_records_(make_records), res_(res), planes_out_(planes) {}
  // Every ray of every camera; false when a ray could not be decided
  // (problem() says why).
  bool Run();
  const std::string& problem() const { return problem_; }

 private:
  // The viewing ray of the contour vertex shared by cone faces `in` (the
  // edge into the vertex) and `out` (the edge out of it) of camera i.
  void ClipRay(int in, int out, int i, int contour, int vertex);
  // The contour edges of camera j that the projection [p0, p1] of an
  // interval of a ray of camera i can cross (polar bins around the
  // epipole of i), as the range [*first, *last): one polar bin's own list
  // (not copied: the single-bin copy was ~1.5 % of the EPVH hull), else
  // cand_. Returns the polar bin when the range is exactly one bin's list,
  // kNoBin when no edge lies in that direction (empty range), kSeveral
  // otherwise.
  static constexpr int kNoBin = -1, kSeveral = -2;
  int Candidates(int j, int i, const Vec2& p0, const Vec2& p1, const int** first,
                 const int** last);

  const ConeSet& cs_;
  const bool make_records_;
  ViewingEdgesResult* res_;
  std::vector<hull_internal::LineEdge>* planes_out_;
  hull_internal::PredicateCounters pc_;
  std::string problem_;
  std::vector<int> cam_order_;
  std::vector<std::vector<int>> stamp_;  // per camera, per edge: last visit
  int stamp_id_ = 0;
  std::vector<int> cand_;
  std::vector<RayCrossing> cross_;
  std::vector<RayPiece> kept_, pieces_, next_;
  std::vector<int> par_;
  // Per camera: the shared planes (lo, hi) that ended its last clipped ray.
  std::vector<std::pair<int, int>> last_ends_;
  std::vector<ViewingEdge> ray_edges_;
};

int RayClipper::Candidates(int j, int i, const Vec2& p0, const Vec2& p1, const int** first,
                           const int** last) {
  const int n = static_cast<int>(cs_.cams.size());
  const CamData& cd = cs_.cams[j];
  const PolarBins& pb = cs_.polar[j * n + i];
  const int num_edges = static_cast<int>(cd.segs.size());
  cand_.clear();
  *first = *last = cand_.data();
  auto all = [&] {
    cand_.resize(num_edges);
    std::iota(cand_.begin(), cand_.end(), 0);
    *first = cand_.data(), *last = cand_.data() + cand_.size();
    return kSeveral;
  };
  if (!pb.valid) return all();
  // The segment lies on one half-line from the epipole (the ray starts at
  // camera i's centre, which projects onto it): its direction from the
  // farther end. An edge crossing it covers that direction within the
  // rounding of the projections (~1e-12 px), far inside delta; edges are
  // binned by their arcs widened by the on-edge tolerance, edges through
  // the epipole are in every bin.
  const Vec2 d0 = p0 - pb.e, d1 = p1 - pb.e;
  const Vec2& df = d0.squaredNorm() > d1.squaredNorm() ? d0 : d1;
  const double r = df.norm();
  if (!(r > 0)) return all();
  const double delta = 1e-9 / r + 1e-12;
  const double w = pb.span / pb.nbins;
  if (2 * delta >= pb.span) return all();
  double rel = AngleOf(df) - pb.a0;
  rel -= kTurn * std::floor(rel / kTurn);
  int b0, b1;
  if (pb.span < kTurn) {
    // Outside the silhouette's angular range: no edge there.
    if (rel > pb.span + delta && rel < kTurn - delta) return kNoBin;
    if (rel > pb.span + delta) rel -= kTurn;  // just below the range start
    b0 = std::clamp(static_cast<int>(std::floor((rel - delta) / w)), 0, pb.nbins - 1);
    b1 = std::clamp(static_cast<int>(std::floor((rel + delta) / w)), 0, pb.nbins - 1);
  } else {
    b0 = static_cast<int>(std::floor((rel - delta) / w));
    b1 = static_cast<int>(std::floor((rel + delta) / w));
    if (b1 - b0 >= pb.nbins) return all();
  }
  if (b0 == b1) {
    const int bb = hull_internal::WrapBin(b0, pb.nbins);
    *first = pb.items.data() + pb.start[bb], *last = pb.items.data() + pb.start[bb + 1];
    return bb;
  }
  ++stamp_id_;
  std::vector<int>& stamp = stamp_[j];
  for (int b = b0; b <= b1; ++b) {
    const int bb = hull_internal::WrapBin(b, pb.nbins);
    for (int it = pb.start[bb]; it < pb.start[bb + 1]; ++it) {
      const int ei = pb.items[it];
      if (stamp[ei] != stamp_id_) stamp[ei] = stamp_id_, cand_.push_back(ei);
    }
  }
  *first = cand_.data(), *last = cand_.data() + cand_.size();
  return kSeveral;
}

void RayClipper::ClipRay(int in, int out, int i, int contour, int vertex) {
  const auto& planes = cs_.planes;
  const int n = static_cast<int>(cs_.cams.size());
  ++res_->num_rays;
  const int a = std::min(in, out), b = std::max(in, out);
  if (NormalsParallel(planes[a].c, planes[b].c)) return;
  const LinePredicates line(planes[a].c, planes[b].c);
  using LV = LinePredicates::Vertex;
  auto s3 = [&](const LV& vx, int x) { return cs_.LineS3(vx, a, b, x); };
  // sign det4(a, b, x, y)
  auto s4 = [&](const LV& vx, int x, int y) { return cs_.LineS4(vx, a, b, x, y, &pc_); };
  // The interval of the ray inside the box and every near half-space (the
  // near plane of camera i keeps its front half): [vertex (a,b,lo),
  // vertex (a,b,hi)] along u = na x nb.
  int lo = -1, hi = -1, slo = 0, shi = 0;
  LV vlo{}, vhi{};
  auto position = [&](const LV& v, int x) -> Vec3 {
    if (std::abs(v.v[3]) > 0.1 * v.mag[3]) return v.v.head<3>() / v.v[3];
    return IntersectPlanes(planes[a].c, planes[b].c, planes[x].c);
  };
  // The interval's ends among the planes `only` (all shared planes when
  // null), in the order of cs_.shared; false when it is empty (or a
  // parallel plane excludes the ray).
  auto clip = [&](const std::pair<int, int>* only) {
    lo = hi = -1, slo = shi = 0;
    par_.clear();
    for (int c : cs_.shared) {
      if (only && c != only->first && c != only->second) continue;
      const LV vc = line.Meet(planes[c].c);
      const int s = s3(vc, c);
      if (s == 0) {
        par_.push_back(c);
        continue;
      }
      // Inside (n.X + d < 0) lies below the vertex along u when s > 0.
      if (s > 0) {
        if (hi < 0 || s4(vc, c, hi) * s * shi < 0) hi = c, shi = s, vhi = vc;
      } else {
        if (lo < 0 || s4(vc, c, lo) * s * slo > 0) lo = c, slo = s, vlo = vc;
      }
    }
    if (lo < 0 || hi < 0) return false;
    if (s4(vlo, lo, hi) * slo * shi >= 0) return false;
    for (int c : par_)
      if (s4(vlo, lo, c) * slo >= 0) return false;  // parallel and outside
    return true;
  };
  // The rays of one camera nearly all end on the same two shared planes
  // (its near plane or a box face, and a far box face): the interval is
  // first clipped by the two that ended this camera's last ray. Every
  // other shared plane that holds both ends strictly inside (by far more
  // than the ~1e-12 m rounding of a vertex position) meets the line outside
  // the interval (a half-space meets a line in one interval, or holds it
  // whole when parallel), so it is neither end nor excludes the ray: the
  // full clip would choose the same ends. Otherwise the full clip decides.
  // An interval empty on the two planes is empty on all (more constraints
  // only shrink it).
  std::pair<int, int>& last = last_ends_[i];
  bool done = false;
  if (last.first >= 0) {
    if (!clip(&last)) {
      if (lo >= 0 && hi >= 0) return;  // empty already
    } else {
      const Vec3 xlo = position(vlo, lo), xhi = position(vhi, hi);
      done = true;
      for (int c : cs_.shared) {
        if (c == lo || c == hi) continue;
        if (!(planes[c].Eval(xlo) < -1e-6 && planes[c].Eval(xhi) < -1e-6)) {
          done = false;
          break;
        }
      }
    }
  }
  if (!done) {
    const bool kept = clip(nullptr);
    SKELCAP_CHECK(lo >= 0 && hi >= 0);  // the box bounds every line
    last = {lo, hi};
    if (!kept) return;
  }
  // The parts of the ray kept so far, sorted along u and disjoint: at
  // first [lo, hi]. Camera by camera they are cut to the parts inside its
  // cone, and a camera is searched only over the span of what is left
  // (first start to last end): crossings where another camera already
  // removed the ray are not tested (a ray crosses the other cones ~13 times
  // for ~1 kept edge).
  kept_.assign(1, {{lo, slo, vlo}, {hi, shi, vhi}});
  // x before y along u (two ends of the same plane are the same vertex).
  auto before = [&](const RayEnd& x, const RayEnd& y) {
    return x.plane != y.plane && s4(x.v, x.plane, y.plane) * x.s3 * y.s3 < 0;
  };
  const double margin = 1e-6;  // px: candidates farther than this cannot cross
  // The span's end points, computed again only when an end moved (a camera
  // that keeps the whole span leaves both).
  int xs_plane = -1, xt_plane = -1;
  Vec3 xs, xt;
  for (int oj = 0; oj < n; ++oj) {
    const int j = cam_order_[oj];
    if (j == i) continue;
    const RayEnd s = kept_.front().first, t = kept_.back().second;
    if (s.plane != xs_plane) xs = position(s.v, s.plane), xs_plane = s.plane;
    if (t.plane != xt_plane) xt = position(t.v, t.plane), xt_plane = t.plane;
    const CamData& cd = cs_.cams[j];
    // Both ends are in front of camera j (its near plane bounds the interval).
    const Vec3 h0 = cd.P * xs.homogeneous(), h1 = cd.P * xt.homogeneous();
    const Vec2 p0(h0.x() / h0.z(), h0.y() / h0.z()), p1(h1.x() / h1.z(), h1.y() / h1.z());
    const Vec2 d01 = p1 - p0;
    const double l01 = d01.norm(), il01 = l01 > 0 ? 1.0 / l01 : 0.0;
    const int *cand_first, *cand_last;
    const int cbin = Candidates(j, i, p0, p1, &cand_first, &cand_last);
    res_->num_candidates += static_cast<long long>(cand_last - cand_first);
    // The status at the span's start in the same scan when the candidates
    // are exactly the list ConeSet::EvenOdd counts at p0 (the polar bin of
    // p0's direction): the same float operations on the same edges, so the
    // same answer as ConeSet::VertexInCone (which is asked when they differ).
    const PolarBins& pb = cs_.polar[j * n + i];
    const Vec2 dir0 = p0 - pb.e;
    const bool fused = pb.valid && dir0.squaredNorm() != 0 && h0.z() > 0 && cbin != kSeveral &&
                       pb.Bin(AngleOf(dir0)) == cbin;
    const Vec2 udir0 = fused ? dir0.normalized() : Vec2::Zero();
    const double tol = cs_.opt.on_edge_tolerance_px;
    bool inside = false;
    int near[3], num_near = 0;
    cross_.clear();
    for (const int* it = cand_first; it != cand_last; ++it) {
      const CamData::Seg& sg = cd.segs[*it];
      if (fused) hull_internal::EvenOddEdge(sg, p0, udir0, tol, &inside, near, &num_near);
      const double q0 = sg.nrm.dot(p0) - sg.off, q1 = sg.nrm.dot(p1) - sg.off;
      if ((q0 > margin && q1 > margin) || (q0 < -margin && q1 < -margin)) continue;
      if (l01 > margin) {
        // Products by the inverse length (a last-bit difference matters
        // only 1e-6 px from the pre-test's limit; the exact tests decide).
        const Vec2 ea = sg.a - p0, eb = sg.b - p0;
        const double r0 = Cross2(d01, ea) * il01, r1 = Cross2(d01, eb) * il01;
        if ((r0 > margin && r1 > margin) || (r0 < -margin && r1 < -margin)) continue;
        const double u0 = d01.dot(ea) * il01, u1 = d01.dot(eb) * il01;
        if ((u0 < -margin && u1 < -margin) || (u0 > l01 + margin && u1 > l01 + margin)) continue;
      }
      ++res_->num_crossing_tests;
      const int q = sg.plane;
      const LV vq = line.Meet(planes[q].c);
      const int sq = s3(vq, q);
      if (sq == 0) continue;  // parallel to the ray: no crossing
      // Strictly between the span's ends s and t, and inside q's wedge.
      if (s4(s.v, s.plane, q) * s.s3 * sq >= 0 || s4(vq, q, t.plane) * sq * t.s3 >= 0) continue;
      const Plane& Q = planes[q];
      if ((s4(vq, q, Q.prev) * sq < 0) != Q.convex_p) continue;
      if ((s4(vq, q, Q.next) * sq < 0) != Q.convex_q) continue;
      cross_.push_back({q, j, sq > 0, sq, vq});
    }
    ++res_->num_inside_tests;
    int st = fused ? cs_.VertexInConeNear(j, a, b, s.plane, p0, inside, near, num_near, &pc_, &problem_)
                   : cs_.VertexInCone(j, a, b, s.plane, xs, i, &pc_, &problem_);
    res_->num_fused_inside_tests += fused;
    if (st < 0) return;
    res_->num_crossings += static_cast<long long>(cross_.size());
    std::sort(cross_.begin(), cross_.end(), [&](const RayCrossing& x, const RayCrossing& y) {
      return s4(x.v, x.plane, y.plane) * x.s3 * y.s3 < 0;
    });
    // Inside camera j's cone all along [s, t]: the kept parts stay.
    if (cross_.empty() && st == 1) continue;
    // The parts of [s, t] inside camera j's cone.
    pieces_.clear();
    RayEnd from = s;
    for (const RayCrossing& c : cross_) {
      if (st == (c.exit ? 0 : 1)) {
        char buf[200];
        std::snprintf(buf, sizeof(buf),
                      "camera %d, contour %d, vertex %d: the ray's crossing of camera %d's cone "
                      "(plane %d) disagrees with its inside test",
                      i, contour, vertex, c.camera, c.plane);
        if (problem_.empty()) problem_ = buf;
        return;
      }
      const RayEnd here{c.plane, c.s3, c.v};
      if (c.exit) pieces_.push_back({from, here});
      from = here;
      st = c.exit ? 0 : 1;
    }
    if (st == 1) pieces_.push_back({from, t});
    // Kept = kept ∩ pieces (two sorted lists of disjoint intervals).
    next_.clear();
    for (size_t k = 0, m = 0; k < kept_.size() && m < pieces_.size();) {
      const auto& x = kept_[k];
      const auto& y = pieces_[m];
      const RayEnd& l = before(x.first, y.first) ? y.first : x.first;
      const RayEnd& h = before(x.second, y.second) ? x.second : y.second;
      if (before(l, h)) next_.push_back({l, h});
      if (before(x.second, y.second)) {
        ++k;
      } else if (before(y.second, x.second)) {
        ++m;
      } else {
        ++k, ++m;
      }
    }
    kept_.swap(next_);
    if (kept_.empty()) {
      // Nothing left; that camera first next time.
      std::rotate(cam_order_.begin(), cam_order_.begin() + oj, cam_order_.begin() + oj + 1);
      return;
    }
  }
  ++res_->num_rays_with_edges;
  if (planes_out_)
    for (const auto& piece : kept_) planes_out_->push_back({a, b, piece.first.plane, piece.second.plane});
  if (!make_records_) return;
  ray_edges_.clear();
  for (const auto& piece : kept_) {
    // Vertex (a,b,x) before (a,b,y) along u.
    const int x = piece.first.plane, y = piece.second.plane;
    ViewingEdge e;
    e.camera = i;
    e.contour = contour;
    e.vertex = vertex;
    e.face_in = LabelOf(planes[in]);
    e.face_out = LabelOf(planes[out]);
    e.start_label = LabelOf(planes[x]);
    e.end_label = LabelOf(planes[y]);
    // As HullMesh's vertices: the three planes in id order.
    auto at = [&](int z) {
      int id[3] = {a, b, z};
      std::sort(id, id + 3);
      return IntersectPlanes(planes[id[0]].c, planes[id[1]].c, planes[id[2]].c);
    };
    e.start = at(x);
    e.end = at(y);
    ray_edges_.push_back(e);
  }
  // From the camera outwards: u = na x nb against the ray's direction (the
  // ray through the vertex, unit, well conditioned against u).
  const Vec3 u = planes[a].n().cross(planes[b].n());
  if (u.dot(planes[out].dir_p) < 0) {
    std::reverse(ray_edges_.begin(), ray_edges_.end());
    for (ViewingEdge& e : ray_edges_) std::swap(e.start, e.end), std::swap(e.start_label, e.end_label);
  }
  res_->edges.insert(res_->edges.end(), ray_edges_.begin(), ray_edges_.end());
}

bool RayClipper::Run() {
  const int n = static_cast<int>(cs_.cams.size());
  cam_order_.resize(n);
  std::iota(cam_order_.begin(), cam_order_.end(), 0);
  stamp_.resize(n);
  for (int k = 0; k < n; ++k) stamp_[k].assign(cs_.cams[k].segs.size(), 0);
  last_ends_.assign(n, {-1, -1});
  for (int i = 0; i < n && problem_.empty(); ++i) {
    const CamData& cd = cs_.cams[i];
    for (size_t c = 0; c < cd.contours.size() && problem_.empty(); ++c) {
      const int m = static_cast<int>(cd.contours[c].size());
      for (int e = 0; e < m && problem_.empty(); ++e) {
        // The vertex p of edge e: the ray between its face and the previous one.
        const int out = cd.first_plane[c] + e;
        ClipRay(cs_.planes[out].prev, out, i, cd.orig_contour[c], cd.orig_index[c][e]);
      }
    }
  }
  res_->num_det4 = pc_.det4;
  res_->num_coincident_pieces = pc_.perturbed;
  return problem_.empty();
}

}  // namespace

bool hull_internal::ClipViewingRays(const ConeSet& cs, bool make_records, ViewingEdgesResult* res,
                                    std::vector<hull_internal::LineEdge>* planes,
                                    std::string* problem) {
  RayClipper clipper(cs, make_records, res, planes);
  const bool ok = clipper.Run();
  if (!ok) *problem = clipper.problem();
  return ok;
}

ViewingEdgesResult ComputeViewingEdges(const std::vector<Camera>& cameras,
                                       const std::vector<Silhouette>& silhouettes,
                                       const HullOptions& options) {
  options.Check();
  SKELCAP_REQUIRE(cameras.size() >= 2, "the viewing edges need at least two cameras, got "
                                           << cameras.size());
  SKELCAP_REQUIRE(cameras.size() == silhouettes.size(),
                  "got " << cameras.size() << " cameras but " << silhouettes.size()
                         << " silhouettes");
  for (const Camera& c : cameras) c.Check();
  ViewingEdgesResult res;
  const auto t0 = Clock::now();
  const long long exact0 = ExactPredicateCount();
  res.num_cameras = static_cast<int>(cameras.size());
  ConeSet cs;
  if (!cs.Build(cameras, silhouettes, options)) {
    res.status = HullStatus::kEmpty;
    res.message = "the silhouettes have no common volume";
    res.time_total_s = res.time_setup_s = Seconds(t0, Clock::now());
    return res;
  }
  const auto t1 = Clock::now();
  std::string problem;
  if (hull_internal::ClipViewingRays(cs, true, &res, nullptr, &problem)) {
    res.status = HullStatus::kOk;
    res.message.clear();
  } else {
    res.status = HullStatus::kFailed;
    res.message = problem;
  }
  const auto t2 = Clock::now();
  res.num_exact_predicates = ExactPredicateCount() - exact0;
  res.time_setup_s = Seconds(t0, t1);
  res.time_rays_s = Seconds(t1, t2);
  res.time_total_s = Seconds(t0, t2);
  return res;
}

}  // namespace skelcap
