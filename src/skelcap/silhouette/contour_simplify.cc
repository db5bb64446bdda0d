#include "skelcap/silhouette/contour_simplify.h"

#include <algorithm>
#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {

void ContourSimplifyOptions::Check() const {
  SKELCAP_REQUIRE(tolerance_px > 0.0 && std::isfinite(tolerance_px),
                  "ContourSimplifyOptions: tolerance_px must be > 0, got " << tolerance_px);
  SKELCAP_REQUIRE(grid_cell_px >= 2 && grid_cell_px <= 1024,
                  "ContourSimplifyOptions: grid_cell_px must be in [2, 1024], got "
                      << grid_cell_px);
}

namespace {

using Segment = ContourSimplifyWorkspace::Segment;

// Exact predicates on integer crack corners (|coordinates| < 2^30: products
// fit in int64).
int64_t Cross(const cv::Point& a, const cv::Point& b) {
  return static_cast<int64_t>(a.x) * b.y - static_cast<int64_t>(a.y) * b.x;
}
int64_t Dot(const cv::Point& a, const cv::Point& b) {
  return static_cast<int64_t>(a.x) * b.x + static_cast<int64_t>(a.y) * b.y;
}
int Orient(const cv::Point& a, const cv::Point& b, const cv::Point& c) {
  const int64_t v = Cross(b - a, c - a);
  return (v > 0) - (v < 0);
}
// c is collinear with a, b: is it on the closed segment ab?
bool WithinBox(const cv::Point& a, const cv::Point& b, const cv::Point& c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
         c.y <= std::max(a.y, b.y);
}

// Do the closed segments pq and ru meet anywhere they are not allowed to?
// Allowed: one shared endpoint and nothing else (the vertex of two adjacent
// segments, or a corner shared by two boundary passes; whether such passes
// cross is decided separately, by SharedCornerCrosses).
bool SegmentsConflict(const cv::Point& p, const cv::Point& q, const cv::Point& r,
                      const cv::Point& u) {
  if (std::max(p.x, q.x) < std::min(r.x, u.x) || std::max(r.x, u.x) < std::min(p.x, q.x) ||
      std::max(p.y, q.y) < std::min(r.y, u.y) || std::max(r.y, u.y) < std::min(p.y, q.y))
    return false;
  const bool pr = p == r, pu = p == u, qr = q == r, qu = q == u;
  const int shared = pr + pu + qr + qu;
  if (shared >= 2) return true;  // the same segment twice
  if (shared == 1) {
    // Two segments from a common point meet elsewhere only if they run
    // along the same ray.
    const cv::Point x = (pr || pu) ? p : q;
    const cv::Point y = (pr || pu) ? q : p;
    const cv::Point z = (pr || qr) ? u : r;
    return Cross(y - x, z - x) == 0 && Dot(y - x, z - x) > 0;
  }
  const int o1 = Orient(p, q, r), o2 = Orient(p, q, u);
  const int o3 = Orient(r, u, p), o4 = Orient(r, u, q);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && WithinBox(p, q, r)) || (o2 == 0 && WithinBox(p, q, u)) ||
         (o3 == 0 && WithinBox(r, u, p)) || (o4 == 0 && WithinBox(r, u, q));
}

// Angular order around a corner: is the angle from `ref` to u (turning
// towards +cross) smaller than the angle from `ref` to v? Angles in (0, 2pi);
// u and v are not along `ref`.
int Half(const cv::Point& ref, const cv::Point& v) {
  const int64_t c = Cross(ref, v);
  return c > 0 ? 0 : 1;  // c == 0 here means the opposite direction (angle pi)
}
bool AngleBefore(const cv::Point& ref, const cv::Point& u, const cv::Point& v) {
  const int hu = Half(ref, u), hv = Half(ref, v);
  if (hu != hv) return hu < hv;
  return Cross(u, v) > 0;
}

// Two boundary passes through one corner, each given by the directions to
// its previous and next vertex (four distinct rays): do they cross there?
bool SharedCornerCrosses(const cv::Point& a1, const cv::Point& b1, const cv::Point& a2,
                         const cv::Point& b2) {
  return AngleBefore(a1, a2, b1) != AngleBefore(a1, b2, b1);
}

class Repairer {
 public:
  Repairer(const std::vector<CrackContour>& contours, const ContourSimplifyOptions& options,
           ContourSimplifyWorkspace* ws, ContourSimplifyStats* stats)
      : contours_(contours), options_(options), ws_(*ws), stats_(*stats) {}

