// `skelcap calib convert IN OUT`: convert a calibration between EasyMocap
// (intri.yml + extri.yml), Pose2Sim/anipose Calib.toml and the per-camera
// OpenCV XML of uu-4cam, with units and a floor re-orientation (z down -> z up).
#include <cstdio>
#include <memory>
#include <string>

#include "skelcap/cli/command.h"
#include "skelcap/core/error.h"
#include "skelcap/io/calibration_convert.h"

namespace skelcap::cli {
namespace {

struct ConvertArgs {
  std::string in;
  std::string out;
  std::string from = "auto";
  std::string to = "auto";
  std::string units = "auto";
  std::string out_units = "auto";
  std::string image_size;
  CalibrationConvertOptions options;
};

const std::vector<std::string> kFormats = {"auto", "easymocap", "toml", "opencv-xml"};
const std::vector<std::string> kUnits = {"auto", "m", "mm"};

std::optional<LengthUnit> Units(const std::string& s) {
  if (s == "auto") return std::nullopt;
  return ParseLengthUnit(s);
}

void Setup(CLI::App& app) {
  auto* calib = app.add_subcommand("calib", "Calibration files (see docs/FORMATS.md)");
  calib->require_subcommand(1);
  auto args = std::make_shared<ConvertArgs>();
  auto* cmd = calib->add_subcommand(
      "convert",
      "Convert IN to OUT between EasyMocap (a folder with intri.yml + extri.yml), Calib.toml "
      "(a .toml file) and OpenCV XML (a folder of <cam>/config.xml)");
  cmd->add_option("IN", args->in, "Input calibration: file or folder")->required();
  cmd->add_option("OUT", args->out,
                  "Output: a folder (easymocap, opencv-xml) or a .toml file (toml)")
      ->required();
  cmd->add_option("--from", args->from, "Input format (auto: detected from IN)")
      ->check(CLI::IsMember(kFormats))
      ->capture_default_str();
  cmd->add_option("--to", args->to,
                  "Output format (auto: toml if OUT ends in .toml, else easymocap)")
      ->check(CLI::IsMember(kFormats))
      ->capture_default_str();
  cmd->add_option("--units", args->units,
                  "Unit of the input translations (auto: mm for opencv-xml, m otherwise)")
      ->check(CLI::IsMember(kUnits))
      ->capture_default_str();
  cmd->add_option("--out-units", args->out_units,
                  "Unit of the output translations (auto: mm for opencv-xml, m otherwise)")
      ->check(CLI::IsMember(kUnits))
      ->capture_default_str();
  cmd->add_flag("--reorient-floor", args->options.reorient_floor,
                "The input world has the floor at z = 0 with z DOWN (uu-4cam checkerboard): "
                "rotate it 180 deg about x, (x,y,z) -> (x,-y,-z), so that z points up");
  cmd->add_option("--image-size", args->image_size,
                  "WxH for OpenCV XML cameras without ImageWidth/ImageHeight and without a "
                  "video beside config.xml, e.g. 644x486");
  cmd->callback([args] {
    CalibrationConvertOptions opt = args->options;
    opt.from = ParseCalibrationFormat(args->from);
    opt.to = ParseCalibrationFormat(args->to);
    opt.in_units = Units(args->units);
    opt.out_units = Units(args->out_units);
    if (!args->image_size.empty()) {
      int w = 0, h = 0;
      char x = 0, rest = 0;
      SKELCAP_REQUIRE(std::sscanf(args->image_size.c_str(), "%d%c%d%c", &w, &x, &h, &rest) == 3 &&
                          (x == 'x' || x == 'X') && w > 0 && h > 0,
                      "--image-size '" << args->image_size << "': expected WxH, e.g. 644x486");
      opt.fallback_width = w;
      opt.fallback_height = h;
    }
    const CalibrationConvertSummary sum = ConvertCalibration(args->in, args->out, opt);
    std::printf("%s\n", sum.Report().c_str());
  });
}

}  // namespace
SKELCAP_REGISTER_COMMAND(200, Setup);
}  // namespace skelcap::cli
