#include "skelcap/io/calibration.h"

#include <toml++/toml.h>
#include <algorithm>
#include <fstream>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"

namespace skelcap {
namespace fs = std::filesystem;

namespace {

// Where a value comes from, for error messages: "FILE: camera 'c': key 'k': ...".
struct Where {
  fs::path file;
  std::string camera;  // empty: not camera-specific

  std::string Key(const std::string& key) const {
    std::string s = file.string() + ": ";
    if (!camera.empty()) s += "camera '" + camera + "': ";
    return s + "key '" + key + "'";
  }
  std::string Prefix() const {
    std::string s = file.string() + ": ";
    if (!camera.empty()) s += "camera '" + camera + "': ";
    return s;
  }
};

// ---------------------------------------------------------------------------
// Validation shared by the readers. Each check names the key, so that a user
// knows which line of which file to fix.

void RequireFinite(const Where& w, const std::string& key, const double* v, int n) {
  for (int i = 0; i < n; ++i)
    SKELCAP_REQUIRE(std::isfinite(v[i]),
                    w.Key(key) << ": value " << i << " is not finite (" << v[i] << ")");
}

void SetIntrinsics(const Where& w, const std::string& key, const Mat3& k, Camera* cam) {
  RequireFinite(w, key, k.data(), 9);
  SKELCAP_REQUIRE(k(1, 0) == 0.0 && k(2, 0) == 0.0 && k(2, 1) == 0.0 && k(2, 2) == 1.0,
                  w.Key(key) << ": not an intrinsic matrix [fx s cx; 0 fy cy; 0 0 1]");
  SKELCAP_REQUIRE(k(0, 0) > 0.0 && k(1, 1) > 0.0, w.Key(key)
                                                      << ": focal length fx=" << k(0, 0)
                                                      << ", fy=" << k(1, 1) << " must be > 0");
  cam->SetK(k);
}

// `coeffs`: OpenCV order. `model_name`: "", "radtan", "fisheye" or "none".
void SetDistortion(const Where& w, const std::string& key, const std::vector<double>& coeffs,
                   const std::string& model_name, Camera* cam) {
  RequireFinite(w, key, coeffs.data(), static_cast<int>(coeffs.size()));
  cam->dist.fill(0.0);
  const size_t n = coeffs.size();
  if (model_name == "fisheye") {
    SKELCAP_REQUIRE(
        n == 4, w.Key(key) << ": the fisheye model needs 4 coefficients (k1 k2 k3 k4), got " << n);
    cam->model = DistortionModel::kFisheye;
  } else if (model_name == "none") {
    for (double d : coeffs)
      SKELCAP_REQUIRE(d == 0.0, w.Key(key)
                                    << ": distortion model 'none' with non-zero coefficients");
    cam->model = DistortionModel::kNone;
    return;
  } else if (model_name.empty() &&
             std::all_of(coeffs.begin(), coeffs.end(), [](double d) { return d == 0.0; })) {
    // Formats without a model key: all-zero coefficients are the pinhole model.
    cam->model = DistortionModel::kNone;
    return;
  } else if (model_name.empty() || model_name == "radtan") {
    SKELCAP_REQUIRE(n == 4 || n == 5 || n == 8,
                    w.Key(key) << ": expected 4, 5 or 8 distortion coefficients (k1 k2 p1 p2 [k3 "
                                  "[k4 k5 k6]]), got "
                               << n << " (thin-prism and tilt terms are not supported)");
    cam->model = DistortionModel::kRadTan;
  } else {
    SKELCAP_THROW(w.Prefix() << "unknown distortion model '" << model_name
                             << "' (valid: radtan, fisheye, none)");
  }
  std::copy(coeffs.begin(), coeffs.end(), cam->dist.begin());
}

Mat3 RotationFromMatrixKey(const Where& w, const std::string& key, const Mat3& r) {
  RequireFinite(w, key, r.data(), 9);
  const double err = RotationError(r);
  SKELCAP_REQUIRE(err <= 1e-6, w.Key(key)
                                   << ": not a rotation (orthonormality or determinant off by "
                                   << err << " > 1e-6)");
  return r;
}

Mat3 RotationFromRodriguesKey(const Where& w, const std::string& key, const Vec3& rvec) {
  RequireFinite(w, key, rvec.data(), 3);
  return RotationFromRodrigues(rvec);
}

void SetImageSize(const Where& w, const std::string& key, double width, double height,
                  Camera* cam) {
  SKELCAP_REQUIRE(std::isfinite(width) && std::isfinite(height) && width >= 1 && height >= 1 &&
                      width == std::floor(width) && height == std::floor(height) && width < 1e6 &&
                      height < 1e6,
                  w.Key(key) << ": image size " << width << " x " << height
                             << " is not a positive whole number of pixels");
  cam->width = static_cast<int>(width);
  cam->height = static_cast<int>(height);
}

// Camera::Check() for what the per-key checks above do not cover, with the
// file in the message.
void CheckCamera(const fs::path& file, const Camera& cam) {
  try {
    cam.Check();
  } catch (const Error& e) {
    SKELCAP_THROW(file.string() << ": " << e.what());
  }
}

void CheckForWriting(const std::vector<Camera>& cameras, bool names_are_keys) {
  std::map<std::string, int> seen;
  for (const Camera& cam : cameras) {
    cam.Check();
    SKELCAP_REQUIRE(!cam.name.empty(), "cannot write a camera without a name");
    SKELCAP_REQUIRE(seen[cam.name]++ == 0, "camera '" << cam.name << "' appears twice");
    if (names_are_keys) {
      for (char c : cam.name)
        SKELCAP_REQUIRE(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-',
                        "camera '" << cam.name
                                   << "': the name may only hold letters, digits, '_' and '-' "
                                      "(it becomes a key of the file)");
    }
  }
}

std::vector<double> DistortionForWriting(const Camera& cam) {
  switch (cam.model) {
    case DistortionModel::kNone:
      return {0, 0, 0, 0, 0};
    case DistortionModel::kFisheye:
      return {cam.dist[0], cam.dist[1], cam.dist[2], cam.dist[3]};
    case DistortionModel::kRadTan: {
      const bool rational = cam.dist[5] != 0 || cam.dist[6] != 0 || cam.dist[7] != 0;
      return std::vector<double>(cam.dist.begin(), cam.dist.begin() + (rational ? 8 : 5));
    }
  }
  return {};
}

// ---------------------------------------------------------------------------
// cv::FileStorage helpers (EasyMocap YAML and OpenCV XML).

// OpenCV 4.6's FileStorage parsers read past a NUL byte and can crash on
// it (found by fuzz/calib_xml); a calibration file is text, so a NUL byte is
// an error here, before OpenCV sees the file.
void RequireNoNulByte(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  SKELCAP_REQUIRE(in.good(), file.string() << ": cannot open the file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const size_t nul = bytes.find('\0');
  SKELCAP_REQUIRE(nul == std::string::npos,
                  file.string() << ": not a text file (a NUL byte at offset " << nul << ")");
}

cv::FileStorage OpenStorage(const fs::path& file) {
  SKELCAP_REQUIRE(fs::is_regular_file(file), file.string() << ": file not found");
  RequireNoNulByte(file);
  cv::FileStorage storage;
  try {
    storage.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    SKELCAP_THROW(file.string() << ": cannot parse the file: " << e.msg);
  } catch (const std::exception& e) {
    // OpenCV 4.6's YAML parser lets std::length_error out on some damaged
    // files (found by fuzz/calib_easymocap).
    SKELCAP_THROW(file.string() << ": cannot parse the file: " << e.what());
  }
  SKELCAP_REQUIRE(storage.isOpened(), file.string() << ": cannot open the file");
  return storage;
}

// Any matrix node, as doubles, row major.
std::vector<double> ReadAnyMatrix(const cv::FileNode& node, const Where& w, const std::string& key,
                                  int* rows, int* cols) {
  SKELCAP_REQUIRE(!node.empty() && !node.isNone(), w.Key(key) << " is missing");
  cv::Mat m;
  try {
    SKELCAP_REQUIRE(node.isMap(), w.Key(key) << ": not a matrix");
    // Calibration matrices are at most 3x3 or 1x8: a huge announced shape
    // would make OpenCV allocate it before reading (fuzz/calib_easymocap).
    const cv::FileNode rows_node = node["rows"], cols_node = node["cols"], dt_node = node["dt"];
    SKELCAP_REQUIRE(rows_node.isInt() && cols_node.isInt() && dt_node.isString() && node["sizes"].empty(),
                    w.Key(key) << ": not a matrix (integer rows and cols, a dt string expected)");
    const int r = static_cast<int>(rows_node), c = static_cast<int>(cols_node);
    const std::string dt = static_cast<std::string>(dt_node);
    SKELCAP_REQUIRE(r >= 0 && c >= 0 && r <= 16 && c <= 16 && dt.size() == 1,
                    w.Key(key) << ": a " << r << "x" << c << " '" << dt
                               << "' matrix is not a calibration matrix");
    node >> m;
  } catch (const cv::Exception& e) {
    SKELCAP_THROW(w.Key(key) << ": not a matrix (" << e.msg << ")");
  }
  SKELCAP_REQUIRE(!m.empty() && m.channels() == 1, w.Key(key) << ": not a matrix");
  *rows = m.rows;
  *cols = m.cols;
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return std::vector<double>(d.begin<double>(), d.end<double>());
}

// A matrix node of shape rows x cols (a vector key also accepts the
// transposed shape when `vector_any_orientation`), as doubles, row major.
std::vector<double> ReadMatrix(const cv::FileNode& node, const Where& w, const std::string& key,
                               int rows, int cols, bool vector_any_orientation = false) {
  int r = 0, c = 0;
  std::vector<double> v = ReadAnyMatrix(node, w, key, &r, &c);
  const bool ok = (r == rows && c == cols) || (vector_any_orientation && r == cols && c == rows);
  SKELCAP_REQUIRE(
      ok, w.Key(key) << ": expected a " << rows << "x" << cols << " matrix, got " << r << "x" << c);
  return v;
}

// A 1xN or Nx1 matrix of any length N >= 1.
std::vector<double> ReadVector(const cv::FileNode& node, const Where& w, const std::string& key) {
  int r = 0, c = 0;
  std::vector<double> v = ReadAnyMatrix(node, w, key, &r, &c);
  SKELCAP_REQUIRE(r == 1 || c == 1, w.Key(key)
                                        << ": expected a 1xN or Nx1 matrix, got " << r << "x" << c);
  return v;
}

double ReadNumber(const cv::FileNode& node, const Where& w, const std::string& key) {
  SKELCAP_REQUIRE(!node.empty() && !node.isNone(), w.Key(key) << " is missing");
  SKELCAP_REQUIRE(node.isInt() || node.isReal(), w.Key(key) << ": not a number");
  return node.isInt() ? static_cast<double>(static_cast<int>(node)) : static_cast<double>(node);
}

std::string ReadOptionalString(const cv::FileNode& node, const Where& w, const std::string& key) {
  if (node.empty() || node.isNone()) return "";
  SKELCAP_REQUIRE(node.isString(), w.Key(key) << ": not a string");
  return node.string();
}

Mat3 ToMat3(const std::vector<double>& v) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = v[static_cast<size_t>(3 * r + c)];
  return m;
}
Vec3 ToVec3(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }

cv::Mat CvMat(const double* data, int rows, int cols) {
  cv::Mat m(rows, cols, CV_64F);
  for (int i = 0; i < rows * cols; ++i) m.at<double>(i) = data[i];
  return m;
}
cv::Mat CvMat(const Mat3& m) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  return CvMat(r.data(), 3, 3);
}
cv::Mat CvCol(const Vec3& v) { return CvMat(v.data(), 3, 1); }
cv::Mat CvRow(const std::vector<double>& v) {
  return CvMat(v.data(), 1, static_cast<int>(v.size()));
}

cv::FileStorage MemoryWriter(const char* extension) {
  return cv::FileStorage(extension, cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
}

// ---------------------------------------------------------------------------
// TOML helpers.

std::string TomlDouble(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest exact representation
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a TOML float
  return s;
}

std::string TomlString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string TomlKey(const std::string& s) {
  const bool bare = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  return bare ? s : TomlString(s);
}

template <typename Range>
std::string TomlArray(const Range& values) {
  std::string s = "[";
  bool first = true;
  for (double v : values) {
    if (!first) s += ", ";
    s += TomlDouble(v);
    first = false;
  }
  return s + "]";
}

std::vector<double> TomlNumbers(const toml::node* node, const Where& w, const std::string& key) {
  SKELCAP_REQUIRE(node != nullptr, w.Key(key) << " is missing");
  const toml::array* arr = node->as_array();
  SKELCAP_REQUIRE(arr != nullptr, w.Key(key) << ": not an array");
  std::vector<double> out;
  for (const toml::node& e : *arr) {
    const std::optional<double> v = e.value<double>();
    SKELCAP_REQUIRE(v.has_value() && (e.is_floating_point() || e.is_integer()),
                    w.Key(key) << ": element " << out.size() << " is not a number");
    out.push_back(*v);
  }
  return out;
}

std::vector<double> TomlFixed(const toml::node* node, const Where& w, const std::string& key,
                              size_t n) {
  std::vector<double> v = TomlNumbers(node, w, key);
  SKELCAP_REQUIRE(v.size() == n, w.Key(key) << ": expected " << n << " numbers, got " << v.size());
  return v;
}

Mat3 TomlMatrix3(const toml::node* node, const Where& w, const std::string& key) {
  SKELCAP_REQUIRE(node != nullptr, w.Key(key) << " is missing");
  const toml::array* rows = node->as_array();
  SKELCAP_REQUIRE(rows != nullptr && rows->size() == 3,
                  w.Key(key) << ": expected a 3x3 matrix (3 arrays of 3 numbers)");
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    const toml::node& row = (*rows)[static_cast<size_t>(r)];
    SKELCAP_REQUIRE(row.is_array(), w.Key(key)
                                        << ": expected a 3x3 matrix (3 arrays of 3 numbers)");
    const std::vector<double> v = TomlNumbers(&row, w, key);
    SKELCAP_REQUIRE(v.size() == 3, w.Key(key) << ": expected a 3x3 matrix, row " << r << " has "
                                              << v.size() << " numbers");
    for (int c = 0; c < 3; ++c) m(r, c) = v[static_cast<size_t>(c)];
  }
  return m;
}

const char* kToolTag = "written by skelcap, see docs/FORMATS.md";

}  // namespace

