// The cones of a visual hull problem (internal to hull/): the cleaned
// contours of every camera, one stored plane per cone face (plus a near
// plane per camera and six box planes), the bounding box, and the polar bins
// of every camera's contour edges around every other camera's epipole.
// Shared by the face-by-face builder (visual_hull.cc) and the EPVH viewing
// edges (viewing_edges.cc), so that both ask the same exact predicates
// (plane_predicates.h) of the same stored plane coefficients.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "skelcap/core/buckets.h"
#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"
#include "skelcap/hull/plane_predicates.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap::hull_internal {

// Wall-clock timings of the hull stages (HullResult, ViewingEdgesResult).
using Clock = std::chrono::steady_clock;
inline double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

inline double Cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// A full and a half turn of the pseudo-angle (AngleOf below).
constexpr double kTurn = 4.0, kHalfTurn = 2.0;

enum class PlaneKind : uint8_t { kCone, kBox, kNear };

// A plane n.X + d = 0 with n the unit outward normal of the solid it bounds,
// stored once as c = (n, d): every predicate reads these numbers.
struct Plane {
  Vec4 c = Vec4::Zero();
  PlaneKind kind = PlaneKind::kCone;
  int camera = -1, contour = -1, edge = -1;
  // Cone faces: the neighbouring cone faces of the same contour (their
  // planes contain the viewing rays through p and q) and whether the contour
  // is convex at p and at q. The wedge of the face is the part of the plane
  // inside prev's solid if convex at p (outside if reflex), and likewise for
  // next at q.
  int prev = -1, next = -1;
  bool convex_p = true, convex_q = true;
  int edge_index = -1;  // index into CamData::edges
  Vec3 dir_p = Vec3::Zero(), dir_q = Vec3::Zero();  // unit ray directions through p and q
  // In-plane normals of the wedge's sides, pointing into the wedge:
  // side_p.(X - C) >= 0 and side_q.(X - C) >= 0 inside.
  Vec3 side_p = Vec3::Zero(), side_q = Vec3::Zero();
  Vec3 n() const { return c.head<3>(); }
  double Eval(const Vec3& x) const { return c.head<3>().dot(x) + c[3]; }
  // The camera whose cone this plane bounds (-1 for box and near planes).
  int ConeCamera() const { return kind == PlaneKind::kCone ? camera : -1; }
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
  std::vector<bool> reversed;  // per contour: orientation fixed by nesting
  // Flattened edges for bins: (contour, edge).
  std::vector<std::pair<int, int>> edges;
  // Per flattened edge: its end points, its plane id, and the unit normal
  // and offset of its line (distance of x to the line = |nrm.x - off|).
  struct Seg {
    Vec2 a, b, nrm;
    double off;
    int plane;
  };
  std::vector<Seg> segs;
  // y-slab bins over all edges, for inside tests without an epipole.
  // CSR: slab s holds slab_items[slab_start[s] .. slab_start[s+1]).
  double slab_y0 = 0, slab_h = 1;
  int num_slabs = 0;
  std::vector<int> slab_start, slab_items;
  int near_plane = -1;
};

// Edges of camera k binned by angle around the epipole of camera i, over the
// angular range the silhouette covers seen from the epipole (the whole circle
// when a contour winds around it). CSR layout: bin b holds
// items[start[b] .. start[b+1]).
struct PolarBins {
  bool valid = false;
  Vec2 e = Vec2::Zero();  // epipole (finite)
  double a0 = 0;    // pseudo-angle (AngleOf) of the range start
  double span = 0;  // range width, (0, kTurn]
  int nbins = 0;
  std::vector<int> start, items;
  // Bin of an absolute angle, or -1 outside the range.
  int Bin(double angle) const {
    double r = angle - a0;
    r -= kTurn * std::floor(r / kTurn);
    if (r > span) return -1;
    return std::min(nbins - 1, static_cast<int>(r / span * nbins));
  }
};

