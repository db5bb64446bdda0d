// Triangle rasterizer with a z-buffer, for exact synthetic silhouettes
// (issue 3).
//
// Coverage rule: a pixel belongs to a triangle when its centre (integer
// coordinates, core/types.h) is inside the triangle's projection. Vertices are
// snapped to a fixed-point grid of 1/256 pixel and the edge functions are
// evaluated in exact 64-bit integer arithmetic, so the test is exact for the
// snapped triangle. A centre exactly on an edge or a vertex is resolved by the
// top-left fill rule: two triangles sharing an edge never both cover a pixel
// and never both miss it (no double counting, no cracks), which makes the
// mask of a closed mesh exactly "pixel centre inside the projected body".
//
// Projection: vertices go through Camera::Project, i.e. with the camera's lens
// distortion; the triangles are then drawn with straight edges in distorted
// pixels, which is exact for a pinhole camera and accurate to the curvature
// of the distortion over one triangle (sub-pixel for a body mesh of cm-sized
// triangles).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/types.h"

namespace skelcap {

// Sub-pixel precision of the fixed-point vertices: 8 bits = 1/256 pixel.
inline constexpr int kRasterSubpixelBits = 8;
// Vertices farther than this from the image origin (pixels) are not drawn
// (their triangle is counted as outside); it keeps the integer edge
// functions within 63 bits.
inline constexpr double kRasterGuardBandPx = 1 << 20;

// Calls fragment(col, row, w0, w1, w2) for every pixel centre (col, row) of
// the width x height image covered by the 2D triangle (p0, p1, p2) under the
// top-left rule. (w0, w1, w2) are the screen-space barycentric coordinates of
// the pixel centre with respect to p0, p1, p2 (sum 1). Either orientation is
// accepted; degenerate (zero-area) triangles cover nothing. Returns false when
// a vertex is not finite or outside the guard band (nothing drawn).
template <class Fragment>
bool RasterizeTriangle(const Vec2& p0, const Vec2& p1, const Vec2& p2, int width, int height,
                       Fragment&& fragment);

struct RasterOptions {
  // Triangles with a vertex at camera depth below this (metres) are skipped:
  // the rasterizer does no near-plane clipping. > 0.
  double near_m = 0.01;
  // Also fill depth, triangle and barycentrics (else only the mask).
  bool z_buffer = true;
  // Throws skelcap::Error when a value is out of range.
  void Check() const;
};

// Per-pixel outputs of RasterizeMesh, all width x height.
struct RasterBuffers {
  cv::Mat1b mask;      // 255 where some triangle covers the pixel centre, else 0
  cv::Mat1f depth;     // camera depth (m) of the nearest surface; +inf where none
  cv::Mat1i triangle;  // index of the nearest triangle; -1 where none
  // Perspective-correct barycentrics (b1, b2) of the pixel centre in the
  // nearest triangle (b0 = 1 - b1 - b2), relative to its vertex order.
  cv::Mat2f barycentric;

  // Allocates (when the size changed) and clears: mask 0, depth +inf,
  // triangle -1, barycentric 0. Only the mask when z_buffer is false.
  void Reset(int width, int height, bool z_buffer = true);
};

struct RasterSummary {
  int64_t triangles = 0;          // triangles given
  int64_t triangles_drawn = 0;    // covered at least one pixel centre
  int64_t triangles_near = 0;     // skipped: a vertex closer than near_m
  int64_t triangles_outside = 0;  // skipped: outside the guard band or not finite
  int64_t fragments = 0;          // covered (pixel, triangle) pairs
  int64_t foreground_pixels = 0;  // mask pixels set by this call
};

// Reusable per-thread scratch memory of RasterizeMesh (projected vertices).
struct RasterWorkspace {
  std::vector<Vec2> pixel;    // #V projected (distorted) pixels
  std::vector<double> depth;  // #V camera depths, metres
};

// Projects `vertices_in_world` (#V) with `camera` and draws `triangles` (#T
// triples of vertex indices) into `buffers`, which must have been Reset() to
// the camera's image size; several calls accumulate (z-buffered). Depth is
// interpolated perspective-correctly (1/z linear in screen space). Ties in
// depth keep the earlier triangle. `workspace` may be null (allocates).
// Throws skelcap::Error when a triangle index is out of range or the buffers
// do not match the camera.
RasterSummary RasterizeMesh(const Camera& camera, const std::vector<Vec3>& vertices_in_world,
                            const std::vector<std::array<int, 3>>& triangles,
                            const RasterOptions& options, RasterBuffers* buffers,
                            RasterWorkspace* workspace = nullptr);

// ---------------------------------------------------------------------------
// Implementation of the template.

namespace raster_internal {

struct FixedPoint {
  int64_t x, y;
};

inline bool ToFixed(const Vec2& p, FixedPoint* out) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || std::abs(p.x()) > kRasterGuardBandPx ||
      std::abs(p.y()) > kRasterGuardBandPx) {
    return false;
  }
  constexpr double kScale = 1 << kRasterSubpixelBits;
  out->x = std::llround(p.x() * kScale);
  out->y = std::llround(p.y() * kScale);
  return true;
}