// ---------------------------------------------------------------------------
// Names and options.

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kAuto:
      return "auto";
    case CalibrationFormat::kEasyMocap:
      return "easymocap";
    case CalibrationFormat::kCalibToml:
      return "toml";
    case CalibrationFormat::kOpenCvXml:
      return "opencv-xml";
  }
  return "?";
}

CalibrationFormat ParseCalibrationFormat(std::string_view name) {
  if (name == "auto") return CalibrationFormat::kAuto;
  if (name == "easymocap" || name == "yml") return CalibrationFormat::kEasyMocap;
  if (name == "toml" || name == "calib.toml") return CalibrationFormat::kCalibToml;
  if (name == "opencv-xml" || name == "xml") return CalibrationFormat::kOpenCvXml;
  SKELCAP_THROW("unknown calibration format '" << name
                                               << "' (valid: auto, easymocap, toml, opencv-xml)");
}

const char* LengthUnitName(LengthUnit unit) { return unit == LengthUnit::kMetre ? "m" : "mm"; }

LengthUnit ParseLengthUnit(std::string_view name) {
  if (name == "m") return LengthUnit::kMetre;
  if (name == "mm") return LengthUnit::kMillimetre;
  SKELCAP_THROW("unknown length unit '" << name << "' (valid: m, mm)");
}

