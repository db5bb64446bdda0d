#include "skelcap/hull/epvh.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "skelcap/core/buckets.h"
#include "skelcap/core/error.h"
#include "skelcap/hull/plane_predicates.h"

namespace skelcap::hull_internal {
namespace {

// A uniform grid of one camera's contour edges (pixels): cell (cx, cy) holds
// the edges whose bounding box, padded by `pad`, meets it. CSR layout, and a
// summed-area table of the non-empty cells (a box of cells without any edge
// in one look-up: nearly half of the walks' visits to a camera meet none).
struct EdgeGrid {
  double x0 = 0, y0 = 0, cell = 1, inv = 1;
  int nx = 0, ny = 0;
  std::vector<int> start, items;
  std::vector<int> sat;  // (nx + 1) x (ny + 1): non-empty cells below and left
  // The cell index along axis k (0: x, 1: y) of coordinate v, clamped to
  // the grid: clamp(floor(t), 0, n - 1) without the floor (for 0 <= t < n
  // it is the truncation; NaN gives 0 as the conversion of floor did).
  int Cell(int k, double v) const {
    const double t = (v - (k == 0 ? x0 : y0)) * inv;
    const int n = k == 0 ? nx : ny;
    if (!(t >= 0)) return 0;
    if (t >= n) return n - 1;
    return static_cast<int>(t);
  }
  // No edge in the cells [c0, c1] x [r0, r1] (inclusive).
  bool Empty(int c0, int r0, int c1, int r1) const {
    const size_t w = static_cast<size_t>(nx) + 1;
    return sat[(r1 + 1) * w + c1 + 1] - sat[r0 * w + c1 + 1] - sat[(r1 + 1) * w + c0] +
               sat[r0 * w + c0] ==
           0;
  }
  void Build(const CamData& cd, double pad) {
    double xa = 1e300, ya = 1e300, xb = -1e300, yb = -1e300, perimeter = 0;
    for (const CamData::Seg& s : cd.segs) {
      xa = std::min({xa, s.a.x(), s.b.x()}), xb = std::max({xb, s.a.x(), s.b.x()});
      ya = std::min({ya, s.a.y(), s.b.y()}), yb = std::max({yb, s.a.y(), s.b.y()});
      perimeter += (s.b - s.a).norm();
    }
    const int ne = static_cast<int>(cd.segs.size());
    // About one edge length per cell (candidates per walked edge: 29 at four
    // lengths, 12 at two, 5.6 at one), at most 256 cells a side.
    cell = std::max({1.0 * perimeter / std::max(ne, 1), (xb - xa) / 256, (yb - ya) / 256, 1e-3});
    inv = 1.0 / cell;
    x0 = xa - pad, y0 = ya - pad;
    nx = std::max(1, static_cast<int>(std::ceil((xb + pad - x0) * inv)));
    ny = std::max(1, static_cast<int>(std::ceil((yb + pad - y0) * inv)));
    auto range = [&](const CamData::Seg& s, int* c0, int* c1, int* r0, int* r1) {
      *c0 = std::clamp(static_cast<int>((std::min(s.a.x(), s.b.x()) - pad - x0) * inv), 0, nx - 1);
      *c1 = std::clamp(static_cast<int>((std::max(s.a.x(), s.b.x()) + pad - x0) * inv), 0, nx - 1);
      *r0 = std::clamp(static_cast<int>((std::min(s.a.y(), s.b.y()) - pad - y0) * inv), 0, ny - 1);
      *r1 = std::clamp(static_cast<int>((std::max(s.a.y(), s.b.y()) + pad - y0) * inv), 0, ny - 1);
    };
    std::vector<int> fill;
    FillBuckets(
        nx * ny,
        [&](auto&& put) {
          for (int ei = 0; ei < ne; ++ei) {
            int c0, c1, r0, r1;
            range(cd.segs[ei], &c0, &c1, &r0, &r1);
            for (int r = r0; r <= r1; ++r)
              for (int c = c0; c <= c1; ++c) put(r * nx + c, ei);
          }
        },
        &start, &items, &fill);
    const size_t w = static_cast<size_t>(nx) + 1;
    sat.assign(w * (ny + 1), 0);
    for (int r = 0; r < ny; ++r)
      for (int c = 0; c < nx; ++c) {
        const size_t k = static_cast<size_t>(r) * nx + c;
        sat[(r + 1) * w + c + 1] = (start[k + 1] > start[k]) + sat[r * w + c + 1] +
                                   sat[(r + 1) * w + c] - sat[r * w + c];
      }
  }
};

// A line to walk: the line of planes a < b from the vertex (a, b, z), in
// direction sgn along u = na x nb.
struct Walk {
  int a, b, z, sgn;
};

class Walker {
 public:
  Walker(const ConeSet& cs, HullResult* res) : cs_(cs), res_(res) {}
  // Walks every edge reachable from the viewing edges; appends the edges
  // of every face to *face_edges. False on an inconsistency (problem()).
  bool Run(const std::vector<LineEdge>& viewing, std::vector<FaceEdge>* face_edges);
  const std::string& problem() const { return problem_; }
  // The number of dense vertex ids handed out (FaceEdge::id_a: 1 .. this).
  int num_ids() const { return num_ids_; }

