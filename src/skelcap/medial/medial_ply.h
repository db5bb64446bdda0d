// PLY files of medial-axis points (docs/FORMATS.md, "medial.ply"): one vertex
// per kept Voronoi centre, for viewers (MeshLab, CloudCompare, Open3D) and for
// reloading in tests and tools.
//
// Format "skelcap_medial_points" version 1: binary_little_endian PLY 1.0,
//   comment format skelcap_medial_points 1
//   comment units metres radians, world frame z up
//   element vertex #M
//   property float x, y, z          centre C (world, metres)
//   property float radius           rho(C) (metres)
//   property float bisector_angle   theta(C) (radians)
// Values are stored as float (~1e-7 relative precision, well below the
// hull's accuracy).
#pragma once

#include <filesystem>

#include "skelcap/medial/medial_axis.h"

namespace skelcap {

// Writes atomically (io/atomic_file.h); throws skelcap::Error naming the file
// when it cannot be written.
void WriteMedialPly(const std::filesystem::path& path, const MedialPoints& points);

// Reads a file written by WriteMedialPly. Throws skelcap::Error naming the
// file when it is missing, not in this format, or truncated.
MedialPoints ReadMedialPly(const std::filesystem::path& path);

}  // namespace skelcap