double MetresPerUnit(LengthUnit unit) { return unit == LengthUnit::kMetre ? 1.0 : 1e-3; }

LengthUnit DefaultLengthUnit(CalibrationFormat format) {
  return format == CalibrationFormat::kOpenCvXml ? LengthUnit::kMillimetre : LengthUnit::kMetre;
}

void CalibrationReadOptions::Check() const {
  SKELCAP_REQUIRE(fallback_width >= 0 && fallback_height >= 0,
                  "calibration options: fallback image size "
                      << fallback_width << "x" << fallback_height << " must not be negative");
  SKELCAP_REQUIRE((fallback_width == 0) == (fallback_height == 0),
                  "calibration options: give both fallback_width and fallback_height, or neither");
}

CalibrationFormat DetectCalibrationFormat(const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    const std::string name = path.filename().string();
    const std::string ext = path.extension().string();
    if (name == "intri.yml" || name == "extri.yml") return CalibrationFormat::kEasyMocap;
    if (ext == ".toml") return CalibrationFormat::kCalibToml;
    if (ext == ".xml") return CalibrationFormat::kOpenCvXml;
    SKELCAP_THROW(path.string() << ": not a calibration file (expected intri.yml, *.toml or "
                                   "config.xml)");
  }
  SKELCAP_REQUIRE(fs::is_directory(path, ec), path.string() << ": no such file or folder");
  if (fs::is_regular_file(path / "intri.yml") && fs::is_regular_file(path / "extri.yml"))
    return CalibrationFormat::kEasyMocap;
  if (fs::is_regular_file(path / "Calib.toml")) return CalibrationFormat::kCalibToml;
  int tomls = 0;
  bool xml = false;
  for (const auto& e : fs::directory_iterator(path)) {
    if (e.is_regular_file() && e.path().extension() == ".toml") ++tomls;
    if (e.is_directory() && fs::is_regular_file(e.path() / "config.xml")) xml = true;
  }
  if (tomls == 1) return CalibrationFormat::kCalibToml;
  if (xml) return CalibrationFormat::kOpenCvXml;
  SKELCAP_THROW(path.string() << ": no calibration found (looked for intri.yml + extri.yml, "
                                 "Calib.toml, one *.toml, or <cam>/config.xml folders)");
}

