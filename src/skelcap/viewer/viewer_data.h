// The data of the browser viewer (`skelcap view`, issue 9): a track output
// folder (pipeline/track.h: joints3d.csv, poses.jsonl, report.json, and
// hulls/*.ply, medial/*.ply when saved) and, optionally, its capture
// (cameras from the calibration, truth from gt/joints3d.csv) turned into one
// JSON object, format "skelcap-viewer-data" version 1 (docs/FORMATS.md):
//
//   format, version         "skelcap-viewer-data", 1
//   title                   the track folder's name
//   length_scale_m          1e-4: every array of lengths below holds integers
//                           in units of 0.1 mm (x = value * 1e-4 m), world
//                           frame, z up
//   fps                     playback rate at speed 1 (frames per second)
//   joint_names [15], segments [12][2], segment_names [12]   (core/joints.h)
//   frames [F]              frame numbers (the capture's), in file order
//   status [F], message [F] poses.jsonl status and message ("" without it)
//   has_pose [F]            0 / 1
//   joints [F*45]           fitted joints, frame-major, joint-major, x y z
//                           (0 where has_pose is 0)
//   truth                   null, or {has: [F], joints: [F*45]} from the
//                           capture's gt/joints3d.csv matched by frame number
//   error_mm [F]            null, or per-frame MPJPE (mm; null where either
//                           skeleton is missing)
//   cameras [C]             {name, width, height, fx, fy, cx, cy, skew,
//                            R [9] (cam_from_world rotation, row-major),
//                            t [3] (m), model, centre [3] (m)}
//   hulls                   null, or [F] of null | {v: [3V], t: [3T]} (vertex
//                           integers as above, triangle vertex indices)
//   medial                  null, or [F] of null | [3M] point integers
//   summary_line, notes     one line from report.json; what was decimated or
//                           missing, one sentence each
//
// The page is written as data.js (`window.SKELCAP_DATA = {...};`, a classic
// script so that it loads from file://), next to index.html and the bundled
// viewer skelcap-viewer.js (web/, built by CMake).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

struct ViewerDataOptions {
  // Capture folder for the cameras and the truth; empty = none (the page then
  // shows the skeleton, hulls and medial points without cameras).
  std::filesystem::path capture_dir;
  // Playback rate at speed 1, frames per second (> 0).
  double fps = 25.0;
  // Read hulls/*.ply and medial/*.ply when the track folder has them.
  bool include_hulls = true;
  bool include_medial = true;
  // Budgets over all frames (> 0). When the saved hulls (medial points) hold
  // more triangles (points) than this, only every k-th frame's is kept, with
  // k the smallest stride that fits, and a note says so. A triangle of the
  // walk's hulls costs about 23 bytes of data.js, a medial point 18: the
  // defaults keep data.js under about 23 MB (40 walk frames with hulls:
  // 608 k triangles, 14 MB; docs/results/viewer.md).
  int64_t max_hull_triangles = 600'000;
  int64_t max_medial_points = 500'000;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct ViewerDataSummary {
  bool built = false;  // default: not run
  int frames = 0;
  int frames_with_pose = 0;
  int cameras = 0;
  int truth_frames = 0;  // frames with a truth skeleton
  int hull_frames = 0;   // frames whose hull is in the data
  int hull_stride = 0;   // 0 = no hulls, 1 = every frame, k = every k-th
  int64_t hull_triangles = 0;
  int medial_frames = 0;
  int medial_stride = 0;
  int64_t medial_points = 0;
  double mean_error_mm = -1.0;  // over frames with both skeletons; -1 = no truth
  std::vector<std::string> notes;
  double seconds = 0.0;

  std::string Report() const;  // one line
};

struct ViewerData {
  nlohmann::json json;
  ViewerDataSummary summary;
};

// Reads the track folder `track_dir` (and options.capture_dir) into the
// viewer data. Throws skelcap::Error naming the file when joints3d.csv is
// missing or unreadable, a poses.jsonl line is not JSON or names a frame that
// joints3d.csv does not have, a PLY cannot be read, or the capture cannot be
// opened.
ViewerData BuildViewerData(const std::filesystem::path& track_dir,
                           const ViewerDataOptions& options = {});

// Reads a hull PLY written by hull/hull_mesh.h WritePly (ASCII, double
// x y z, polygon faces with optional camera/contour/edge labels). Throws
// skelcap::Error naming the file and line when it is not in that format.
HullMesh ReadHullPly(const std::filesystem::path& path);

// Rounds metres to the data's 0.1 mm integers.
inline int64_t ToViewerUnits(double metres) {
  return static_cast<int64_t>(metres * 1e4 + (metres >= 0 ? 0.5 : -0.5));
}

}  // namespace skelcap
