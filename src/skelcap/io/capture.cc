#include "skelcap/io/capture.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/io/mask_file.h"

namespace skelcap {
namespace fs = std::filesystem;

namespace {

// Videos are decoded by OpenCV's FFmpeg backend only. With the default
// (CAP_ANY) a file FFmpeg cannot open is handed to every other backend:
// GStreamer (seconds per file), then gPhoto2, which scans the USB bus for
// cameras (and leaks libusb's device list, an ASan report); and a different
// backend could count a damaged file's frames differently.
constexpr int kVideoBackend = cv::CAP_FFMPEG;

const char* const kImageExts[] = {".png", ".jpg", ".jpeg"};
const char* const kVideoExts[] = {".mp4", ".avi", ".mov", ".mkv"};

bool HasExt(const fs::path& p, const char* const* begin, const char* const* end) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return std::find_if(begin, end, [&](const char* e) { return ext == e; }) != end;
}
bool IsImage(const fs::path& p) { return HasExt(p, std::begin(kImageExts), std::end(kImageExts)); }

// Files NNNNNN.<ext> of `dir` by frame number. Other files are ignored.
std::map<int, fs::path> ListNumbered(const fs::path& dir, bool (*accept)(const fs::path&)) {
  std::map<int, fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file() || !accept(e.path())) continue;
    const std::string stem = e.path().stem().string();
    if (stem.empty() || stem.size() > 9 ||
        !std::all_of(stem.begin(), stem.end(), [](unsigned char c) { return std::isdigit(c); }))
      continue;
    const int number = std::stoi(stem);
    const auto [it, inserted] = out.emplace(number, e.path());
    SKELCAP_REQUIRE(inserted, dir.string() << ": frame " << number << " appears twice ("
                                           << it->second.filename().string() << " and "
                                           << e.path().filename().string() << ")");
  }
  return out;
}

// "3, 5-9, 12" (at most `max_ranges` ranges, then "...").
std::string Ranges(const std::vector<int>& sorted, size_t max_ranges = 12) {
  std::ostringstream s;
  size_t ranges = 0;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (ranges == max_ranges) {
      s << ", ...";
      break;
    }
    s << (ranges ? ", " : "") << sorted[i];
    if (j > i) s << "-" << sorted[j];
    ++ranges;
    i = j + 1;
  }
  return s.str();
}

// Throws when some camera lacks some of the frames in `all`.
void RequireSameFrames(const fs::path& capture, const std::string& what,
                       const std::vector<std::string>& names,
                       const std::vector<std::map<int, fs::path>>& per_camera,
                       const std::vector<fs::path>& folders, const std::set<int>& all) {
  std::ostringstream msg;
  bool missing_any = false;
  for (size_t c = 0; c < names.size(); ++c) {
    std::vector<int> missing;
    for (int f : all)
      if (!per_camera[c].count(f)) missing.push_back(f);
    if (missing.empty()) continue;
    msg << (missing_any ? "; " : "") << "camera '" << names[c] << "' lacks "
        << (missing.size() == all.size() ? "all " : "") << missing.size() << " of " << all.size()
        << " frames in " << folders[c].string() << ": " << Ranges(missing);
    missing_any = true;
  }
  SKELCAP_REQUIRE(!missing_any, capture.string() << ": every camera must have the same " << what
                                                 << " frames: " << msg.str());
}

int CountVideoFrames(const fs::path& video, bool decode) {
  cv::VideoCapture cap(video.string(), kVideoBackend);
  SKELCAP_REQUIRE(cap.isOpened(), video.string() << ": cannot open the video");
  if (!decode) return static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT));
  int n = 0;
  while (cap.grab()) ++n;
  return n;
}

void CheckSize(const Camera& cam, const cv::Size& size, const std::string& frame,
               const fs::path& file) {
  SKELCAP_REQUIRE(size.width == cam.width && size.height == cam.height,
                  file.string() << ": camera '" << cam.name << "'" << frame << ": image size "
                                << size.width << "x" << size.height
                                << " differs from the calibration's " << cam.width << "x"
                                << cam.height);
}

std::string FrameText(int number) { return ", frame " + std::to_string(number); }