 private:
  // Walks one line; on success emits its edge and queues the lines at its
  // far vertex.
  void WalkLine(const Walk& w);
  // The edge on the line a < b from vertex (a,b,x) to (a,b,y) (x before y
  // along u), to both faces, oriented as the face-by-face builder does;
  // id_x, id_y: the two vertices' dense ids.
  void Emit(int a, int b, int x, int y, int id_x, int id_y);
  // At the vertex {p, q, r} (any order), the line p∩q leaving towards the
  // side of r that its faces keep: queued unless walked already.
  void Queue(int p, int q, int r);
  // Queue with the state *m of the vertex `key` = PackKey(p, q, r) already
  // looked up (valid: Queue inserts nothing into the map).
  void QueueAt(uint8_t* m, uint64_t key, int p, int q, int r);
  // The state of the line at a vertex (`key`, the line omitting plane
  // `omit`): kQueued once a walk from there is queued, kArrived once its
  // edge is emitted (by a walk from its other end, or as a viewing edge).
  static constexpr uint8_t kQueued = 1, kArrived = 8;
  // Per hull vertex: the state bits of its three lines and its dense id
  // (1, 2, ... in order of first sight), which the assembly uses instead of
  // hashing the vertex's key again.
  struct VertexState {
    uint8_t mark = 0;
    int id = 0;
  };
  // The state of vertex `key`, inserted (with the next id) when missing.
  VertexState& State(uint64_t key) {
    VertexState& st = marks_.At(key);
    if (st.id == 0) st.id = ++num_ids_;
    return st;
  }
  static uint8_t BitOf(uint64_t key, int omit);
  bool InsideSide(int f, int g) const { return cs_.InsideSide(f, g); }
  void Problem(const std::string& what) {
    if (problem_.empty()) problem_ = what;
  }

