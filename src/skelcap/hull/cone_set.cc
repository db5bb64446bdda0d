#include "skelcap/hull/cone_set.h"

#include <algorithm>
#include <numeric>

#include "skelcap/core/error.h"

namespace skelcap::hull_internal {
namespace {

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
      const Vec2& c = p[i + 1 == n ? 0 : i + 1];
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
// point is moved by kSeparationPx along its angle bisector (see below): the
// silhouettes change by ~1e-7 px^2 and the cones no longer touch.
constexpr double kSeparationPx = 1e-7;
void SeparateTouchingVertices(std::vector<std::vector<Vec2>>* contours, double eps) {
  // The rounded points of every contour, sorted: a point is repeated when
  // its key occurs twice (a sorted vector rather than a std::map: one
  // allocation, no tree).
  using Key = std::pair<double, double>;
  auto key = [eps](const Vec2& p) {
    const double q = std::max(eps, 1e-12);
    return Key(std::round(p.x() / q), std::round(p.y() / q));
  };
  std::vector<Key> keys;
  for (const auto& c : *contours)
    for (const Vec2& p : c) keys.push_back(key(p));
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) == keys.end()) return;  // nothing repeated
  auto repeated = [&](const Vec2& p) {
    const auto r = std::equal_range(keys.begin(), keys.end(), key(p));
    return r.second - r.first >= 2;
  };
  for (auto& c : *contours) {
    const size_t n = c.size();
    std::vector<Vec2> moved = c;
    for (size_t i = 0; i < n; ++i) {
      if (!repeated(c[i])) continue;
      const Vec2 a = (c[i] - c[(i + n - 1) % n]).normalized();
      const Vec2 b = (c[(i + 1) % n] - c[i]).normalized();
      // Inside is on the left, (-dy, dx), of every edge. A convex copy moves
      // into its region, a reflex one out of it: either way into the quarter
      // it owns, so that two copies (two pixels or two holes touching at a
      // corner) move apart instead of overlapping.
      Vec2 dir = Vec2(-a.y(), a.x()) + Vec2(-b.y(), b.x());
      if (dir.norm() < 1e-6) dir = Vec2(-a.y(), a.x());
      if (Cross2(a, b) < 0) dir = -dir;
      moved[i] = c[i] + kSeparationPx * dir.normalized();
    }
    c.swap(moved);
  }
}