// Angles around an epipole are pseudo-angles: the "diamond angle" of v, a
// strictly increasing function of atan2(v.y, v.x) (mod a full turn) with
// values in [0, 4) (a full turn is kTurn = 4, a half turn kHalfTurn = 2:
// the opposite direction is exactly 2 further), computed with one division
// instead of atan2. Its derivative against the true angle lies in [1/2, 1],
// so a pad of x radians is covered by a pad of x pseudo-angle units.
inline double AngleOf(const Vec2& v) {
  const double x = v.x(), y = v.y();
  if (x == 0 && y == 0) return 0.0;
  if (y >= 0) return x >= 0 ? y / (x + y) : 1.0 - x / (y - x);
  return x < 0 ? 2.0 - y / (-x - y) : 3.0 + x / (x - y);
}
// a wrapped into [-kHalfTurn, kHalfTurn).
inline double WrapPi(double a) {
  a -= kTurn * std::floor((a + kHalfTurn) / kTurn);
  return a;
}

// b modulo n, in [0, n) (the integer divisions only when b is outside).
inline int WrapBin(int b, int n) { return b >= 0 && b < n ? b : ((b % n) + n) % n; }

inline uint64_t PackKey(int a, int b, int c) {
  // The three ids sorted by three compare-exchanges (std::sort's call cost
  // showed in profiles).
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(a) << 42) | (static_cast<uint64_t>(b) << 21) |
         static_cast<uint64_t>(c);
}
// A map from vertex keys (PackKey) to small values: open addressing with
// linear probing, power-of-two capacity, at most half full, in place of
// std::unordered_map (its node allocations and modulo showed in profiles:
// ~7 % of the EPVH hull for the walk's state alone). Each key is stored
// beside its value (one cache line per look-up: the look-ups of new
// vertices miss the cache, and separate key and value arrays missed twice).
// Find() returns nullptr for a missing key; a pointer or reference into the
// map is valid until the next insertion.
template <typename V>
class KeyMap {
 public:
  void Reserve(size_t n) { Rehash(NextPow2(std::max<size_t>(64, 2 * n))); }
  // The value of key, inserted as V{} when missing.
  V& At(uint64_t key) {
    if (2 * (size_ + 1) > slots_.size()) Rehash(std::max<size_t>(64, 2 * slots_.size()));
    size_t h = Hash(key) & mask_;
    while (slots_[h].key != kEmpty && slots_[h].key != key) h = (h + 1) & mask_;
    Slot& s = slots_[h];
    if (s.key == kEmpty) s.key = key, s.val = V{}, ++size_;
    return s.val;
  }
  // Starts loading key's first slot into the cache (no effect on the map).
  void Prefetch(uint64_t key) const {
    if (!slots_.empty()) __builtin_prefetch(&slots_[Hash(key) & mask_]);
  }
  const V* Find(uint64_t key) const {
    if (slots_.empty()) return nullptr;
    size_t h = Hash(key) & mask_;
    while (slots_[h].key != kEmpty) {
      if (slots_[h].key == key) return &slots_[h].val;
      h = (h + 1) & mask_;
    }
    return nullptr;
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};  // never a PackKey (ids < 2^21)
  static size_t NextPow2(size_t n) {
    size_t p = 1;
    while (p < n) p <<= 1;
    return p;
  }
  static size_t Hash(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<size_t>(k);
  }
  struct Slot {
    uint64_t key = kEmpty;
    V val{};
  };
  void Rehash(size_t cap) {
    if (cap <= slots_.size()) return;
    std::vector<Slot> slots(cap);
    const size_t mask = cap - 1;
    for (const Slot& s : slots_) {
      if (s.key == kEmpty) continue;
      size_t h = Hash(s.key) & mask;
      while (slots[h].key != kEmpty) h = (h + 1) & mask;
      slots[h] = s;
    }
    slots_.swap(slots), mask_ = mask;
  }
  std::vector<Slot> slots_;
  size_t mask_ = 0, size_ = 0;
};