  const ConeSet& cs_;
  HullResult* res_;
  PredicateCounters pc_;
  std::string problem_;
  std::vector<EdgeGrid> grid_;
  std::vector<std::vector<int>> stamp_;
  int stamp_id_ = 0;
  std::vector<int> cam_order_;
  std::vector<Vec2> proj_;  // WalkLine: per camera j, the start (2 j) and end (2 j + 1) projected
  KeyMap<VertexState> marks_;  // the walk's state per hull vertex
  int num_ids_ = 0;
  std::vector<Walk> queue_;
  std::vector<FaceEdge>* out_ = nullptr;
};

uint8_t Walker::BitOf(uint64_t key, int omit) {
  int id[3];
  UnpackKey(key, id);
  return static_cast<uint8_t>(1u << (omit == id[0] ? 0 : omit == id[1] ? 1 : 2));
}

void Walker::Emit(int a, int b, int x, int y, int id_x, int id_y) {
  EmitLineEdge(PackKey(a, b, x), PackKey(a, b, y), a, b, InsideSide(a, b), InsideSide(b, a), id_x,
               id_y, out_);
  ++res_->num_segments;
}

void Walker::Queue(int p, int q, int r) {
  const uint64_t key = PackKey(p, q, r);
  QueueAt(&State(key).mark, key, p, q, r);
}

void Walker::QueueAt(uint8_t* m, uint64_t key, int p, int q, int r) {
  const uint8_t bit = BitOf(key, r);
  if (*m & (bit * (kQueued | kArrived))) return;
  *m |= bit * kQueued;
  const int a = std::min(p, q), b = std::max(p, q);
  const auto& planes = cs_.planes;
  if (planes[a].ConeCamera() >= 0 && planes[a].ConeCamera() == planes[b].ConeCamera()) {
    char buf[160];
    std::snprintf(buf, sizeof(buf),
                  "planes %d/%d/%d: a walked edge ends on a viewing ray where no viewing edge ends",
                  a, b, r);
    Problem(buf);
    return;
  }
  // Which side of r the faces on a∩b keep: a wedge side of a neighbouring
  // face of a (or b) as that face's wedge, any other plane its inside.
  const Plane& A = planes[a];
  const Plane& B = planes[b];
  bool inside = true;
  if (A.kind == PlaneKind::kCone && (r == A.prev || r == A.next)) {
    inside = InsideSide(a, r);
  } else if (B.kind == PlaneKind::kCone && (r == B.prev || r == B.next)) {
    inside = InsideSide(b, r);
  }
  // Along u = na x nb, n_r.X grows with sign det3(na, nb, nr).
  const int s = cs_.S3(a, b, r);
  if (s == 0) {
    Problem("a vertex's third plane is parallel to the line of the other two");
    return;
  }
  queue_.push_back({a, b, r, inside ? -s : s});
}

void Walker::WalkLine(const Walk& w) {
  const auto& planes = cs_.planes;
  const int a = w.a, b = w.b, z = w.z, sgn = w.sgn;
  // The start's state (the map is not changed before the edge is emitted,
  // so the pointer stays valid until then).
  const uint64_t kz = PackKey(a, b, z);
  const uint8_t z_bit = BitOf(kz, z);
  VertexState* z_state = &State(kz);
  if (z_state->mark & (z_bit * kArrived)) return;  // walked from its other end
  ++res_->num_lines;
  if (NormalsParallel(planes[a].c, planes[b].c)) {
    Problem("a walked line has parallel planes");
    return;
  }
  const LinePredicates line(planes[a].c, planes[b].c);
  using LV = LinePredicates::Vertex;
  auto s3 = [&](const LV& vx, int x) { return cs_.LineS3(vx, a, b, x); };
  // sign det4(a, b, x, y)
  auto s4 = [&](const LV& vx, int x, int y) { return cs_.LineS4(vx, a, b, x, y, &pc_); };
  auto position = [&](const LV& v, int x) -> Vec3 {
    if (std::abs(v.v[3]) > 0.1 * v.mag[3]) return v.v.head<3>() / v.v[3];
    return IntersectPlanes(planes[a].c, planes[b].c, planes[x].c);
  };
  const LV vz = line.Meet(planes[z].c);
  const int sz = s3(vz, z);
  // ahead(x): vertex (a,b,x) lies beyond the start in the walk's direction:
  // sign(t_z - t_x) = det4(a,b,z,x) s3(z) s3(x) is -sgn.
  // The line's interval end: the nearest constraint (wedge sides of a and
  // b, box and near planes) that the walk leaves.
  int e = -1, se = 0;
  LV ve{};
  auto consider = [&](int c, bool inside) {
    if (c == z || c == a || c == b) return;
    const LV vc = line.Meet(planes[c].c);
    const int sc = s3(vc, c);
    if (sc == 0) return;  // parallel: the start satisfies it, so does the whole line
    if ((sgn * sc > 0) != inside) return;  // entered moving forward: behind the start
    if (e < 0 || s4(vc, c, e) * sc * se * sgn < 0) e = c, se = sc, ve = vc;
  };
  const bool ray = planes[a].ConeCamera() >= 0 && planes[a].ConeCamera() == planes[b].ConeCamera();
  SKELCAP_CHECK(!ray);  // rays are the viewing edges, never walked
  for (int f : {a, b}) {
    const Plane& p = planes[f];
    if (p.kind != PlaneKind::kCone) continue;
    const int other = f == a ? b : a;
    if (p.prev != other) consider(p.prev, p.convex_p);
    if (p.next != other) consider(p.next, p.convex_q);
  }
  // The box and near planes. One that holds the wedge sides' end strictly
  // inside (by far more than the ~1e-12 m rounding of a vertex position)
  // cannot end the walk before that end: the start is inside it too, and a
  // half-space meets the line in one interval. So only the others are asked
  // (the end chosen is the same; most walks ask none).
  if (e >= 0) {
    const Vec3 xw = position(ve, e);
    for (int c : cs_.shared)
      if (!(planes[c].Eval(xw) < -1e-6)) consider(c, true);
  } else {
    for (int c : cs_.shared) consider(c, true);
  }
  SKELCAP_CHECK(e >= 0);  // the box bounds every line
  if (s4(vz, z, e) * sz * se != -sgn) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "planes %d/%d: a walked edge starts outside its interval (plane %d)",
                  a, b, e);
    Problem(buf);
    return;
  }
  // The far vertex's state is looked up at the end: its slot is fetched
  // now (a new vertex's slot misses the cache), and again when e changes.
  marks_.Prefetch(PackKey(a, b, e));
  // The first crossing of another camera's cone face before e.
  const int ca = planes[a].ConeCamera(), cb = planes[b].ConeCamera();
  const int n = static_cast<int>(cs_.cams.size());
  const Vec3 xs = position(vz, z);
  Vec3 xe = position(ve, e);
  int e_camera = -1;
  const double margin = 1e-6;  // px: candidates farther than this cannot cross
  // Both ends projected into every other camera first, in one loop: the
  // projections (and their divisions) are independent work that overlaps
  // here, instead of waiting ahead of each camera's branches. An end that
  // moves (a crossing found) is projected again for the cameras after it;
  // the same expressions on the same numbers, so the same bits.
  proj_.resize(2 * n);
  for (int j = 0; j < n; ++j) {
    if (j == ca || j == cb) continue;
    const Mat34& P = cs_.cams[j].P;
    const Vec3 h0 = P * xs.homogeneous(), h1 = P * xe.homogeneous();
    proj_[2 * j] = Vec2(h0.x() / h0.z(), h0.y() / h0.z());
    proj_[2 * j + 1] = Vec2(h1.x() / h1.z(), h1.y() / h1.z());
  }
  for (int oj = 0; oj < n; ++oj) {
    const int j = cam_order_[oj];
    if (j == ca || j == cb) continue;
    const CamData& cd = cs_.cams[j];
    const EdgeGrid& g = grid_[j];
    // Both ends are in front of camera j (its near plane bounds the line).
    const Vec2 p0 = proj_[2 * j];
    Vec2 p1 = proj_[2 * j + 1];
    if (e_camera >= 0) {
      const Vec3 h1 = cd.P * xe.homogeneous();
      p1 = Vec2(h1.x() / h1.z(), h1.y() / h1.z());
    }
    const Vec2 d = p1 - p0;
    // Clip the segment to the grid (padded): t in [t0, t1].
    double t0 = 0, t1 = 1;
    // The only cell the traversal can visit, when the box below is one cell.
    size_t one_cell = ~size_t{0};
    {
      const double lo[2] = {g.x0 - margin, g.y0 - margin};
      const double hi[2] = {g.x0 + g.nx * g.cell + margin, g.y0 + g.ny * g.cell + margin};
      // Both ends inside the padded grid (nearly always: the hull projects
      // into every silhouette): the loop below would leave [0, 1] as it is
      // (with a <= p0, p1 <= b, rounding is monotonic: (a - p0) / d <= 0
      // and (b - p0) / d >= 1), so it is skipped.
      const bool inside = lo[0] <= p0.x() && p0.x() <= hi[0] && lo[1] <= p0.y() &&
                          p0.y() <= hi[1] && lo[0] <= p1.x() && p1.x() <= hi[0] &&
                          lo[1] <= p1.y() && p1.y() <= hi[1];
      bool miss = false;
      for (int k = 0; k < 2 && !miss && !inside; ++k) {
        const double o = p0[k], dk = d[k];
        if (std::abs(dk) < 1e-300) {
          miss = o < lo[k] || o > hi[k];
          continue;
        }
        double ta = (lo[k] - o) / dk, tb = (hi[k] - o) / dk;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
        miss = t0 > t1;
      }
      if (miss) continue;
      // Every cell the traversal below can visit lies in the box of the
      // segment padded by the margin (its columns run from p0's to
      // p0 + d's, its rows between p0 + ta d and p0 + tb d with ta, tb in
      // [0, 1], less or more the margin): when that box holds no edge, no
      // candidate is seen and the camera is skipped.
      if (inside) {
        const Vec2 q = p0 + d;
        const int c0 = g.Cell(0, std::min(p0.x(), q.x()) - margin);
        const int c1 = g.Cell(0, std::max(p0.x(), q.x()) + margin);
        const int r0 = g.Cell(1, std::min(p0.y(), q.y()) - margin);
        const int r1 = g.Cell(1, std::max(p0.y(), q.y()) + margin);
        if (g.Empty(c0, r0, c1, r1)) continue;
        if (c0 == c1 && r0 == r1) one_cell = static_cast<size_t>(r0) * g.nx + c0;
      }
    }
    // The current segment [p0, p1] for the pre-test (renewed when p1 moves).
    Vec2 dd = p1 - p0;
    double l01 = dd.norm(), il01 = l01 > 0 ? 1.0 / l01 : 0.0;
    // One candidate edge: when it crosses the line strictly between the
    // start and the current end (and inside its wedge), it becomes the end
    // (true). (Inlined in both loops below: a call per candidate cost more
    // than the one-cell path saves.)
    auto try_edge = [&](int ei) __attribute__((always_inline)) {
      const CamData::Seg& sg = cd.segs[ei];
      const int q = sg.plane;
      if (q == z || q == e) return false;
      const double q0 = sg.nrm.dot(p0) - sg.off, q1 = sg.nrm.dot(p1) - sg.off;
      if ((q0 > margin && q1 > margin) || (q0 < -margin && q1 < -margin)) return false;
      if (l01 > margin) {
        // (Products by the inverse length: a last-bit difference
        // matters only 1e-6 px from the pre-test's limit, where no
        // crossing is; the exact tests below decide.)
        const Vec2 ea = sg.a - p0, eb = sg.b - p0;
        const double w0 = Cross2(dd, ea) * il01, w1 = Cross2(dd, eb) * il01;
        if ((w0 > margin && w1 > margin) || (w0 < -margin && w1 < -margin)) return false;
        const double v0 = dd.dot(ea) * il01, v1 = dd.dot(eb) * il01;
        if ((v0 < -margin && v1 < -margin) || (v0 > l01 + margin && v1 > l01 + margin)) return false;
      }
      const LV vq = line.Meet(planes[q].c);
      const int sq = s3(vq, q);
      if (sq == 0) return false;  // parallel to the line: no crossing
      // Strictly after the start and before the current end.
      if (s4(vz, z, q) * sz * sq != -sgn) return false;
      if (s4(vq, q, e) * sq * se != -sgn) return false;
      const Plane& Q = planes[q];
      if ((s4(vq, q, Q.prev) * sq < 0) != Q.convex_p) return false;
      if ((s4(vq, q, Q.next) * sq < 0) != Q.convex_q) return false;
      e = q, se = sq, ve = vq, e_camera = j;
      marks_.Prefetch(PackKey(a, b, e));
      xe = position(ve, e);
      const Vec3 h = cd.P * xe.homogeneous();
      p1 = Vec2(h.x() / h.z(), h.y() / h.z());
      dd = p1 - p0, l01 = dd.norm(), il01 = l01 > 0 ? 1.0 / l01 : 0.0;
      return true;
    };
    if (one_cell != ~size_t{0}) {
      // The box is one cell (about half the traversals: the projected
      // segment is ~1.7 px, a cell about one contour edge), so the
      // traversal below would visit that cell alone, once: its one column
      // holds p0 and p0 + d (t0 = 0, t1 = 1: both ends are inside), so the
      // column's t range, padded by tm >> the rounding of the column
      // boundaries, meets [0, 1], and its rows lie in the box. Its edges
      // are tried here in the same order, without the column set-up and the
      // stamps (a cell holds each edge once). (Were p0 within the margin
      // outside the grid, the traversal could skip the cell; trying its
      // edges anyway changes nothing: the exact tests reject every edge
      // that does not cross.)
      const int* it = g.items.data() + g.start[one_cell];
      const int* it_end = g.items.data() + g.start[one_cell + 1];
      res_->num_walk_candidates += it_end - it;
      for (; it != it_end; ++it) try_edge(*it);
    } else {
      // The cells along the segment in order, column by column along the
      // longer axis; the segment's end moves nearer at every crossing found.
      const int major = std::abs(d.x()) >= std::abs(d.y()) ? 0 : 1;
      const int minor = 1 - major;
      const double org[2] = {g.x0, g.y0};
      const double len = d.norm();
      const double tm = len > 0 ? margin / len : 1.0;  // the margin in t
      double t_end = 1.0;                              // the current end e, in t
      auto cell_of = [&](int k, double v) { return g.Cell(k, v); };
      const double dmaj = d[major];
      const int c_first = cell_of(major, p0[major] + t0 * dmaj);
      const int c_last = cell_of(major, p0[major] + t1 * dmaj);
      const int step = c_last >= c_first ? 1 : -1;
      ++stamp_id_;
      std::vector<int>& stamp = stamp_[j];
      const Vec2 d01 = d;
      // The parameter of the column boundary shared with the next column
      // (the same expression either way, so one division per column).
      double u_shared = 0;
      for (int c = c_first;; c += step) {
        // The t range of the segment in column c (all of it when d is ~0 on
        // the major axis), padded by the margin.
        double ta = t0, tb = t1;
        if (std::abs(dmaj) > 1e-300) {
          auto boundary = [&](int k) { return (org[major] + k * g.cell - p0[major]) / dmaj; };
          const bool first = c == c_first;
          const double u0 = step < 0 || first ? boundary(c) : u_shared;
          const double u1 = step > 0 || first ? boundary(c + 1) : u_shared;
          u_shared = step > 0 ? u1 : u0;
          ta = std::max(t0, std::min(u0, u1) - tm), tb = std::min(t1, std::max(u0, u1) + tm);
        }
        if (ta > t_end + tm) break;
        tb = std::min(tb, t_end + tm);
        if (ta <= tb) {
          const double m0 = p0[minor] + ta * d[minor], m1 = p0[minor] + tb * d[minor];
          const int r0 = cell_of(minor, std::min(m0, m1) - margin);
          const int r1 = cell_of(minor, std::max(m0, m1) + margin);
          for (int r = r0; r <= r1; ++r) {
            const int cx = major == 0 ? c : r, cy = major == 0 ? r : c;
            const size_t cell = static_cast<size_t>(cy) * g.nx + cx;
            for (int it = g.start[cell]; it < g.start[cell + 1]; ++it) {
              const int ei = g.items[it];
              if (stamp[ei] == stamp_id_) continue;
              stamp[ei] = stamp_id_;
              ++res_->num_walk_candidates;
              if (try_edge(ei)) {
                // The new end's parameter along the original segment.
                t_end = len > 0 ? std::clamp((p1 - p0).dot(d01) / (len * len), 0.0, 1.0) : 1.0;
              }
            }
          }
        }
        if (c == c_last) break;
      }
    }
    if (e_camera == j)
      std::rotate(cam_order_.begin(), cam_order_.begin() + oj, cam_order_.begin() + oj + 1);
  }
  if (e_camera >= 0 && sgn * se < 0) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "planes %d/%d: the first crossing after vertex plane %d enters camera %d's cone "
                  "(plane %d): the start was not inside it",
                  a, b, z, e_camera, e);
    Problem(buf);
    return;
  }
  ++res_->num_walked_edges;
  // The far vertex {a, b, e}: this line is done there; its other two start
  // (one map look-up for the three lines there; it invalidates z_state).
  z_state->mark |= z_bit * kArrived;
  const int z_id = z_state->id;
  const uint64_t ke = PackKey(a, b, e);
  const uint8_t e_bit = BitOf(ke, e);
  VertexState& e_state = State(ke);
  if (sgn > 0) {
    Emit(a, b, z, e, z_id, e_state.id);
  } else {
    Emit(a, b, e, z, e_state.id, z_id);
  }
  e_state.mark |= e_bit * kArrived;
  QueueAt(&e_state.mark, ke, a, e, b);
  QueueAt(&e_state.mark, ke, b, e, a);
}

