#include "skelcap/io/joint_table.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {
namespace fs = std::filesystem;

fs::path TmpFile(const std::string& name) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "io_joint_table";
  fs::create_directories(dir);
  return dir / name;
}

JointTable RandomTable(unsigned seed, int rows) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  JointTable t;
  for (int i = 0; i < rows; ++i) {
    JointTable::Row row;
    row.frame = 3 * i + 1;
    if (i % 4 != 2) {
      JointPositions p;
      for (auto& j : p) j = Vec3(u(rng), u(rng), u(rng));
      row.joints = p;
    }
    t.rows.push_back(row);
  }
  return t;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ErrorOf(const fs::path& file) {
  try {
    ReadJointTable(file);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(JointTable, RoundTripIsBitExact) {
  JointTable t = RandomTable(1, 12);
  // Values that need all 17 digits, tiny and huge magnitudes, negative zero.
  (*t.rows[0].joints)[kPelvis] = Vec3(0.1 + 0.2, 1.0 / 3.0, -0.0);
  (*t.rows[0].joints)[kHead] = Vec3(std::numeric_limits<double>::denorm_min(), 1e300, -5e-324);
  const fs::path file = TmpFile("round_trip.csv");
  WriteJointTable(file, t);
  const JointTable back = ReadJointTable(file);
  ASSERT_EQ(back.rows.size(), t.rows.size());
  for (size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_EQ(back.rows[i].frame, t.rows[i].frame);
    ASSERT_EQ(back.rows[i].joints.has_value(), t.rows[i].joints.has_value());
    if (!t.rows[i].joints) continue;
    for (int j = 0; j < kNumJoints; ++j)
      for (int a = 0; a < 3; ++a)
        EXPECT_EQ((*back.rows[i].joints)[j][a], (*t.rows[i].joints)[j][a]) << i << " " << j;
  }
}

TEST(JointTable, HeaderAndEmptyRowLayout) {
  const std::string header = JointTableHeader();
  EXPECT_EQ(header.substr(0, 41), "frame,pelvis_x,pelvis_y,pelvis_z,neck_x,n");
  EXPECT_EQ(header.substr(header.size() - 10), ",r_ankle_z");
  JointTable t;
  t.rows.push_back({7, std::nullopt});
  const fs::path file = TmpFile("empty_row.csv");
  WriteJointTable(file, t);
  EXPECT_EQ(Slurp(file), header + "\n7" + std::string(45, ',') + "\n");
}

TEST(JointTable, EmptyTableHasOnlyTheHeader) {
  const fs::path file = TmpFile("no_rows.csv");
  WriteJointTable(file, JointTable{});
  EXPECT_EQ(Slurp(file), JointTableHeader() + "\n");
  EXPECT_TRUE(ReadJointTable(file).rows.empty());
}

TEST(JointTable, ReadsCrLfAndSpaces) {
  const fs::path file = TmpFile("crlf.csv");
  std::string row = "4";
  for (int i = 0; i < 45; ++i) row += ", " + std::to_string(i) + ".5";
  std::ofstream(file, std::ios::binary) << JointTableHeader() << "\r\n" << row << "\r\n\r\n";
  const JointTable t = ReadJointTable(file);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0].frame, 4);
  EXPECT_EQ((*t.rows[0].joints)[kRAnkle].z(), 44.5);
}

// Writes a file with a good header, a good row 0 and `bad` as line 3.
fs::path BadFile(const std::string& name, const std::string& bad) {
  const fs::path file = TmpFile(name);
  std::string good = "0";
  for (int i = 0; i < 45; ++i) good += ",1.25";
  std::ofstream(file) << JointTableHeader() << "\n" << good << "\n" << bad << "\n";
  return file;
}

std::string Row(const std::string& frame, const std::string& value, int bad_index = -1,
                const std::string& bad_value = "") {
  std::string r = frame;
  for (int i = 0; i < 45; ++i) r += "," + (i == bad_index ? bad_value : value);
  return r;
}

TEST(JointTable, BadRowsNameFileAndLine) {
  struct Case {
    const char* name;
    std::string line;
    const char* expect;
  };
  const Case cases[] = {
      {"few_fields", "1,2,3", "expected 46 fields"},
      {"not_number", Row("1", "0.5", 4, "abc"), "neck_y"},  // field 4 after the frame
      {"nan", Row("1", "0.5", 0, "nan"), "pelvis_x"},
      {"inf", Row("1", "0.5", 44, "inf"), "r_ankle_z"},
      {"partial", Row("1", "0.5", 10, ""), "empty fields"},
      {"frame_text", Row("x", "0.5"), "not an integer"},
      {"frame_negative", Row("-1", "0.5"), "negative"},
      {"frame_repeated", Row("0", "0.5"), "frames must increase"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = BadFile(std::string(c.name) + ".csv", c.line);
    const std::string m = ErrorOf(file);
    EXPECT_NE(m.find(file.string() + ":3:"), std::string::npos) << m;
    EXPECT_NE(m.find(c.expect), std::string::npos) << m;
  }
}

TEST(JointTable, BadHeaderAndEmptyFile) {
  const fs::path file = TmpFile("bad_header.csv");
  std::ofstream(file) << "frame,x,y,z\n";
  EXPECT_NE(ErrorOf(file).find(file.string() + ":1:"), std::string::npos);
  const fs::path empty = TmpFile("empty.csv");
  std::ofstream(empty) << "";
  EXPECT_NE(ErrorOf(empty).find(empty.string() + ":1:"), std::string::npos);
  EXPECT_NE(ErrorOf(TmpFile("does_not_exist.csv")).find("does_not_exist.csv"), std::string::npos);
}

TEST(JointTable, WriterRejectsBadTables) {
  JointTable t = RandomTable(2, 3);
  (*t.rows[1].joints)[kLKnee].x() = std::nan("");
  EXPECT_THROW(WriteJointTable(TmpFile("w_nan.csv"), t), Error);
  t = RandomTable(2, 3);
  t.rows[2].frame = t.rows[1].frame;
  EXPECT_THROW(WriteJointTable(TmpFile("w_order.csv"), t), Error);
  EXPECT_FALSE(fs::exists(TmpFile("w_order.csv")));
}

TEST(JointTable, RowWriterStreamsAndAbandonedWriterLeavesNothing) {
  const JointTable t = RandomTable(3, 300);  // ~250 kB: several buffer flushes
  const fs::path file = TmpFile("row_writer.csv");
  fs::remove(file);
  {
    JointTableWriter w(file);
    for (const auto& row : t.rows) w.Add(row);
    EXPECT_EQ(w.rows(), 300);
    EXPECT_FALSE(fs::exists(file));  // visible only once committed
    w.Commit();
  }
  const JointTable back = ReadJointTable(file);
  ASSERT_EQ(back.rows.size(), t.rows.size());
  for (size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_EQ(back.rows[i].frame, t.rows[i].frame);
    EXPECT_EQ(back.rows[i].joints.has_value(), t.rows[i].joints.has_value());
  }
  const fs::path bad = TmpFile("row_writer_bad.csv");
  fs::remove(bad);
  {
    JointTableWriter w(bad);
    w.Add(t.rows[1]);
    EXPECT_THROW(w.Add(t.rows[0]), Error);  // frames must increase
  }
  EXPECT_FALSE(fs::exists(bad));
}

}  // namespace
}  // namespace skelcap
