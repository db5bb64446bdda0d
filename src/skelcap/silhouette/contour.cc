#include "skelcap/silhouette/contour.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "skelcap/core/error.h"

namespace skelcap {

Contour CrackContour::ToContour() const {
  Contour c;
  c.is_hole = is_hole();
  c.points.reserve(corners.size());
  for (const cv::Point& p : corners) c.points.emplace_back(p.x - 0.5, p.y - 0.5);
  return c;
}

namespace {

// Directions: 0 = +x, 1 = +y, 2 = -x, 3 = -y (pixel axes, y down).
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};

// Traces the contour whose first edge is the top edge of the pixel below-right
// of corner k0 (a foreground pixel with background above), walking with the
// foreground on the (-dy, dx) side.
void TraceOne(const uint8_t* p, uint8_t* visited, int step, int k0, int i0, int j0,
              CrackContour* out) {
  // Offsets from a corner index to the four pixels around it in the padded
  // buffer: TL = 0, TR = 1, BL = step, BR = step + 1.
  const int delta[4] = {1, step, -1, -step};
  // Ahead pixel on the foreground side and on the background side.
  const int fg_off[4] = {step + 1, step, 0, 1};
  const int bg_off[4] = {1, step + 1, step, 0};

  out->corners.clear();
  int k = k0, i = i0, j = j0, d = 0;
  int64_t twice = 0;
  int px = 0, py = 0;  // previous stored corner, for the running shoelace sum
  bool have_prev = false;
  cv::Point first;
  auto push = [&](int x, int y) {
    if (have_prev) {
      twice += static_cast<int64_t>(px) * y - static_cast<int64_t>(x) * py;
    } else {
      first = cv::Point(x, y);
      have_prev = true;
    }
    out->corners.emplace_back(x, y);
    px = x;
    py = y;
  };
  for (;;) {
    if (d == 0) visited[k] = 1;
    k += delta[d];
    i += kDx[d];
    j += kDy[d];
    int nd;
    if (p[k + bg_off[d]]) {
      nd = (d + 3) & 3;  // concave corner or 8-connected diagonal: turn to the background side
    } else if (p[k + fg_off[d]]) {
      nd = d;
    } else {
      nd = (d + 1) & 3;  // convex corner
    }
    if (nd != d) push(i, j);
    d = nd;
    if (k == k0 && d == 0) break;
  }
  SKELCAP_CHECK(out->corners.size() >= 4);
  twice += static_cast<int64_t>(px) * first.y - static_cast<int64_t>(first.x) * py;
  out->twice_area = twice;
}

inline uint64_t Word(const uint8_t* p) {
  uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}

}  // namespace

void TraceCrackContoursPadded(const cv::Mat& padded, cv::Mat* visited,
                              std::vector<CrackContour>* contours) {
  SKELCAP_CHECK(padded.type() == CV_8U && padded.rows >= 3 && padded.cols >= 3);
  SKELCAP_CHECK(padded.isContinuous());
  const int step = padded.cols;
  const int width = padded.cols - 2;
  const int height = padded.rows - 2;
  visited->create(padded.size(), CV_8U);
  visited->setTo(0);
  contours->clear();
  const uint8_t* p = padded.ptr<uint8_t>();
  uint8_t* vis = visited->ptr<uint8_t>();
  CrackContour traced;
  for (int r = 0; r < height; ++r) {
    const uint8_t* cur = p + (r + 1) * step + 1;  // image row r
    const uint8_t* above = p + r * step + 1;      // image row r - 1 (or the zero border)
    // Blocks of 32 pixels where no foreground pixel has background above are
    // skipped (most of every row); the others are looked at 8 pixels at a
    // time, then pixel by pixel. Contours are found in the same raster order.
    for (int c0 = 0; c0 < width; c0 += 32) {
      const int end = std::min(c0 + 32, width);
      if (end - c0 == 32 && (Word(cur + c0) & ~Word(above + c0)) == 0 &&
          (Word(cur + c0 + 8) & ~Word(above + c0 + 8)) == 0 &&
          (Word(cur + c0 + 16) & ~Word(above + c0 + 16)) == 0 &&
          (Word(cur + c0 + 24) & ~Word(above + c0 + 24)) == 0)
        continue;
      for (int c = c0; c < end; ++c) {
        if ((c & 7) == 0 && c + 8 <= end && (Word(cur + c) & ~Word(above + c)) == 0) {
          c += 7;
          continue;
        }
        if (!cur[c] || above[c]) continue;
        const int k = r * step + c;  // corner (c, r) = top-left corner of pixel (c, r)
        if (vis[k]) continue;
        TraceOne(p, vis, step, k, c, r, &traced);
        contours->push_back(traced);
      }
    }
  }
}