// A JPEG ends with the end-of-image marker FF D9 (entropy-coded data never
// holds FF D9: FF is stuffed as FF 00). libjpeg decodes a truncated file with
// a warning and grey rows, so the marker is checked here; a few bytes of
// padding after it are allowed.
bool JpegLooksTruncated(const fs::path& file) {
  if (!HasExt(file, std::begin(kImageExts) + 1, std::end(kImageExts))) return false;
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in.good()) return false;  // imread reports it
  const std::streamoff size = in.tellg();
  const std::streamoff tail = std::min<std::streamoff>(size, 64);
  std::string bytes(static_cast<size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(bytes.data(), tail);
  for (size_t i = 0; i + 1 < bytes.size(); ++i)
    if (static_cast<unsigned char>(bytes[i]) == 0xFF && static_cast<unsigned char>(bytes[i + 1]) == 0xD9)
      return false;
  return true;
}

cv::Mat ReadImageFile(const fs::path& file, int flags, const Camera& cam,
                      const std::string& frame) {
  SKELCAP_REQUIRE(!JpegLooksTruncated(file), file.string() << ": camera '" << cam.name << "'" << frame
                                                           << ": cannot read the image: the JPEG is "
                                                              "truncated (no end-of-image marker)");
  cv::Mat m = cv::imread(file.string(), flags);
  SKELCAP_REQUIRE(!m.empty(), file.string() << ": camera '" << cam.name << "'" << frame
                                            << ": cannot read the image");
  CheckSize(cam, m.size(), frame, file);
  return m;
}

cv::Mat ToBgr(const cv::Mat& m) {
  if (m.type() == CV_8UC3) return m;
  cv::Mat out;
  if (m.channels() == 1) {
    cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  } else {
    out = m;
  }
  if (out.depth() != CV_8U) out.convertTo(out, CV_8U);
  return out;
}

}  // namespace

const char* FrameSourceName(FrameSource source) {
  switch (source) {
    case FrameSource::kNone:
      return "none";
    case FrameSource::kImages:
      return "images";
    case FrameSource::kVideos:
      return "videos";
    case FrameSource::kMasksOnly:
      return "masks";
  }
  return "?";
}

void CaptureOptions::Check() const {
  SKELCAP_REQUIRE(min_camera_distance_m >= 0.0 && std::isfinite(min_camera_distance_m),
                  "CaptureOptions.min_camera_distance_m must be >= 0, got " << min_camera_distance_m);
}

std::string CaptureSummary::Report() const {
  std::ostringstream s;
  s << "capture " << dir.string() << ": " << num_cameras << " cameras ("
    << CalibrationFormatName(calibration) << "), " << num_frames << " frames ("
    << FrameSourceName(frames) << "), masks: " << (has_masks ? "yes" : "no")
    << ", background: " << num_backgrounds << "/" << num_cameras << " cameras, gt: ";
  if (has_gt) {
    s << gt_rows << " rows";
  } else {
    s << "no";
  }
  s << ", opened in " << open_seconds << " s";
  return s.str();
}

struct CameraFiles {
  std::vector<fs::path> images;  // per frame index (kImages)
  std::vector<fs::path> masks;   // per frame index (has_masks)
  fs::path video;                // kVideos
  fs::path background;           // empty: none
  bool background_is_video = false;
  int background_frames = 0;
};

struct VideoStream {
  cv::VideoCapture cap;
  int next = 0;  // index of the frame the next read() returns
};

struct Capture::State {
  CaptureOptions options;
  CaptureSummary summary;
  std::vector<Camera> cameras;
  std::vector<int> frame_numbers;
  std::vector<CameraFiles> files;
  std::vector<VideoStream> streams;
  JointTable gt;

  void RequireFrame(int f, int cam) const {
    SKELCAP_REQUIRE(cam >= 0 && cam < static_cast<int>(cameras.size()),
                    summary.dir.string() << ": camera index " << cam << " out of range [0, "
                                         << cameras.size() << ")");
    SKELCAP_REQUIRE(f >= 0 && f < static_cast<int>(frame_numbers.size()),
                    summary.dir.string() << ": camera '" << cameras[static_cast<size_t>(cam)].name
                                         << "': frame index " << f << " out of range [0, "
                                         << frame_numbers.size() << ")");
  }
};

