#include "skelcap/io/calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <variant>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

fs::path TmpDir(const std::string& name) { return test_util::FreshTmpDir("io_calibration", name); }

// Cameras covering every distortion model, skew, and names that look like
// numbers (YAML must keep them strings).
std::vector<Camera> TestCameras(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Camera> cams;
  const char* names[] = {"cam_a", "01", "side-2", "top"};
  const DistortionModel models[] = {DistortionModel::kRadTan, DistortionModel::kRadTan,
                                    DistortionModel::kFisheye, DistortionModel::kNone};
  for (int i = 0; i < 4; ++i) {
    Camera c;
    c.name = names[i];
    c.width = 640 + 2 * i;
    c.height = 480 + 3 * i;
    c.fx = 500.0 + 100.0 * u(rng);
    c.fy = c.fx * (1.0 + 0.01 * u(rng));
    c.cx = 320.0 + 10.0 * u(rng);
    c.cy = 240.0 + 10.0 * u(rng);
    c.skew = i == 1 ? 0.37 * u(rng) : 0.0;
    c.model = models[i];
    if (c.model == DistortionModel::kRadTan) {
      for (int k = 0; k < (i == 1 ? 8 : 5); ++k) c.dist[static_cast<size_t>(k)] = 0.1 * u(rng);
    } else if (c.model == DistortionModel::kFisheye) {
      for (int k = 0; k < 4; ++k) c.dist[static_cast<size_t>(k)] = 0.05 * u(rng);
    }
    c.cam_from_world = Rigid3(RotationFromRodrigues(Vec3(u(rng), u(rng), u(rng)) * 1.5),
                              Vec3(u(rng), u(rng), 3.0 + u(rng)));
    cams.push_back(c);
  }
  return cams;
}

void ExpectSameCameras(const std::vector<Camera>& a, const std::vector<Camera>& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("camera " + a[i].name);
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].width, b[i].width);
    EXPECT_EQ(a[i].height, b[i].height);
    EXPECT_EQ(a[i].model, b[i].model);
    EXPECT_NEAR((a[i].K() - b[i].K()).cwiseAbs().maxCoeff(), 0.0, tol * a[i].fx);
    for (size_t k = 0; k < 8; ++k) EXPECT_NEAR(a[i].dist[k], b[i].dist[k], tol);
    EXPECT_NEAR((a[i].cam_from_world.rotation - b[i].cam_from_world.rotation).cwiseAbs().maxCoeff(),
                0.0, tol);
    EXPECT_NEAR(
        (a[i].cam_from_world.translation - b[i].cam_from_world.translation).cwiseAbs().maxCoeff(),
        0.0, tol);
  }
}

// The message of the skelcap::Error thrown by f ("" if none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_NAMES(message, file, camera, key)                                     \
  do {                                                                                     \
    const std::string m_ = (message);                                                      \
    EXPECT_NE(m_, "") << "no skelcap::Error thrown";                                       \
    EXPECT_NE(m_.find(fs::path(file).string()), std::string::npos) << m_;                  \
    EXPECT_NE(m_.find(std::string("camera '") + (camera) + "'"), std::string::npos) << m_; \
    EXPECT_NE(m_.find(std::string("'") + (key) + "'"), std::string::npos) << m_;           \
  } while (0)

TEST(Calibration, EasyMocapRoundTripIsExact) {
  const fs::path dir = TmpDir("easymocap");
  const std::vector<Camera> cams = TestCameras(1);
  WriteEasyMocap(dir, cams);
  ASSERT_TRUE(fs::is_regular_file(dir / "intri.yml"));
  ASSERT_TRUE(fs::is_regular_file(dir / "extri.yml"));
  EXPECT_EQ(DetectCalibrationFormat(dir), CalibrationFormat::kEasyMocap);
  ExpectSameCameras(cams, ReadCalibration(dir), 1e-12);
  ExpectSameCameras(cams, ReadEasyMocap(dir / "intri.yml", dir / "extri.yml"), 1e-12);
}

TEST(Calibration, CalibTomlRoundTripIsExact) {
  const fs::path dir = TmpDir("toml");
  const std::vector<Camera> cams = TestCameras(2);
  WriteCalibToml(dir / "Calib.toml", cams);
  EXPECT_EQ(DetectCalibrationFormat(dir), CalibrationFormat::kCalibToml);
  EXPECT_EQ(DetectCalibrationFormat(dir / "Calib.toml"), CalibrationFormat::kCalibToml);
  // Camera order is the file's order, not toml++'s alphabetical order.
  ExpectSameCameras(cams, ReadCalibration(dir / "Calib.toml"), 1e-12);
  ExpectSameCameras(cams, ReadCalibration(dir), 1e-12);
}

