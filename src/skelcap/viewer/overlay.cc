#include "skelcap/viewer/overlay.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/viewer/track_output.h"

namespace skelcap {
namespace fs = std::filesystem;

namespace {

constexpr double kMinDepthM = 0.01;

cv::Point ToPoint(const Vec2& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

bool Drawable(const Vec2& p) {
  // Far outside the image the int conversion of cv::Point would overflow.
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::abs(p.x()) < 1e6 &&
         std::abs(p.y()) < 1e6;
}

std::vector<std::string> CodecsFor(const fs::path& out, const std::string& codec) {
  if (!codec.empty()) return {codec};
  std::string ext = out.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".avi") return {"MJPG", "XVID"};
  if (ext == ".mkv") return {"avc1", "mp4v", "MJPG"};
  return {"avc1", "mp4v"};
}

}  // namespace

int DrawSkeleton(const Camera& camera, const JointPositions& joints, const cv::Scalar& bone_bgr,
                 const cv::Scalar& joint_bgr, const OverlayStyle& style, cv::Mat* image) {
  SKELCAP_CHECK(image != nullptr && image->type() == CV_8UC3);
  std::array<bool, kNumJoints> visible{};
  std::array<Vec2, kNumJoints> px;
  for (int j = 0; j < kNumJoints; ++j) {
    visible[j] = camera.Depth(joints[j]) > kMinDepthM;
    if (visible[j]) {
      px[j] = camera.Project(joints[j]);
      visible[j] = Drawable(px[j]);
    }
  }
  const int samples = std::max(style.bone_samples, 2);
  for (const auto& seg : kModelSegmentJoints) {
    const int a = seg[0], b = seg[1];
    if (!visible[a] || !visible[b]) continue;
    std::vector<cv::Point> curve;
    curve.reserve(samples + 1);
    bool ok = true;
    for (int k = 0; k <= samples; ++k) {
      const double t = static_cast<double>(k) / samples;
      const Vec3 p = (1.0 - t) * joints[a] + t * joints[b];
      if (camera.Depth(p) <= kMinDepthM) {
        ok = false;
        break;
      }
      const Vec2 q = camera.Project(p);
      if (!Drawable(q)) {
        ok = false;
        break;
      }
      curve.push_back(ToPoint(q));
    }
    if (!ok) continue;
    cv::polylines(*image, std::vector<std::vector<cv::Point>>{curve}, false, bone_bgr,
                  style.bone_thickness_px, cv::LINE_AA);
  }
  int drawn = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!visible[j]) continue;
    cv::circle(*image, ToPoint(px[j]), style.joint_radius_px, joint_bgr, cv::FILLED, cv::LINE_AA);
    ++drawn;
  }
  return drawn;
}

void DrawContours(const Silhouette& silhouette, const cv::Scalar& bgr, int thickness_px,
                  cv::Mat* image) {
  SKELCAP_CHECK(image != nullptr);
  for (const Contour& c : silhouette.contours) {
    std::vector<cv::Point> pts;
    pts.reserve(c.points.size());
    for (const Vec2& p : c.points)
      if (Drawable(p)) pts.push_back(ToPoint(p));
    if (pts.size() >= 2)
      cv::polylines(*image, std::vector<std::vector<cv::Point>>{pts}, true, bgr, thickness_px,
                    cv::LINE_AA);
  }
}

void OverlayOptions::Check() const {
  SKELCAP_REQUIRE(!camera.empty(), "overlay: the camera name is required (--camera)");
  SKELCAP_REQUIRE(std::isfinite(fps) && fps > 0.0, "overlay: fps must be > 0, got " << fps);
  SKELCAP_REQUIRE(codec.empty() || codec.size() == 4,
                  "overlay: codec must be a 4-character FourCC (e.g. mp4v), got '" << codec << "'");
  SKELCAP_REQUIRE(png_frame >= 0, "overlay: png_frame must be >= 0, got " << png_frame);
  SKELCAP_REQUIRE(
      style.bone_thickness_px >= 1 && style.joint_radius_px >= 1 && style.bone_samples >= 2,
      "overlay: bone_thickness_px and joint_radius_px must be >= 1, bone_samples >= 2");
}

std::string OverlaySummary::Report() const {
  if (!written) return "overlay: not written";
  std::ostringstream o;
  o << "overlay: camera '" << camera << "', " << frames << " frames (" << frames_with_pose
    << " with a skeleton), codec " << codec << ", over " << background << ", "
    << static_cast<int>(seconds * 1000) << " ms";
  return o.str();
}