Capture::Capture(std::unique_ptr<State> state) : s_(std::move(state)) {}
Capture::Capture(Capture&&) noexcept = default;
Capture& Capture::operator=(Capture&&) noexcept = default;
Capture::~Capture() = default;

Capture Capture::Open(const fs::path& dir, const CaptureOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  SKELCAP_REQUIRE(fs::is_directory(dir, ec), dir.string() << ": capture folder not found");
  auto s = std::make_unique<State>();
  s->options = options;
  CaptureSummary& sum = s->summary;
  sum.dir = dir;

  // Calibration.
  CalibrationReadOptions calib;
  calib.units = options.calibration_units;
  if (fs::is_regular_file(dir / "intri.yml") && fs::is_regular_file(dir / "extri.yml")) {
    calib.format = CalibrationFormat::kEasyMocap;
    s->cameras = ReadCalibration(dir, calib);
  } else if (fs::is_regular_file(dir / "Calib.toml")) {
    calib.format = CalibrationFormat::kCalibToml;
    s->cameras = ReadCalibration(dir / "Calib.toml", calib);
  } else {
    SKELCAP_THROW(dir.string() << ": no calibration (expected intri.yml + extri.yml, or "
                                  "Calib.toml, in the capture folder)");
  }
  sum.calibration = calib.format;
  const size_t nc = s->cameras.size();
  for (size_t a = 0; a < nc; ++a)
    for (size_t b = a + 1; b < nc; ++b) {
      const double d = (s->cameras[a].Centre() - s->cameras[b].Centre()).norm();
      SKELCAP_REQUIRE(!(d < options.min_camera_distance_m),
                      dir.string() << ": cameras '" << s->cameras[a].name << "' and '" << s->cameras[b].name
                                   << "' have their centres " << d << " m apart (< "
                                   << options.min_camera_distance_m
                                   << " m): a duplicated calibration? (CaptureOptions.min_camera_distance_m)");
    }
  sum.num_cameras = static_cast<int>(nc);
  s->files.resize(nc);
  std::vector<std::string> names;
  for (const Camera& c : s->cameras) names.push_back(c.name);
  const std::set<std::string> name_set(names.begin(), names.end());

  auto note_extra_folders = [&](const fs::path& folder, bool dirs) {
    if (!fs::is_directory(folder, ec)) return;
    for (const auto& e : fs::directory_iterator(folder)) {
      const std::string n = dirs ? e.path().filename().string() : e.path().stem().string();
      if ((dirs ? e.is_directory() : e.is_regular_file()) && !name_set.count(n) && n[0] != '.')
        sum.notes.push_back(e.path().string() + " has no camera in the calibration: ignored");
    }
  };

  // Colour frames: images/<cam>/NNNNNN.* or videos/<cam>.*.
  std::vector<std::map<int, fs::path>> images(nc);
  std::vector<fs::path> image_dirs(nc);
  bool any_image = false;
  for (size_t c = 0; c < nc; ++c) {
    image_dirs[c] = dir / "images" / names[c];
    images[c] = ListNumbered(image_dirs[c], IsImage);
    any_image = any_image || !images[c].empty();
  }
  std::set<int> frames;
  if (any_image) {
    sum.frames = FrameSource::kImages;
    note_extra_folders(dir / "images", true);
    if (fs::is_directory(dir / "videos", ec))
      sum.notes.push_back("both images/ and videos/ exist: the frames come from images/");
    for (const auto& m : images)
      for (const auto& kv : m) frames.insert(kv.first);
    RequireSameFrames(dir, "image", names, images, image_dirs, frames);
    s->frame_numbers.assign(frames.begin(), frames.end());
    for (size_t c = 0; c < nc; ++c)
      for (int f : s->frame_numbers) s->files[c].images.push_back(images[c][f]);
  } else if (fs::is_directory(dir / "videos", ec)) {
    sum.frames = FrameSource::kVideos;
    note_extra_folders(dir / "videos", false);
    std::vector<int> counts(nc);
    for (size_t c = 0; c < nc; ++c) {
      fs::path video;
      for (const char* ext : kVideoExts) {
        const fs::path p = dir / "videos" / (names[c] + ext);
        if (!fs::is_regular_file(p, ec)) continue;
        SKELCAP_REQUIRE(video.empty(), dir.string() << ": camera '" << names[c]
                                                    << "' has two videos: " << video.string()
                                                    << " and " << p.string());
        video = p;
      }
      SKELCAP_REQUIRE(!video.empty(), dir.string() << ": camera '" << names[c] << "' has no video ("
                                                   << (dir / "videos" / names[c]).string()
                                                   << ".mp4 or .avi)");
      cv::VideoCapture cap(video.string(), kVideoBackend);
      SKELCAP_REQUIRE(cap.isOpened(),
                      video.string() << ": camera '" << names[c] << "': cannot open the video");
      CheckSize(s->cameras[c],
                cv::Size(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)),
                         static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT))),
                "", video);
      s->files[c].video = video;
      counts[c] = CountVideoFrames(video, options.count_video_frames);
    }
    const auto [lo, hi] = std::minmax_element(counts.begin(), counts.end());
    if (*lo != *hi) {
      std::ostringstream msg;
      for (size_t c = 0; c < nc; ++c)
        msg << (c ? ", " : "") << s->files[c].video.filename().string() << ": " << counts[c];
      SKELCAP_REQUIRE(options.truncate_videos_to_shortest,
                      dir.string() << ": every camera must have the same frames, but the videos "
                                      "differ in length ("
                                   << msg.str() << " frames); frames " << *lo << "-" << *hi - 1
                                   << " are missing in the shorter ones");
      sum.notes.push_back("videos differ in length (" + msg.str() + " frames): using the first " +
                          std::to_string(*lo));
    }
    for (int f = 0; f < *lo; ++f) s->frame_numbers.push_back(f);
    s->streams.resize(nc);
  }

  // Masks.
  std::vector<std::map<int, fs::path>> masks(nc);
  std::vector<fs::path> mask_dirs(nc);
  bool any_mask = false;
  for (size_t c = 0; c < nc; ++c) {
    mask_dirs[c] = dir / "mask" / names[c];
    masks[c] = ListNumbered(mask_dirs[c], IsImage);
    any_mask = any_mask || !masks[c].empty();
  }
  if (any_mask) {
    sum.has_masks = true;
    note_extra_folders(dir / "mask", true);
    if (sum.frames == FrameSource::kNone) {
      sum.frames = FrameSource::kMasksOnly;
      for (const auto& m : masks)
        for (const auto& kv : m) frames.insert(kv.first);
      s->frame_numbers.assign(frames.begin(), frames.end());
    }
    const std::set<int> wanted(s->frame_numbers.begin(), s->frame_numbers.end());
    RequireSameFrames(dir, "mask", names, masks, mask_dirs, wanted);
    for (size_t c = 0; c < nc; ++c)
      for (int f : s->frame_numbers) s->files[c].masks.push_back(masks[c][f]);
  }
  sum.num_frames = static_cast<int>(s->frame_numbers.size());
  if (sum.num_frames == 0) sum.notes.push_back("no images, videos or masks: calibration only");

  // Background plates.
  for (size_t c = 0; c < nc; ++c) {
    CameraFiles& cf = s->files[c];
    for (const char* const* exts : {std::begin(kImageExts), std::begin(kVideoExts)}) {
      const bool video = exts == std::begin(kVideoExts);
      const size_t n = video ? std::size(kVideoExts) : std::size(kImageExts);
      for (size_t i = 0; i < n; ++i) {
        const fs::path p = dir / "background" / (names[c] + exts[i]);
        if (!fs::is_regular_file(p, ec)) continue;
        SKELCAP_REQUIRE(cf.background.empty(),
                        dir.string() << ": camera '" << names[c] << "' has two backgrounds: "
                                     << cf.background.string() << " and " << p.string());
        cf.background = p;
        cf.background_is_video = video;
      }
    }
    if (cf.background.empty()) continue;
    ++sum.num_backgrounds;
    if (cf.background_is_video) {
      cv::VideoCapture cap(cf.background.string(), kVideoBackend);
      SKELCAP_REQUIRE(cap.isOpened(), cf.background.string() << ": camera '" << names[c]
                                                             << "': cannot open the video");
      CheckSize(s->cameras[c],
                cv::Size(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)),
                         static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT))),
                "", cf.background);
      cf.background_frames = CountVideoFrames(cf.background, options.count_video_frames);
      SKELCAP_REQUIRE(cf.background_frames > 0, cf.background.string()
                                                    << ": camera '" << names[c] << "': no frames");
    } else {
      cf.background_frames = 1;
    }
  }
  note_extra_folders(dir / "background", false);

  // Image sizes: the first frame of each camera, or all of them.
  for (size_t c = 0; c < nc && sum.num_frames > 0; ++c) {
    const size_t last = options.check_all_sizes ? s->frame_numbers.size() : 1;
    for (size_t f = 0; f < last; ++f) {
      const std::string ft = FrameText(s->frame_numbers[f]);
      if (sum.frames == FrameSource::kImages)
        ReadImageFile(s->files[c].images[f], cv::IMREAD_UNCHANGED, s->cameras[c], ft);
      if (sum.has_masks)
        ReadImageFile(s->files[c].masks[f], cv::IMREAD_UNCHANGED, s->cameras[c], ft);
    }
  }

  // Ground truth.
  if (fs::is_regular_file(dir / "gt" / "joints3d.csv", ec)) {
    s->gt = ReadJointTable(dir / "gt" / "joints3d.csv");
    sum.has_gt = true;
    sum.gt_rows = static_cast<int>(s->gt.rows.size());
  }

  sum.open_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return Capture(std::move(s));
}

