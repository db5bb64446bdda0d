#include "skelcap/io/bvh.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

constexpr std::array<const char*, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                      "Xrotation", "Yrotation", "Zrotation"};

struct Token {
  std::string_view text;
  int line = 0;  // 1-based
};

// Splits `text` into lines (LF or CRLF) and lines into whitespace tokens.
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& source) : source_(source) {
    size_t pos = 0;
    while (pos <= text.size()) {
      size_t end = text.find('\n', pos);
      if (end == std::string_view::npos) end = text.size();
      std::string_view line = text.substr(pos, end - pos);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      lines_.push_back(line);
      if (end == text.size()) break;
      pos = end + 1;
    }
  }

  int NumLines() const { return static_cast<int>(lines_.size()); }
  std::string_view Line(int i) const { return lines_[i]; }

  static std::vector<std::string_view> Split(std::string_view line) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      if (j > i) out.push_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  }

  // Next token of the hierarchy section; throws at end of file.
  Token Next() {
    while (token_index_ >= tokens_.size()) {
      SKELCAP_REQUIRE(line_index_ < NumLines(),
                      source_ << ":" << NumLines() << ": unexpected end of file in the HIERARCHY");
      tokens_ = Split(lines_[line_index_]);
      token_index_ = 0;
      ++line_index_;
    }
    return {tokens_[token_index_++], line_index_};
  }
  Token Expect(std::string_view want) {
    Token t = Next();
    SKELCAP_REQUIRE(t.text == want, source_ << ":" << t.line << ": expected '" << want
                                            << "', found '" << t.text << "'");
    return t;
  }
  // Index of the first line not yet consumed; only valid when no tokens of
  // the current line are pending.
  int NextLineIndex() const { return line_index_; }
  bool LinePending() const { return token_index_ < tokens_.size(); }

  double Number(const Token& t) const {
    std::string_view s = t.text;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    double v = 0.0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    SKELCAP_REQUIRE(ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v),
                    source_ << ":" << t.line << ": '" << t.text << "' is not a number");
    return v;
  }
  int Integer(const Token& t) const {
    int v = 0;
    auto [ptr, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    SKELCAP_REQUIRE(ec == std::errc() && ptr == t.text.data() + t.text.size(),
                    source_ << ":" << t.line << ": '" << t.text << "' is not an integer");
    return v;
  }

 private:
  const std::string& source_;
  std::vector<std::string_view> lines_;
  std::vector<std::string_view> tokens_;
  size_t token_index_ = 0;
  int line_index_ = 0;
};