// ---------------------------------------------------------------------------
// EasyMocap.

static std::vector<Camera> ReadEasyMocapNodes(const fs::path& intri_yml, const fs::path& extri_yml,
                                       const CalibrationReadOptions& options);

std::vector<Camera> ReadEasyMocap(const fs::path& intri_yml, const fs::path& extri_yml,
                                  const CalibrationReadOptions& options) {
  // FileNode accessors throw cv::Exception on a node of an unexpected kind
  // (found by fuzz/calib_easymocap): name the files instead.
  try {
    return ReadEasyMocapNodes(intri_yml, extri_yml, options);
  } catch (const cv::Exception& e) {
    SKELCAP_THROW(intri_yml.string() << ", " << extri_yml.string()
                                     << ": unexpected structure: " << e.msg);
  }
}

static std::vector<Camera> ReadEasyMocapNodes(const fs::path& intri_yml, const fs::path& extri_yml,
                                       const CalibrationReadOptions& options) {
  options.Check();
  const double scale = MetresPerUnit(options.units.value_or(LengthUnit::kMetre));
  cv::FileStorage intri = OpenStorage(intri_yml);
  cv::FileStorage extri = OpenStorage(extri_yml);

  const cv::FileNode names = intri["names"];
  const Where wi{intri_yml, ""};
  SKELCAP_REQUIRE(!names.empty() && !names.isNone(), wi.Key("names") << " is missing");
  SKELCAP_REQUIRE(names.isSeq(), wi.Key("names") << ": not a list of camera names");
  std::vector<Camera> cameras;
  std::map<std::string, int> seen;
  for (const cv::FileNode& n : names) {
    std::string name;
    if (n.isString()) {
      name = n.string();
    } else if (n.isInt()) {
      name = std::to_string(static_cast<int>(n));
    } else {
      SKELCAP_THROW(wi.Key("names") << ": element " << cameras.size() << " is not a name");
    }
    SKELCAP_REQUIRE(!name.empty(), wi.Key("names")
                                       << ": element " << cameras.size() << " is an empty name");
    SKELCAP_REQUIRE(seen[name]++ == 0, wi.Key("names")
                                           << ": camera '" << name << "' appears twice");
    Camera cam;
    cam.name = name;
    const Where w{intri_yml, name};
    SetIntrinsics(w, "K_" + name, ToMat3(ReadMatrix(intri["K_" + name], w, "K_" + name, 3, 3)),
                  &cam);
    const std::string model_key = "dist_model_" + name;
    SetDistortion(w, "dist_" + name, ReadVector(intri["dist_" + name], w, "dist_" + name),
                  ReadOptionalString(intri[model_key], w, model_key), &cam);
    const double h = ReadNumber(intri["H_" + name], w, "H_" + name);
    const double wd = ReadNumber(intri["W_" + name], w, "W_" + name);
    SetImageSize(w, "W_" + name + "/H_" + name, wd, h, &cam);

    const Where we{extri_yml, name};
    const cv::FileNode rot = extri["Rot_" + name];
    const cv::FileNode rvec = extri["R_" + name];
    SKELCAP_REQUIRE(!(rot.empty() || rot.isNone()) || !(rvec.empty() || rvec.isNone()),
                    we.Key("R_" + name) << " is missing (and so is Rot_" << name << ")");
    Mat3 r;
    if (!rot.empty() && !rot.isNone()) {
      // Rot_ is the exact matrix; R_ (if present) must describe the same rotation.
      r = RotationFromMatrixKey(we, "Rot_" + name,
                                ToMat3(ReadMatrix(rot, we, "Rot_" + name, 3, 3)));
      if (!rvec.empty() && !rvec.isNone()) {
        const Mat3 r2 = RotationFromRodriguesKey(
            we, "R_" + name, ToVec3(ReadMatrix(rvec, we, "R_" + name, 3, 1, true)));
        const double diff = (r - r2).cwiseAbs().maxCoeff();
        SKELCAP_REQUIRE(diff <= 1e-6, we.Key("R_" + name) << ": disagrees with Rot_" << name
                                                          << " by " << diff << " (> 1e-6)");
      }
    } else {
      r = RotationFromRodriguesKey(we, "R_" + name,
                                   ToVec3(ReadMatrix(rvec, we, "R_" + name, 3, 1, true)));
    }
    const Vec3 t = ToVec3(ReadMatrix(extri["T_" + name], we, "T_" + name, 3, 1, true));
    RequireFinite(we, "T_" + name, t.data(), 3);
    cam.cam_from_world = Rigid3(r, t * scale);
    CheckCamera(intri_yml, cam);
    cameras.push_back(std::move(cam));
  }
  SKELCAP_REQUIRE(!cameras.empty(), wi.Key("names") << ": no cameras");
  return cameras;
}