const fs::path& Capture::dir() const { return s_->summary.dir; }
const CaptureSummary& Capture::summary() const { return s_->summary; }
const std::vector<Camera>& Capture::cameras() const { return s_->cameras; }
int Capture::num_cameras() const { return static_cast<int>(s_->cameras.size()); }

int Capture::CameraIndex(const std::string& name) const {
  for (size_t c = 0; c < s_->cameras.size(); ++c)
    if (s_->cameras[c].name == name) return static_cast<int>(c);
  return -1;
}

int Capture::num_frames() const { return static_cast<int>(s_->frame_numbers.size()); }

int Capture::FrameNumber(int f) const {
  SKELCAP_REQUIRE(f >= 0 && f < num_frames(), s_->summary.dir.string()
                                                  << ": frame index " << f << " out of range [0, "
                                                  << num_frames() << ")");
  return s_->frame_numbers[static_cast<size_t>(f)];
}

int Capture::FrameIndex(int frame_number) const {
  const auto it =
      std::lower_bound(s_->frame_numbers.begin(), s_->frame_numbers.end(), frame_number);
  if (it == s_->frame_numbers.end() || *it != frame_number) return -1;
  return static_cast<int>(it - s_->frame_numbers.begin());
}

FrameSource Capture::frame_source() const { return s_->summary.frames; }
bool Capture::has_images() const {
  return s_->summary.frames == FrameSource::kImages || s_->summary.frames == FrameSource::kVideos;
}
bool Capture::has_videos() const { return s_->summary.frames == FrameSource::kVideos; }
bool Capture::has_masks() const { return s_->summary.has_masks; }
bool Capture::has_background(int cam) const {
  return cam >= 0 && cam < num_cameras() && !s_->files[static_cast<size_t>(cam)].background.empty();
}
bool Capture::has_any_background() const { return s_->summary.num_backgrounds > 0; }
bool Capture::has_gt() const { return s_->summary.has_gt; }
const JointTable& Capture::GroundTruth() const { return s_->gt; }