// A contour vertex may also lie on an edge of another contour (or on a
// non-adjacent edge of its own), strictly between the edge's ends: Douglas-
// Peucker keeps pixel corners, so a simplified outer boundary can pass
// exactly through the corner of a hole inside it. The cones then touch along
// the vertex's viewing ray, and the rounded plane of the edge leaves the
// vertex on either side of it by ~1e-16: when outside, the hole pokes out of
// the silhouette by that much, its cone faces there are no longer on the
// silhouette's boundary, and a face receives loops that cross. Such a vertex
// is moved by kSeparationPx away from the edge, to the side where its two
// neighbours lie (the side its contour occupies; contours do not cross), so
// that the contours no longer touch. Edges that overlap along a line (a 1 px
// hole whose side lies on the simplified outer boundary) are separated the
// same way: the end points of each that lie inside the other move off it,
// leaving a 1e-7 px sliver. Returns the number of vertices moved.
int SeparateVerticesOnEdges(std::vector<std::vector<Vec2>>* contours) {
  auto& cs = *contours;
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  size_t num_edges = 0;
  for (const auto& c : cs) {
    num_edges += c.size();
    for (const Vec2& p : c) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  if (num_edges == 0) return 0;
  // Edges binned on a uniform grid by their bounding boxes (widened by the
  // contact distance); each vertex is tested against the edges of its cell.
  const double touch = kSeparationPx;
  const double cell = std::max({(hi - lo).maxCoeff() / 64.0, 1e-6});
  const int nx = static_cast<int>((hi.x() - lo.x()) / cell) + 1;
  const int ny = static_cast<int>((hi.y() - lo.y()) / cell) + 1;
  auto cx = [&](double x) { return std::clamp(static_cast<int>((x - lo.x()) / cell), 0, nx - 1); };
  auto cy = [&](double y) { return std::clamp(static_cast<int>((y - lo.y()) / cell), 0, ny - 1); };
  // Cell k holds items[start[k] .. start[k+1]): edge = contour << 20 |
  // index, in increasing order (a counting sort, filled in edge order: the
  // order a sort of (cell, edge) pairs gives).
  auto for_cells = [&](auto&& f) {
    for (size_t c = 0; c < cs.size(); ++c)
      for (size_t i = 0; i < cs[c].size(); ++i) {
        const Vec2& a = cs[c][i];
        const Vec2& b = cs[c][i + 1 == cs[c].size() ? 0 : i + 1];
        for (int y = cy(std::min(a.y(), b.y()) - touch); y <= cy(std::max(a.y(), b.y()) + touch); ++y)
          for (int x = cx(std::min(a.x(), b.x()) - touch); x <= cx(std::max(a.x(), b.x()) + touch); ++x)
            f(y * nx + x, static_cast<int>((c << 20) | i));
      }
  };
  std::vector<int> start, items, fill;
  FillBuckets(nx * ny, for_cells, &start, &items, &fill);
  std::vector<std::vector<Vec2>> moved = cs;
  int num_moved = 0;
  for (size_t c = 0; c < cs.size(); ++c) {
    const size_t n = cs[c].size();
    for (size_t i = 0; i < n; ++i) {
      const Vec2& v = cs[c][i];
      const int key = cy(v.y()) * nx + cx(v.x());
      for (int it = start[key]; it < start[key + 1]; ++it) {
        const size_t ec = static_cast<size_t>(items[it]) >> 20;
        const size_t ei = static_cast<size_t>(items[it]) & ((1u << 20) - 1);
        const size_t m = cs[ec].size();
        if (ec == c && (ei == i || (ei + 1) % m == i)) continue;  // its own edges
        const Vec2& a = cs[ec][ei];
        const Vec2& b = cs[ec][(ei + 1) % m];
        const Vec2 ab = b - a;
        const double len = ab.norm();
        if (len <= 2 * touch) continue;
        const Vec2 nrm(-ab.y() / len, ab.x() / len);
        const double dist = nrm.dot(v - a);
        const double t = ab.dot(v - a) / (len * len);
        // Strictly inside the edge (an end point in contact is a touching
        // vertex pair, SeparateTouchingVertices) and within the contact distance.
        if (std::abs(dist) >= touch || t * len <= touch || (1 - t) * len <= touch) continue;
        const double sp = nrm.dot(cs[c][(i + n - 1) % n] - a);
        const double sn = nrm.dot(cs[c][(i + 1) % n] - a);
        // The side of the edge the contour occupies at v: where its
        // neighbours lie; a neighbour on the edge's line (two edges that
        // overlap along a line) does not vote; neighbours on both sides
        // (contours that cross) leave v where it is.
        const int cp = sp > touch ? 1 : sp < -touch ? -1 : 0;
        const int cn = sn > touch ? 1 : sn < -touch ? -1 : 0;
        if (cp * cn < 0 || cp + cn == 0) continue;
        moved[c][i] = v + ((cp + cn > 0 ? touch : -touch) - dist) * nrm;
        ++num_moved;
        break;
      }
    }
  }
  cs.swap(moved);
  return num_moved;
}


}  // namespace

// Vertices of the convex polytope {x : A x + b <= 0} by brute force over plane
// triples (few planes). The half-space that rejected the last candidate is
// tried first (most candidates are rejected, mostly by the same few); the
// verdict is the same in any order.
static std::vector<Vec3> PolytopeVertices(const std::vector<Vec4>& hs, double tol) {
  std::vector<Vec3> out;
  const size_t m = hs.size();
  size_t last = 0;
  auto violates = [&](size_t j, const Vec3& x) { return !(hs[j].head<3>().dot(x) + hs[j][3] <= tol); };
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
        if (violates(last, x)) continue;
        bool ok = true;
        for (size_t j = 0; j < m && ok; ++j)
          if (j != last && violates(j, x)) ok = false, last = j;
        if (ok) out.push_back(x);
      }
  return out;
}

