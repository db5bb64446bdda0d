#include "skelcap/viewer/track_output.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "skelcap/core/error.h"
#include "skelcap/core/testing/tmp_dir.h"
#include "skelcap/io/joint_table.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  return test_util::FreshTmpDir("track_output_test", name);
}

void WriteText(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// Expects `f` to throw a skelcap::Error whose message contains every needle.
template <typename F>
void ExpectErrorMentioning(F&& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    for (const std::string& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
}

TEST(TrackOutput, ReadsTheJointTableOfATrackFolder) {
  const fs::path d = FreshDir("joints");
  JointPositions joints;
  for (int j = 0; j < kNumJoints; ++j) joints[j] = Vec3(j, 0.5 * j, 1.0);
  JointTable t;
  t.rows.push_back({3, joints});
  t.rows.push_back({4, std::nullopt});
  WriteJointTable(d / "joints3d.csv", t);
  const JointTable r = ReadTrackJoints(d);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].frame, 3);
  ASSERT_TRUE(r.rows[0].joints.has_value());
  EXPECT_EQ((*r.rows[0].joints)[7], Vec3(7, 3.5, 1.0));
  EXPECT_FALSE(r.rows[1].joints.has_value());
}

TEST(TrackOutput, AFolderWithoutJointsIsNotATrackFolder) {
  const fs::path d = FreshDir("empty");
  ExpectErrorMentioning([&] { ReadTrackJoints(d); }, {d.string(), "not a track output folder"});
}

TEST(TrackOutput, ReadsStatusesAndMessages) {
  const fs::path d = FreshDir("statuses");
  WriteText(d / "poses.jsonl",
            "{\"frame\": 10, \"status\": \"tracked\"}\n"
            "\n"
            "{\"frame\": 11, \"status\": \"reinitialized\", \"message\": \"left leg\"}\r\n");
  const auto s = ReadTrackStatuses(d / "poses.jsonl");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.at(10).status, "tracked");
  EXPECT_EQ(s.at(10).message, "");
  EXPECT_EQ(s.at(11).status, "reinitialized");
  EXPECT_EQ(s.at(11).message, "left leg");
  EXPECT_TRUE(ReadTrackStatuses(d / "missing.jsonl").empty());
}

TEST(TrackOutput, BadStatusLinesNameTheFileAndLine) {
  const fs::path d = FreshDir("bad");
  const fs::path p = d / "poses.jsonl";
  WriteText(p, "{\"frame\": 1, \"status\": \"tracked\"}\n{\"frame\": 2, \"sta");
  ExpectErrorMentioning([&] { ReadTrackStatuses(p); }, {p.string() + ":2", "not a JSON object"});
  WriteText(p, "{\"frame\": \"one\", \"status\": \"tracked\"}\n");
  ExpectErrorMentioning([&] { ReadTrackStatuses(p); }, {p.string() + ":1", "integer 'frame'"});
  WriteText(p, "[1, 2]\n");
  ExpectErrorMentioning([&] { ReadTrackStatuses(p); }, {p.string() + ":1", "string 'status'"});
}

}  // namespace
}  // namespace skelcap
