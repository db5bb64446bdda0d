#include "skelcap/io/calibration_convert.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"
#include "skelcap/io/capture.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

const fs::path kUu = fs::path(SKELCAP_TEST_DATA_DIR) / "real" / "uu-4cam";

fs::path TmpDir(const std::string& name) {
  return test_util::FreshTmpDir("io_calibration_convert", name);
}

// The conversion documented in data/real/uu-4cam/README.md.
CalibrationConvertOptions UuOptions() {
  CalibrationConvertOptions opt;
  opt.from = CalibrationFormat::kOpenCvXml;
  opt.to = CalibrationFormat::kEasyMocap;
  opt.reorient_floor = true;
  opt.fallback_width = 644;
  opt.fallback_height = 486;
  return opt;
}

std::vector<Camera> OriginalUuCameras() {
  CalibrationReadOptions read;
  read.fallback_width = 644;
  read.fallback_height = 486;
  // The file is in millimetres; the reader returns metres. World: z down.
  return ReadOpenCvXml(kUu / "original", read);
}

TEST(CalibrationConvert, BundledUuCalibrationIsTheToolsOutput) {
  const fs::path out = TmpDir("uu");
  const CalibrationConvertSummary sum = ConvertCalibration(kUu / "original", out, UuOptions());
  EXPECT_EQ(sum.from, CalibrationFormat::kOpenCvXml);
  EXPECT_EQ(sum.in_units, LengthUnit::kMillimetre);
  EXPECT_EQ(sum.out_units, LengthUnit::kMetre);
  EXPECT_TRUE(sum.reoriented);
  ASSERT_EQ(sum.cameras.size(), 4u);
  EXPECT_NE(sum.Report().find("from opencv-xml [mm] to easymocap [m]"), std::string::npos)
      << sum.Report();
  const std::vector<Camera> fresh = ReadCalibration(out);
  const std::vector<Camera> bundled = ReadCalibration(kUu);
  ASSERT_EQ(fresh.size(), bundled.size());
  for (size_t i = 0; i < fresh.size(); ++i) {
    EXPECT_EQ(fresh[i].name, bundled[i].name);
    EXPECT_EQ(fresh[i].width, bundled[i].width);
    EXPECT_NEAR((fresh[i].K() - bundled[i].K()).cwiseAbs().maxCoeff(), 0.0, 1e-12);
    EXPECT_NEAR((fresh[i].cam_from_world.Matrix() - bundled[i].cam_from_world.Matrix())
                    .cwiseAbs()
                    .maxCoeff(),
                0.0, 1e-12);
  }
}

TEST(CalibrationConvert, UuCamerasProjectTheBoardLikeTheOriginal) {
  const std::vector<Camera> original = OriginalUuCameras();
  const std::vector<Camera> converted = ReadCalibration(kUu);
  ASSERT_EQ(original.size(), 4u);
  ASSERT_EQ(converted.size(), 4u);
  // Board origin and points 1 m along the board's axes: in the original world
  // (z down) and in skelcap's (z up; y and z flipped).
  const std::vector<std::pair<Vec3, Vec3>> points = {
      {Vec3(0, 0, 0), Vec3(0, 0, 0)},
      {Vec3(1, 0, 0), Vec3(1, 0, 0)},
      {Vec3(0, 1, 0), Vec3(0, -1, 0)},
      {Vec3(0, 0, -1), Vec3(0, 0, 1)},  // 1 m above the floor
  };
  for (size_t c = 0; c < 4; ++c) {
    SCOPED_TRACE(original[c].name);
    EXPECT_EQ(original[c].name, converted[c].name);
    EXPECT_EQ(converted[c].width, 644);
    EXPECT_EQ(converted[c].height, 486);
    for (const auto& [x_orig, x_up] : points) {
      EXPECT_GT(original[c].Depth(x_orig), 0.0);
      const Vec2 a = original[c].Project(x_orig);
      const Vec2 b = converted[c].Project(x_up);
      EXPECT_LT((a - b).norm(), 1e-6) << a.transpose() << " vs " << b.transpose();
    }
    // The board origin is seen by every camera, and every camera is above
    // the floor (z up) and 1.5-8 m away from the board.
    const Vec2 o = converted[c].Project(Vec3::Zero());
    EXPECT_GT(o.x(), 0.0);
    EXPECT_LT(o.x(), 644.0);
    EXPECT_GT(o.y(), 0.0);
    EXPECT_LT(o.y(), 486.0);
    EXPECT_GT(converted[c].Centre().z(), 0.5);
    EXPECT_GT(converted[c].Centre().norm(), 1.5);
    EXPECT_LT(converted[c].Centre().norm(), 8.0);
    // The centre is the original's with y and z flipped.
    const Vec3 co = original[c].Centre();
    EXPECT_LT((converted[c].Centre() - Vec3(co.x(), -co.y(), -co.z())).norm(), 1e-12);
  }
}

TEST(CalibrationConvert, BundledCaptureOpens) {
  const Capture cap = Capture::Open(kUu);
  EXPECT_EQ(cap.num_cameras(), 4);
  EXPECT_EQ(cap.frame_source(), FrameSource::kVideos);
  EXPECT_EQ(cap.num_frames(), 426);  // decoded count; the AVI headers say 428
  for (int c = 0; c < 4; ++c) EXPECT_GT(cap.NumBackgroundFrames(c), 100);
  EXPECT_FALSE(cap.has_masks());
}

TEST(CalibrationConvert, OutputFormatAndUnitsFollowOptions) {
  const fs::path dir = TmpDir("formats");
  CalibrationConvertOptions opt = UuOptions();
  opt.to = CalibrationFormat::kAuto;
  opt.out_units = LengthUnit::kMillimetre;
  const CalibrationConvertSummary sum = ConvertCalibration(kUu / "original", dir / "c.toml", opt);
  EXPECT_EQ(sum.to, CalibrationFormat::kCalibToml);  // from the .toml extension
  CalibrationReadOptions mm;
  mm.units = LengthUnit::kMillimetre;
  const std::vector<Camera> toml = ReadCalibration(dir / "c.toml", mm);
  const std::vector<Camera> bundled = ReadCalibration(kUu);
  for (size_t i = 0; i < 4; ++i) EXPECT_LT((toml[i].Centre() - bundled[i].Centre()).norm(), 1e-12);

  // Without re-orientation, back to XML in mm: the original numbers.
  CalibrationConvertOptions back;
  back.from = CalibrationFormat::kEasyMocap;
  back.to = CalibrationFormat::kOpenCvXml;
  ConvertCalibration(kUu, dir / "xml_zup", back);
  const std::vector<Camera> xml = ReadCalibration(dir / "xml_zup");
  for (size_t i = 0; i < 4; ++i) EXPECT_LT((xml[i].Centre() - bundled[i].Centre()).norm(), 1e-12);
}

TEST(CalibrationConvert, BadOptions) {
  CalibrationConvertOptions opt;
  opt.fallback_width = 10;  // without a height
  EXPECT_THROW(ConvertCalibration(kUu, TmpDir("bad") / "x", opt), Error);
  // OpenCV XML without a size and no fallback: the error names the key.
  CalibrationConvertOptions nosize;
  try {
    ConvertCalibration(kUu / "original", TmpDir("nosize") / "x", nosize);
    FAIL() << "expected skelcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ImageWidth"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skelcap