  void Run() {
    BuildGrid();
    ws_.segments.clear();
    ws_.stamp.clear();
    ws_.worklist.clear();
    ws_.corner_passes.clear();
    for (int k = 0; k < static_cast<int>(contours_.size()); ++k) {
      const int n = Size(k);
      const char* keep = Keep(k);
      int a = 0;
      for (int i = 1; i <= n; ++i)
        if (keep[i]) {
          AddSegment(k, a, i);
          a = i;
        }
    }
    initial_ = false;
    for (;;) {
      while (!ws_.worklist.empty()) {
        const int s = ws_.worklist.back();
        ws_.worklist.pop_back();
        CheckSegment(s);
      }
      if (!RepairSharedCorners()) break;
    }
  }

 private:
  int Size(int k) const { return static_cast<int>(contours_[k].corners.size()); }
  char* Keep(int k) { return ws_.keep.data() + ws_.first[k] + k; }
  const Vec2* Ring(int k) const { return ws_.points.data() + ws_.first[k]; }
  const cv::Point& Corner(int k, int i) const {
    const int n = Size(k);
    return contours_[k].corners[i == n ? 0 : i];
  }

  void BuildGrid() {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool any = false;
    for (const CrackContour& c : contours_)
      for (const cv::Point& p : c.corners) {
        if (!any) {
          x0 = x1 = p.x;
          y0 = y1 = p.y;
          any = true;
        }
        x0 = std::min(x0, p.x);
        x1 = std::max(x1, p.x);
        y0 = std::min(y0, p.y);
        y1 = std::max(y1, p.y);
      }
    cell_ = options_.grid_cell_px;
    gx0_ = x0;
    gy0_ = y0;
    cols_ = (x1 - x0) / cell_ + 1;
    rows_ = (y1 - y0) / cell_ + 1;
    const size_t cells = static_cast<size_t>(cols_) * rows_;
    if (ws_.grid.size() < cells) ws_.grid.resize(cells);
    for (size_t i = 0; i < cells; ++i) ws_.grid[i].clear();
    query_ = 0;
  }

