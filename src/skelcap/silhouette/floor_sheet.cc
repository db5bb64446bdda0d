#include "skelcap/silhouette/floor_sheet.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"
#include "skelcap/silhouette/view_masks.h"

namespace skelcap {

void FloorSheetOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(floor_z_m),
                  "FloorSheetOptions: floor_z_m must be finite, got " << floor_z_m);
  SKELCAP_REQUIRE(min_depth_m > 0, "FloorSheetOptions: min_depth_m must be > 0, got " << min_depth_m);
  SKELCAP_REQUIRE(max_depth_m > min_depth_m, "FloorSheetOptions: max_depth_m must be > min_depth_m ("
                                                 << min_depth_m << "), got " << max_depth_m);
  SKELCAP_REQUIRE(cell_m > 0, "FloorSheetOptions: cell_m must be > 0, got " << cell_m);
  SKELCAP_REQUIRE(max_cells_per_axis >= 8,
                  "FloorSheetOptions: max_cells_per_axis must be >= 8, got " << max_cells_per_axis);
  SKELCAP_REQUIRE(body_clearance_m >= 0,
                  "FloorSheetOptions: body_clearance_m must be >= 0, got " << body_clearance_m);
  SKELCAP_REQUIRE(min_sheet_volume_m3 > 0,
                  "FloorSheetOptions: min_sheet_volume_m3 must be > 0, got " << min_sheet_volume_m3);
}

int64_t FloorSheetStats::TotalRemovedPx() const {
  int64_t n = 0;
  for (int r : removed_px) n += r;
  return n;
}

namespace {

struct Box2 {
  double x0 = -1e300, y0 = -1e300, x1 = 1e300, y1 = 1e300;
  bool Empty() const { return !(x0 < x1 && y0 < y1); }
};

// Inside the foreground of every view (a point behind a camera or outside its
// image is outside).
bool InsideAll(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& masks,
               const Vec3& p) {
  for (size_t c = 0; c < cameras.size(); ++c) {
    const Camera& cam = cameras[c];
    if (cam.Depth(p) <= 0) return false;
    const Vec2 px = cam.Project(p);
    const int u = static_cast<int>(std::floor(px.x()));
    const int v = static_cast<int>(std::floor(px.y()));
    if (u < 0 || v < 0 || u >= masks[c].cols || v >= masks[c].rows) return false;
    if (masks[c].at<uint8_t>(v, u) == 0) return false;
  }
  return true;
}

// Paints the square of half side r px around p's projection into `paint`.
void Splat(const Camera& cam, const Vec3& p, double half_m, cv::Mat* paint) {
  const double depth = cam.Depth(p);
  if (depth <= 0) return;
  const Vec2 px = cam.Project(p);
  const int r = static_cast<int>(std::ceil(half_m * std::max(cam.fx, cam.fy) / depth * M_SQRT2));
  const int u = static_cast<int>(std::floor(px.x()));
  const int v = static_cast<int>(std::floor(px.y()));
  const int u0 = std::max(0, u - r), u1 = std::min(paint->cols - 1, u + r);
  const int v0 = std::max(0, v - r), v1 = std::min(paint->rows - 1, v + r);
  for (int y = v0; y <= v1; ++y) {
    uint8_t* row = paint->ptr<uint8_t>(y);
    for (int x = u0; x <= u1; ++x) row[x] = 1;
  }
}

// XY box of the foreground box of view `cam` on the plane z = z_plane (the
// rays through its corners); unbounded when a corner ray does not meet it.
Box2 FootprintBox(const Camera& cam, const cv::Rect& rect, double z_plane) {
  Box2 b;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  const Vec3 o = cam.Centre();
  for (int k = 0; k < 4; ++k) {
    const double u = (k & 1) ? rect.x + rect.width : rect.x;
    const double v = (k & 2) ? rect.y + rect.height : rect.y;
    const Vec3 d = cam.RayDirection(Vec2(u, v));
    if (std::abs(d.z()) < 1e-9) return b;
    const double t = (z_plane - o.z()) / d.z();
    if (t <= 0) return b;
    const Vec3 q = o + t * d;
    x0 = std::min(x0, q.x());
    y0 = std::min(y0, q.y());
    x1 = std::max(x1, q.x());
    y1 = std::max(y1, q.y());
  }
  b.x0 = x0;
  b.y0 = y0;
  b.x1 = x1;
  b.y1 = y1;
  return b;
}

// The bounding box of the nonzero pixels of a CV_8U mask (an empty rect
// when there is none), as cv::boundingRect gives it, in one pass that the
// compiler vectorizes: the OR of the rows per column, and whether each row
// has any. `column_any` is scratch.
cv::Rect NonzeroBounds(const cv::Mat& mask, std::vector<uint8_t>* column_any) {
  const int w = mask.cols;
  column_any->assign(static_cast<size_t>(w), 0);
  uint8_t* acc = column_any->data();
  int r0 = -1, r1 = -1;
  for (int r = 0; r < mask.rows; ++r) {
    const uint8_t* row = mask.ptr<uint8_t>(r);
    uint8_t any = 0;
    for (int c = 0; c < w; ++c) {
      acc[c] |= row[c];
      any |= row[c];
    }
    if (any != 0) {
      if (r0 < 0) r0 = r;
      r1 = r;
    }
  }
  if (r0 < 0) return cv::Rect();
  int c0 = 0, c1 = w - 1;
  while (acc[c0] == 0) ++c0;
  while (acc[c1] == 0) --c1;
  return cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1);
}

}  // namespace

