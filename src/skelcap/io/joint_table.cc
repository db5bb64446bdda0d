#include "skelcap/io/joint_table.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <string_view>
#include <vector>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"

namespace skelcap {
namespace {

constexpr int kNumFields = 1 + 3 * kNumJoints;

void AppendDouble(std::string* out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest exact form
  out->append(buf, res.ptr);
}

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string JointTableHeader() {
  std::string h = "frame";
  for (const char* name : kJointNames)
    for (const char* axis : {"_x", "_y", "_z"}) h += std::string(",") + name + axis;
  return h;
}

JointTable ReadJointTable(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  SKELCAP_REQUIRE(in.good(), file.string() << ": cannot open the joint table");
  const std::string header = JointTableHeader();
  JointTable table;
  std::string line;
  int line_no = 0;
  bool saw_header = false;
  bool saw_blank = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = file.string() + ":" + std::to_string(line_no);
    if (!saw_header) {
      SKELCAP_REQUIRE(line == header, where << ": the header must be '" << header.substr(0, 40)
                                            << "...' (" << kNumFields
                                            << " columns, joints in core/joints.h order)");
      saw_header = true;
      continue;
    }
    if (line.empty()) {
      saw_blank = true;
      continue;
    }
    SKELCAP_REQUIRE(!saw_blank, where << ": a row after an empty line");
    const std::vector<std::string_view> f = SplitCommas(line);
    SKELCAP_REQUIRE(static_cast<int>(f.size()) == kNumFields,
                    where << ": expected " << kNumFields << " fields, got " << f.size());
    JointTable::Row row;
    const std::string_view frame = Trim(f[0]);
    const auto fr = std::from_chars(frame.data(), frame.data() + frame.size(), row.frame);
    SKELCAP_REQUIRE(fr.ec == std::errc() && fr.ptr == frame.data() + frame.size() && !frame.empty(),
                    where << ": frame '" << frame << "' is not an integer");
    SKELCAP_REQUIRE(row.frame >= 0, where << ": frame " << row.frame << " is negative");
    SKELCAP_REQUIRE(table.rows.empty() || row.frame > table.rows.back().frame,
                    where << ": frame " << row.frame << " does not follow frame "
                          << table.rows.back().frame << " (frames must increase)");
    int empty = 0;
    for (int i = 1; i < kNumFields; ++i) empty += Trim(f[static_cast<size_t>(i)]).empty();
    SKELCAP_REQUIRE(empty == 0 || empty == kNumFields - 1,
                    where << ": frame " << row.frame << " has " << empty
                          << " empty fields; a row has all 45 coordinates or none");
    if (empty == 0) {
      JointPositions joints;
      for (int i = 1; i < kNumFields; ++i) {
        const std::string_view s = Trim(f[static_cast<size_t>(i)]);
        double v = 0.0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        const int j = (i - 1) / 3;
        const char axis = "xyz"[(i - 1) % 3];
        SKELCAP_REQUIRE(r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v),
                        where << ": column " << kJointNames[static_cast<size_t>(j)] << "_" << axis
                              << ": '" << s << "' is not a finite number");
        joints[static_cast<size_t>(j)][(i - 1) % 3] = v;
      }
      row.joints = joints;
    }
    table.rows.push_back(row);
  }
  SKELCAP_REQUIRE(saw_header, file.string() << ":1: empty file (expected the header '"
                                            << header.substr(0, 40) << "...')");
  return table;
}

void WriteJointTable(const std::filesystem::path& file, const JointTable& table) {
  JointTableWriter writer(file);
  for (const JointTable::Row& row : table.rows) writer.Add(row);
  writer.Commit();
}

JointTableWriter::JointTableWriter(const std::filesystem::path& file) : file_(file), out_(file) {
  out_.Append(JointTableHeader() + "\n");
}

void JointTableWriter::Add(const JointTable::Row& row) {
  const int i = rows_;
  SKELCAP_REQUIRE(row.frame >= 0,
                  file_.string() << ": row " << i << ": frame " << row.frame << " is negative");
  SKELCAP_REQUIRE(i == 0 || row.frame > last_frame_,
                  file_.string() << ": row " << i << ": frame " << row.frame
                                 << " does not follow frame " << last_frame_);
  line_ = std::to_string(row.frame);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int a = 0; a < 3; ++a) {
      line_ += ',';
      if (!row.joints) continue;
      const double v = (*row.joints)[static_cast<size_t>(j)][a];
      SKELCAP_REQUIRE(std::isfinite(v), file_.string() << ": frame " << row.frame << ": joint "
                                                       << kJointNames[static_cast<size_t>(j)]
                                                       << " has a non-finite coordinate");
      AppendDouble(&line_, v);
    }
  }
  line_ += '\n';
  out_.Append(line_);
  last_frame_ = row.frame;
  ++rows_;
}

}  // namespace skelcap
