#include "skelcap/hull/voxel_carving.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "skelcap/core/error.h"

namespace skelcap {

void VoxelCarvingOptions::Check() const {
  SKELCAP_REQUIRE(!box.IsEmpty() && box.min.allFinite() && box.max.allFinite(),
                  "VoxelCarvingOptions.box must be a finite non-empty box");
  SKELCAP_REQUIRE(voxel_size_m > 0 && voxel_size_m <= 1,
                  "VoxelCarvingOptions.voxel_size_m = " << voxel_size_m << " must be in (0, 1]");
  const Vec3 n = ((box.max - box.min) / voxel_size_m).array().ceil();
  SKELCAP_REQUIRE(n.prod() < 2147483647.0, "VoxelCarvingOptions: the grid has "
                                               << n.prod() << " voxels; use larger voxels");
}

std::string VoxelCarvingResult::Report() const {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "voxels: %dx%dx%d at %.4g m, %lld occupied, volume %.6g m^3, %.1f ms",
                nx, ny, nz, voxel_size_m, static_cast<long long>(num_occupied), volume_m3,
                time_s * 1e3);
  return buf;
}

namespace {

// Per camera: pixel-centre mask (0 out, 1 in, 2 near the contour).
struct CamMask {
  Mat34 P;
  cv::Mat1b state;
  const Silhouette* sil;
};

void FillRows(const Silhouette& sil, cv::Mat1b* m) {
  std::vector<double> xs;
  for (int r = 0; r < m->rows; ++r) {
    RowCrossings(sil, r, &xs);
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k])));
      const int c1 = std::min(m->cols - 1, static_cast<int>(std::floor(xs[k + 1])));
      for (int c = c0; c <= c1; ++c) (*m)(r, c) = 1;
    }
  }
}

}  // namespace

VoxelCarvingResult CarveVoxels(const std::vector<Camera>& cameras,
                               const std::vector<Silhouette>& silhouettes,
                               const VoxelCarvingOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  SKELCAP_REQUIRE(cameras.size() >= 2, "voxel carving needs at least two cameras, got "
                                           << cameras.size());
  SKELCAP_REQUIRE(cameras.size() == silhouettes.size(),
                  "got " << cameras.size() << " cameras but " << silhouettes.size()
                         << " silhouettes");
  std::vector<CamMask> masks(cameras.size());
  for (size_t k = 0; k < cameras.size(); ++k) {
    cameras[k].Check();
    CamMask& cm = masks[k];
    cm.P = cameras[k].ProjectionMatrix();
    cm.sil = &silhouettes[k];
    cm.state = cv::Mat1b(cameras[k].height, cameras[k].width, uchar(0));
    FillRows(silhouettes[k], &cm.state);
    // Mark a band of 2 pixels around every contour edge for the exact test.
    cv::Mat1b band(cm.state.size(), uchar(0));
    for (const Contour& c : silhouettes[k].contours) {
      std::vector<cv::Point> pts;
      for (const Vec2& p : c.points)
        pts.emplace_back(static_cast<int>(std::lround(p.x() * 16)),
                         static_cast<int>(std::lround(p.y() * 16)));
      const cv::Point* ptr = pts.data();
      const int npts = static_cast<int>(pts.size());
      cv::polylines(band, &ptr, &npts, 1, true, cv::Scalar(1), 5, cv::LINE_8, 4);
    }
    cm.state.setTo(2, band);
  }
  VoxelCarvingResult res;
  const double h = options.voxel_size_m;
  res.voxel_size_m = h;
  res.origin = options.box.min;
  const Vec3 ext = options.box.max - options.box.min;
  res.nx = std::max(1, static_cast<int>(std::ceil(ext.x() / h)));
  res.ny = std::max(1, static_cast<int>(std::ceil(ext.y() / h)));
  res.nz = std::max(1, static_cast<int>(std::ceil(ext.z() / h)));
  res.occupancy.assign(static_cast<size_t>(res.nx) * res.ny * res.nz, 0);
  for (int k = 0; k < res.nz; ++k)
    for (int j = 0; j < res.ny; ++j)
      for (int i = 0; i < res.nx; ++i) {
        const Vec3 x = res.origin + h * Vec3(i + 0.5, j + 0.5, k + 0.5);
        bool in = true;
        for (size_t c = 0; c < masks.size() && in; ++c) {
          const Vec3 p = masks[c].P * x.homogeneous();
          if (!(p.z() > 0)) {
            in = false;
            break;
          }
          const double u = p.x() / p.z(), v = p.y() / p.z();
          const int col = static_cast<int>(std::lround(u)), row = static_cast<int>(std::lround(v));
          if (col < 0 || row < 0 || col >= masks[c].state.cols || row >= masks[c].state.rows) {
            // Outside the image: only the polygon can say (it may extend out).
            ++res.num_exact_tests;
            in = Contains(*masks[c].sil, Vec2(u, v));
            continue;
          }
          const uchar s = masks[c].state(row, col);
          if (s == 2) {
            ++res.num_exact_tests;
            in = Contains(*masks[c].sil, Vec2(u, v));
          } else {
            in = s == 1;
          }
        }
        if (in) {
          res.occupancy[i + static_cast<size_t>(res.nx) * (j + static_cast<size_t>(res.ny) * k)] = 1;
          ++res.num_occupied;
        }
      }
  res.volume_m3 = static_cast<double>(res.num_occupied) * h * h * h;
  res.status = res.num_occupied > 0 ? VoxelCarvingStatus::kOk : VoxelCarvingStatus::kEmpty;
  res.message = res.num_occupied > 0 ? "" : "no voxel is inside every silhouette";
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::vector<Vec3> BoundaryVoxelCentres(const VoxelCarvingResult& v) {
  std::vector<Vec3> out;
  if (v.occupancy.size() != static_cast<size_t>(v.nx) * v.ny * v.nz) return out;
  const auto occupied = [&](int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= v.nx || j >= v.ny || k >= v.nz) return false;
    return v.occupancy[static_cast<size_t>(i) +
                       static_cast<size_t>(v.nx) * (j + static_cast<size_t>(v.ny) * k)] != 0;
  };
  for (int k = 0; k < v.nz; ++k)
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i) {
        if (!occupied(i, j, k)) continue;
        if (occupied(i - 1, j, k) && occupied(i + 1, j, k) && occupied(i, j - 1, k) &&
            occupied(i, j + 1, k) && occupied(i, j, k - 1) && occupied(i, j, k + 1))
          continue;
        out.push_back(v.origin + v.voxel_size_m * Vec3(i + 0.5, j + 0.5, k + 0.5));
      }
  return out;
}

}  // namespace skelcap