void WriteEasyMocap(const fs::path& dir, const std::vector<Camera>& cameras, LengthUnit units) {
  CheckForWriting(cameras, true);
  const double per_metre = 1.0 / MetresPerUnit(units);
  cv::FileStorage intri = MemoryWriter(".yml");
  cv::FileStorage extri = MemoryWriter(".yml");
  intri.writeComment(std::string("skelcap easymocap-intri v1, ") + kToolTag);
  extri.writeComment(std::string("skelcap easymocap-extri v1, T_ in ") + LengthUnitName(units) +
                     ", " + kToolTag);
  for (cv::FileStorage* s : {&intri, &extri}) {
    *s << "names"
       << "[";
    for (const Camera& cam : cameras) *s << cam.name;
    *s << "]";
  }
  for (const Camera& cam : cameras) {
    intri << "K_" + cam.name << CvMat(cam.K());
    intri << "dist_" + cam.name << CvRow(DistortionForWriting(cam));
    if (cam.model != DistortionModel::kRadTan)
      intri << "dist_model_" + cam.name << DistortionModelName(cam.model);
    intri << "H_" + cam.name << cam.height;
    intri << "W_" + cam.name << cam.width;
    const Mat3& r = cam.cam_from_world.rotation;
    extri << "R_" + cam.name << CvCol(RodriguesFromRotation(r));
    extri << "Rot_" + cam.name << CvMat(r);
    extri << "T_" + cam.name << CvCol(cam.cam_from_world.translation * per_metre);
  }
  WriteFileAtomic(dir / "intri.yml", intri.releaseAndGetString());
  WriteFileAtomic(dir / "extri.yml", extri.releaseAndGetString());
}