bool ConeSet::ComputeBox() {
  const int n = static_cast<int>(cams.size());
  // A big box around the cameras so that the pyramids' intersection is bounded.
  Vec3 lo = cams[0].centre, hi = cams[0].centre;
  for (const CamData& cd : cams) lo = lo.cwiseMin(cd.centre), hi = hi.cwiseMax(cd.centre);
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
    Vec2 mn = cams[k].contours[0][0], mx = mn;
    for (const auto& c : cams[k].contours)
      for (const Vec2& p : c) mn = mn.cwiseMin(p), mx = mx.cwiseMax(p);
    const Vec2 corner[4] = {mn, Vec2(mx.x(), mn.y()), mx, Vec2(mn.x(), mx.y())};
    Vec3 dir[4];
    for (int j = 0; j < 4; ++j) dir[j] = (*cameras)[k].RayDirectionIdeal(corner[j]);
    for (int j = 0; j < 4; ++j) {
      Vec3 nrm = dir[(j + 1) % 4].cross(dir[j]);
      if (nrm.norm() == 0) continue;
      nrm.normalize();
      hs.push_back(Vec4(nrm.x(), nrm.y(), nrm.z(), -nrm.dot(cams[k].centre)));
    }
    const Plane& np = planes[cams[k].near_plane];
    hs.push_back(np.c);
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
  box = autobox;
  std::array<bool, 6> user_side{};
  if (!opt.bounding_box.IsEmpty()) {
    for (int a = 0; a < 3; ++a) {
      if (opt.bounding_box.min[a] > box.min[a]) box.min[a] = opt.bounding_box.min[a], user_side[2 * a] = true;
      if (opt.bounding_box.max[a] < box.max[a]) box.max[a] = opt.bounding_box.max[a], user_side[2 * a + 1] = true;
    }
    if (box.IsEmpty()) return false;
  }
  box_plane0 = static_cast<int>(planes.size());
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s) {
      Plane pl;
      pl.kind = PlaneKind::kBox;
      pl.edge = 2 * a + s;
      pl.c = Vec4::Zero();
      pl.c[a] = s == 0 ? -1 : 1;
      pl.c[3] = s == 0 ? box.min[a] : -box.max[a];
      planes.push_back(pl);
    }
  active.assign(planes.size(), true);
  for (int b = 0; b < 6; ++b) active[box_plane0 + b] = user_side[b];
  // A near plane can carry a face only if the polytope reaches it.
  for (int k = 0; k < n; ++k) {
    double min_depth = 1e300;
    for (const Vec3& v : verts) min_depth = std::min(min_depth, cams[k].axis.dot(v - cams[k].centre));
    active[cams[k].near_plane] = min_depth <= opt.near_plane_m * (1 + 1e-6) + 1e-9 * span;
  }
  return true;
}


ConeFaceLabel LabelOf(const Plane& p) {
  switch (p.kind) {
    case PlaneKind::kCone: return {p.camera, p.contour, p.edge};
    case PlaneKind::kBox: return {-1, -1, p.edge};
    case PlaneKind::kNear: return {p.camera, -1, -1};
  }
  return {};
}