bool Walker::Run(const std::vector<LineEdge>& viewing, std::vector<FaceEdge>* face_edges) {
  const int n = static_cast<int>(cs_.cams.size());
  out_ = face_edges;
  grid_.resize(n);
  stamp_.resize(n);
  for (int k = 0; k < n; ++k) {
    grid_[k].Build(cs_.cams[k], 1e-6);
    stamp_[k].assign(cs_.cams[k].segs.size(), 0);
  }
  cam_order_.resize(n);
  std::iota(cam_order_.begin(), cam_order_.end(), 0);
  marks_.Reserve(4 * viewing.size() + 16);
  // About three walked edges per viewing edge on the walk, two face edges
  // each (a hint: fewer growth copies).
  out_->reserve(out_->size() + 8 * viewing.size() + 16);
  // The viewing edges: both ends known, the ray line marked there.
  for (const LineEdge& v : viewing) {
    const uint64_t kx = PackKey(v.a, v.b, v.x), ky = PackKey(v.a, v.b, v.y);
    VertexState& sx = State(kx);
    sx.mark |= BitOf(kx, v.x) * kArrived;
    const int id_x = sx.id;  // (before the next insertion moves sx)
    VertexState& sy = State(ky);
    sy.mark |= BitOf(ky, v.y) * kArrived;
    Emit(v.a, v.b, v.x, v.y, id_x, sy.id);
  }
  for (const LineEdge& v : viewing) {
    for (int x : {v.x, v.y}) {
      Queue(v.a, x, v.b);
      Queue(v.b, x, v.a);
    }
  }
  while (!queue_.empty() && problem_.empty()) {
    const Walk w = queue_.back();
    queue_.pop_back();
    WalkLine(w);
  }
  res_->num_det4 += pc_.det4;
  res_->num_coincident_pieces += pc_.perturbed;
  return problem_.empty();
}

}  // namespace