// ---------------------------------------------------------------------------
// Pose2Sim / anipose Calib.toml.

std::vector<Camera> ReadCalibToml(const fs::path& file, const CalibrationReadOptions& options) {
  options.Check();
  const double scale = MetresPerUnit(options.units.value_or(LengthUnit::kMetre));
  SKELCAP_REQUIRE(fs::is_regular_file(file), file.string() << ": file not found");
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    SKELCAP_THROW(file.string() << ":" << e.source().begin.line
                                << ": cannot parse the file: " << e.description());
  }
  // toml++ tables are ordered by key; keep the file's order of sections.
  std::vector<std::pair<std::string, const toml::table*>> sections;
  for (const auto& [key, node] : root) {
    if (key.str() == "metadata" || !node.is_table()) continue;
    sections.emplace_back(std::string(key.str()), node.as_table());
  }
  std::stable_sort(sections.begin(), sections.end(), [](const auto& a, const auto& b) {
    return a.second->source().begin.line < b.second->source().begin.line;
  });
  std::vector<Camera> cameras;
  std::map<std::string, int> seen;
  for (const auto& [section, table] : sections) {
    Camera cam;
    const Where ws{file, section};
    const toml::node* name = table->get("name");
    if (name != nullptr) {
      SKELCAP_REQUIRE(name->is_string(), ws.Key("name") << ": not a string");
      cam.name = name->value<std::string>().value_or("");
    } else {
      cam.name = section;
    }
    SKELCAP_REQUIRE(!cam.name.empty(), ws.Key("name") << ": empty camera name");
    SKELCAP_REQUIRE(seen[cam.name]++ == 0, ws.Prefix()
                                               << "camera name '" << cam.name << "' appears twice");
    const Where w{file, cam.name};
    const std::vector<double> size = TomlFixed(table->get("size"), w, "size", 2);
    SetImageSize(w, "size", size[0], size[1], &cam);
    SetIntrinsics(w, "matrix", TomlMatrix3(table->get("matrix"), w, "matrix"), &cam);
    bool fisheye = false;
    if (const toml::node* f = table->get("fisheye")) {
      SKELCAP_REQUIRE(f->is_boolean(), w.Key("fisheye") << ": not true/false");
      fisheye = f->value<bool>().value_or(false);
    }
    SetDistortion(w, "distortions", TomlNumbers(table->get("distortions"), w, "distortions"),
                  fisheye ? "fisheye" : "", &cam);
    const Mat3 r = RotationFromRodriguesKey(
        w, "rotation", ToVec3(TomlFixed(table->get("rotation"), w, "rotation", 3)));
    const Vec3 t = ToVec3(TomlFixed(table->get("translation"), w, "translation", 3));
    RequireFinite(w, "translation", t.data(), 3);
    cam.cam_from_world = Rigid3(r, t * scale);
    CheckCamera(file, cam);
    cameras.push_back(std::move(cam));
  }
  SKELCAP_REQUIRE(!cameras.empty(), file.string() << ": no camera sections");
  return cameras;
}

void WriteCalibToml(const fs::path& file, const std::vector<Camera>& cameras, LengthUnit units) {
  CheckForWriting(cameras, false);
  const double per_metre = 1.0 / MetresPerUnit(units);
  std::ostringstream out;
  out << "# skelcap calib-toml v1 (Pose2Sim/anipose layout), translation in "
      << LengthUnitName(units) << ", " << kToolTag << "\n";
  for (const Camera& cam : cameras) {
    out << "\n[" << TomlKey(cam.name) << "]\n";
    out << "name = " << TomlString(cam.name) << "\n";
    out << "size = " << TomlArray(std::vector<double>{double(cam.width), double(cam.height)})
        << "\n";
    const Mat3 k = cam.K();
    out << "matrix = [" << TomlArray(std::vector<double>{k(0, 0), k(0, 1), k(0, 2)}) << ", "
        << TomlArray(std::vector<double>{k(1, 0), k(1, 1), k(1, 2)}) << ", "
        << TomlArray(std::vector<double>{k(2, 0), k(2, 1), k(2, 2)}) << "]\n";
    std::vector<double> d = DistortionForWriting(cam);
    // Pose2Sim writes [k1, k2, p1, p2]; keep k3.. only when used.
    if (cam.model != DistortionModel::kFisheye && d.size() == 5 && d[4] == 0.0) d.resize(4);
    out << "distortions = " << TomlArray(d) << "\n";
    const Vec3 rvec = RodriguesFromRotation(cam.cam_from_world.rotation);
    out << "rotation = " << TomlArray(std::vector<double>{rvec.x(), rvec.y(), rvec.z()}) << "\n";
    const Vec3 t = cam.cam_from_world.translation * per_metre;
    out << "translation = " << TomlArray(std::vector<double>{t.x(), t.y(), t.z()}) << "\n";
    out << "fisheye = " << (cam.model == DistortionModel::kFisheye ? "true" : "false") << "\n";
  }
  out << "\n[metadata]\nadjusted = false\nerror = 0.0\n";
  WriteFileAtomic(file, out.str());
}

