// Voxel carving of the same silhouettes as the exact hull (issue 5): the
// cross-check of the exact polyhedral hull in tests, and a fallback when an
// approximate occupancy grid is enough.
//
// A voxel is occupied when its centre projects inside the silhouette of every
// camera (and lies in front of it). Inside tests are exact for the silhouette
// polygons: a per-camera mask of pixel-centre states answers far from the
// contour, and an exact even-odd test on the polygon answers for points whose
// pixel is within two pixels of the contour.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {

struct VoxelCarvingOptions {
  // Region to carve (world, metres); required (not empty). The hull's
  // HullResult::box is a good choice.
  Box3 box;
  // Voxel edge length (metres), (0, 1]; the grid has at most 2^31 voxels.
  double voxel_size_m = 0.005;
  // Throws skelcap::Error naming the field that is out of range.
  void Check() const;
};

enum class VoxelCarvingStatus { kNotRun, kOk, kEmpty };

struct VoxelCarvingResult {
  VoxelCarvingStatus status = VoxelCarvingStatus::kNotRun;
  std::string message = "not run";
  // Grid: nx * ny * nz voxels, voxel (i, j, k) has centre
  // box.min + voxel_size * (i + 0.5, j + 0.5, k + 0.5); index i + nx * (j + ny * k).
  int nx = 0, ny = 0, nz = 0;
  double voxel_size_m = 0.0;
  Vec3 origin = Vec3::Zero();       // box.min
  std::vector<uint8_t> occupancy;   // 1 = occupied
  int64_t num_occupied = 0;
  int64_t num_exact_tests = 0;      // point-in-polygon tests near contours
  double volume_m3 = 0.0;           // num_occupied * voxel_size^3
  double time_s = 0.0;
  std::string Report() const;
};

// Throws skelcap::Error when there are fewer than two cameras, the sizes
// differ, a camera fails Check() or the options are invalid.
VoxelCarvingResult CarveVoxels(const std::vector<Camera>& cameras,
                               const std::vector<Silhouette>& silhouettes,
                               const VoxelCarvingOptions& options);

// Centres of the occupied voxels that have at least one empty 6-neighbour
// (or lie on the grid's border): points about half a voxel inside the carved
// surface, in the grid's order. Used as surface points when the exact hull
// fails (pipeline/track.cc).
std::vector<Vec3> BoundaryVoxelCentres(const VoxelCarvingResult& voxels);

}  // namespace skelcap