Mat3 AxisRotation(int axis, double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, Vec3::Unit(axis)).toRotationMatrix();
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& source, const BvhReadOptions& options)
      : lex_(text, source), source_(source), options_(options) {}

  BvhMotion Parse() {
    lex_.Expect("HIERARCHY");
    Token root = lex_.Next();
    SKELCAP_REQUIRE(root.text == "ROOT", source_ << ":" << root.line << ": expected 'ROOT', found '"
                                                 << root.text << "'");
    ParseJoint(-1, root);
    Token motion = lex_.Next();
    SKELCAP_REQUIRE(motion.text == "MOTION", source_ << ":" << motion.line
                                                     << ": expected 'MOTION' after the hierarchy, "
                                                        "found '"
                                                     << motion.text << "'");
    SKELCAP_REQUIRE(!lex_.LinePending(),
                    source_ << ":" << motion.line << ": unexpected text after 'MOTION'");
    ParseMotion();
    return std::move(m_);
  }

 private:
  void ParseJoint(int parent, const Token& keyword) {
    BvhJoint j;
    j.parent = parent;
    const bool end_site = keyword.text == "End";
    if (end_site) {
      lex_.Expect("Site");
      SKELCAP_REQUIRE(parent >= 0, source_ << ":" << keyword.line << ": End Site without a parent");
      j.name = m_.joints[parent].name + "_End";
      j.end_site = true;
    } else {
      Token name = lex_.Next();
      SKELCAP_REQUIRE(name.text != "{", source_ << ":" << name.line << ": joint without a name");
      j.name = std::string(name.text);
    }
    lex_.Expect("{");
    lex_.Expect("OFFSET");
    for (int a = 0; a < 3; ++a) j.offset[a] = lex_.Number(lex_.Next()) * options_.scale;
    const int index = static_cast<int>(m_.joints.size());
    m_.joints.push_back(std::move(j));
    for (;;) {
      Token t = lex_.Next();
      if (t.text == "}") return;
      if (t.text == "CHANNELS") {
        SKELCAP_REQUIRE(!end_site, source_ << ":" << t.line << ": an End Site has no CHANNELS");
        SKELCAP_REQUIRE(m_.joints[index].channels.empty(), source_ << ":" << t.line << ": joint '"
                                                                   << m_.joints[index].name
                                                                   << "' has two CHANNELS lines");
        const int n = lex_.Integer(lex_.Next());
        // Frame columns follow the order of the CHANNELS lines in the file.
        m_.joints[index].first_channel = m_.num_channels;
        SKELCAP_REQUIRE(n >= 0 && n <= 6, source_ << ":" << t.line << ": joint '"
                                                  << m_.joints[index].name << "': " << n
                                                  << " channels (0..6 allowed)");
        for (int c = 0; c < n; ++c) {
          Token ct = lex_.Next();
          int found = -1;
          for (int k = 0; k < 6; ++k)
            if (ct.text == kChannelNames[k]) found = k;
          SKELCAP_REQUIRE(found >= 0, source_ << ":" << ct.line << ": joint '"
                                              << m_.joints[index].name << "': unknown channel '"
                                              << ct.text << "'");
          m_.joints[index].channels.push_back(static_cast<BvhChannel>(found));
        }
        m_.num_channels += n;
      } else if (t.text == "JOINT" || t.text == "End") {
        SKELCAP_REQUIRE(!end_site, source_ << ":" << t.line << ": an End Site has no children");
        ParseJoint(index, t);
      } else {
        SKELCAP_THROW(source_ << ":" << t.line << ": unexpected '" << t.text << "' in joint '"
                              << m_.joints[index].name << "'");
      }
    }
  }

  // "Frames: N", "Frame Time: t", then one line of num_channels values per frame.
  void ParseMotion() {
    int li = lex_.NextLineIndex();
    auto next_nonempty = [&]() {
      while (li < lex_.NumLines() && Lexer::Split(lex_.Line(li)).empty()) ++li;
      SKELCAP_REQUIRE(li < lex_.NumLines(),
                      source_ << ":" << lex_.NumLines() << ": unexpected end of file in MOTION");
      return Lexer::Split(lex_.Line(li++));
    };
    auto frames = next_nonempty();
    SKELCAP_REQUIRE(frames.size() == 2 && frames[0] == "Frames:",
                    source_ << ":" << li << ": expected 'Frames: <count>'");
    const int num_frames = lex_.Integer({frames[1], li});
    SKELCAP_REQUIRE(num_frames >= 0, source_ << ":" << li << ": negative frame count");
    auto ft = next_nonempty();
    SKELCAP_REQUIRE(ft.size() == 3 && ft[0] == "Frame" && ft[1] == "Time:",
                    source_ << ":" << li << ": expected 'Frame Time: <seconds>'");
    m_.frame_time_s = lex_.Number({ft[2], li});
    SKELCAP_REQUIRE(m_.frame_time_s > 0.0,
                    source_ << ":" << li << ": Frame Time must be > 0, is " << ft[2]);
    // A lying frame count must not allocate: reserve at most what the lines hold.
    m_.values.reserve(static_cast<size_t>(std::min(num_frames, lex_.NumLines() - li)) *
                      m_.num_channels);
    // Which columns are positions (scaled).
    std::vector<bool> is_position(m_.num_channels, false);
    for (const BvhJoint& j : m_.joints)
      for (size_t c = 0; c < j.channels.size(); ++c)
        is_position[j.first_channel + c] = !IsRotation(j.channels[c]);
    int frame = 0;
    for (; frame < num_frames && li < lex_.NumLines(); ++li) {
      const auto tokens = Lexer::Split(lex_.Line(li));
      if (tokens.empty()) continue;
      SKELCAP_REQUIRE(static_cast<int>(tokens.size()) == m_.num_channels,
                      source_ << ":" << li + 1 << ": frame " << frame << " has " << tokens.size()
                              << " values, the hierarchy has " << m_.num_channels << " channels");
      for (int c = 0; c < m_.num_channels; ++c) {
        const double v = lex_.Number({tokens[c], li + 1});
        m_.values.push_back(is_position[c] ? v * options_.scale : v);
      }
      ++frame;
    }
    SKELCAP_REQUIRE(frame == num_frames, source_ << ":" << lex_.NumLines()
                                                 << ": truncated file: 'Frames: " << num_frames
                                                 << "' but only " << frame << " frame lines");
    for (; li < lex_.NumLines(); ++li)
      SKELCAP_REQUIRE(
          Lexer::Split(lex_.Line(li)).empty(),
          source_ << ":" << li + 1 << ": more frame lines than 'Frames: " << num_frames << "'");
  }

  Lexer lex_;
  const std::string& source_;
  BvhReadOptions options_;
  BvhMotion m_;
};

void FormatJoint(const BvhMotion& m, const std::vector<std::vector<int>>& children, int j,
                 int depth, std::ostringstream& os) {
  const std::string indent(depth, '\t');
  const BvhJoint& joint = m.joints[j];
  if (joint.end_site) {
    os << indent << "End Site\n";
  } else {
    os << indent << (joint.parent < 0 ? "ROOT " : "JOINT ") << joint.name << "\n";
  }
  os << indent << "{\n";
  os << indent << "\tOFFSET " << joint.offset.x() << " " << joint.offset.y() << " "
     << joint.offset.z() << "\n";
  if (!joint.end_site) {
    os << indent << "\tCHANNELS " << joint.channels.size();
    for (BvhChannel c : joint.channels) os << " " << BvhChannelName(c);
    os << "\n";
  }
  for (int c : children[j]) FormatJoint(m, children, c, depth + 1, os);
  os << indent << "}\n";
}

}  // namespace