bool ConeSet::Setup(const std::vector<Silhouette>& sils) {
  const int n = static_cast<int>((*cameras).size());
  cams.resize(n);
  for (int k = 0; k < n; ++k) {
    const Camera& cam = (*cameras)[k];
    CamData& cd = cams[k];
    cd.P = cam.ProjectionMatrix();
    cd.centre = cam.Centre();
    cd.axis = cam.ViewDirection();
    for (size_t c = 0; c < sils[k].contours.size(); ++c) {
      std::vector<Vec2> pts = sils[k].contours[c].points;
      for (const Vec2& p : pts)
        SKELCAP_REQUIRE(p.allFinite(), "camera '" << cam.name << "': contour " << c
                                                  << " has a non-finite point");
      std::vector<int> orig(pts.size());
      std::iota(orig.begin(), orig.end(), 0);
      if (!CleanContour(&pts, &orig, opt.contour_epsilon_px)) continue;
      cd.contours.push_back(std::move(pts));
      cd.orig_contour.push_back(static_cast<int>(c));
      cd.orig_index.push_back(std::move(orig));
    }
    if (cd.contours.empty()) return false;
    // Contacts of a vertex with another edge first: the nesting probe below
    // is an edge midpoint, which must not lie on another contour's edge (an
    // edge that overlaps another along a line would have its even-odd depth
    // undefined and its orientation flipped).
    SeparateVerticesOnEdges(&cd.contours);
    // Orientation by nesting (even-odd, as the inside tests count): a contour
    // inside an even number of others is an outer boundary (positive area),
    // else a hole. Simplification can flip a thin hole's orientation; the
    // cone faces must agree with the even-odd region, so such a contour is
    // reversed (its labels still name the caller's edges).
    cd.reversed.assign(cd.contours.size(), false);
    for (size_t c = 0; c < cd.contours.size(); ++c) {
      const auto& pts = cd.contours[c];
      size_t best = 0;
      for (size_t i = 1; i < pts.size(); ++i)
        if ((pts[(i + 1) % pts.size()] - pts[i]).squaredNorm() >
            (pts[(best + 1) % pts.size()] - pts[best]).squaredNorm())
          best = i;
      const Vec2 probe = 0.5 * (pts[best] + pts[(best + 1) % pts.size()]);
      int depth = 0;
      for (size_t o = 0; o < cd.contours.size(); ++o) {
        if (o == c) continue;
        Silhouette one;
        one.contours.push_back({cd.contours[o], false});
        depth += Contains(one, probe);
      }
      if ((SignedArea(pts) > 0) != (depth % 2 == 0)) {
        std::reverse(cd.contours[c].begin(), cd.contours[c].end());
        std::reverse(cd.orig_index[c].begin(), cd.orig_index[c].end());
        cd.reversed[c] = true;
      }
    }
    SeparateTouchingVertices(&cd.contours, opt.contour_epsilon_px);
  }
  // Cone planes (one per contour edge), then the near and box planes:
  // reserved at once (the growth copied ~0.4 MB of planes per frame).
  {
    size_t total = 0;
    for (const CamData& cd : cams)
      for (const auto& c : cd.contours) total += c.size();
    planes.reserve(total + n + 6);
  }
  std::vector<Vec3> dirs;
  for (int k = 0; k < n; ++k) {
    CamData& cd = cams[k];
    for (size_t c = 0; c < cd.contours.size(); ++c) {
      const auto& pts = cd.contours[c];
      const int m = static_cast<int>(pts.size());
      const int base = static_cast<int>(planes.size());
      cd.first_plane.push_back(base);
      // Each vertex's ray direction once (edge e's q is edge e + 1's p).
      dirs.resize(m);
      for (int e = 0; e < m; ++e) dirs[e] = (*cameras)[k].RayDirectionIdeal(pts[e]);
      for (int e = 0; e < m; ++e) {
        Plane pl;
        pl.kind = PlaneKind::kCone;
        pl.camera = k;
        pl.contour = cd.orig_contour[c];
        // The caller's edge between these two points (reversed contours run
        // backwards: our edge e joins the caller's points e+1 and e).
        pl.edge = cd.reversed[c] ? cd.orig_index[c][(e + 1) % m] : cd.orig_index[c][e];
        pl.dir_p = dirs[e];
        pl.dir_q = dirs[(e + 1) % m];
        // d(q) x d(p) points out of the silhouette side (contour inside on the left).
        const Vec3 nrm = pl.dir_q.cross(pl.dir_p).normalized();
        pl.c << nrm, -nrm.dot(cd.centre);
        pl.prev = base + (e + m - 1) % m;
        pl.next = base + (e + 1) % m;
        pl.edge_index = static_cast<int>(cd.edges.size());
        pl.side_p = nrm.cross(pl.dir_p);
        if (pl.side_p.dot(pl.dir_q) < 0) pl.side_p = -pl.side_p;
        pl.side_q = nrm.cross(pl.dir_q);
        if (pl.side_q.dot(pl.dir_p) < 0) pl.side_q = -pl.side_q;
        planes.push_back(pl);
        cd.edges.push_back({static_cast<int>(c), e});
      }
      // Convexity at p: the ray through q lies inside the previous face's solid.
      for (int e = 0; e < m; ++e) {
        Plane& pl = planes[base + e];
        pl.convex_p = planes[pl.prev].n().dot(pl.dir_q) < 0;
      }
      for (int e = 0; e < m; ++e) {
        Plane& pl = planes[base + e];
        pl.convex_q = planes[pl.next].convex_p;
      }
    }
  }
  for (int k = 0; k < n; ++k) {
    CamData& cd = cams[k];
    cd.segs.resize(cd.edges.size());
    for (size_t ei = 0; ei < cd.edges.size(); ++ei) {
      const auto& pts = cd.contours[cd.edges[ei].first];
      const int e = cd.edges[ei].second;
      CamData::Seg& sg = cd.segs[ei];
      sg.a = pts[e];
      sg.b = pts[(e + 1) % pts.size()];
      const Vec2 d = sg.b - sg.a;
      sg.nrm = Vec2(-d.y(), d.x()) / d.norm();
      sg.off = sg.nrm.dot(sg.a);
      sg.plane = cd.first_plane[cd.edges[ei].first] + e;
    }
  }
  num_cone_faces = static_cast<int>(planes.size());
  // Near planes: depth >= near  <=>  -axis.X + axis.C + near <= 0.
  for (int k = 0; k < n; ++k) {
    Plane pl;
    pl.kind = PlaneKind::kNear;
    pl.camera = k;
    pl.c << -cams[k].axis, cams[k].axis.dot(cams[k].centre) + opt.near_plane_m;
    cams[k].near_plane = static_cast<int>(planes.size());
    planes.push_back(pl);
  }
  SKELCAP_REQUIRE(planes.size() + 6 < (1u << 21),
                  "the silhouettes have " << planes.size()
                                          << " contour edges; simplify the contours");
  return true;
}

