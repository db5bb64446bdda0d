#include "skelcap/silhouette/contour_simplify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/silhouette_extractor.h"
#include "skelcap/silhouette/toy_scene.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/camera_rig.h"
#include "skelcap/synth/mesh_sequence.h"
#include "skelcap/synth/rasterizer.h"
#include "skelcap/synth/synth.h"

namespace skelcap {
namespace {

// ---------------------------------------------------------------------------
// An independent brute-force check (no grid, every pair of segments), on
// doubled coordinates: a traced vertex (i - 0.5, j - 0.5) becomes the
// integer point (2i - 1, 2j - 1), so every predicate below is exact.

struct IPoint {
  int64_t x, y;
  bool operator==(const IPoint& o) const { return x == o.x && y == o.y; }
  bool operator<(const IPoint& o) const { return x < o.x || (x == o.x && y < o.y); }
};

IPoint Doubled(const Vec2& p) {
  return {static_cast<int64_t>(std::llround(2.0 * p.x())),
          static_cast<int64_t>(std::llround(2.0 * p.y()))};
}

int64_t Orient(const IPoint& a, const IPoint& b, const IPoint& c) {
  const int64_t v = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  return (v > 0) - (v < 0);
}

// Closed segments ab and cd have a common point.
bool Meet(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  const int64_t o1 = Orient(a, b, c), o2 = Orient(a, b, d), o3 = Orient(c, d, a),
                o4 = Orient(c, d, b);
  auto on = [](const IPoint& p, const IPoint& q, const IPoint& r) {  // r on pq, collinear
    return std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) && std::min(p.y, q.y) <= r.y &&
           r.y <= std::max(p.y, q.y);
  };
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && on(a, b, c)) || (o2 == 0 && on(a, b, d)) || (o3 == 0 && on(c, d, a)) ||
         (o4 == 0 && on(c, d, b));
}

// Counts the defects of one camera's polygons:
//  - two segments that meet other than at one common vertex (crossing,
//    touching, overlapping), adjacent segments included;
//  - at a vertex shared by two polygon passes, passes that cross (their four
//    edges alternate around the vertex).
// `allowed` are the points where two traced boundary passes meet (the only
// places the contours may share a vertex).
struct Defects {
  int meets = 0, shared_crossings = 0, shared_not_allowed = 0;
  int total() const { return meets + shared_crossings + shared_not_allowed; }
  std::string str() const {
    return std::to_string(meets) + " meeting segments, " + std::to_string(shared_crossings) +
           " crossing passes, " + std::to_string(shared_not_allowed) + " new shared vertices";
  }
};

Defects FindDefects(const std::vector<Contour>& contours, const std::vector<IPoint>& allowed) {
  struct Seg {
    IPoint a, b;
  };
  std::vector<Seg> segs;
  std::map<IPoint, std::vector<std::pair<IPoint, IPoint>>> passes;  // vertex -> (prev, next)
  for (const Contour& c : contours) {
    const size_t n = c.points.size();
    for (size_t i = 0; i < n; ++i) {
      const IPoint p = Doubled(c.points[(i + n - 1) % n]), x = Doubled(c.points[i]),
                   q = Doubled(c.points[(i + 1) % n]);
      segs.push_back({x, q});
      passes[x].push_back({p, q});
    }
  }
  Defects d;
  for (size_t i = 0; i < segs.size(); ++i)
    for (size_t j = i + 1; j < segs.size(); ++j) {
      const Seg& s = segs[i];
      const Seg& t = segs[j];
      if (!Meet(s.a, s.b, t.a, t.b)) continue;
      // One common endpoint and nothing else is fine.
      IPoint x;
      int common = 0;
      for (const IPoint& e : {s.a, s.b})
        for (const IPoint& f : {t.a, t.b})
          if (e == f) {
            x = e;
            ++common;
          }
      if (common == 1) {
        const IPoint y = s.a == x ? s.b : s.a, z = t.a == x ? t.b : t.a;
        const bool same_ray = Orient(x, y, z) == 0 && (y.x - x.x) * (z.x - x.x) + (y.y - x.y) * (z.y - x.y) > 0;
        if (!same_ray) continue;
      }
      ++d.meets;
    }
  for (const auto& [x, ps] : passes) {
    if (ps.size() < 2) continue;
    if (std::find(allowed.begin(), allowed.end(), x) == allowed.end()) ++d.shared_not_allowed;
    for (size_t u = 0; u < ps.size(); ++u)
      for (size_t v = u + 1; v < ps.size(); ++v) {
        // Angles of the four edges around x; the passes cross iff they alternate.
        auto ang = [&](const IPoint& p) {
          return std::atan2(static_cast<double>(p.y - x.y), static_cast<double>(p.x - x.x));
        };
        std::vector<std::pair<double, int>> rays = {{ang(ps[u].first), 0},
                                                    {ang(ps[u].second), 0},
                                                    {ang(ps[v].first), 1},
                                                    {ang(ps[v].second), 1}};
        std::sort(rays.begin(), rays.end());
        if (rays[0].second != rays[1].second && rays[1].second != rays[2].second) ++d.shared_crossings;
      }
  }
  return d;
}