// Twice the signed area of (a, b, c) in fixed-point units: positive for the
// triangle (0,0), (1,0), (0,1), which is clockwise as seen on a y-down screen.
inline int64_t Edge(const FixedPoint& a, const FixedPoint& b, const FixedPoint& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Top-left rule for a positively oriented triangle: a "top" edge is
// horizontal with the interior below it (dx > 0, dy == 0), a "left" edge goes
// up (dy < 0). A centre on such an edge is inside; on any other edge outside.
// The rule is antisymmetric (exactly one of d and -d qualifies), which is
// what makes shared edges count once.
inline int64_t TopLeftBias(const FixedPoint& a, const FixedPoint& b) {
  const int64_t dx = b.x - a.x, dy = b.y - a.y;
  return (dy < 0 || (dy == 0 && dx > 0)) ? 0 : -1;
}

}  // namespace raster_internal

template <class Fragment>
bool RasterizeTriangle(const Vec2& p0, const Vec2& p1, const Vec2& p2, int width, int height,
                       Fragment&& fragment) {
  using raster_internal::Edge;
  using raster_internal::FixedPoint;
  using raster_internal::TopLeftBias;
  FixedPoint v[3];
  if (!raster_internal::ToFixed(p0, &v[0]) || !raster_internal::ToFixed(p1, &v[1]) ||
      !raster_internal::ToFixed(p2, &v[2])) {
    return false;
  }
  int64_t area = Edge(v[0], v[1], v[2]);
  if (area == 0) return true;
  // Map the caller's vertex order to a positive orientation; idx[k] is the
  // caller's index of positive-order vertex k.
  int idx[3] = {0, 1, 2};
  if (area < 0) {
    std::swap(v[1], v[2]);
    std::swap(idx[1], idx[2]);
    area = -area;
  }
  constexpr int kBits = kRasterSubpixelBits;
  constexpr int64_t kOne = int64_t{1} << kBits;
  const int64_t min_x = std::min({v[0].x, v[1].x, v[2].x});
  const int64_t max_x = std::max({v[0].x, v[1].x, v[2].x});
  const int64_t min_y = std::min({v[0].y, v[1].y, v[2].y});
  const int64_t max_y = std::max({v[0].y, v[1].y, v[2].y});
  // Pixel centres c with min <= c * kOne <= max (ceil / floor division by a
  // power of two on possibly negative values: arithmetic shifts).
  const int64_t c0 = std::max<int64_t>(0, -((-min_x) >> kBits));
  const int64_t c1 = std::min<int64_t>(width - 1, max_x >> kBits);
  const int64_t r0 = std::max<int64_t>(0, -((-min_y) >> kBits));
  const int64_t r1 = std::min<int64_t>(height - 1, max_y >> kBits);
  if (c0 > c1 || r0 > r1) return true;

  // Edge k is opposite positive-order vertex k: e0 = (v1, v2), e1 = (v2, v0),
  // e2 = (v0, v1); e_k evaluated at vertex k equals the area.
  const FixedPoint* ea[3] = {&v[1], &v[2], &v[0]};
  const FixedPoint* eb[3] = {&v[2], &v[0], &v[1]};
  int64_t bias[3], step_x[3], step_y[3], row_start[3];
  const FixedPoint start{c0 * kOne, r0 * kOne};
  for (int k = 0; k < 3; ++k) {
    bias[k] = TopLeftBias(*ea[k], *eb[k]);
    step_x[k] = -(eb[k]->y - ea[k]->y) * kOne;  // dE per +1 column
    step_y[k] = (eb[k]->x - ea[k]->x) * kOne;   // dE per +1 row
    row_start[k] = Edge(*ea[k], *eb[k], start);
  }
  const double inv_area = 1.0 / static_cast<double>(area);
  for (int64_t row = r0; row <= r1; ++row) {
    int64_t e[3] = {row_start[0], row_start[1], row_start[2]};
    for (int64_t col = c0; col <= c1; ++col) {
      if ((e[0] + bias[0]) >= 0 && (e[1] + bias[1]) >= 0 && (e[2] + bias[2]) >= 0) {
        double w[3];
        w[idx[0]] = static_cast<double>(e[0]) * inv_area;
        w[idx[1]] = static_cast<double>(e[1]) * inv_area;
        w[idx[2]] = static_cast<double>(e[2]) * inv_area;
        fragment(static_cast<int>(col), static_cast<int>(row), w[0], w[1], w[2]);
      }
      e[0] += step_x[0];
      e[1] += step_x[1];
      e[2] += step_x[2];
    }
    row_start[0] += step_y[0];
    row_start[1] += step_y[1];
    row_start[2] += step_y[2];
  }
  return true;
}

}  // namespace skelcap