void ConeSet::BuildBins() {
  const int n = static_cast<int>(cams.size());
  // Scratch of both bin kinds, reused across cameras and pairs.
  std::vector<int> fill;
  std::vector<std::pair<int, int>> arcs;
  std::vector<double> vang, vlen, eturn;
  // Slab bins per camera and polar bins per camera pair.
  for (int k = 0; k < n; ++k) {
    CamData& cd = cams[k];
    double y0 = 1e300, y1 = -1e300;
    for (const auto& c : cd.contours)
      for (const Vec2& p : c) y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
    const int ns = std::clamp(static_cast<int>(cd.edges.size() / 4), 1, 4096);
    cd.slab_y0 = y0;
    cd.slab_h = std::max((y1 - y0) / ns, 1e-9);
    cd.num_slabs = ns;
    // Two passes (count, fill) into one CSR array: every slab's edges in
    // edge order, as one vector per slab held them (~50 allocations per
    // camera and frame less).
    auto slab_range = [&](size_t ei, int* s0, int* s1) {
      const Vec2& a = cd.segs[ei].a;
      const Vec2& b = cd.segs[ei].b;
      const double lo = std::min(a.y(), b.y()) - opt.on_edge_tolerance_px;
      const double hi = std::max(a.y(), b.y()) + opt.on_edge_tolerance_px;
      *s0 = std::clamp(static_cast<int>(std::floor((lo - y0) / cd.slab_h)), 0, ns - 1);
      *s1 = std::clamp(static_cast<int>(std::floor((hi - y0) / cd.slab_h)), 0, ns - 1);
    };
    FillBuckets(
        ns,
        [&](auto&& f) {
          for (size_t ei = 0; ei < cd.edges.size(); ++ei) {
            int s0, s1;
            slab_range(ei, &s0, &s1);
            for (int s = s0; s <= s1; ++s) f(s, static_cast<int>(ei));
          }
        },
        &cd.slab_start, &cd.slab_items, &fill);
  }
  polar.assign(n * n, {});
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < n; ++i) {
      if (i == k) continue;
      PolarBins& pb = polar[k * n + i];
      const Vec3 eh = cams[k].P * cams[i].centre.homogeneous();
      const double w = eh.z();
      const double scale = std::max((*cameras)[k].width, (*cameras)[k].height) + 1.0;
      // An epipole at (or near) infinity: use the slabs instead.
      if (std::abs(w) * 1e6 * scale < std::abs(eh.x()) + std::abs(eh.y())) continue;
      pb.valid = true;
      pb.e = Vec2(eh.x() / w, eh.y() / w);
      const CamData& cd = cams[k];
      // Angular range of the silhouette around the epipole: unwrapped along
      // every contour from a common reference.
      const double ref = AngleOf(cd.contours[0][0] - pb.e);
      double lo = 1e300, hi = -1e300;
      bool winds = false;
      // Each vertex's angle and distance from the epipole, and each edge's
      // turn (the arcs below use the same values: flat vertex index = flat
      // edge index of the edge leaving it).
      vang.resize(cd.edges.size()), vlen.resize(cd.edges.size()), eturn.resize(cd.edges.size());
      size_t base = 0;
      for (const auto& c : cd.contours) {
        // (Each vertex's angle computed once, no modulo per vertex.)
        double cur = AngleOf(c[0] - pb.e);
        double ang = WrapPi(cur - ref), total = 0;
        for (size_t j = 0; j < c.size(); ++j) {
          lo = std::min(lo, ang), hi = std::max(hi, ang);
          vang[base + j] = cur;
          vlen[base + j] = (c[j] - pb.e).norm();
          const double next = AngleOf(c[j + 1 == c.size() ? 0 : j + 1] - pb.e);
          const double d = WrapPi(next - cur);
          eturn[base + j] = d;
          cur = next;
          ang += d;
          total += d;
        }
        if (std::abs(total) > kHalfTurn) winds = true;
        base += c.size();
      }
      const double pad = 1e-6;  // (pseudo-angle units, >= radians) covers points within the on-edge tolerance
      if (winds || hi - lo + 2 * pad >= kTurn - 1e-6) {
        pb.a0 = 0;
        pb.span = kTurn;
      } else {
        pb.a0 = ref + lo - pad;
        pb.span = hi - lo + 2 * pad;
      }
      pb.nbins = std::clamp(static_cast<int>(cd.edges.size()), 16, opt.polar_bins);
      // Two passes (count, fill) over the edges' arcs.
      arcs.resize(cd.edges.size());
      for (size_t ei = 0; ei < cd.edges.size(); ++ei) {
        const Vec2 a = cd.segs[ei].a - pb.e;
        const Vec2 b = cd.segs[ei].b - pb.e;
        // b's flat index: the next vertex of the same contour.
        const int e = cd.edges[ei].second;
        const size_t ib = ei - e + (e + 1 == static_cast<int>(cd.contours[cd.edges[ei].first].size()) ? 0 : e + 1);
        const double la = vlen[ei], lb = vlen[ib];
        const Vec2 ab = b - a;
        const double dist = std::abs(Cross2(a, b)) / std::max(ab.norm(), 1e-300);
        if (dist <= 2 * opt.on_edge_tolerance_px + 1e-12 * (la + lb) || la == 0 || lb == 0) {
          arcs[ei] = {0, pb.nbins - 1};  // through the epipole: every bin
          continue;
        }
        // Angular arc (< pi) from a to b, widened by the on-edge tolerance.
        double ra = vang[ei] - pb.a0;
        ra -= kTurn * std::floor(ra / kTurn);
        const double d = eturn[ei];  // WrapPi(AngleOf(b) - AngleOf(a))
        const double epad = 2 * opt.on_edge_tolerance_px / std::min(la, lb) + 1e-12;
        double r0 = ra + std::min(0.0, d) - epad, r1 = ra + std::max(0.0, d) + epad;
        if (pb.span < kTurn && r0 > pb.span + 1) r0 -= kTurn, r1 -= kTurn;
        const double wbin = pb.span / pb.nbins;
        int b0 = static_cast<int>(std::floor(r0 / wbin)), b1 = static_cast<int>(std::floor(r1 / wbin));
        if (pb.span < kTurn) {
          b0 = std::clamp(b0, 0, pb.nbins - 1), b1 = std::clamp(b1, 0, pb.nbins - 1);
        } else if (b1 - b0 >= pb.nbins) {
          b0 = 0, b1 = pb.nbins - 1;
        }
        arcs[ei] = {b0, b1};
      }
      // Bins arc.first .. arc.second modulo nbins: at most one modulo per
      // arc (WrapBin: the integer divisions only when the arc starts outside
      // [0, nbins); two per bin visit were most of this function's time, two
      // per arc ~10 %), then a wrapping counter.
      FillBuckets(
          pb.nbins,
          [&](auto&& f) {
            const int nb = pb.nbins;
            for (size_t ei = 0; ei < arcs.size(); ++ei) {
              int bb = WrapBin(arcs[ei].first, nb);
              for (int k = arcs[ei].first; k <= arcs[ei].second; ++k) {
                f(bb, static_cast<int>(ei));
                if (++bb == nb) bb = 0;
              }
            }
          },
          &pb.start, &pb.items, &fill);
    }  for (int q = cams[0].near_plane; q < static_cast<int>(planes.size()); ++q) shared.push_back(q);
}