// Points where two traced boundary passes meet (8-connected diagonal pixels).
std::vector<IPoint> TracedSharedCorners(const std::vector<CrackContour>& cracks) {
  std::map<IPoint, int> count;
  for (const CrackContour& c : cracks)
    for (const cv::Point& p : c.corners) ++count[{2 * p.x - 1, 2 * p.y - 1}];
  std::vector<IPoint> out;
  for (const auto& [p, n] : count)
    if (n > 1) out.push_back(p);
  return out;
}

std::vector<Contour> PlainDouglasPeucker(const std::vector<CrackContour>& cracks, double tol) {
  std::vector<Contour> out;
  for (const CrackContour& c : cracks) {
    Contour ct = c.ToContour();
    ct.points = SimplifyClosedPolygon(ct.points, tol);
    out.push_back(std::move(ct));
  }
  return out;
}

// Every output polygon keeps a subsequence of its traced corners, starting
// at corner 0, and every dropped corner is within `tol` of the segment that
// replaces it. Returns the largest such distance (or +inf if not a
// subsequence).
double MaxDroppedDistance(const std::vector<CrackContour>& cracks,
                          const std::vector<Contour>& out) {
  double worst = 0.0;
  for (size_t k = 0; k < cracks.size(); ++k) {
    const Contour raw = cracks[k].ToContour();
    const auto& s = out[k].points;
    const size_t n = raw.points.size();
    if (s.empty() || s[0] != raw.points[0]) return INFINITY;
    size_t i = 0;
    for (size_t v = 0; v < s.size(); ++v) {
      const Vec2 a = s[v], b = s[(v + 1) % s.size()];
      size_t j = i + 1;
      while (j < n && raw.points[j] != b) ++j;
      if (v + 1 < s.size() && j >= n) return INFINITY;
      if (v + 1 == s.size()) j = n;
      for (size_t m = i + 1; m < j; ++m) {
        const Vec2 p = raw.points[m];
        const Vec2 ab = b - a;
        const double len2 = ab.squaredNorm();
        const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        worst = std::max(worst, (p - a - t * ab).norm());
      }
      i = j;
    }
  }
  return worst;
}

struct Outcome {
  Defects plain, repaired;
  ContourSimplifyStats stats;
  double max_dropped = 0.0;
  bool identical = false;  // repaired == plain
};

Outcome Simplify(const cv::Mat& mask, double tol) {
  std::vector<CrackContour> cracks;
  TraceCrackContours(mask, &cracks);
  const std::vector<IPoint> allowed = TracedSharedCorners(cracks);
  const std::vector<Contour> plain = PlainDouglasPeucker(cracks, tol);
  ContourSimplifyOptions o;
  o.tolerance_px = tol;
  std::vector<Contour> out;
  Outcome r;
  r.stats = SimplifyCrackContours(cracks, o, &out);
  r.plain = FindDefects(plain, allowed);
  r.repaired = FindDefects(out, allowed);
  r.max_dropped = MaxDroppedDistance(cracks, out);
  r.identical = out.size() == plain.size();
  for (size_t k = 0; r.identical && k < out.size(); ++k)
    r.identical = out[k].points == plain[k].points && out[k].is_hole == plain[k].is_hole;
  return r;
}