void TraceCrackContours(const cv::Mat& mask, std::vector<CrackContour>* contours,
                        CrackTraceWorkspace* workspace) {
  SKELCAP_REQUIRE(mask.type() == CV_8U && !mask.empty(),
                  "TraceCrackContours: the mask must be a non-empty CV_8U image");
  CrackTraceWorkspace local;
  CrackTraceWorkspace* ws = workspace ? workspace : &local;
  ws->padded.create(mask.rows + 2, mask.cols + 2, CV_8U);
  cv::copyMakeBorder(mask, ws->padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  TraceCrackContoursPadded(ws->padded, &ws->visited, contours);
}

void FillCrackContour(const CrackContour& contour, uint8_t value, cv::Mat* mask, int offset) {
  SKELCAP_CHECK(mask->type() == CV_8U);
  const auto& q = contour.corners;
  if (q.size() < 4) return;
  int ymin = q[0].y, ymax = q[0].y;
  for (const cv::Point& p : q) {
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  // Crossings of the vertical crack edges with each pixel row: an edge at
  // corner x = i separates columns i - 1 and i.
  std::vector<std::vector<int>> crossings(ymax - ymin);
  for (size_t a = q.size() - 1, b = 0; b < q.size(); a = b++) {
    if (q[a].x != q[b].x) continue;
    const int y0 = std::min(q[a].y, q[b].y), y1 = std::max(q[a].y, q[b].y);
    for (int y = y0; y < y1; ++y) crossings[y - ymin].push_back(q[a].x);
  }
  for (int y = ymin; y < ymax; ++y) {
    auto& xs = crossings[y - ymin];
    std::sort(xs.begin(), xs.end());
    SKELCAP_CHECK(xs.size() % 2 == 0);
    const int row = y + offset;
    if (row < 0 || row >= mask->rows) continue;
    uint8_t* m = mask->ptr<uint8_t>(row);
    for (size_t s = 0; s + 1 < xs.size(); s += 2) {
      const int x0 = std::max(xs[s] + offset, 0);
      const int x1 = std::min(xs[s + 1] + offset, mask->cols);
      if (x1 > x0) std::memset(m + x0, value, x1 - x0);
    }
  }
}

int FarthestFromChord(const Vec2* ring, int n, int a, int b, double* d2_out) {
  auto at = [&](int i) -> const Vec2& { return ring[i == n ? 0 : i]; };
  const Vec2& pa = at(a);
  const Vec2 ab = at(b) - pa;
  const double len2 = ab.squaredNorm();
  int best = -1;
  double best_d2 = -1.0;
  for (int i = a + 1; i < b; ++i) {
    const Vec2 ap = at(i) - pa;
    double d2;
    if (len2 > 0.0) {
      const double t = std::clamp(ap.dot(ab) / len2, 0.0, 1.0);
      d2 = (ap - t * ab).squaredNorm();
    } else {
      d2 = ap.squaredNorm();
    }
    if (d2 > best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  *d2_out = best_d2;
  return best;
}

void DouglasPeuckerChain(const Vec2* ring, int n, int a, int b, double tolerance_px, char* keep,
                         std::vector<int>* stack) {
  const double tol2 = tolerance_px * tolerance_px;
  const size_t base = stack->size();
  stack->push_back(a);
  stack->push_back(b);
  while (stack->size() > base) {
    const int hi = stack->back();
    stack->pop_back();
    const int lo = stack->back();
    stack->pop_back();
    if (hi - lo < 2) continue;
    double d2;
    const int best = FarthestFromChord(ring, n, lo, hi, &d2);
    if (d2 <= tol2) continue;
    keep[best] = 1;
    stack->push_back(lo);
    stack->push_back(best);
    stack->push_back(best);
    stack->push_back(hi);
  }
}

int FarthestRingVertex(const Vec2* ring, int n) {
  int far = 0;
  double far_d2 = -1.0;
  for (int i = 1; i < n; ++i) {
    const double d2 = (ring[i] - ring[0]).squaredNorm();
    if (d2 > far_d2) {
      far_d2 = d2;
      far = i;
    }
  }
  return far;
}

std::vector<Vec2> SimplifyClosedPolygon(const std::vector<Vec2>& polygon, double tolerance_px,
                                        std::vector<int>* scratch) {
  SKELCAP_REQUIRE(tolerance_px > 0.0 && std::isfinite(tolerance_px),
                  "SimplifyClosedPolygon: tolerance_px must be > 0, got " << tolerance_px);
  const int n = static_cast<int>(polygon.size());
  if (n <= 3) return polygon;
  // Split the ring at vertex 0 and the vertex farthest from it; simplify both
  // chains. Index n stands for vertex 0 again.
  const int far = FarthestRingVertex(polygon.data(), n);
  std::vector<int> local;
  std::vector<int>& stack = scratch ? *scratch : local;
  stack.clear();
  std::vector<char> keep(n + 1, 0);
  keep[0] = keep[far] = keep[n] = 1;
  DouglasPeuckerChain(polygon.data(), n, 0, far, tolerance_px, keep.data(), &stack);
  DouglasPeuckerChain(polygon.data(), n, far, n, tolerance_px, keep.data(), &stack);
  std::vector<Vec2> out;
  for (int i = 0; i < n; ++i)
    if (keep[i]) out.push_back(polygon[i]);
  if (out.size() < 3) return polygon;
  return out;
}

double Perimeter(const std::vector<Vec2>& polygon) {
  double len = 0.0;
  const size_t n = polygon.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) len += (polygon[i] - polygon[j]).norm();
  return n < 2 ? 0.0 : len;
}

}  // namespace skelcap
