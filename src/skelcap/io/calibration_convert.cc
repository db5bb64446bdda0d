#include "skelcap/io/calibration_convert.h"

#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {

void CalibrationConvertOptions::Check() const {
  CalibrationReadOptions r;
  r.fallback_width = fallback_width;
  r.fallback_height = fallback_height;
  r.Check();
}

std::string CalibrationConvertSummary::Report() const {
  std::ostringstream s;
  s << "converted " << cameras.size() << " cameras (";
  for (size_t i = 0; i < cameras.size(); ++i) s << (i ? ", " : "") << cameras[i];
  s << ") from " << CalibrationFormatName(from) << " [" << LengthUnitName(in_units) << "] to "
    << CalibrationFormatName(to) << " [" << LengthUnitName(out_units) << "]"
    << (reoriented ? ", floor re-oriented to z up" : "") << ": " << output.string();
  return s.str();
}

CalibrationConvertSummary ConvertCalibration(const std::filesystem::path& in,
                                             const std::filesystem::path& out,
                                             const CalibrationConvertOptions& options) {
  options.Check();
  CalibrationConvertSummary sum;
  sum.from = options.from == CalibrationFormat::kAuto ? DetectCalibrationFormat(in) : options.from;
  sum.to = options.to;
  if (sum.to == CalibrationFormat::kAuto)
    sum.to =
        out.extension() == ".toml" ? CalibrationFormat::kCalibToml : CalibrationFormat::kEasyMocap;
  sum.in_units = options.in_units.value_or(DefaultLengthUnit(sum.from));
  sum.out_units = options.out_units.value_or(DefaultLengthUnit(sum.to));

  CalibrationReadOptions read;
  read.format = sum.from;
  read.units = sum.in_units;
  read.fallback_width = options.fallback_width;
  read.fallback_height = options.fallback_height;
  std::vector<Camera> cameras = ReadCalibration(in, read);
  if (options.reorient_floor) {
    cameras = TransformWorld(cameras, ZDownToZUp());
    sum.reoriented = true;
  }
  WriteCalibration(out, cameras, sum.to, sum.out_units);
  for (const Camera& c : cameras) sum.cameras.push_back(c.name);
  sum.output = out;
  return sum;
}

}  // namespace skelcap