FloorSheetStats RemoveFloorSheet(const std::vector<Camera>& cameras,
                                 const FloorSheetOptions& options, std::vector<cv::Mat>* masks) {
  options.Check();
  CheckViewMasks("RemoveFloorSheet", cameras, masks);
  const auto t0 = std::chrono::steady_clock::now();
  FloorSheetStats stats;
  stats.removed_px.assign(cameras.size(), 0);
  auto finish = [&] {
    stats.total_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return stats;
  };
  if (!options.enabled || cameras.size() < 3) return finish();
  stats.ran = true;
  // 1. The box on the floor's planes where the below-floor hull can be.
  Box2 box;
  std::vector<uint8_t> column_any;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const cv::Rect rect = NonzeroBounds((*masks)[c], &column_any);
    if (rect.area() == 0) return finish();
    Box2 view;
    view.x0 = view.y0 = 1e300;
    view.x1 = view.y1 = -1e300;
    for (double depth : {options.min_depth_m, options.max_depth_m}) {
      const Box2 b = FootprintBox(cameras[c], rect, options.floor_z_m - depth);
      view.x0 = std::min(view.x0, b.x0);
      view.y0 = std::min(view.y0, b.y0);
      view.x1 = std::max(view.x1, b.x1);
      view.y1 = std::max(view.y1, b.y1);
    }
    box.x0 = std::max(box.x0, view.x0);
    box.y0 = std::max(box.y0, view.y0);
    box.x1 = std::min(box.x1, view.x1);
    box.y1 = std::min(box.y1, view.y1);
  }
  if (box.Empty() || box.x1 - box.x0 > 1e6 || box.y1 - box.y0 > 1e6) return finish();
  // A quick look first, on cells 4 times as wide: most frames have no
  // sheet (a volume far below min_sheet_volume_m3), and this pass costs a
  // sixteenth of the fine one's column tests (the fine pass cost 2.4 ms per
  // exact-walk frame, one core, load 9).
  {
    const double coarse = 4.0 * options.cell_m;
    int n = 0;
    for (double y = box.y0 + 0.5 * coarse; y < box.y1; y += coarse) {
      for (double x = box.x0 + 0.5 * coarse; x < box.x1; x += coarse) {
        for (double depth = options.min_depth_m; depth <= options.max_depth_m; depth += options.cell_m) {
          if (!InsideAll(cameras, *masks, Vec3(x, y, options.floor_z_m - depth))) break;
          ++n;
        }
      }
    }
    // Each coarse column stands for 16 fine ones; half the threshold leaves a
    // margin for the coarse sampling.
    if (16.0 * n * std::pow(options.cell_m, 3) < 0.5 * options.min_sheet_volume_m3) return finish();
  }
  // A box wider than the grid at cell_m is not looked at: on coarser cells
  // a foot's below-floor part reads as litres, and the real capture's
  // seated person lost the feet (its ceiling lights, foreground in one view,
  // widen the box).
  const double cell = options.cell_m;
  if (box.x1 - box.x0 > cell * options.max_cells_per_axis ||
      box.y1 - box.y0 > cell * options.max_cells_per_axis)
    return finish();
  const int nx = std::max(1, static_cast<int>(std::ceil((box.x1 - box.x0) / cell)));
  const int ny = std::max(1, static_cast<int>(std::ceil((box.y1 - box.y0) / cell)));
  const int nz_levels =
      std::max(1, static_cast<int>(std::floor((options.max_depth_m - options.min_depth_m) / cell)) + 1);
  auto centre_x = [&](int ix) { return box.x0 + (ix + 0.5) * cell; };
  auto centre_y = [&](int iy) { return box.y0 + (iy + 0.5) * cell; };
  // Deepest below-floor cell per column (m below the floor, 0 = none).
  std::vector<double> column_depth(static_cast<size_t>(nx) * ny, 0.0);
  int sx0 = nx, sy0 = ny, sx1 = -1, sy1 = -1;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      double& deepest = column_depth[static_cast<size_t>(iy) * nx + ix];
      // The run of inside cells from min_depth_m down (the below-floor
      // part of a cone pair is one interval per column).
      for (int iz = 0; iz < nz_levels; ++iz) {
        const double depth = options.min_depth_m + iz * cell;
        if (!InsideAll(cameras, *masks, Vec3(centre_x(ix), centre_y(iy), options.floor_z_m - depth)))
          break;
        deepest = depth;
        ++stats.below_floor_cells;
      }
      if (deepest > 0) {
        sx0 = std::min(sx0, ix);
        sy0 = std::min(sy0, iy);
        sx1 = std::max(sx1, ix);
        sy1 = std::max(sy1, iy);
      }
    }
  }
  if (stats.below_floor_cells * cell * cell * cell < options.min_sheet_volume_m3) return finish();
  // The sheet's rim, where its below-floor part is thinner than
  // min_depth_m, is the sheet too: the columns within 3 min_depth_m of a
  // sheet column count min_depth_m deep.
  {
    cv::Mat1b has(ny, nx, uint8_t{0});
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix)
        has(iy, ix) = column_depth[static_cast<size_t>(iy) * nx + ix] > 0 ? 255 : 0;
    const int k = static_cast<int>(std::ceil(3.0 * options.min_depth_m / cell));
    cv::Mat1b grown;
    cv::dilate(has, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k + 1, 2 * k + 1)));
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        double& d = column_depth[static_cast<size_t>(iy) * nx + ix];
        if (d > 0 || grown(iy, ix) == 0) continue;
        d = options.min_depth_m;
        sx0 = std::min(sx0, ix);
        sy0 = std::min(sy0, iy);
        sx1 = std::max(sx1, ix);
        sy1 = std::max(sy1, iy);
      }
    }
  }
  // 2. The sheet above the floor, painted into each view.
  std::vector<cv::Mat> sheet(cameras.size()), body(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    sheet[c] = cv::Mat::zeros((*masks)[c].size(), CV_8U);
    body[c] = cv::Mat::zeros((*masks)[c].size(), CV_8U);
  }
  double top_of_sheet = 0.0;
  for (int iy = sy0; iy <= sy1; ++iy) {
    for (int ix = sx0; ix <= sx1; ++ix) {
      const double deepest = column_depth[static_cast<size_t>(iy) * nx + ix];
      if (deepest <= 0) continue;
      for (double h = 0.5 * cell; h < deepest + cell; h += cell) {
        const Vec3 p(centre_x(ix), centre_y(iy), options.floor_z_m + h);
        if (!InsideAll(cameras, *masks, p)) continue;
        ++stats.sheet_cells;
        top_of_sheet = std::max(top_of_sheet, h);
        for (size_t c = 0; c < cameras.size(); ++c) Splat(cameras[c], p, 0.5 * cell, &sheet[c]);
      }
    }
  }
  if (stats.sheet_cells == 0) return finish();
  // 3. The body above the sheet, on a grid twice as coarse, around the sheet's
  // columns (a view sees the sheet through what stands within about
  // body_clearance_m of it).
  const double bcell = 2.0 * cell;
  const double reach = options.body_clearance_m;
  const double bx0 = centre_x(sx0) - reach, bx1 = centre_x(sx1) + reach;
  const double by0 = centre_y(sy0) - reach, by1 = centre_y(sy1) + reach;
  for (double y = by0; y <= by1; y += bcell) {
    for (double x = bx0; x <= bx1; x += bcell) {
      // Above the sheet's top everywhere: its rim, where the below-floor
      // part is thinner than min_depth_m, is not the body either.
      for (double h = top_of_sheet + 0.5 * bcell + 0.5 * cell; h <= top_of_sheet + reach;
           h += bcell) {
        const Vec3 p(x, y, options.floor_z_m + h);
        if (!InsideAll(cameras, *masks, p)) continue;
        ++stats.body_cells;
        for (size_t c = 0; c < cameras.size(); ++c) Splat(cameras[c], p, 0.5 * bcell, &body[c]);
      }
    }
  }
  // 4. Erase what only the sheet explains.
  for (size_t c = 0; c < cameras.size(); ++c) {
    cv::Mat& m = (*masks)[c];
    int removed = 0;
    for (int y = 0; y < m.rows; ++y) {
      uint8_t* row = m.ptr<uint8_t>(y);
      const uint8_t* s = sheet[c].ptr<uint8_t>(y);
      const uint8_t* b = body[c].ptr<uint8_t>(y);
      for (int x = 0; x < m.cols; ++x) {
        if (row[x] != 0 && s[x] != 0 && b[x] == 0) {
          row[x] = 0;
          ++removed;
        }
      }
    }
    stats.removed_px[c] = removed;
  }
  return finish();
}

}  // namespace skelcap