TEST(Calibration, OpenCvXmlRoundTripIsExact) {
  const fs::path dir = TmpDir("xml");
  const std::vector<Camera> cams = TestCameras(3);
  WriteOpenCvXml(dir, cams);  // millimetres
  EXPECT_EQ(DetectCalibrationFormat(dir), CalibrationFormat::kOpenCvXml);
  // Folder order is sorted by name.
  std::vector<Camera> sorted = cams;
  std::sort(sorted.begin(), sorted.end(),
            [](const Camera& a, const Camera& b) { return a.name < b.name; });
  ExpectSameCameras(sorted, ReadCalibration(dir), 1e-12);
  ExpectSameCameras({cams[0]}, ReadOpenCvXml(dir / "cam_a" / "config.xml"), 1e-12);
}

TEST(Calibration, ConvertsThroughEveryFormat) {
  const fs::path dir = TmpDir("chain");
  const std::vector<Camera> cams = TestCameras(4);
  WriteCalibration(dir / "a", cams, CalibrationFormat::kEasyMocap);
  WriteCalibration(dir / "b.toml", ReadCalibration(dir / "a"), CalibrationFormat::kCalibToml);
  WriteCalibration(dir / "c", ReadCalibration(dir / "b.toml"), CalibrationFormat::kOpenCvXml);
  std::vector<Camera> back = ReadCalibration(dir / "c");
  std::map<std::string, Camera> by_name;
  for (const Camera& c : back) by_name[c.name] = c;
  std::vector<Camera> ordered;
  for (const Camera& c : cams) ordered.push_back(by_name.at(c.name));
  ExpectSameCameras(cams, ordered, 1e-12);
}

TEST(Calibration, UnitsScaleTranslationsOnly) {
  const fs::path dir = TmpDir("units");
  const std::vector<Camera> cams = TestCameras(5);
  WriteEasyMocap(dir, cams, LengthUnit::kMillimetre);
  CalibrationReadOptions opt;
  opt.units = LengthUnit::kMillimetre;
  ExpectSameCameras(cams, ReadCalibration(dir, opt), 1e-12);
  // Read as metres, the translations come out 1000 times larger.
  const std::vector<Camera> as_m = ReadCalibration(dir);
  EXPECT_NEAR(as_m[0].cam_from_world.translation.z(),
              1000.0 * cams[0].cam_from_world.translation.z(), 1e-9);
  EXPECT_DOUBLE_EQ(as_m[0].fx, cams[0].fx);
  EXPECT_EQ(ParseLengthUnit("mm"), LengthUnit::kMillimetre);
  EXPECT_THROW(ParseLengthUnit("cm"), Error);
  EXPECT_EQ(ParseCalibrationFormat(CalibrationFormatName(CalibrationFormat::kCalibToml)),
            CalibrationFormat::kCalibToml);
  EXPECT_THROW(ParseCalibrationFormat("json"), Error);
}

TEST(Calibration, ZDownToZUpKeepsProjectionsAndFloor) {
  const std::vector<Camera> cams = TestCameras(6);
  const Rigid3 up_from_down = ZDownToZUp();
  const std::vector<Camera> up = TransformWorld(cams, up_from_down);
  EXPECT_NEAR(up_from_down.rotation.determinant(), 1.0, 1e-15);
  const Vec3 x_down(0.3, -0.2, -1.0);  // 1 m above the floor in a z-down world
  const Vec3 x_up = up_from_down * x_down;
  EXPECT_NEAR(x_up.z(), 1.0, 1e-15);
  for (size_t i = 0; i < cams.size(); ++i) {
    EXPECT_LT((cams[i].Project(x_down) - up[i].Project(x_up)).norm(), 1e-9);
    EXPECT_LT((up_from_down * cams[i].Centre() - up[i].Centre()).norm(), 1e-12);
    EXPECT_NO_THROW(up[i].Check());
  }
}

// ---------------------------------------------------------------------------
// Bad input, EasyMocap. The files are written entry by entry so that a test
// can drop or replace any one key.

using Entry = std::variant<cv::Mat, int>;
struct RawYaml {
  std::vector<std::pair<std::string, Entry>> intri, extri;
};