inline void UnpackKey(uint64_t key, int out[3]) {
  out[0] = static_cast<int>(key >> 42);
  out[1] = static_cast<int>((key >> 21) & ((1u << 21) - 1));
  out[2] = static_cast<int>(key & ((1u << 21) - 1));
}



// One edge's part of ConeSet::EvenOdd at the projection p, counting along
// the unit direction dir: flips *inside when the edge crosses the half-line
// from p, and records the edge in near[] / *num_near when it passes within
// tol px of p (the first 3 are kept).
inline void EvenOddEdge(const CamData::Seg& sg, const Vec2& p, const Vec2& dir, double tol,
                        bool* inside, int near[3], int* num_near) {
  const Vec2& pa = sg.a;
  const Vec2& pbb = sg.b;
  const Vec2 ab = pbb - pa;
  // Near the edge: within tol of its line (cheap) and of the segment.
  if (std::abs(sg.nrm.dot(p) - sg.off) <= 2 * tol) {
    const double t = std::clamp((p - pa).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    if ((pa + t * ab - p).norm() <= tol) {
      if (*num_near < 3) near[*num_near] = sg.plane;
      ++*num_near;
    }
  }
  const double sa = Cross2(dir, pa - p), sb = Cross2(dir, pbb - p);
  if ((sa > 0) != (sb > 0)) {
    const Vec2 y = pa + (sa / (sa - sb)) * ab;
    if ((y - p).dot(dir) > 0) *inside = !*inside;
  }
}

// The label of a plane's faces (HullMesh::face_labels).
ConeFaceLabel LabelOf(const Plane& p);

// Counters of the predicates asked (HullResult's det4 and symbolic counts).
struct PredicateCounters {
  long long det4 = 0;
  int perturbed = 0;  // exact zeros resolved by the symbolic perturbation
};

class ConeSet {
 public:
  // Cleans the contours, builds the planes, the box (HullOptions.bounding_box
  // or automatic) and the bins. Returns false when the silhouettes can have
  // no common volume (a camera without contour, an empty box). Throws
  // skelcap::Error on a non-finite contour point.
  bool Build(const std::vector<Camera>& cameras, const std::vector<Silhouette>& sils,
             const HullOptions& opt);

  // Predicates on the stored coefficients (plane_predicates.h).
  int S3(int a, int b, int c) const {
    return SignDet3(planes[a].c.head<3>(), planes[b].c.head<3>(), planes[c].c.head<3>());
  }
  // Perturbed sign of det4 (never 0).
  int S4(int a, int b, int c, int d, PredicateCounters* counters) const;
  // The same signs at vertex vx = (a, b, x) of the line a∩b
  // (LinePredicates::Meet of plane x): the line's float filter, the exact
  // sign when it is unsure. LineS4 counts one det4 in *counters.
  int LineS3(const LinePredicates::Vertex& vx, int a, int b, int x) const {
    const int s = LinePredicates::Det3Sign(vx);
    return s != LinePredicates::kUnsure ? s : S3(a, b, x);
  }
  int LineS4(const LinePredicates::Vertex& vx, int a, int b, int x, int y,
             PredicateCounters* counters) const {
    ++counters->det4;
    const int s = LinePredicates::Det4Sign(vx, planes[y].c);
    return s != LinePredicates::kUnsure ? s : S4(a, b, x, y, counters);
  }
  // Does face f's region lie on the inside of plane g along the line f n g?
  // (a cone face against its contour neighbours by the contour's convexity
  // at the shared vertex; against every other plane: yes).
  bool InsideSide(int f, int g) const {
    const Plane& p = planes[f];
    if (p.kind != PlaneKind::kCone) return true;
    if (g == p.prev) return p.convex_p;
    if (g == p.next) return p.convex_q;
    return true;
  }
  // Float even-odd count of x's projection in camera j's silhouette (0
  // behind the camera), counted along the epipolar line of camera src when
  // src >= 0 (polar bins), else along +x (slabs); edges within tol px of the
  // projection (the first 3 in near[]) are counted in *num_near; *proj
  // receives the projection.
  int EvenOdd(int j, const Vec3& x, int src, double tol, int near[3], int* num_near,
              Vec2* proj) const;
  // EvenOdd's answer, or -1 when an edge is within tol px.
  int FloatInside(int j, const Vec3& x, int src, double tol) const;
  // Exact inside test of the vertex (a, b, c) at x against camera j's cone:
  // 1 inside, 0 outside, -1 undecidable (*problem set when it was empty).
  int VertexInCone(int j, int a, int b, int c, const Vec3& x, int src,
                   PredicateCounters* counters, std::string* problem) const;
  // VertexInCone when EvenOdd's count (inside, num_near, near[] at the
  // projection p) is already known.
  int VertexInConeNear(int j, int a, int b, int c, const Vec2& p, bool inside, const int near[3],
                       int num_near, PredicateCounters* counters, std::string* problem) const;

  const std::vector<Camera>* cameras = nullptr;
  HullOptions opt;
  std::vector<CamData> cams;
  std::vector<Plane> planes;
  std::vector<PolarBins> polar;  // [k * n + i]: camera k's edges around the epipole of camera i
  Box3 box;
  int box_plane0 = -1;
  std::vector<bool> active;  // per plane: may carry a face
  std::vector<int> shared;   // box and near planes (constraints of every W)
  int num_cone_faces = 0;

 private:
  bool Setup(const std::vector<Silhouette>& sils);
  bool ComputeBox();
  void BuildBins();
};

// An edge a face receives, oriented with the face's outward normal: the
// vertex keys (PackKey of the three planes), a -> b, the face's plane, and
// the builder's dense id of vertex a (> 0, the same for every edge with
// that tail) or 0 when the builder has none (the assembly then finds a's
// mesh vertex by its key in a hash map).
struct FaceEdge {
  uint64_t a, b;
  int plane;
  int id_a;
};

// The hull edge on the line of planes a < b from the vertex kx = PackKey(a,
// b, x) to ky = PackKey(a, b, y), x before y along u = na x nb, handed to
// both faces (the one emission of both builders): face a receives it as x ->
// y when its region lies on the inside of b (in_a = ConeSet::InsideSide(a,
// b)), else y -> x; face b the other way round (in_b = InsideSide(b, a)).
// id_x, id_y: the two vertices' dense ids (FaceEdge::id_a; 0 without ids).
inline void EmitLineEdge(uint64_t kx, uint64_t ky, int a, int b, bool in_a, bool in_b, int id_x,
                         int id_y, std::vector<FaceEdge>* out) {
  out->push_back(in_a ? FaceEdge{kx, ky, a, id_x} : FaceEdge{ky, kx, a, id_y});
  out->push_back(in_b ? FaceEdge{ky, kx, b, id_y} : FaceEdge{kx, ky, b, id_x});
}

// The mesh from the edges every face received, in any order
// (visual_hull.cc; shared by the face-by-face and the EPVH builders): per
// plane the edges are sorted by their tail and linked into loops (one edge
// in and one out at every vertex, else kFailed), faces with holes are
// triangulated, vertices are computed from their three planes in id order,
// and the mesh is checked closed and 2-manifold (HullOptions::validate).
// The mesh depends only on the set of edges, not on their order. Sets
// res->status, message, mesh and the face counters; a non-empty `problem`
// (an earlier stage's failure) gives kFailed with that message.
// num_ids: the largest FaceEdge::id_a (0 when the edges carry no ids).
void AssembleHull(const ConeSet& cs, const std::vector<FaceEdge>& face_edges, int num_ids,
                  std::string problem, HullResult* res);

}  // namespace skelcap::hull_internal