OverlaySummary WriteOverlayVideo(const fs::path& capture_dir, const fs::path& track_dir,
                                 const fs::path& out_video, const OverlayOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path joints_path = track_dir / "joints3d.csv";
  const JointTable table = ReadTrackJoints(track_dir);
  SKELCAP_REQUIRE(!table.rows.empty(), joints_path.string() << ": no frames");
  const std::map<int, TrackFrameStatus> statuses = ReadTrackStatuses(track_dir / "poses.jsonl");

  Capture capture = Capture::Open(capture_dir);
  const int cam = capture.CameraIndex(options.camera);
  if (cam < 0) {
    std::string names;
    for (const Camera& c : capture.cameras()) names += (names.empty() ? "" : ", ") + c.name;
    SKELCAP_THROW(capture_dir.string()
                  << ": no camera '" << options.camera << "' (cameras: " << names << ")");
  }
  const Camera& camera = capture.cameras()[cam];
  SKELCAP_REQUIRE(static_cast<int>(table.rows.size()) <= capture.num_frames(),
                  joints_path.string()
                      << ": frame count mismatch: " << table.rows.size() << " frames, the capture "
                      << capture_dir.string() << " has " << capture.num_frames());
  std::vector<int> index(table.rows.size());
  for (size_t i = 0; i < table.rows.size(); ++i) {
    index[i] = capture.FrameIndex(table.rows[i].frame);
    SKELCAP_REQUIRE(index[i] >= 0, joints_path.string()
                                       << ": frame count mismatch: frame " << table.rows[i].frame
                                       << " is not a frame of the capture " << capture_dir.string()
                                       << " (frames " << capture.FrameNumber(0) << ".."
                                       << capture.FrameNumber(capture.num_frames() - 1) << ")");
  }
  SKELCAP_REQUIRE(options.png.empty() || options.png_frame < static_cast<int>(table.rows.size()),
                  "overlay: png_frame " << options.png_frame << " is past the " << table.rows.size()
                                        << " frames of " << joints_path.string());

  std::map<int, const JointPositions*> truth_of;
  if (options.truth) {
    SKELCAP_REQUIRE(capture.has_gt(), capture_dir.string()
                                          << ": --truth: the capture has no gt/joints3d.csv");
    for (const auto& row : capture.GroundTruth().rows)
      if (row.joints) truth_of[row.frame] = &*row.joints;
  }
  std::unique_ptr<CaptureSilhouettes> silhouettes;
  if (options.contour)
    silhouettes = std::make_unique<CaptureSilhouettes>(&capture, CaptureSilhouetteOptions{});

  OverlaySummary s;
  s.camera = camera.name;
  s.background = capture.has_images() ? "images" : capture.has_masks() ? "masks" : "grey";
  const cv::Size size(camera.width, camera.height);
  const std::vector<std::string> codecs = CodecsFor(out_video, options.codec);

  WriteFileAtomicWith(out_video, [&](const fs::path& tmp) {
    cv::VideoWriter writer;
    for (const std::string& c : codecs) {
      writer.open(tmp.string(), cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), options.fps, size,
                  true);
      if (writer.isOpened()) {
        s.codec = c;
        break;
      }
    }
    if (!writer.isOpened()) {
      std::string tried;
      for (const std::string& c : codecs) tried += (tried.empty() ? "" : ", ") + c;
      SKELCAP_THROW(out_video.string() << ": OpenCV cannot write this video (codecs tried: "
                                       << tried << "); try another extension (.avi) or --codec");
    }
    for (size_t i = 0; i < table.rows.size(); ++i) {
      const int f = index[i];
      cv::Mat frame;
      if (capture.has_images()) {
        frame = capture.Image(f, cam).clone();
      } else if (capture.has_masks()) {
        const cv::Mat m = capture.Mask(f, cam);
        cv::Mat grey(m.size(), CV_8UC1, cv::Scalar(40));
        grey.setTo(cv::Scalar(110), m);
        cv::cvtColor(grey, frame, cv::COLOR_GRAY2BGR);
      } else {
        frame = cv::Mat(size, CV_8UC3, cv::Scalar(64, 64, 64));
      }
      if (silhouettes) {
        const SilhouetteResult r = silhouettes->Get(f, cam);
        DrawContours(r.silhouette, options.style.contour_bgr, 2, &frame);
      }
      const auto& row = table.rows[i];
      if (const auto t = truth_of.find(row.frame); t != truth_of.end())
        DrawSkeleton(camera, *t->second, options.style.truth_bgr, options.style.truth_bgr,
                     options.style, &frame);
      if (row.joints) {
        DrawSkeleton(camera, *row.joints, options.style.bone_bgr, options.style.joint_bgr,
                     options.style, &frame);
        ++s.frames_with_pose;
      }
      if (options.label) {
        std::string text = camera.name + "  frame " + std::to_string(row.frame);
        if (const auto st = statuses.find(row.frame); st != statuses.end())
          text += "  " + st->second.status;
        if (!row.joints) text += "  (no pose)";
        const double scale = std::max(0.5, camera.height / 900.0);
        cv::putText(frame, text, cv::Point(12, static_cast<int>(30 * scale)),
                    cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 4, cv::LINE_AA);
        cv::putText(frame, text, cv::Point(12, static_cast<int>(30 * scale)),
                    cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      }
      writer.write(frame);
      if (!options.png.empty() && static_cast<int>(i) == options.png_frame) {
        WriteFileAtomicWith(options.png, [&](const fs::path& png_tmp) {
          SKELCAP_REQUIRE(cv::imwrite(png_tmp.string(), frame), options.png.string()
                                                                    << ": cannot write the PNG");
        });
      }
      ++s.frames;
    }
    writer.release();
  });
  s.written = true;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace skelcap