fs::path Capture::ImagePath(int f, int cam) const {
  s_->RequireFrame(f, cam);
  const CameraFiles& cf = s_->files[static_cast<size_t>(cam)];
  if (has_videos()) return cf.video;
  SKELCAP_REQUIRE(!cf.images.empty(), s_->summary.dir.string() << ": the capture has no images");
  return cf.images[static_cast<size_t>(f)];
}

fs::path Capture::MaskPath(int f, int cam) const {
  s_->RequireFrame(f, cam);
  SKELCAP_REQUIRE(has_masks(), s_->summary.dir.string() << ": the capture has no masks");
  return s_->files[static_cast<size_t>(cam)].masks[static_cast<size_t>(f)];
}

fs::path Capture::BackgroundPath(int cam) const {
  SKELCAP_REQUIRE(cam >= 0 && cam < num_cameras(),
                  s_->summary.dir.string() << ": camera index " << cam << " out of range");
  return s_->files[static_cast<size_t>(cam)].background;
}

cv::Mat Capture::Image(int f, int cam) {
  s_->RequireFrame(f, cam);
  const Camera& camera = s_->cameras[static_cast<size_t>(cam)];
  const std::string ft = FrameText(FrameNumber(f));
  SKELCAP_REQUIRE(has_images(), s_->summary.dir.string()
                                    << ": camera '" << camera.name << "'" << ft
                                    << ": the capture has no images or videos");
  const CameraFiles& cf = s_->files[static_cast<size_t>(cam)];
  if (!has_videos())
    return ToBgr(ReadImageFile(cf.images[static_cast<size_t>(f)], cv::IMREAD_COLOR, camera, ft));
  VideoStream& vs = s_->streams[static_cast<size_t>(cam)];
  if (!vs.cap.isOpened() || f < vs.next) {
    // Seeking by CAP_PROP_POS_FRAMES is not frame-exact for every codec;
    // decoding forward from the start is.
    vs.cap.open(cf.video.string(), kVideoBackend);
    vs.next = 0;
    SKELCAP_REQUIRE(vs.cap.isOpened(), cf.video.string() << ": camera '" << camera.name
                                                         << "': cannot reopen the video");
  }
  while (vs.next < f) {
    SKELCAP_REQUIRE(vs.cap.grab(), cf.video.string()
                                       << ": camera '" << camera.name << "'" << FrameText(vs.next)
                                       << ": cannot decode the frame");
    ++vs.next;
  }
  cv::Mat m;
  SKELCAP_REQUIRE(vs.cap.read(m) && !m.empty(), cf.video.string()
                                                    << ": camera '" << camera.name << "'" << ft
                                                    << ": cannot decode the frame");
  ++vs.next;
  CheckSize(camera, m.size(), ft, cf.video);
  return ToBgr(m);
}