bool ConeSet::Build(const std::vector<Camera>& cams_in, const std::vector<Silhouette>& sils,
                    const HullOptions& options) {
  cameras = &cams_in;
  opt = options;
  if (!Setup(sils) || !ComputeBox()) return false;
  BuildBins();
  return true;
}

int ConeSet::S4(int a, int b, int c, int d, PredicateCounters* counters) const {
  bool perturbed = false;
  const int s = SignDet4Perturbed({&planes[a].c, &planes[b].c, &planes[c].c, &planes[d].c},
                                  {a, b, c, d}, &perturbed);
  counters->perturbed += perturbed;
  SKELCAP_CHECK(s != 0);
  return s;
}

int ConeSet::EvenOdd(int j, const Vec3& x, int src, double tol, int near[3], int* num_near,
                     Vec2* proj) const {
  *num_near = 0;
  const CamData& cd = cams[j];
  const Vec3 h = cd.P * x.homogeneous();
  if (!(h.z() > 0)) return 0;
  const Vec2 p(h.x() / h.z(), h.y() / h.z());
  *proj = p;
  const PolarBins* pb = nullptr;
  if (src >= 0) {
    pb = &polar[j * cams.size() + src];
    if (!pb->valid) pb = nullptr;
  }
  Vec2 dir;
  const int* cbeg;
  const int* cend;
  if (pb) {
    dir = p - pb->e;
    if (dir.squaredNorm() == 0) pb = nullptr;
  }
  if (pb) {
    const int bin = pb->Bin(AngleOf(dir));
    if (bin < 0) return 0;  // no contour edge in that direction
    cbeg = pb->items.data() + pb->start[bin];
    cend = pb->items.data() + pb->start[bin + 1];
  } else {
    dir = Vec2(1, 0);
    const int s = static_cast<int>(std::floor((p.y() - cd.slab_y0) / cd.slab_h));
    if (s < 0 || s >= cd.num_slabs) return 0;
    cbeg = cd.slab_items.data() + cd.slab_start[s];
    cend = cd.slab_items.data() + cd.slab_start[s + 1];
  }
  dir.normalize();
  bool inside = false;
  for (const int* it = cbeg; it != cend; ++it) EvenOddEdge(cd.segs[*it], p, dir, tol, &inside, near, num_near);
  return inside ? 1 : 0;
}