void ComputeEpvhHull(const std::vector<Camera>& cameras,
                     const std::vector<Silhouette>& silhouettes, const HullOptions& options,
                     HullResult* res) {
  const auto t0 = Clock::now();
  const long long exact0 = ExactPredicateCount();
  res->num_cameras = static_cast<int>(cameras.size());
  ConeSet cs;
  const bool built = cs.Build(cameras, silhouettes, options);
  res->num_cone_faces = cs.num_cone_faces;
  if (!built) {
    res->status = HullStatus::kEmpty;
    res->message = "the silhouettes have no common volume";
    res->time_total_s = res->time_setup_s = Seconds(t0, Clock::now());
    return;
  }
  res->box = cs.box;
  const auto t1 = Clock::now();
  res->time_setup_s = Seconds(t0, t1);
  std::string problem;
  ViewingEdgesResult ve;
  std::vector<LineEdge> viewing;
  std::vector<FaceEdge> face_edges;
  int num_ids = 0;
  if (ClipViewingRays(cs, false, &ve, &viewing, &problem)) {
    res->num_viewing_edges = static_cast<long long>(viewing.size());
    res->num_det4 += ve.num_det4;
    res->num_coincident_pieces += ve.num_coincident_pieces;
    Walker walker(cs, res);
    if (!walker.Run(viewing, &face_edges)) problem = walker.problem();
    num_ids = walker.num_ids();
  }
  const auto t2 = Clock::now();
  res->time_faces_s = Seconds(t1, t2);
  AssembleHull(cs, face_edges, num_ids, problem, res);
  const auto t3 = Clock::now();
  res->num_exact_predicates = ExactPredicateCount() - exact0;
  res->time_weld_s = Seconds(t2, t3);
  res->time_total_s = Seconds(t0, t3);
}

}  // namespace skelcap::hull_internal