// ---------------------------------------------------------------------------

// Two blobs whose facing sides are interlocking combs, 1 px apart: teeth 2 px
// deep, so at 2 px each side is flattened across the other's teeth.
cv::Mat InterlockingBlobs() {
  cv::Mat m(80, 80, CV_8U, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(10, 10, 20, 60), cv::Scalar(255), cv::FILLED);  // x 10..29
  cv::rectangle(m, cv::Rect(33, 10, 20, 60), cv::Scalar(255), cv::FILLED);  // x 33..52
  for (int y = 12; y < 68; y += 6) {
    cv::rectangle(m, cv::Rect(30, y, 2, 2), cv::Scalar(255), cv::FILLED);      // A's teeth x 30..31
    cv::rectangle(m, cv::Rect(31, y + 3, 2, 2), cv::Scalar(255), cv::FILLED);  // B's teeth x 31..32
  }
  return m;
}

// A disc with a thin curved slot (a 4-connected hole, so one hole) running
// `gap` px inside its boundary: the chords of the outer boundary cut into
// the disc by up to the tolerance.
cv::Mat HoleNearTheOuterBoundary(int gap) {
  cv::Mat m(100, 100, CV_8U, cv::Scalar(0));
  cv::circle(m, cv::Point(50, 50), 40, cv::Scalar(255), cv::FILLED, cv::LINE_8);
  cv::ellipse(m, cv::Point(50, 50), cv::Size(39 - gap, 39 - gap), 0, 20, 160, cv::Scalar(0), 1,
              cv::LINE_4);
  return m;
}

// A long curved sliver one pixel wide: its two sides are staircases 1 px
// apart whose chords cut inwards by up to the tolerance.
cv::Mat Sliver(int thickness) {
  cv::Mat m(140, 140, CV_8U, cv::Scalar(0));
  cv::ellipse(m, cv::Point(20, 20), cv::Size(110, 110), 0, 5, 85, cv::Scalar(255), thickness,
              cv::LINE_8);
  return m;
}

void ExpectRepaired(const cv::Mat& mask, double tol, const std::string& what) {
  const Outcome r = Simplify(mask, tol);
  SCOPED_TRACE(what + " at " + std::to_string(tol) + " px");
  // The case is real: plain Douglas-Peucker breaks it ...
  EXPECT_GT(r.plain.total(), 0) << "plain: " << r.plain.str();
  // ... the repaired simplification does not, and stays within the tolerance.
  EXPECT_EQ(r.repaired.total(), 0) << "repaired: " << r.repaired.str();
  EXPECT_LE(r.max_dropped, tol);
  EXPECT_GT(r.stats.rejected_shortcuts, 0);
  EXPECT_EQ(r.stats.unresolved, 0);
}

TEST(ContourSimplify, TwoBlobsNearlyTouchingStayApart) {
  for (double tol : {2.0, 3.0}) ExpectRepaired(InterlockingBlobs(), tol, "interlocking blobs");
}

TEST(ContourSimplify, HoleStaysInsideItsOuterBoundary) {
  // (At the other combinations of 1-3 px plain Douglas-Peucker happens to
  // stay valid on these two masks.)
  ExpectRepaired(HoleNearTheOuterBoundary(1), 1.5, "hole 1 px in");
  ExpectRepaired(HoleNearTheOuterBoundary(1), 2.0, "hole 1 px in");
  ExpectRepaired(HoleNearTheOuterBoundary(2), 3.0, "hole 2 px in");
}

TEST(ContourSimplify, ThinSliverDoesNotCrossItself) {
  for (double tol : {1.0, 1.5, 2.0, 3.0}) ExpectRepaired(Sliver(1), tol, "sliver");
}

// Random masks: blobs, holes, islands in holes, diagonal links, 1 px lines
// (silhouette/toy_scene.h).
cv::Mat RandomTestMask(uint32_t seed) {
  RandomMaskOptions o;
  o.width = 200;
  o.height = 150;
  o.ellipses = 14;
  o.max_radius_px = 35;
  o.minor_divisor = 3;
  o.angle_step_deg = 23.0;
  o.flipped_pixels = 400;
  o.random_lines = 4;
  o.corner_line = false;
  return skelcap::RandomMask(seed, o);
}

