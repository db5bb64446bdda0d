// Calibration files: EasyMocap intri.yml/extri.yml, Pose2Sim/anipose
// Calib.toml, and the per-camera OpenCV XML of data/real/uu-4cam.
// Exact round trip; bad input throws skelcap::Error naming the file, the
// camera and the key. See docs/FORMATS.md.
#pragma once

#include <filesystem>
#include <vector>

#include "skelcap/core/camera.h"

namespace skelcap {

enum class CalibrationFormat { kAuto, kEasyMocap, kCalibToml, kOpenCvXml };

// Reads cameras from a file or a folder: a folder with intri.yml + extri.yml
// (EasyMocap), a Calib.toml / *.toml file, or a folder of <cam>/config.xml.
// Every camera passes Camera::Check().
std::vector<Camera> ReadCalibration(const std::filesystem::path& path,
                                    CalibrationFormat format = CalibrationFormat::kAuto);

// Writes intri.yml and extri.yml into `dir` (created if needed).
void WriteEasyMocap(const std::filesystem::path& dir, const std::vector<Camera>& cameras);
// Writes a Pose2Sim Calib.toml file.
void WriteCalibToml(const std::filesystem::path& file, const std::vector<Camera>& cameras);

}  // namespace skelcap