cv::Mat Capture::Mask(int f, int cam) const {
  s_->RequireFrame(f, cam);
  const Camera& camera = s_->cameras[static_cast<size_t>(cam)];
  SKELCAP_REQUIRE(has_masks(), s_->summary.dir.string()
                                   << ": camera '" << camera.name << "': the capture has no masks");
  cv::Mat out;
  Mask(f, cam, &out);
  return out;
}

void Capture::Mask(int f, int cam, cv::Mat* mask) const {
  s_->RequireFrame(f, cam);
  const Camera& camera = s_->cameras[static_cast<size_t>(cam)];
  SKELCAP_REQUIRE(has_masks(), s_->summary.dir.string()
                                   << ": camera '" << camera.name << "': the capture has no masks");
  const fs::path& file = s_->files[static_cast<size_t>(cam)].masks[static_cast<size_t>(f)];
  const std::string frame = FrameText(FrameNumber(f));
  SKELCAP_REQUIRE(!JpegLooksTruncated(file), file.string() << ": camera '" << camera.name << "'" << frame
                                                           << ": cannot read the image: the JPEG is "
                                                              "truncated (no end-of-image marker)");
  SKELCAP_REQUIRE(ReadBinaryMask(file, mask),
                  file.string() << ": camera '" << camera.name << "'" << frame << ": cannot read the image");
  CheckSize(camera, mask->size(), frame, file);
}

int Capture::NumBackgroundFrames(int cam) const {
  SKELCAP_REQUIRE(cam >= 0 && cam < num_cameras(),
                  s_->summary.dir.string() << ": camera index " << cam << " out of range");
  return s_->files[static_cast<size_t>(cam)].background_frames;
}