const char* BvhChannelName(BvhChannel channel) { return kChannelNames[static_cast<int>(channel)]; }

void BvhReadOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(scale) && scale > 0.0,
                  "BvhReadOptions.scale must be > 0, is " << scale);
}

int BvhMotion::FindJoint(std::string_view name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

const double* BvhMotion::Frame(int frame) const {
  SKELCAP_CHECK(frame >= 0 && frame < NumFrames());
  return values.data() + static_cast<size_t>(frame) * num_channels;
}

Rigid3 BvhMotion::LocalTransform(const double* row, int joint) const {
  const BvhJoint& j = joints[joint];
  Rigid3 t(Mat3::Identity(), j.offset);
  for (size_t c = 0; c < j.channels.size(); ++c) {
    const double v = row[j.first_channel + c];
    const BvhChannel ch = j.channels[c];
    if (IsRotation(ch)) {
      t.rotation = t.rotation * AxisRotation(ChannelAxis(ch), v);
    } else {
      t.translation[ChannelAxis(ch)] += v;
    }
  }
  return t;
}

void BvhMotion::GlobalTransforms(int frame, std::vector<Rigid3>* world_from_joint) const {
  const double* row = Frame(frame);
  world_from_joint->resize(joints.size());
  for (size_t i = 0; i < joints.size(); ++i) {
    const Rigid3 local = LocalTransform(row, static_cast<int>(i));
    const int p = joints[i].parent;
    (*world_from_joint)[i] = p < 0 ? local : (*world_from_joint)[p] * local;
  }
}

std::vector<Vec3> BvhMotion::GlobalPositions(int frame) const {
  std::vector<Rigid3> g;
  GlobalTransforms(frame, &g);
  std::vector<Vec3> out(g.size());
  for (size_t i = 0; i < g.size(); ++i) out[i] = g[i].translation;
  return out;
}

std::vector<Vec3> BvhMotion::ZeroPosePositions() const {
  std::vector<Vec3> out(joints.size());
  for (size_t i = 0; i < joints.size(); ++i) {
    const int p = joints[i].parent;
    out[i] = p < 0 ? joints[i].offset : out[p] + joints[i].offset;
  }
  return out;
}

BvhMotion ParseBvh(std::string_view text, const std::string& source_name,
                   const BvhReadOptions& options) {
  options.Check();
  return Parser(text, source_name, options).Parse();
}

BvhMotion ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  SKELCAP_REQUIRE(in, path.string() << ": cannot open the BVH file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseBvh(ss.str(), path.string(), options);
}

std::string FormatBvhHeader(const BvhMotion& motion, int num_frames, int precision) {
  SKELCAP_REQUIRE(!motion.joints.empty() && motion.joints[0].parent < 0,
                  "FormatBvh: the motion has no root joint");
  SKELCAP_REQUIRE(num_frames >= 0, "FormatBvh: negative frame count " << num_frames);
  std::vector<std::vector<int>> children(motion.joints.size());
  for (size_t i = 1; i < motion.joints.size(); ++i) {
    SKELCAP_REQUIRE(motion.joints[i].parent >= 0 && motion.joints[i].parent < static_cast<int>(i),
                    "FormatBvh: joint '" << motion.joints[i].name
                                         << "' must come after its parent (one root only)");
    children[motion.joints[i].parent].push_back(static_cast<int>(i));
  }
  std::ostringstream os;
  os.precision(precision);
  os << "HIERARCHY\n";
  FormatJoint(motion, children, 0, 0, os);
  os << "MOTION\nFrames: " << num_frames << "\nFrame Time: " << motion.frame_time_s << "\n";
  return os.str();
}

std::string FormatBvhFrame(const double* values, int num_channels, int precision) {
  std::ostringstream os;
  os.precision(precision);
  for (int c = 0; c < num_channels; ++c) os << (c ? " " : "") << values[c];
  os << "\n";
  return os.str();
}

std::string FormatBvh(const BvhMotion& motion, int precision) {
  std::string out = FormatBvhHeader(motion, motion.NumFrames(), precision);
  for (int f = 0; f < motion.NumFrames(); ++f) out += FormatBvhFrame(motion.Frame(f), motion.num_channels, precision);
  return out;
}

void WriteBvh(const BvhMotion& motion, const std::filesystem::path& path, int precision) {
  const std::string text = FormatBvh(motion, precision);
  std::ofstream out(path, std::ios::binary);
  SKELCAP_REQUIRE(out, path.string() << ": cannot open for writing");
  out << text;
  out.close();
  SKELCAP_REQUIRE(out, path.string() << ": write failed");
}

}  // namespace skelcap