cv::Mat Mat(int rows, int cols, std::initializer_list<double> v) {
  cv::Mat m(rows, cols, CV_64F);
  int i = 0;
  for (double x : v) m.at<double>(i++) = x;
  return m;
}

RawYaml GoodYaml() {
  RawYaml y;
  y.intri = {{"K_cam_a", Mat(3, 3, {500, 0, 320, 0, 510, 240, 0, 0, 1})},
             {"dist_cam_a", Mat(1, 5, {-0.1, 0.01, 0, 0, 0})},
             {"H_cam_a", 480},
             {"W_cam_a", 640}};
  y.extri = {{"R_cam_a", Mat(3, 1, {0.1, 0.2, 0.3})},
             {"Rot_cam_a", cv::Mat()},
             {"T_cam_a", Mat(3, 1, {0.1, 0.2, 3.0})}};
  cv::Mat rot;
  const Mat3 r = RotationFromRodrigues(Vec3(0.1, 0.2, 0.3));
  rot = cv::Mat(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rot.at<double>(i, j) = r(i, j);
  y.extri[1].second = rot;
  return y;
}

void Set(std::vector<std::pair<std::string, Entry>>* list, const std::string& key,
         std::optional<Entry> value) {
  for (auto it = list->begin(); it != list->end(); ++it) {
    if (it->first != key) continue;
    if (value) {
      it->second = *value;
    } else {
      list->erase(it);
    }
    return;
  }
  FAIL() << "no key " << key;
}

fs::path WriteYaml(const std::string& test, const RawYaml& y) {
  const fs::path dir = TmpDir(test);
  for (const auto& [file, list] : {std::pair{"intri.yml", &y.intri}, {"extri.yml", &y.extri}}) {
    cv::FileStorage fs((dir / file).string(), cv::FileStorage::WRITE);
    fs << "names"
       << "["
       << "cam_a"
       << "]";
    for (const auto& [key, value] : *list) {
      if (std::holds_alternative<int>(value)) {
        fs << key << std::get<int>(value);
      } else {
        fs << key << std::get<cv::Mat>(value);
      }
    }
  }
  return dir;
}

TEST(CalibrationErrors, EasyMocapGoodFileReads) {
  const fs::path dir = WriteYaml("ok", GoodYaml());
  const std::vector<Camera> cams = ReadCalibration(dir);
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].name, "cam_a");
  EXPECT_EQ(cams[0].width, 640);
  EXPECT_EQ(cams[0].height, 480);
  EXPECT_DOUBLE_EQ(cams[0].fy, 510);
  EXPECT_DOUBLE_EQ(cams[0].dist[0], -0.1);
  EXPECT_DOUBLE_EQ(cams[0].cam_from_world.translation.z(), 3.0);
}

TEST(CalibrationErrors, EasyMocapMissingKey) {
  RawYaml y = GoodYaml();
  Set(&y.extri, "T_cam_a", std::nullopt);
  const fs::path dir = WriteYaml("missing", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "extri.yml", "cam_a", "T_cam_a");
  y = GoodYaml();
  Set(&y.intri, "K_cam_a", std::nullopt);
  const fs::path dir2 = WriteYaml("missing_k", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "intri.yml", "cam_a",
                     "K_cam_a");
}

TEST(CalibrationErrors, EasyMocapWrongShape) {
  RawYaml y = GoodYaml();
  Set(&y.intri, "K_cam_a", Mat(2, 3, {500, 0, 320, 0, 510, 240}));
  const fs::path dir = WriteYaml("shape", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "intri.yml", "cam_a", "K_cam_a");
  y = GoodYaml();
  Set(&y.intri, "dist_cam_a", Mat(1, 3, {0.1, 0.2, 0.3}));
  const fs::path dir2 = WriteYaml("shape_dist", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "intri.yml", "cam_a",
                     "dist_cam_a");
}

TEST(CalibrationErrors, EasyMocapNonFinite) {
  RawYaml y = GoodYaml();
  Set(&y.extri, "T_cam_a", Mat(3, 1, {0.1, std::nan(""), 3.0}));
  const fs::path dir = WriteYaml("nan", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "extri.yml", "cam_a", "T_cam_a");
  y = GoodYaml();
  Set(&y.intri, "dist_cam_a", Mat(1, 5, {-0.1, HUGE_VAL, 0, 0, 0}));
  const fs::path dir2 = WriteYaml("inf", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "intri.yml", "cam_a",
                     "dist_cam_a");
}

