#include "skelcap/viewer/viewer_data.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"
#include "skelcap/viewer/viewer_page.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A unit cube [0,1]^3 + offset as 6 quads, outward.
HullMesh Cube(const Vec3& offset) {
  HullMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(offset + Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  m.faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  return m;
}

// A 4-frame synthetic capture (masks only) and a hand-made track folder:
// frame 0 the truth exactly, frame 1 the truth moved by 1 cm in x (error 10
// mm), frame 2 without a pose, frame 3 the truth; statuses in poses.jsonl;
// a hull for frame 0, medial points for frames 0 and 1.
class ViewerDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(SKELCAP_TEST_TMP_DIR) / "viewer_data_test");
    fs::remove_all(*dir_);
    WriteSyntheticCapture(synth_test::WalkMasks(4), SKELCAP_TEST_DATA_DIR, *dir_ / "capture");

    const Capture capture = Capture::Open(*dir_ / "capture");
    JointTable t = capture.GroundTruth();
    for (Vec3& p : *t.rows[1].joints) p.x() += 0.01;
    t.rows[2].joints.reset();
    const fs::path trk = *dir_ / "track";
    WriteJointTable(trk / "joints3d.csv", t);
    const char* statuses[] = {"initialized", "tracked", "suspect", "reinitialized"};
    std::ofstream poses(trk / "poses.jsonl");
    for (int i = 0; i < 4; ++i)
      poses << json{{"frame", t.rows[i].frame},
                    {"index", i},
                    {"status", statuses[i]},
                    {"message", std::string("m") + std::to_string(i)},
                    {"has_pose", i != 2}}
                   .dump()
            << "\n";
    poses.close();
    char name[32];
    fs::create_directories(trk / "hulls");
    std::snprintf(name, sizeof name, "%06d.ply", t.rows[0].frame);
    WritePly(trk / "hulls" / name, Cube(Vec3(0.1, 0.2, 0.3)));
    for (int i = 0; i < 2; ++i) {
      MedialPoints m;
      for (int k = 0; k < 5 + i; ++k) {
        m.points.push_back(Vec3(0.01 * k, -0.02 * k, 1.0 + 0.12345678 * i));
        m.radius_m.push_back(0.05);
        m.bisector_angle_rad.push_back(1.0);
      }
      std::snprintf(name, sizeof name, "%06d.ply", t.rows[i].frame);
      WriteMedialPly(trk / "medial" / name, m);
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* ViewerDataTest::dir_ = nullptr;

TEST_F(ViewerDataTest, WritesFramesJointsStatusesTruthAndErrors) {
  ViewerDataOptions o;
  o.capture_dir = *dir_ / "capture";
  const ViewerData d = BuildViewerData(*dir_ / "track", o);
  const json& j = d.json;
  EXPECT_EQ(j["format"], "skelcap-viewer-data");
  EXPECT_EQ(j["version"], 1);
  EXPECT_DOUBLE_EQ(j["length_scale_m"].get<double>(), 1e-4);
  ASSERT_EQ(j["frames"].size(), 4u);
  EXPECT_EQ(d.summary.frames, 4);
  EXPECT_EQ(d.summary.frames_with_pose, 3);
  EXPECT_EQ(j["has_pose"], json({1, 1, 0, 1}));
  EXPECT_EQ(j["status"], json({"initialized", "tracked", "suspect", "reinitialized"}));
  EXPECT_EQ(j["message"][3], "m3");
  ASSERT_EQ(j["joints"].size(), 4u * 45u);
  ASSERT_EQ(j["segments"].size(), 12u);
  EXPECT_EQ(j["segments"][0], json({0, 1}));

  // Units: integers of 0.1 mm, within half a unit of the file's metres.
  const JointTable pred = ReadJointTable(*dir_ / "track" / "joints3d.csv");
  EXPECT_EQ(j["frames"][1], pred.rows[1].frame);
  for (int f : {0, 1, 3})
    for (int k = 0; k < 45; ++k) {
      ASSERT_TRUE(j["joints"][f * 45 + k].is_number_integer());
      EXPECT_NEAR(j["joints"][f * 45 + k].get<double>() * 1e-4,
                  (*pred.rows[f].joints)[k / 3][k % 3], 0.5e-4 + 1e-12);
    }
  for (int k = 0; k < 45; ++k) EXPECT_EQ(j["joints"][2 * 45 + k], 0);

  // Truth and per-frame error (mm).
  ASSERT_TRUE(j["truth"].is_object());
  EXPECT_EQ(j["truth"]["has"], json({1, 1, 1, 1}));
  EXPECT_EQ(d.summary.truth_frames, 4);
  ASSERT_EQ(j["error_mm"].size(), 4u);
  EXPECT_NEAR(j["error_mm"][0].get<double>(), 0.0, 0.05);
  EXPECT_NEAR(j["error_mm"][1].get<double>(), 10.0, 0.05);
  EXPECT_TRUE(j["error_mm"][2].is_null());
  EXPECT_NEAR(d.summary.mean_error_mm, 10.0 / 3.0, 1e-6);

  // Cameras: the calibration's pose and intrinsics.
  const Capture capture = Capture::Open(*dir_ / "capture");
  ASSERT_EQ(j["cameras"].size(), static_cast<size_t>(capture.num_cameras()));
  const Camera& c0 = capture.cameras()[0];
  const json& jc = j["cameras"][0];
  EXPECT_EQ(jc["name"], c0.name);
  EXPECT_EQ(jc["width"], c0.width);
  EXPECT_NEAR(jc["fx"].get<double>(), c0.fx, 1e-6);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(jc["R"][i].get<double>(), c0.cam_from_world.rotation(i / 3, i % 3), 1e-6);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(jc["centre"][i].get<double>(), c0.Centre()[i], 1e-6);

  // Hull of frame 0: 8 vertices, 6 quads -> 12 triangles; none elsewhere.
  ASSERT_TRUE(j["hulls"].is_array());
  ASSERT_EQ(j["hulls"].size(), 4u);
  EXPECT_EQ(j["hulls"][0]["v"].size(), 24u);
  EXPECT_EQ(j["hulls"][0]["t"].size(), 36u);
  EXPECT_EQ(j["hulls"][0]["v"][0], 1000);  // x of (0.1, 0.2, 0.3)
  EXPECT_EQ(j["hulls"][0]["v"][2], 3000);
  EXPECT_TRUE(j["hulls"][1].is_null());
  EXPECT_EQ(d.summary.hull_frames, 1);
  EXPECT_EQ(d.summary.hull_triangles, 12);

  // Medial points of frames 0 (5) and 1 (6), rounded to 0.1 mm.
  ASSERT_TRUE(j["medial"].is_array());
  EXPECT_EQ(j["medial"][0].size(), 15u);
  EXPECT_EQ(j["medial"][1].size(), 18u);
  EXPECT_EQ(j["medial"][1][2], 11235);  // 1.12345678 m (stored as float)
  EXPECT_TRUE(j["medial"][2].is_null());
  EXPECT_EQ(d.summary.medial_points, 11);
  EXPECT_TRUE(d.summary.notes.empty());
}

TEST_F(ViewerDataTest, WithoutCaptureHasNoCamerasNorTruth) {
  const ViewerData d = BuildViewerData(*dir_ / "track");
  EXPECT_TRUE(d.json["cameras"].empty());
  EXPECT_TRUE(d.json["truth"].is_null());
  EXPECT_TRUE(d.json["error_mm"].is_null());
  EXPECT_EQ(d.summary.mean_error_mm, -1.0);
}

TEST_F(ViewerDataTest, BudgetKeepsEveryKthFrameWithANote) {
  ViewerDataOptions o;
  o.max_medial_points = 5;  // frame 0 alone (5 points) fits, 0 + 1 (11) does not
  o.include_hulls = false;
  const ViewerData d = BuildViewerData(*dir_ / "track", o);
  EXPECT_TRUE(d.json["hulls"].is_null());
  EXPECT_EQ(d.summary.medial_stride, 2);
  EXPECT_EQ(d.json["medial"][0].size(), 15u);
  EXPECT_TRUE(d.json["medial"][1].is_null());
  ASSERT_EQ(d.summary.notes.size(), 1u);
  EXPECT_NE(d.summary.notes[0].find("every 2th frame"), std::string::npos) << d.summary.notes[0];
  EXPECT_EQ(d.json["notes"].size(), 1u);
}

TEST_F(ViewerDataTest, PageParsesBack) {
  const fs::path bundle = *dir_ / "bundle";
  fs::create_directories(bundle);
  std::ofstream(bundle / "index.html") << "<!doctype html><script src=\"data.js\"></script>";
  std::ofstream(bundle / "skelcap-viewer.js") << "console.log('viewer');";
  ViewerPageOptions o;
  o.bundle_dir = bundle;
  o.data.capture_dir = *dir_ / "capture";
  const fs::path out = *dir_ / "page";
  const ViewerPageSummary s = WriteViewerPage(*dir_ / "track", out, o);
  EXPECT_TRUE(s.written);
  EXPECT_EQ(ReadText(out / "index.html"), "<!doctype html><script src=\"data.js\"></script>");
  EXPECT_EQ(ReadText(out / "skelcap-viewer.js"), "console.log('viewer');");
  const std::string js = ReadText(out / "data.js");
  EXPECT_EQ(s.data_bytes, static_cast<int64_t>(js.size()));
  const std::string prefix = "window.SKELCAP_DATA = ";
  const size_t at = js.find(prefix);
  ASSERT_NE(at, std::string::npos);
  ASSERT_GE(js.size(), at + prefix.size() + 2);
  const std::string body = js.substr(at + prefix.size(), js.size() - at - prefix.size() - 2);
  EXPECT_EQ(js.substr(js.size() - 2), ";\n");
  const json back = json::parse(body);
  EXPECT_EQ(back, BuildViewerData(*dir_ / "track", o.data).json);
  EXPECT_NE(s.Report().find("data.js"), std::string::npos);
}

TEST_F(ViewerDataTest, BundleDirFromEnvironment) {
  const fs::path bundle = *dir_ / "bundle_env";
  fs::create_directories(bundle);
  ::setenv("SKELCAP_VIEWER_DIR", bundle.c_str(), 1);
  EXPECT_THROW(ViewerBundleDir(), Error);  // files missing
  std::ofstream(bundle / "index.html") << "x";
  std::ofstream(bundle / "skelcap-viewer.js") << "y";
  EXPECT_EQ(ViewerBundleDir(), bundle);
  ::unsetenv("SKELCAP_VIEWER_DIR");
}

TEST_F(ViewerDataTest, BadInputNamesTheFile) {
  const fs::path empty = *dir_ / "empty_track";
  fs::create_directories(empty);
  try {
    BuildViewerData(empty);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("joints3d.csv"), std::string::npos) << e.what();
  }

  const fs::path bad = *dir_ / "bad_poses";
  fs::create_directories(bad);
  fs::copy_file(*dir_ / "track" / "joints3d.csv", bad / "joints3d.csv",
                fs::copy_options::overwrite_existing);
  std::ofstream(bad / "poses.jsonl") << "{\"frame\": 999999, \"status\": \"tracked\"}\n";
  try {
    BuildViewerData(bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 999999"), std::string::npos) << e.what();
  }
  std::ofstream(bad / "poses.jsonl") << "not json\n";
  EXPECT_THROW(BuildViewerData(bad), Error);

  ViewerDataOptions o;
  o.fps = 0;
  EXPECT_THROW(BuildViewerData(*dir_ / "track", o), Error);
}

TEST(ReadHullPlyTest, RoundTripsTheHullWriter) {
  const fs::path p = fs::path(SKELCAP_TEST_TMP_DIR) / "viewer_hull_ply_test" / "cube.ply";
  fs::create_directories(p.parent_path());
  HullMesh cube = Cube(Vec3(-0.5, 0.25, 1.0 / 3.0));
  cube.face_labels.assign(cube.faces.size(), ConeFaceLabel{1, 0, 7});
  WritePly(p, cube);
  const HullMesh back = ReadHullPly(p);
  ASSERT_EQ(back.vertices.size(), 8u);
  ASSERT_EQ(back.faces, cube.faces);
  ASSERT_EQ(back.face_labels.size(), 6u);
  EXPECT_EQ(back.face_labels[3].edge, 7);
  for (size_t i = 0; i < 8; ++i) EXPECT_LT((back.vertices[i] - cube.vertices[i]).norm(), 1e-5);
  EXPECT_NEAR(back.Volume(), 1.0, 1e-4);

  std::ofstream(p) << "ply\nformat binary_little_endian 1.0\nend_header\n";
  EXPECT_THROW(ReadHullPly(p), Error);
  std::ofstream(p) << "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nelement face "
                      "0\nend_header\n0 0 0\n";
  EXPECT_THROW(ReadHullPly(p), Error);  // truncated
}

}  // namespace
}  // namespace skelcap
