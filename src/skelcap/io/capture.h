// The capture layout reader (docs/FORMATS.md, "Capture layout"; it follows
// EasyMocap's layout):
//
//   <capture>/intri.yml + extri.yml             calibration (or Calib.toml)
//   <capture>/images/<cam>/NNNNNN.jpg|png        colour frames, or
//   <capture>/videos/<cam>.mp4|avi               one video per camera
//   <capture>/background/<cam>.png|jpg|mp4|avi   empty-scene plate(s), optional
//   <capture>/mask/<cam>/NNNNNN.png              silhouettes 0/255, optional
//   <capture>/gt/joints3d.csv                    ground truth, optional
//
// Frames. A frame has an index f in [0, num_frames()) and a frame number:
// the NNNNNN of its image file (any run of digits, need not start at 0 nor be
// contiguous) or, for videos, the index itself. Every camera must have exactly
// the same frame numbers; Open() throws a skelcap::Error that lists, per
// camera, which frames are missing where. Masks, when present, must exist for
// every frame of every camera. When there are neither images nor videos the
// masks alone define the frames. The `frame` column of gt/joints3d.csv holds
// frame numbers.
//
// Truncated files. An image that cannot be decoded is an error naming the
// camera, frame and file; a JPEG whose end-of-image marker is missing (a
// file cut short, which the decoder would silently fill with grey) is one
// too.
//
// Sizes. Every image, mask, video and background must have the calibration's
// image size; a mismatch throws a skelcap::Error naming the camera, the frame
// and the file (videos are checked at Open(), the first image of each camera
// at Open(), every other image when it is read).
//
// Reuse. A Capture keeps one open decoder per video: reading frames in
// increasing order decodes each frame once; going back reopens the video and
// decodes forward again. Image() is therefore not const and not thread-safe;
// Mask(), Background() and the accessors are const and safe for concurrent
// readers.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/joints.h"
#include "skelcap/io/calibration.h"

namespace skelcap {

struct CaptureOptions {
  // Calibration unit of the translations; nullopt = the format's default
  // (metres for intri.yml/extri.yml and Calib.toml).
  std::optional<LengthUnit> calibration_units;
  // Count video frames by decoding them at Open() (exact). The container's
  // frame count (CAP_PROP_FRAME_COUNT) is often a few frames too high (the
  // bundled uu-4cam videos announce 428 frames and hold 426); false trusts it.
  bool count_video_frames = true;
  // Videos of different lengths: false = error naming the cameras; true = use
  // the shortest length and record a note in the summary.
  bool truncate_videos_to_shortest = false;
  // Check the size of every image and mask at Open() (reads them all);
  // false checks the first of each camera at Open() and the others on read.
  bool check_all_sizes = false;
  // Two cameras whose centres are closer than this (metres) are an error at
  // Open(): a duplicated or mis-pasted calibration (the visual hull gains
  // nothing from a second view from the same point). >= 0; 0 disables.
  double min_camera_distance_m = 0.01;

  // Throws skelcap::Error naming the bad field.
  void Check() const;
};

enum class FrameSource { kNone, kImages, kVideos, kMasksOnly };
const char* FrameSourceName(FrameSource source);  // "none", "images", "videos", "masks"

// What Open() found. Defaults say "not opened".
struct CaptureSummary {
  std::filesystem::path dir;
  CalibrationFormat calibration = CalibrationFormat::kAuto;  // kAuto = not opened
  int num_cameras = 0;
  int num_frames = 0;
  FrameSource frames = FrameSource::kNone;
  bool has_masks = false;
  int num_backgrounds = 0;  // cameras with a background plate
  bool has_gt = false;
  int gt_rows = 0;
  // Things the reader ignored or decided, one sentence each (extra folders,
  // images chosen over videos, truncated videos).
  std::vector<std::string> notes;
  double open_seconds = 0.0;

  // One line: "capture <dir>: 4 cameras, 426 frames (videos), masks: no, ...".
  std::string Report() const;
};

class Capture {
 public:
  // Reads the calibration, lists the frames and checks the layout. Throws
  // skelcap::Error naming the file, camera, frame or key that is wrong.
  static Capture Open(const std::filesystem::path& dir, const CaptureOptions& options = {});

  Capture(Capture&&) noexcept;
  Capture& operator=(Capture&&) noexcept;
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  ~Capture();

  const std::filesystem::path& dir() const;
  const CaptureSummary& summary() const;

  // Cameras in calibration order; world frame as in the calibration file.
  const std::vector<Camera>& cameras() const;
  int num_cameras() const;
  // Index of the camera called `name`, or -1.
  int CameraIndex(const std::string& name) const;

  int num_frames() const;
  // Frame number of frame index f (see the file comment).
  int FrameNumber(int f) const;
  // Frame index of a frame number, or -1.
  int FrameIndex(int frame_number) const;

  FrameSource frame_source() const;
  bool has_images() const;  // colour frames from images/ or videos/
  bool has_videos() const;  // colour frames from videos/
  bool has_masks() const;
  bool has_background(int cam) const;
  bool has_any_background() const;
  bool has_gt() const;

  // Colour frame f of camera `cam`: CV_8UC3 BGR, the calibration's size.
  // Requires has_images(). Throws skelcap::Error for an unreadable file or
  // frame, or a size that differs from the calibration.
  cv::Mat Image(int f, int cam);
  // Silhouette f of camera `cam`: CV_8UC1, 255 inside (file value >= 128),
  // 0 outside. Requires has_masks().
  // Decoded by ReadBinaryMask (io/mask_file.h).
  cv::Mat Mask(int f, int cam) const;
  // The same into *mask, whose buffer is reused when it has the size (it must
  // not be shared with a Mat that is still in use).
  void Mask(int f, int cam, cv::Mat* mask) const;
  // Number of background plates of camera `cam` (0 without background; 1 for
  // an image; the frame count of a video).
  int NumBackgroundFrames(int cam) const;
  // The background plates of camera `cam` (CV_8UC3 BGR): the image, or the
  // frames of the video; max_frames > 0 keeps that many, evenly spaced.
  // Empty when the camera has no background.
  std::vector<cv::Mat> Background(int cam, int max_frames = 0) const;
  // gt/joints3d.csv (empty table without ground truth).
  const JointTable& GroundTruth() const;

  // Files behind frame f of camera cam (videos: the video file).
  std::filesystem::path ImagePath(int f, int cam) const;
  std::filesystem::path MaskPath(int f, int cam) const;
  std::filesystem::path BackgroundPath(int cam) const;  // empty without background

 private:
  struct State;
  explicit Capture(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

// A multi-line description for `skelcap info` / `skelcap demo`: the cameras
// (name, size, focal lengths, principal point, distortion, centre in world in
// metres), the frame count and source, and which inputs are present.
std::string DescribeCapture(const Capture& capture);

}  // namespace skelcap