TEST(CalibrationErrors, EasyMocapNotARotation) {
  RawYaml y = GoodYaml();
  const cv::Mat rot = std::get<cv::Mat>(y.extri[1].second) * (1.0 + 2e-6);
  Set(&y.extri, "Rot_cam_a", rot);
  Set(&y.extri, "R_cam_a", std::nullopt);
  const fs::path dir = WriteYaml("rot", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "extri.yml", "cam_a",
                     "Rot_cam_a");
  // A reflection (det = -1) is not a rotation either.
  y = GoodYaml();
  Set(&y.extri, "Rot_cam_a", Mat(3, 3, {1, 0, 0, 0, 1, 0, 0, 0, -1}));
  Set(&y.extri, "R_cam_a", std::nullopt);
  const fs::path dir2 = WriteYaml("reflection", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "extri.yml", "cam_a",
                     "Rot_cam_a");
  // Rot_ and R_ that disagree.
  y = GoodYaml();
  Set(&y.extri, "R_cam_a", Mat(3, 1, {0.1, 0.2, 0.31}));
  const fs::path dir3 = WriteYaml("disagree", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir3); }), dir3 / "extri.yml", "cam_a",
                     "R_cam_a");
}

TEST(CalibrationErrors, EasyMocapNonPositiveFocal) {
  RawYaml y = GoodYaml();
  Set(&y.intri, "K_cam_a", Mat(3, 3, {500, 0, 320, 0, 0, 240, 0, 0, 1}));
  const fs::path dir = WriteYaml("fy0", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "intri.yml", "cam_a", "K_cam_a");
  y = GoodYaml();
  Set(&y.intri, "K_cam_a", Mat(3, 3, {-500, 0, 320, 0, 510, 240, 0, 0, 1}));
  const fs::path dir2 = WriteYaml("fxneg", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "intri.yml", "cam_a",
                     "K_cam_a");
}

TEST(CalibrationErrors, EasyMocapBadImageSizeAndNames) {
  RawYaml y = GoodYaml();
  Set(&y.intri, "W_cam_a", 0);
  const fs::path dir = WriteYaml("w0", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "intri.yml", "cam_a",
                     "W_cam_a/H_cam_a");
  // No names list at all.
  const fs::path dir2 = TmpDir("nonames");
  {
    cv::FileStorage fs((dir2 / "intri.yml").string(), cv::FileStorage::WRITE);
    fs << "x" << 1;
  }
  {
    cv::FileStorage fs((dir2 / "extri.yml").string(), cv::FileStorage::WRITE);
    fs << "x" << 1;
  }
  const std::string m = ErrorOf([&] { ReadCalibration(dir2); });
  EXPECT_NE(m.find("'names'"), std::string::npos) << m;
  // Not YAML.
  std::ofstream(dir2 / "intri.yml") << "{{{ not yaml";
  EXPECT_NE(ErrorOf([&] { ReadCalibration(dir2); }).find((dir2 / "intri.yml").string()),
            std::string::npos);
}

TEST(CalibrationErrors, EasyMocapRodriguesOnlyAndIntriPath) {
  RawYaml y = GoodYaml();
  Set(&y.extri, "Rot_cam_a", std::nullopt);  // R_ alone is enough (EasyMocap reads R_)
  const fs::path dir = WriteYaml("rvec_only", y);
  const std::vector<Camera> a = ReadCalibration(dir / "intri.yml");  // the file, not the folder
  ASSERT_EQ(a.size(), 1u);
  EXPECT_LT((a[0].cam_from_world.rotation - RotationFromRodrigues(Vec3(0.1, 0.2, 0.3)))
                .cwiseAbs()
                .maxCoeff(),
            1e-15);
  // Neither R_ nor Rot_.
  Set(&y.extri, "R_cam_a", std::nullopt);
  const fs::path dir2 = WriteYaml("no_rotation", y);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir2); }), dir2 / "extri.yml", "cam_a",
                     "R_cam_a");
}

