// Calibration files: EasyMocap intri.yml/extri.yml, Pose2Sim/anipose
// Calib.toml, and the per-camera OpenCV XML of data/real/uu-4cam.
// Exact round trip; bad input throws skelcap::Error naming the file, the
// camera and the key. See docs/FORMATS.md for every key, unit and frame.
//
// All three formats store the pose as cam_from_world (x_cam = R x_world + T)
// with OpenCV camera axes (x right, y down, z forward). What differs:
//
//  | format     | files                 | rotation              | T unit | image size  |
//  |------------|-----------------------|-----------------------|--------|-------------|
//  | kEasyMocap | intri.yml + extri.yml | Rot_ 3x3 (and R_ 3x1) | metre  | W_, H_      |
//  | kCalibToml | Calib.toml            | rotation (Rodrigues)  | metre  | size [w, h] |
//  | kOpenCvXml | <cam>/config.xml      | Rotation 3x1 or 3x3   | mm     | (1)         |
//
// (1) ImageWidth/ImageHeight when present, else the first video beside
// config.xml, else CalibrationReadOptions::fallback_width/height.
//
// Readers return metres (translations are scaled by the file's unit, see
// CalibrationReadOptions::units). They do not change the world frame: the
// uu-4cam checkerboard world has z pointing down; use TransformWorld with
// ZDownToZUp() to bring it to skelcap's z-up world (the `skelcap calib
// convert --reorient-floor` command does this).
//
// Writers go through io/atomic_file.h and first call Camera::Check() on every
// camera. Doubles are written so that they read back exactly (17 significant digits
// in YAML/XML, the shortest exact form in TOML).
#pragma once

#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

#include "skelcap/core/camera.h"

namespace skelcap {

enum class CalibrationFormat { kAuto, kEasyMocap, kCalibToml, kOpenCvXml };

// "auto", "easymocap", "toml", "opencv-xml".
const char* CalibrationFormatName(CalibrationFormat format);
// Inverse of CalibrationFormatName; also accepts "yml", "calib.toml", "xml".
// Throws skelcap::Error listing the valid names.
CalibrationFormat ParseCalibrationFormat(std::string_view name);

// Length unit of the translations stored in a file.
enum class LengthUnit { kMetre, kMillimetre };
const char* LengthUnitName(LengthUnit unit);        // "m", "mm"
LengthUnit ParseLengthUnit(std::string_view name);  // "m" or "mm", else skelcap::Error
double MetresPerUnit(LengthUnit unit);              // 1 or 0.001
// The unit a format uses when nothing else is said: metres, except
// millimetres for kOpenCvXml.
LengthUnit DefaultLengthUnit(CalibrationFormat format);

struct CalibrationReadOptions {
  // kAuto: see DetectCalibrationFormat.
  CalibrationFormat format = CalibrationFormat::kAuto;
  // Unit of the translations in the file; nullopt = the format's default
  // (DefaultLengthUnit). The cameras returned are always in metres.
  std::optional<LengthUnit> units;
  // Image size (pixels) for an OpenCV XML camera that stores none and has no
  // video beside its config.xml. 0 = none (such a camera is then an error).
  int fallback_width = 0;
  int fallback_height = 0;

  // Throws skelcap::Error when a field is invalid (negative size, only one of
  // width/height given).
  void Check() const;
};

// Which format `path` holds:
//  - a folder with intri.yml and extri.yml, or the path of intri.yml: kEasyMocap;
//  - a *.toml file, or a folder with Calib.toml (or exactly one *.toml): kCalibToml;
//  - a config.xml file, or a folder whose subfolders hold config.xml: kOpenCvXml.
// Throws skelcap::Error saying what was looked for when nothing matches.
CalibrationFormat DetectCalibrationFormat(const std::filesystem::path& path);

// Reads cameras from a file or a folder: a folder with intri.yml + extri.yml
// (EasyMocap), a Calib.toml / *.toml file, or a folder of <cam>/config.xml.
// Every camera passes Camera::Check(). Cameras keep the file's order
// (EasyMocap: `names`; toml: section order; XML: sorted folder names).
std::vector<Camera> ReadCalibration(const std::filesystem::path& path,
                                    CalibrationFormat format = CalibrationFormat::kAuto);
std::vector<Camera> ReadCalibration(const std::filesystem::path& path,
                                    const CalibrationReadOptions& options);

// Format-specific readers (ReadCalibration dispatches to them).
std::vector<Camera> ReadEasyMocap(const std::filesystem::path& intri_yml,
                                  const std::filesystem::path& extri_yml,
                                  const CalibrationReadOptions& options = {});
std::vector<Camera> ReadCalibToml(const std::filesystem::path& file,
                                  const CalibrationReadOptions& options = {});
// `path`: a folder of <cam>/config.xml (camera names = folder names, sorted)
// or one config.xml (camera name = its folder's name).
std::vector<Camera> ReadOpenCvXml(const std::filesystem::path& path,
                                  const CalibrationReadOptions& options = {});

// Writes intri.yml and extri.yml into `dir` (created if needed). Camera names
// must be non-empty and made of letters, digits, '_' and '-' (they become
// YAML keys).
void WriteEasyMocap(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                    LengthUnit units = LengthUnit::kMetre);
// Writes a Pose2Sim Calib.toml file.
void WriteCalibToml(const std::filesystem::path& file, const std::vector<Camera>& cameras,
                    LengthUnit units = LengthUnit::kMetre);
// Writes <dir>/<cam>/config.xml per camera (CameraMatrix, DistortionCoeffs,
// Rotation as Rodrigues 3x1, Translation, ImageWidth, ImageHeight).
void WriteOpenCvXml(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                    LengthUnit units = LengthUnit::kMillimetre);
// Dispatch on `format` (not kAuto). `out`: a folder for kEasyMocap and
// kOpenCvXml, a file for kCalibToml. nullopt units = DefaultLengthUnit(format).
void WriteCalibration(const std::filesystem::path& out, const std::vector<Camera>& cameras,
                      CalibrationFormat format, std::optional<LengthUnit> units = std::nullopt);

// Re-expresses cameras in a new world frame:
// cam_from_new = cam_from_old * new_from_old^-1. Intrinsics are unchanged.
std::vector<Camera> TransformWorld(const std::vector<Camera>& cameras, const Rigid3& new_from_old);
// new_from_old for a world whose floor is z = 0 with z pointing down (the
// uu-4cam checkerboard world): a rotation of 180 degrees about x, i.e.
// (x, y, z) -> (x, -y, -z). The floor stays z = 0, z then points up, and the
// frame stays right-handed.
Rigid3 ZDownToZUp();

}  // namespace skelcap
