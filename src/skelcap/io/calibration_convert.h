// `skelcap calib convert`: read a calibration in one format, optionally change
// the translation unit and re-orient the world so that the floor is z = 0 with
// z up, and write it in another format. See io/calibration.h for the formats
// and docs/FORMATS.md for their keys.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "skelcap/io/calibration.h"

namespace skelcap {

struct CalibrationConvertOptions {
  // Input format; kAuto detects it (DetectCalibrationFormat).
  CalibrationFormat from = CalibrationFormat::kAuto;
  // Output format; kAuto: kCalibToml when OUT ends in ".toml", else kEasyMocap
  // (OUT is then a folder).
  CalibrationFormat to = CalibrationFormat::kAuto;
  // Unit of the input translations; nullopt = the input format's default
  // (mm for OpenCV XML, m otherwise).
  std::optional<LengthUnit> in_units;
  // Unit of the output translations; nullopt = the output format's default.
  std::optional<LengthUnit> out_units;
  // The input world has its floor at z = 0 with z pointing DOWN (the uu-4cam
  // checkerboard world): rotate it 180 degrees about x, (x, y, z) ->
  // (x, -y, -z), so that z points up. Projections are unchanged.
  bool reorient_floor = false;
  // Image size for OpenCV XML cameras that store none and have no video
  // beside config.xml (CalibrationReadOptions::fallback_width/height).
  int fallback_width = 0;
  int fallback_height = 0;

  // Throws skelcap::Error for a negative or half-given fallback size.
  void Check() const;
};

struct CalibrationConvertSummary {
  CalibrationFormat from = CalibrationFormat::kAuto;  // kAuto = not run
  CalibrationFormat to = CalibrationFormat::kAuto;
  LengthUnit in_units = LengthUnit::kMetre;
  LengthUnit out_units = LengthUnit::kMetre;
  bool reoriented = false;
  std::vector<std::string> cameras;  // names, in output order
  std::filesystem::path output;

  // "converted 4 cameras (cam1, ...) from opencv-xml [mm] to easymocap [m],
  // floor re-oriented to z up: OUT".
  std::string Report() const;
};

// Converts `in` to `out`. Throws skelcap::Error for bad input (see
// ReadCalibration) or options.
CalibrationConvertSummary ConvertCalibration(const std::filesystem::path& in,
                                             const std::filesystem::path& out,
                                             const CalibrationConvertOptions& options);

}  // namespace skelcap