// A Calib.toml as Pose2Sim writes it (integer-valued numbers, a metadata
// table, section names that differ from the camera names).
TEST(Calibration, ReadsHandWrittenPose2SimToml) {
  const fs::path dir = TmpDir("pose2sim");
  std::ofstream(dir / "Calib.toml") << R"([int_cam01_img]
name = "int_cam01_img"
size = [ 1088, 1920]
matrix = [ [ 1677.5, 0.0, 543.5], [ 0.0, 1677.5, 959.5], [ 0, 0, 1]]
distortions = [ -0.052, 0.0, 0.0, 0.0]
rotation = [ 1.41, -1.06, 0.74]
translation = [ 0.15, 0.67, 4.55]
fisheye = false

[cam_b]
size = [ 640.0, 480.0]
matrix = [ [ 500.0, 0.0, 320.0], [ 0.0, 500.0, 240.0], [ 0.0, 0.0, 1.0]]
distortions = [ 0.01, 0.02, 0.03, 0.04]
rotation = [ 0.0, 0.0, 0.0]
translation = [ 0.0, 0.0, 2.0]
fisheye = true

[metadata]
adjusted = false
error = 0.0
)";
  const std::vector<Camera> cams = ReadCalibration(dir / "Calib.toml");
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].name, "int_cam01_img");
  EXPECT_EQ(cams[0].width, 1088);
  EXPECT_EQ(cams[0].height, 1920);
  EXPECT_EQ(cams[0].model, DistortionModel::kRadTan);
  EXPECT_DOUBLE_EQ(cams[0].dist[0], -0.052);
  EXPECT_DOUBLE_EQ(cams[0].cam_from_world.translation.z(), 4.55);
  EXPECT_EQ(cams[1].name, "cam_b");  // from the table name
  EXPECT_EQ(cams[1].model, DistortionModel::kFisheye);
  EXPECT_DOUBLE_EQ(cams[1].dist[3], 0.04);
  EXPECT_TRUE(cams[1].cam_from_world.rotation.isIdentity(0.0));
}

TEST(Calibration, EasyMocapNamesWrittenAsNumbers) {
  const fs::path dir = TmpDir("int_names");
  std::vector<Camera> cams = TestCameras(9);
  cams.resize(1);
  cams[0].name = "7";
  WriteEasyMocap(dir, cams);
  // Rewrite `names` with an unquoted number, as some tools do.
  for (const char* file : {"intri.yml", "extri.yml"}) {
    std::ifstream in(dir / file);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const size_t at = text.find("- \"7\"");
    ASSERT_NE(at, std::string::npos) << text;
    text.replace(at, 5, "- 7");
    in.close();
    std::ofstream(dir / file) << text;
  }
  const std::vector<Camera> back = ReadCalibration(dir);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].name, "7");
  EXPECT_DOUBLE_EQ(back[0].fx, cams[0].fx);
}

// ---------------------------------------------------------------------------
// Bad input, Calib.toml: edit one line of a good file.

fs::path WriteEditedToml(const std::string& test, const std::string& pattern,
                         const std::string& replacement) {
  const fs::path dir = TmpDir(test);
  std::vector<Camera> cams = TestCameras(7);
  cams.resize(1);
  WriteCalibToml(dir / "Calib.toml", cams);
  std::ifstream in(dir / "Calib.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string edited = std::regex_replace(ss.str(), std::regex(pattern), replacement,
                                                std::regex_constants::format_first_only);
  EXPECT_NE(edited, ss.str()) << "pattern " << pattern << " did not match";
  std::ofstream(dir / "Calib.toml") << edited;
  return dir / "Calib.toml";
}

TEST(CalibrationErrors, TomlBadInputs) {
  struct Case {
    const char* pattern;
    const char* replacement;
    const char* key;
  };
  const Case cases[] = {
      {"translation = [^\n]*\n", "", "translation"},                     // missing
      {"rotation = \\[[^\n]*\\]", "rotation = [0.1, 0.2]", "rotation"},  // shape
      {"matrix = [^\n]*", "matrix = [[1.0, 2.0], [0.0, 1.0, 2.0], [0.0, 0.0, 1.0]]", "matrix"},
      {"translation = \\[[^,]*,", "translation = [nan,", "translation"},  // non-finite
      {"distortions = \\[[^,]*,", "distortions = [inf,", "distortions"},  // non-finite
      {"matrix = \\[\\[[^,]*,", "matrix = [[0.0,", "matrix"},             // fx <= 0
      {"size = [^\n]*", "size = [640.0]", "size"},                        // shape
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pattern);
    const fs::path file = WriteEditedToml("toml_bad", c.pattern, c.replacement);
    EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(file); }), file, "cam_a", c.key);
  }
  const fs::path file = WriteEditedToml("toml_syntax", "\\[cam_a\\]", "[cam_a");
  EXPECT_NE(ErrorOf([&] { ReadCalibration(file); }).find(file.string()), std::string::npos);
}