// ---------------------------------------------------------------------------
// OpenCV XML, one config.xml per camera folder.

namespace {

// Image size of the first video in `dir`, or {0, 0}.
std::pair<int, int> VideoSizeIn(const fs::path& dir) {
  std::vector<fs::path> videos;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".avi" || ext == ".mp4" || ext == ".mov" || ext == ".mkv"))
      videos.push_back(e.path());
  }
  std::sort(videos.begin(), videos.end());
  for (const fs::path& v : videos) {
    cv::VideoCapture cap(v.string(), cv::CAP_FFMPEG);  // as io/capture.cc
    if (!cap.isOpened()) continue;
    const int w = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (w > 0 && h > 0) return {w, h};
  }
  return {0, 0};
}

Camera ReadOneXmlNodes(const fs::path& file, const std::string& name,
                       const CalibrationReadOptions& options, double scale);

Camera ReadOneXml(const fs::path& file, const std::string& name,
                  const CalibrationReadOptions& options, double scale) {
  try {
    return ReadOneXmlNodes(file, name, options, scale);
  } catch (const cv::Exception& e) {
    SKELCAP_THROW(file.string() << ": camera '" << name << "': unexpected structure: " << e.msg);
  }
}

Camera ReadOneXmlNodes(const fs::path& file, const std::string& name,
                       const CalibrationReadOptions& options, double scale) {
  cv::FileStorage s = OpenStorage(file);
  const Where w{file, name};
  Camera cam;
  cam.name = name;
  SetIntrinsics(w, "CameraMatrix", ToMat3(ReadMatrix(s["CameraMatrix"], w, "CameraMatrix", 3, 3)),
                &cam);
  SetDistortion(w, "DistortionCoeffs", ReadVector(s["DistortionCoeffs"], w, "DistortionCoeffs"),
                ReadOptionalString(s["DistortionModel"], w, "DistortionModel"), &cam);
  // Rotation: Rodrigues 3x1 (as in uu-4cam) or a 3x3 matrix.
  int rows = 0, cols = 0;
  const std::vector<double> rv = ReadAnyMatrix(s["Rotation"], w, "Rotation", &rows, &cols);
  Mat3 r;
  if ((rows == 3 && cols == 1) || (rows == 1 && cols == 3)) {
    r = RotationFromRodriguesKey(w, "Rotation", ToVec3(rv));
  } else {
    SKELCAP_REQUIRE(rows == 3 && cols == 3, w.Key("Rotation")
                                                << ": expected a 3x1 Rodrigues vector or a 3x3 "
                                                   "matrix, got "
                                                << rows << "x" << cols);
    r = RotationFromMatrixKey(w, "Rotation", ToMat3(rv));
  }
  const Vec3 t = ToVec3(ReadMatrix(s["Translation"], w, "Translation", 3, 1, true));
  RequireFinite(w, "Translation", t.data(), 3);
  cam.cam_from_world = Rigid3(r, t * scale);

  const cv::FileNode wn = s["ImageWidth"], hn = s["ImageHeight"];
  if (!wn.empty() || !hn.empty()) {
    SetImageSize(w, "ImageWidth/ImageHeight", ReadNumber(wn, w, "ImageWidth"),
                 ReadNumber(hn, w, "ImageHeight"), &cam);
  } else if (const auto [vw, vh] = VideoSizeIn(file.parent_path()); vw > 0) {
    cam.width = vw;
    cam.height = vh;
  } else {
    SKELCAP_REQUIRE(options.fallback_width > 0,
                    w.Prefix() << "no image size: keys 'ImageWidth'/'ImageHeight' are missing and "
                                  "there is no readable video beside the file");
    cam.width = options.fallback_width;
    cam.height = options.fallback_height;
  }
  CheckCamera(file, cam);
  return cam;
}

}  // namespace