  template <typename F>
  void ForCells(const cv::Point& p, const cv::Point& q, F&& f) {
    const int c0 = (std::min(p.x, q.x) - gx0_) / cell_, c1 = (std::max(p.x, q.x) - gx0_) / cell_;
    const int r0 = (std::min(p.y, q.y) - gy0_) / cell_, r1 = (std::max(p.y, q.y) - gy0_) / cell_;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) f(ws_.grid[static_cast<size_t>(r) * cols_ + c]);
  }

  void AddSegment(int k, int a, int b) {
    const cv::Point p = Corner(k, a), q = Corner(k, b);
    if (p == q) {
      // A chain that returns to its start (around a diagonal pixel corner)
      // must not collapse to a point: split it at once.
      const int id = static_cast<int>(ws_.segments.size());
      ws_.segments.push_back({k, a, b, false, p, q});
      ws_.stamp.push_back(0);
      ++stats_.rejected_shortcuts;
      SplitChain(id);
      return;
    }
    const int id = static_cast<int>(ws_.segments.size());
    ws_.segments.push_back({k, a, b, true, p, q});
    ws_.stamp.push_back(0);
    ForCells(p, q, [id](std::vector<int>& cell) { cell.push_back(id); });
    // The initial traced edges (chains of one edge) are not checked from
    // their side: two traced edges never meet (nor cross at a shared
    // corner), so a conflict of one involves a shortcut, whose own check
    // finds it. Every segment made later by a split is checked: it may meet
    // a shortcut that was checked before it existed.
    if (b - a >= 2 || !initial_) ws_.worklist.push_back(id);
  }

  // Keeps the farthest vertex of the segment's chain and re-simplifies both
  // halves with the tolerance; the new segments go to the worklist.
  void SplitChain(int id) {
    const Segment seg = ws_.segments[id];
    ws_.segments[id].alive = false;
    const int k = seg.contour, n = Size(k);
    const Vec2* ring = Ring(k);
    double d2;
    const int best = FarthestFromChord(ring, n, seg.a, seg.b, &d2);
    char* keep = Keep(k);
    keep[best] = 1;
    DouglasPeuckerChain(ring, n, seg.a, best, options_.tolerance_px, keep, &ws_.stack);
    DouglasPeuckerChain(ring, n, best, seg.b, options_.tolerance_px, keep, &ws_.stack);
    int a = seg.a;
    for (int i = seg.a + 1; i <= seg.b; ++i)
      if (keep[i]) {
        AddSegment(k, a, i);
        a = i;
      }
  }

  // Two segments that may touch only at one common endpoint: if that
  // endpoint is a different vertex (a second boundary pass through the same
  // corner), remember both passes for RepairSharedCorners.
  void RecordSharedCorner(const Segment& s, const Segment& t) {
    const cv::Point &p = s.p, &q = s.q, &r = t.p, &u = t.q;
    int is = -1, it = -1;
    if (p == r) is = s.a, it = t.a;
    else if (p == u) is = s.a, it = t.b;
    else if (q == r) is = s.b, it = t.a;
    else if (q == u) is = s.b, it = t.b;
    if (is < 0) return;
    const int ns = Size(s.contour), nt = Size(t.contour);
    if (is == ns) is = 0;
    if (it == nt) it = 0;
    if (s.contour == t.contour && is == it) return;  // adjacent segments of one polygon
    const int64_t key = static_cast<int64_t>(p == r || p == u ? p.y : q.y) << 32 |
                        static_cast<uint32_t>(p == r || p == u ? p.x : q.x);
    ws_.corner_passes.push_back({key, s.contour, is});
    ws_.corner_passes.push_back({key, t.contour, it});
  }

  void CheckSegment(int s) {
    if (!ws_.segments[s].alive) return;
    const Segment seg = ws_.segments[s];
    const cv::Point p = seg.p, q = seg.q;
    ++query_;
    ws_.conflicts.clear();
    ForCells(p, q, [&](const std::vector<int>& cell) {
      for (const int t : cell) {
        if (t == s || ws_.stamp[t] == query_) continue;
        ws_.stamp[t] = query_;
        const Segment& other = ws_.segments[t];
        if (!other.alive) continue;
        if (SegmentsConflict(p, q, other.p, other.q))
          ws_.conflicts.push_back(t);
        else
          RecordSharedCorner(seg, other);
      }
    });
    if (ws_.conflicts.empty()) return;
    // Conflicts in creation order: the result does not depend on the grid.
    std::sort(ws_.conflicts.begin(), ws_.conflicts.end());
    for (const int t : ws_.conflicts) {
      if (!ws_.segments[t].alive) continue;
      const Segment other = ws_.segments[t];
      if (!SegmentsConflict(p, q, other.p, other.q)) continue;  // can change only if t died
      const int span_s = seg.b - seg.a, span_t = other.b - other.a;
      int victim = span_s >= span_t ? s : t;
      if (ws_.segments[victim].b - ws_.segments[victim].a < 2) victim = victim == s ? t : s;
      if (ws_.segments[victim].b - ws_.segments[victim].a < 2) {
        ++stats_.unresolved;  // two traced edges meet: not a crack contour set
        continue;
      }
      ++stats_.rejected_shortcuts;
      SplitChain(victim);
      if (victim == s) return;
    }
  }

  // The corners kept by two boundary passes were recorded by CheckSegment
  // (two segments of different passes sharing an endpoint). Splits the
  // segments around those where the passes cross. Returns whether anything
  // was split.
  bool RepairSharedCorners() {
    auto& cp = ws_.corner_passes;
    std::sort(cp.begin(), cp.end());
    cp.erase(std::unique(cp.begin(), cp.end()), cp.end());
    stats_.shared_corners = static_cast<int>(cp.size());
    for (size_t g = 0; g < cp.size();) {
      size_t e = g + 1;
      while (e < cp.size() && cp[e].key == cp[g].key) ++e;
      passes_.clear();
      for (size_t j = g; j < e; ++j) {
        const int k = cp[j].contour, i = cp[j].index, n = Size(k);
        const char* keep = Keep(k);
        int prev = i == 0 ? n - 1 : i - 1;
        while (!keep[prev]) prev = prev == 0 ? n - 1 : prev - 1;
        int next = i + 1;
        while (!keep[next]) ++next;
        passes_.push_back({k, i, prev, next});
      }
      const cv::Point x = Corner(cp[g].contour, cp[g].index);
      g = e;
      for (size_t u = 0; u < passes_.size(); ++u)
        for (size_t v = u + 1; v < passes_.size(); ++v) {
          const auto& p1 = passes_[u];
          const auto& p2 = passes_[v];
          if (!SharedCornerCrosses(Corner(p1.k, p1.prev) - x, Corner(p1.k, p1.next) - x,
                                   Corner(p2.k, p2.prev) - x, Corner(p2.k, p2.next) - x))
            continue;
          // Split the longest splittable segment at the corner.
          int victim = -1, victim_span = 1;
          for (const auto& p : {p1, p2}) {
            const int n = Size(p.k);
            for (const int id : {FindSegment(p.k, p.prev, p.i == 0 ? n : p.i),
                                 FindSegment(p.k, p.i, p.next)}) {
              const int span = id < 0 ? 0 : ws_.segments[id].b - ws_.segments[id].a;
              if (span > victim_span) {
                victim = id;
                victim_span = span;
              }
            }
          }
          if (victim < 0) {
            ++stats_.unresolved;
            continue;
          }
          ++stats_.rejected_shortcuts;
          SplitChain(victim);
          return true;  // the worklist checks the new segments, then this runs again
        }
    }
    return false;
  }

  // The alive segment of contour k from chain index a to b (b may be n), or -1.
  int FindSegment(int k, int a, int b) const {
    const int n = Size(k);
    if (b < a) b = n;  // the closing segment ends at vertex 0 = index n
    for (int id = static_cast<int>(ws_.segments.size()) - 1; id >= 0; --id) {
      const Segment& s = ws_.segments[id];
      if (s.alive && s.contour == k && s.a == a && s.b == b) return id;
    }
    return -1;
  }

  struct PassAtCorner {
    int k, i, prev, next;
  };
  std::vector<PassAtCorner> passes_;

  const std::vector<CrackContour>& contours_;
  const ContourSimplifyOptions& options_;
  ContourSimplifyWorkspace& ws_;
  ContourSimplifyStats& stats_;
  int cell_ = 16, gx0_ = 0, gy0_ = 0, cols_ = 1, rows_ = 1;
  int query_ = 0;
  bool initial_ = true;  // making the segments of plain Douglas-Peucker
};

}  // namespace