// ---------------------------------------------------------------------------
// Bad input, OpenCV XML.

fs::path WriteXml(const std::string& test, const cv::Mat& k, const cv::Mat& rotation,
                  bool with_translation, bool with_size) {
  const fs::path dir = TmpDir(test);
  fs::create_directories(dir / "cam1");
  cv::FileStorage fs((dir / "cam1" / "config.xml").string(), cv::FileStorage::WRITE);
  fs << "CameraMatrix" << k;
  fs << "DistortionCoeffs" << Mat(1, 5, {-0.3, 0.2, 0, 0, -0.07});
  fs << "Rotation" << rotation;
  if (with_translation) fs << "Translation" << Mat(3, 1, {289.0, 1008.0, 5836.0});
  if (with_size) fs << "ImageWidth" << 644 << "ImageHeight" << 486;
  return dir;
}

const cv::Mat kGoodK = Mat(3, 3, {490.7, 0, 334.7, 0, 493.3, 222.4, 0, 0, 1});

TEST(CalibrationErrors, OpenCvXmlGoodFileInMillimetres) {
  const fs::path dir = WriteXml("xml_ok", kGoodK, Mat(3, 1, {-1.37, 0.50, 0.61}), true, true);
  const std::vector<Camera> cams = ReadCalibration(dir);
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].name, "cam1");
  EXPECT_EQ(cams[0].width, 644);
  EXPECT_NEAR(cams[0].cam_from_world.translation.z(), 5.836, 1e-12);
}

TEST(CalibrationErrors, OpenCvXmlBadInputs) {
  const cv::Mat rvec = Mat(3, 1, {-1.37, 0.50, 0.61});
  fs::path dir = WriteXml("xml_missing", kGoodK, rvec, false, true);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "cam1" / "config.xml", "cam1",
                     "Translation");
  dir = WriteXml("xml_shape", kGoodK, Mat(2, 2, {1, 0, 0, 1}), true, true);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "cam1" / "config.xml", "cam1",
                     "Rotation");
  dir = WriteXml("xml_rot", kGoodK, Mat(3, 3, {1, 0, 0, 0, 1, 1e-3, 0, 0, 1}), true, true);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "cam1" / "config.xml", "cam1",
                     "Rotation");
  dir = WriteXml("xml_nan", Mat(3, 3, {490.7, 0, std::nan(""), 0, 493.3, 222.4, 0, 0, 1}), rvec,
                 true, true);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "cam1" / "config.xml", "cam1",
                     "CameraMatrix");
  dir = WriteXml("xml_fx", Mat(3, 3, {0, 0, 334.7, 0, 493.3, 222.4, 0, 0, 1}), rvec, true, true);
  EXPECT_ERROR_NAMES(ErrorOf([&] { ReadCalibration(dir); }), dir / "cam1" / "config.xml", "cam1",
                     "CameraMatrix");
}

TEST(CalibrationErrors, OpenCvXmlWithoutImageSize) {
  const fs::path dir = WriteXml("xml_nosize", kGoodK, Mat(3, 1, {-1.37, 0.50, 0.61}), true, false);
  const std::string m = ErrorOf([&] { ReadCalibration(dir); });
  EXPECT_NE(m.find("ImageWidth"), std::string::npos) << m;
  EXPECT_NE(m.find("camera 'cam1'"), std::string::npos) << m;
  CalibrationReadOptions opt;
  opt.fallback_width = 644;
  opt.fallback_height = 486;
  EXPECT_EQ(ReadCalibration(dir, opt)[0].height, 486);
  opt.fallback_height = 0;
  EXPECT_THROW(ReadCalibration(dir, opt), Error);
}

TEST(CalibrationErrors, NothingToRead) {
  const fs::path dir = TmpDir("empty");
  EXPECT_THROW(DetectCalibrationFormat(dir), Error);
  EXPECT_THROW(ReadCalibration(dir / "nope"), Error);
  EXPECT_THROW(WriteCalibration(dir, TestCameras(8), CalibrationFormat::kAuto), Error);
  std::vector<Camera> bad = TestCameras(8);
  bad[0].name = "has space";
  EXPECT_THROW(WriteEasyMocap(dir, bad), Error);
  bad[0].name = "01";  // duplicate of camera 1
  EXPECT_THROW(WriteCalibToml(dir / "x.toml", bad), Error);
}

}  // namespace
}  // namespace skelcap