std::vector<Camera> ReadOpenCvXml(const fs::path& path, const CalibrationReadOptions& options) {
  options.Check();
  const double scale = MetresPerUnit(options.units.value_or(LengthUnit::kMillimetre));
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    const std::string name = fs::absolute(path).parent_path().filename().string();
    return {ReadOneXml(path, name, options, scale)};
  }
  SKELCAP_REQUIRE(fs::is_directory(path, ec), path.string() << ": no such file or folder");
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(path))
    if (e.is_directory() && fs::is_regular_file(e.path() / "config.xml")) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  SKELCAP_REQUIRE(!dirs.empty(), path.string() << ": no <camera>/config.xml folders");
  std::vector<Camera> cameras;
  for (const fs::path& d : dirs)
    cameras.push_back(ReadOneXml(d / "config.xml", d.filename().string(), options, scale));
  return cameras;
}

void WriteOpenCvXml(const fs::path& dir, const std::vector<Camera>& cameras, LengthUnit units) {
  CheckForWriting(cameras, true);
  const double per_unit = 1.0 / MetresPerUnit(units);
  for (const Camera& cam : cameras) {
    cv::FileStorage s = MemoryWriter(".xml");
    s.writeComment(std::string("skelcap opencv-xml-camera v1, Translation in ") +
                   LengthUnitName(units) + ", " + kToolTag);
    s << "CameraMatrix" << CvMat(cam.K());
    s << "DistortionCoeffs" << CvRow(DistortionForWriting(cam));
    if (cam.model != DistortionModel::kRadTan)
      s << "DistortionModel" << DistortionModelName(cam.model);
    s << "Rotation" << CvCol(RodriguesFromRotation(cam.cam_from_world.rotation));
    s << "Translation" << CvCol(cam.cam_from_world.translation * per_unit);
    s << "ImageWidth" << cam.width;
    s << "ImageHeight" << cam.height;
    WriteFileAtomic(dir / cam.name / "config.xml", s.releaseAndGetString());
  }
}

// ---------------------------------------------------------------------------
// Dispatch and world transforms.

std::vector<Camera> ReadCalibration(const fs::path& path, CalibrationFormat format) {
  CalibrationReadOptions options;
  options.format = format;
  return ReadCalibration(path, options);
}

std::vector<Camera> ReadCalibration(const fs::path& path, const CalibrationReadOptions& options) {
  options.Check();
  const CalibrationFormat format =
      options.format == CalibrationFormat::kAuto ? DetectCalibrationFormat(path) : options.format;
  std::error_code ec;
  const bool is_dir = fs::is_directory(path, ec);
  switch (format) {
    case CalibrationFormat::kEasyMocap: {
      const fs::path dir = is_dir ? path : path.parent_path();
      return ReadEasyMocap(dir / "intri.yml", dir / "extri.yml", options);
    }
    case CalibrationFormat::kCalibToml: {
      if (!is_dir) return ReadCalibToml(path, options);
      if (fs::is_regular_file(path / "Calib.toml"))
        return ReadCalibToml(path / "Calib.toml", options);
      std::vector<fs::path> tomls;
      for (const auto& e : fs::directory_iterator(path))
        if (e.is_regular_file() && e.path().extension() == ".toml") tomls.push_back(e.path());
      SKELCAP_REQUIRE(tomls.size() == 1, path.string() << ": expected Calib.toml or exactly one "
                                                          "*.toml file, found "
                                                       << tomls.size());
      return ReadCalibToml(tomls[0], options);
    }
    case CalibrationFormat::kOpenCvXml:
      return ReadOpenCvXml(path, options);
    case CalibrationFormat::kAuto:
      break;
  }
  SKELCAP_CHECK(false);
}

void WriteCalibration(const fs::path& out, const std::vector<Camera>& cameras,
                      CalibrationFormat format, std::optional<LengthUnit> units) {
  const LengthUnit u = units.value_or(DefaultLengthUnit(format));
  switch (format) {
    case CalibrationFormat::kEasyMocap:
      return WriteEasyMocap(out, cameras, u);
    case CalibrationFormat::kCalibToml:
      return WriteCalibToml(out, cameras, u);
    case CalibrationFormat::kOpenCvXml:
      return WriteOpenCvXml(out, cameras, u);
    case CalibrationFormat::kAuto:
      break;
  }
  SKELCAP_THROW(
      "WriteCalibration: choose an output format (easymocap, toml or opencv-xml), not "
      "auto");
}

std::vector<Camera> TransformWorld(const std::vector<Camera>& cameras, const Rigid3& new_from_old) {
  const Rigid3 old_from_new = new_from_old.Inverse();
  std::vector<Camera> out = cameras;
  for (Camera& cam : out) {
    cam.cam_from_world = cam.cam_from_world * old_from_new;
  }
  return out;
}

Rigid3 ZDownToZUp() {
  Mat3 r = Mat3::Zero();
  r(0, 0) = 1.0;
  r(1, 1) = -1.0;
  r(2, 2) = -1.0;
  return Rigid3(r, Vec3::Zero());
}

}  // namespace skelcap
