#include "skelcap/medial/medial_ply.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

std::filesystem::path TmpDir() {
  const std::filesystem::path d = std::filesystem::path(SKELCAP_TEST_TMP_DIR) / "medial_ply";
  std::filesystem::create_directories(d);
  return d;
}

TEST(MedialPly, RoundTripKeepsPointsRadiusAndAngle) {
  MedialPoints m;
  for (int i = 0; i < 100; ++i) {
    m.points.emplace_back(0.01 * i, -0.5 + 0.003 * i, 1.0 + 0.0001 * i * i);
    m.radius_m.push_back(0.04 + 0.001 * i);
    m.bisector_angle_rad.push_back(2.8 + 0.003 * i);
  }
  const auto path = TmpDir() / "round_trip.ply";
  WriteMedialPly(path, m);
  const MedialPoints r = ReadMedialPly(path);
  ASSERT_EQ(r.size(), m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    EXPECT_LT((r.points[i] - m.points[i]).norm(), 1e-6);
    EXPECT_NEAR(r.radius_m[i], m.radius_m[i], 1e-7);
    EXPECT_NEAR(r.bisector_angle_rad[i], m.bisector_angle_rad[i], 1e-6);
  }
  // The header names the format and the properties viewers look for.
  std::ifstream in(path, std::ios::binary);
  std::string header((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(header.find("comment format skelcap_medial_points 1"), std::string::npos);
  EXPECT_NE(header.find("property float radius"), std::string::npos);
  EXPECT_NE(header.find("element vertex 100"), std::string::npos);
}

TEST(MedialPly, EmptySetIsAValidFile) {
  const auto path = TmpDir() / "empty.ply";
  WriteMedialPly(path, MedialPoints{});
  EXPECT_TRUE(ReadMedialPly(path).empty());
}

TEST(MedialPly, BadFilesThrowNamingThePath) {
  EXPECT_THROW(ReadMedialPly(TmpDir() / "missing.ply"), Error);
  MedialPoints m;
  m.points.emplace_back(1, 2, 3);
  m.radius_m.push_back(0.1);
  m.bisector_angle_rad.push_back(3.0);
  const auto path = TmpDir() / "truncated.ply";
  WriteMedialPly(path, m);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 4);
  try {
    ReadMedialPly(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.ply"), std::string::npos);
  }
  const auto other = TmpDir() / "other.ply";
  std::ofstream(other) << "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n";
  EXPECT_THROW(ReadMedialPly(other), Error);
  // Unwritable target: a folder of the same name.
  std::filesystem::create_directories(TmpDir() / "a_folder.ply");
  EXPECT_THROW(WriteMedialPly(TmpDir() / "a_folder.ply", m), Error);
}

}  // namespace
}  // namespace skelcap