ContourSimplifyStats SimplifyCrackContours(const std::vector<CrackContour>& contours,
                                           const ContourSimplifyOptions& options,
                                           std::vector<Contour>* out,
                                           ContourSimplifyWorkspace* workspace) {
  options.Check();
  ContourSimplifyWorkspace local;
  ContourSimplifyWorkspace& ws = workspace ? *workspace : local;
  ContourSimplifyStats stats;
  const int m = static_cast<int>(contours.size());

  // Pixel coordinates and plain Douglas-Peucker (the same calls as
  // SimplifyClosedPolygon, so the same vertices).
  ws.first.resize(m + 1);
  ws.first[0] = 0;
  for (int k = 0; k < m; ++k)
    ws.first[k + 1] = ws.first[k] + static_cast<int>(contours[k].corners.size());
  ws.points.resize(ws.first[m]);
  ws.keep.assign(ws.first[m] + m, 0);
  ws.stack.clear();
  int plain = 0;
  for (int k = 0; k < m; ++k) {
    const auto& q = contours[k].corners;
    const int n = static_cast<int>(q.size());
    SKELCAP_CHECK(n >= 1);
    Vec2* ring = ws.points.data() + ws.first[k];
    for (int i = 0; i < n; ++i) ring[i] = Vec2(q[i].x - 0.5, q[i].y - 0.5);
    char* keep = ws.keep.data() + ws.first[k] + k;
    int kept = n;
    if (n > 3) {
      const int far = FarthestRingVertex(ring, n);
      keep[0] = keep[far] = keep[n] = 1;
      DouglasPeuckerChain(ring, n, 0, far, options.tolerance_px, keep, &ws.stack);
      DouglasPeuckerChain(ring, n, far, n, options.tolerance_px, keep, &ws.stack);
      kept = static_cast<int>(std::count(keep, keep + n, 1));
    }
    if (kept < 3 || n <= 3) {
      std::fill(keep, keep + n + 1, 1);
      kept = n;
    }
    plain += kept;
  }

  if (options.keep_disjoint && m > 0) Repairer(contours, options, &ws, &stats).Run();

  out->clear();
  out->resize(m);
  for (int k = 0; k < m; ++k) {
    const int n = static_cast<int>(contours[k].corners.size());
    const Vec2* ring = ws.points.data() + ws.first[k];
    const char* keep = ws.keep.data() + ws.first[k] + k;
    Contour& c = (*out)[k];
    c.is_hole = contours[k].is_hole();
    for (int i = 0; i < n; ++i)
      if (keep[i]) c.points.push_back(ring[i]);
    stats.vertices += static_cast<int>(c.points.size());
  }
  stats.added_vertices = stats.vertices - plain;
  return stats;
}

}  // namespace skelcap