TEST(ContourSimplify, RandomMasksAreSimpleDisjointAndPlainWhenPlainIsValid) {
  int plain_broken = 0, identical = 0, cases = 0;
  for (uint32_t seed = 1; seed <= 12; ++seed)
    for (double tol : {0.7, 1.0, 1.5, 2.0, 3.0}) {
      const Outcome r = Simplify(RandomTestMask(seed), tol);
      SCOPED_TRACE("seed " + std::to_string(seed) + ", " + std::to_string(tol) + " px");
      ++cases;
      EXPECT_EQ(r.repaired.total(), 0) << r.repaired.str();
      EXPECT_LE(r.max_dropped, tol);
      EXPECT_EQ(r.stats.unresolved, 0);
      if (r.plain.total() > 0) {
        ++plain_broken;
        EXPECT_GT(r.stats.rejected_shortcuts, 0);
        EXPECT_GT(r.stats.added_vertices, 0);
      } else {
        // Nothing to repair: exactly plain Douglas-Peucker.
        EXPECT_TRUE(r.identical);
        EXPECT_EQ(r.stats.rejected_shortcuts, 0);
        EXPECT_EQ(r.stats.added_vertices, 0);
      }
      identical += r.identical;
    }
  // Both branches are exercised.
  EXPECT_GT(plain_broken, cases / 4) << plain_broken << " of " << cases;
  EXPECT_GT(identical, 0);
}

TEST(ContourSimplify, DisjointOffIsPlainDouglasPeucker) {
  const cv::Mat mask = RandomTestMask(3);
  std::vector<CrackContour> cracks;
  TraceCrackContours(mask, &cracks);
  ContourSimplifyOptions o;
  o.tolerance_px = 2.0;
  o.keep_disjoint = false;
  std::vector<Contour> out;
  const ContourSimplifyStats st = SimplifyCrackContours(cracks, o, &out);
  const std::vector<Contour> plain = PlainDouglasPeucker(cracks, 2.0);
  ASSERT_EQ(out.size(), plain.size());
  for (size_t k = 0; k < out.size(); ++k) EXPECT_EQ(out[k].points, plain[k].points);
  EXPECT_EQ(st.rejected_shortcuts, 0);
  EXPECT_GT(FindDefects(out, TracedSharedCorners(cracks)).total(), 0);
}

TEST(ContourSimplify, OutputDoesNotDependOnTheGrid) {
  std::vector<CrackContour> cracks;
  TraceCrackContours(RandomTestMask(5), &cracks);
  ContourSimplifyOptions o;
  o.tolerance_px = 2.0;
  std::vector<Contour> ref, out;
  const ContourSimplifyStats st = SimplifyCrackContours(cracks, o, &ref);
  EXPECT_GT(st.rejected_shortcuts, 0);
  ContourSimplifyWorkspace ws;  // reused across calls
  for (int cell : {2, 5, 64, 1024}) {
    o.grid_cell_px = cell;
    SimplifyCrackContours(cracks, o, &out, &ws);
    ASSERT_EQ(out.size(), ref.size());
    for (size_t k = 0; k < out.size(); ++k) EXPECT_EQ(out[k].points, ref[k].points) << cell;
  }
}

TEST(ContourSimplify, DiagonalPixelsKeepTheirSharedCornerWithoutCrossing) {
  // A checkerboard of pixels: every contour passes its corners twice.
  cv::Mat m(40, 40, CV_8U, cv::Scalar(0));
  for (int y = 5; y < 35; ++y)
    for (int x = 5; x < 35; ++x)
      if ((x + y) % 2 == 0 || (x > 12 && x < 27 && y > 12 && y < 27)) m.at<uint8_t>(y, x) = 255;
  for (double tol : {0.7, 1.0, 2.0, 5.0}) {
    const Outcome r = Simplify(m, tol);
    SCOPED_TRACE(std::to_string(tol) + " px");
    EXPECT_EQ(r.repaired.total(), 0) << r.repaired.str();
    EXPECT_LE(r.max_dropped, tol);
    EXPECT_EQ(r.stats.unresolved, 0);
  }
}