std::vector<cv::Mat> Capture::Background(int cam, int max_frames) const {
  const int n = NumBackgroundFrames(cam);
  const Camera& camera = s_->cameras[static_cast<size_t>(cam)];
  const CameraFiles& cf = s_->files[static_cast<size_t>(cam)];
  std::vector<cv::Mat> out;
  if (n == 0) return out;
  if (!cf.background_is_video) {
    out.push_back(ToBgr(ReadImageFile(cf.background, cv::IMREAD_COLOR, camera, "")));
    return out;
  }
  // Frames to keep: all, or max_frames evenly spaced.
  const int keep = max_frames > 0 ? std::min(max_frames, n) : n;
  std::vector<int> wanted;
  for (int k = 0; k < keep; ++k)
    wanted.push_back(static_cast<int>((static_cast<long long>(k) * n) / keep));
  cv::VideoCapture cap(cf.background.string(), kVideoBackend);
  SKELCAP_REQUIRE(cap.isOpened(), cf.background.string()
                                      << ": camera '" << camera.name << "': cannot open the video");
  size_t w = 0;
  for (int i = 0; i < n && w < wanted.size(); ++i) {
    if (i != wanted[w]) {
      SKELCAP_REQUIRE(cap.grab(), cf.background.string()
                                      << ": camera '" << camera.name << "'" << FrameText(i)
                                      << ": cannot decode the frame");
      continue;
    }
    cv::Mat m;
    SKELCAP_REQUIRE(cap.read(m) && !m.empty(), cf.background.string()
                                                   << ": camera '" << camera.name << "'"
                                                   << FrameText(i) << ": cannot decode the frame");
    CheckSize(camera, m.size(), FrameText(i), cf.background);
    out.push_back(ToBgr(m));
    ++w;
  }
  return out;
}

std::string DescribeCapture(const Capture& capture) {
  const CaptureSummary& sum = capture.summary();
  std::ostringstream s;
  char line[512];
  s << "capture: " << capture.dir().string() << "\n";
  s << "calibration: " << CalibrationFormatName(sum.calibration) << ", " << sum.num_cameras
    << " cameras (centre: camera position in world, metres)\n";
  std::snprintf(line, sizeof(line), "  %-10s %9s %9s %9s %8s %8s %-11s %s\n", "camera", "size",
                "fx", "fy", "cx", "cy", "distortion", "centre in world (m)");
  s << line;
  for (const Camera& c : capture.cameras()) {
    int used = 0;
    for (size_t i = 0; i < c.dist.size(); ++i)
      if (c.dist[i] != 0.0) used = static_cast<int>(i) + 1;
    const std::string dist =
        c.model == DistortionModel::kNone
            ? "none"
            : std::string(DistortionModelName(c.model)) + "(" + std::to_string(used) + ")";
    const std::string size = std::to_string(c.width) + "x" + std::to_string(c.height);
    const Vec3 centre = c.Centre();
    std::snprintf(line, sizeof(line),
                  "  %-10s %9s %9.2f %9.2f %8.2f %8.2f %-11s (%.3f, %.3f, %.3f)\n", c.name.c_str(),
                  size.c_str(), c.fx, c.fy, c.cx, c.cy, dist.c_str(), centre.x(), centre.y(),
                  centre.z());
    s << line;
  }
  s << "frames: " << sum.num_frames;
  switch (sum.frames) {
    case FrameSource::kImages:
      s << " (images/<cam>/NNNNNN.*)";
      break;
    case FrameSource::kVideos:
      s << " (videos/<cam>.*)";
      break;
    case FrameSource::kMasksOnly:
      s << " (masks only)";
      break;
    case FrameSource::kNone:
      s << " (no images, videos or masks)";
      break;
  }
  if (sum.num_frames > 0)
    s << ", frame numbers " << capture.FrameNumber(0) << ".."
      << capture.FrameNumber(sum.num_frames - 1);
  s << "\n";
  s << "images: " << (capture.has_images() ? (capture.has_videos() ? "yes (videos)" : "yes") : "no")
    << "\n";
  s << "masks: " << (sum.has_masks ? "yes" : "no") << "\n";
  s << "background: " << sum.num_backgrounds << "/" << sum.num_cameras << " cameras";
  bool first = true;
  for (int c = 0; c < capture.num_cameras(); ++c) {
    if (!capture.has_background(c)) continue;
    s << (first ? " (" : ", ") << capture.cameras()[static_cast<size_t>(c)].name << ": "
      << capture.NumBackgroundFrames(c) << " plate"
      << (capture.NumBackgroundFrames(c) == 1 ? "" : "s");
    first = false;
  }
  s << (sum.num_backgrounds ? ")\n" : "\n");
  s << "ground truth: ";
  if (sum.has_gt) {
    s << "gt/joints3d.csv, " << sum.gt_rows << " rows\n";
  } else {
    s << "no\n";
  }
  for (const std::string& n : sum.notes) s << "note: " << n << "\n";
  return s.str();
}

}  // namespace skelcap