int ConeSet::FloatInside(int j, const Vec3& x, int src, double tol) const {
  int near[3], num_near = 0;
  Vec2 p;
  const int in = EvenOdd(j, x, src, tol, near, &num_near, &p);
  return num_near > 0 ? -1 : in;
}

int ConeSet::VertexInCone(int j, int a, int b, int c, const Vec3& x, int src,
                          PredicateCounters* counters, std::string* problem) const {
  // Even-odd count along a ray from the projection p. The answer is exact
  // when p is farther than the tolerance from every edge (p is within ~1e-12
  // px of the true projection); else the planes of the edges near p decide.
  const double tol = opt.on_edge_tolerance_px;
  int near[3], num_near = 0;
  Vec2 p;
  const bool inside = EvenOdd(j, x, src, tol, near, &num_near, &p) == 1;
  return VertexInConeNear(j, a, b, c, p, inside, near, num_near, counters, problem);
}

int ConeSet::VertexInConeNear(int j, int a, int b, int c, const Vec2& p, bool inside,
                              const int near[3], int num_near, PredicateCounters* counters,
                              std::string* problem) const {
  if (num_near == 0) return inside ? 1 : 0;
  const CamData& cd = cams[j];
  const double tol = opt.on_edge_tolerance_px;
  const int sc = S3(a, b, c);
  auto in = [&](int q) {
    ++counters->det4;
    return S4(a, b, c, q, counters) * sc < 0;
  };
  char buf[200];
  if (num_near == 1) {
    const Plane& q = planes[near[0]];
    const auto& pts = cd.contours[cd.edges[q.edge_index].first];
    const int e = cd.edges[q.edge_index].second;
    if ((pts[e] - p).norm() > tol && (pts[(e + 1) % pts.size()] - p).norm() > tol)
      return in(near[0]) ? 1 : 0;
  } else if (num_near == 2) {
    int first = -1;
    if (planes[near[0]].next == near[1]) first = 0;
    if (planes[near[1]].next == near[0]) first = 1;
    if (first >= 0) {
      const bool convex = planes[near[first]].convex_q;
      const bool i0 = in(near[0]), i1 = in(near[1]);
      return (convex ? (i0 && i1) : (i0 || i1)) ? 1 : 0;
    }
  }
  std::snprintf(buf, sizeof(buf),
                "camera %d: a hull vertex projects within %g px of %d contour edges that are "
                "not one edge or two neighbours",
                j, tol, num_near);
  if (problem->empty()) *problem = buf;
  return -1;
}

}  // namespace skelcap::hull_internal