TEST(ContourSimplify, SilhouetteFromMaskUsesIt) {
  SilhouetteOptions so;
  so.simplify_tolerance_px = 2.0;
  SilhouetteResult sr;
  SilhouetteFromMask(InterlockingBlobs(), so, &sr);
  std::vector<CrackContour> cracks;
  TraceCrackContours(InterlockingBlobs(), &cracks);
  EXPECT_EQ(FindDefects(sr.silhouette.contours, TracedSharedCorners(cracks)).total(), 0);
  EXPECT_GT(sr.rejected_shortcuts, 0);
  so.keep_contours_disjoint = false;
  SilhouetteFromMask(InterlockingBlobs(), so, &sr);
  EXPECT_GT(FindDefects(sr.silhouette.contours, TracedSharedCorners(cracks)).total(), 0);
  EXPECT_EQ(sr.rejected_shortcuts, 0);
}

// The standard walk of `skelcap synth` (exact masks of the MakeHuman body in
// the default 6-camera ring): frame 304 is the frame whose 1 px contours broke
// the hull (camera 1: an outer edge crossing both edges of a hole,
// docs/results/hull.md); frame 287 had an outer boundary through the corner
// of a hole at 1.5 and 2 px; frame 409 camera 2 at 2 px caught a first
// version of the "check only shortcuts" speed-up that skipped the traced
// edges made by a split (they can meet a shortcut checked before them).
TEST(ContourSimplify, WalkFramesAtCoarseTolerances) {
  ActorOptions ao;
  ao.motion_bvh = std::string(SKELCAP_TEST_DATA_DIR) + "/motions/cmu/104_22.bvh";
  const SyntheticActor actor(ao, SKELCAP_TEST_DATA_DIR);
  const ActorSequence seq(&actor);
  const std::vector<Camera> cams =
      MakeCameraRing(CameraRigOptions{}, SweptVolume(seq, SynthOptions{}.volume_margin_m));
  ASSERT_EQ(cams.size(), 6u);
  int plain_broken = 0;
  for (int frame : {287, 304, 409}) {
    std::vector<Vec3> verts;
    actor.Pose(frame, &verts, nullptr);
    for (size_t c = 0; c < cams.size(); ++c) {
      RasterOptions ro;
      ro.z_buffer = false;
      RasterBuffers buf;
      buf.Reset(cams[c].width, cams[c].height, false);
      RasterizeMesh(cams[c], verts, actor.Triangles(), ro, &buf);
      for (double tol : {0.7, 1.0, 1.5, 2.0}) {
        const Outcome r = Simplify(buf.mask, tol);
        SCOPED_TRACE("frame " + std::to_string(frame) + " camera " + std::to_string(c) + " at " +
                     std::to_string(tol) + " px");
        EXPECT_EQ(r.repaired.total(), 0) << r.repaired.str();
        EXPECT_LE(r.max_dropped, tol);
        if (r.plain.total() == 0) {
          EXPECT_TRUE(r.identical);
        }
        if (tol == 0.7) {
          EXPECT_EQ(r.plain.total(), 0);  // the default was already safe here
        }
        plain_broken += r.plain.total() > 0;
        if (frame == 304 && c == 1 && tol == 1.0) {
          EXPECT_GT(r.plain.total(), 0) << "the known case";
        }
      }
    }
  }
  EXPECT_GE(plain_broken, 3);
}

TEST(ContourSimplify, BadOptionsThrow) {
  std::vector<Contour> out;
  ContourSimplifyOptions o;
  o.tolerance_px = 0.0;
  EXPECT_THROW(SimplifyCrackContours({}, o, &out), Error);
  o.tolerance_px = std::nan("");
  EXPECT_THROW(SimplifyCrackContours({}, o, &out), Error);
  o.tolerance_px = 1.0;
  o.grid_cell_px = 1;
  EXPECT_THROW(SimplifyCrackContours({}, o, &out), Error);
  o.grid_cell_px = 16;
  EXPECT_NO_THROW(SimplifyCrackContours({}, o, &out));
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace skelcap
