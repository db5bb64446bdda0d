// `skelcap overlay`: the tracked skeleton (and, on request, the silhouette
// contour) drawn over one camera's images, written as a video (issue 9).
//
// Joints are projected with the full camera model (core/camera.h, lens
// distortion included); a bone is drawn as the projection of points along
// the 3D segment, so it bends with the distortion as the real limb's image
// does. The background is the camera's colour frame when the capture has
// images or videos, else its mask (grey person on a dark floor), else a grey
// frame.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/joints.h"
#include "skelcap/core/polygon.h"

namespace skelcap {

struct OverlayStyle {
  cv::Scalar bone_bgr{247, 195, 79};  // fitted skeleton
  cv::Scalar joint_bgr{255, 255, 255};
  cv::Scalar truth_bgr{77, 183, 255};  // truth skeleton
  cv::Scalar contour_bgr{101, 204, 156};
  int bone_thickness_px = 3;  // >= 1
  int joint_radius_px = 4;    // >= 1
  int bone_samples = 12;      // points per bone for the distorted curve (>= 2)
};

// Draws `joints` (world, metres) projected through `camera` into `image`
// (CV_8UC3, the camera's size). Joints behind the camera (depth <= 1 cm) and
// bones touching them are skipped. Returns the number of joints drawn.
int DrawSkeleton(const Camera& camera, const JointPositions& joints, const cv::Scalar& bone_bgr,
                 const cv::Scalar& joint_bgr, const OverlayStyle& style, cv::Mat* image);

// Draws the contours of `silhouette` (distorted pixels) into `image`.
void DrawContours(const Silhouette& silhouette, const cv::Scalar& bgr, int thickness_px,
                  cv::Mat* image);

struct OverlayOptions {
  std::string camera;    // camera name (required)
  bool contour = false;  // draw the silhouette contour (masks or computed)
  bool truth = false;    // also draw the capture's truth skeleton (gt/joints3d.csv)
  bool label = true;     // frame number and status in the top-left corner
  double fps = 25.0;     // video frame rate (> 0)
  // FourCC codes tried in order until the writer opens; "" = by the file's
  // extension (.mp4: avc1 then mp4v; .avi: MJPG; .mkv: avc1, mp4v, MJPG).
  std::string codec;
  // Also write frame index png_frame (of the written frames) as a PNG; empty = none.
  std::filesystem::path png;
  int png_frame = 0;
  OverlayStyle style;

  void Check() const;  // throws skelcap::Error naming the bad field
};

struct OverlaySummary {
  bool written = false;  // default: not run
  std::string camera;
  std::string codec;       // the FourCC that opened
  std::string background;  // "images", "masks" or "grey"
  int frames = 0;          // video frames written (one per joints3d.csv row)
  int frames_with_pose = 0;
  double seconds = 0.0;

  std::string Report() const;  // one line
};

// Reads `track_dir`/joints3d.csv (and poses.jsonl for the labels) and writes
// the overlay video of camera options.camera to `out_video` (atomically).
// Throws skelcap::Error naming the camera, file or frame: unknown camera (the
// message lists the capture's cameras), a track folder without
// joints3d.csv, a joints3d.csv with frames the capture does not have or more
// frames than the capture (frame count mismatch), no codec that opens.
OverlaySummary WriteOverlayVideo(const std::filesystem::path& capture_dir,
                                 const std::filesystem::path& track_dir,
                                 const std::filesystem::path& out_video,
                                 const OverlayOptions& options);

}  // namespace skelcap
