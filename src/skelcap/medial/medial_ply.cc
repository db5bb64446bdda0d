#include "skelcap/medial/medial_ply.h"

#include <bit>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "skelcap/core/error.h"
#include "skelcap/io/atomic_file.h"

namespace skelcap {
namespace {

static_assert(std::endian::native == std::endian::little,
              "medial_ply.cc writes binary_little_endian by copying floats");

constexpr const char* kFormatComment = "comment format skelcap_medial_points 1";

void AppendFloat(std::string* out, double v) {
  const float f = static_cast<float>(v);
  char bytes[sizeof(float)];
  std::memcpy(bytes, &f, sizeof(float));
  out->append(bytes, sizeof(float));
}

}  // namespace

void WriteMedialPly(const std::filesystem::path& path, const MedialPoints& points) {
  SKELCAP_CHECK(points.radius_m.size() == points.size() &&
                points.bisector_angle_rad.size() == points.size());
  std::string data;
  data += "ply\nformat binary_little_endian 1.0\n";
  data += kFormatComment;
  data += "\ncomment units metres radians, world frame z up\n";
  data += "element vertex " + std::to_string(points.size()) + "\n";
  data +=
      "property float x\nproperty float y\nproperty float z\nproperty float radius\n"
      "property float bisector_angle\nend_header\n";
  data.reserve(data.size() + points.size() * 5 * sizeof(float));
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) AppendFloat(&data, points.points[i][k]);
    AppendFloat(&data, points.radius_m[i]);
    AppendFloat(&data, points.bisector_angle_rad[i]);
  }
  WriteFileAtomic(path, data);
}

MedialPoints ReadMedialPly(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  SKELCAP_REQUIRE(in.good(), path.string() << ": cannot open medial PLY file");
  std::string line;
  std::getline(in, line);
  SKELCAP_REQUIRE(line == "ply", path.string() << ": not a PLY file (first line '" << line << "')");
  bool has_format = false, binary = false;
  long long count = -1;
  int num_properties = 0;
  while (std::getline(in, line) && line != "end_header") {
    if (line == kFormatComment) has_format = true;
    if (line == "format binary_little_endian 1.0") binary = true;
    if (line.rfind("element vertex ", 0) == 0) {
      // A bad count is named, not thrown as std::invalid_argument (fuzz/medial_ply).
      const std::string n = line.substr(15);
      const auto [end, ec] = std::from_chars(n.data(), n.data() + n.size(), count);
      SKELCAP_REQUIRE(ec == std::errc() && end == n.data() + n.size() && count >= 0,
                      path.string() << ": bad vertex count '" << n << "'");
    }
    if (line.rfind("property float ", 0) == 0) ++num_properties;
  }
  SKELCAP_REQUIRE(line == "end_header", path.string() << ": PLY header has no end_header");
  SKELCAP_REQUIRE(has_format && binary && num_properties == 5 && count >= 0,
                  path.string() << ": not a skelcap_medial_points v1 PLY (missing '"
                                << kFormatComment
                                << "', binary_little_endian, vertex count or the 5 float "
                                   "properties x y z radius bisector_angle)");
  // The vertices must fit in the rest of the file (a huge count would
  // otherwise allocate before the read fails).
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const long long available = static_cast<long long>(in.tellg() - data_start);
  in.seekg(data_start);
  SKELCAP_REQUIRE(count <= available / static_cast<long long>(5 * sizeof(float)),
                  path.string() << ": truncated: " << count << " vertices announced, room for "
                                << available / static_cast<long long>(5 * sizeof(float)));
  MedialPoints out;
  out.points.resize(count);
  out.radius_m.resize(count);
  out.bisector_angle_rad.resize(count);
  float rec[5];
  for (long long i = 0; i < count; ++i) {
    in.read(reinterpret_cast<char*>(rec), sizeof(rec));
    SKELCAP_REQUIRE(in.good(), path.string()
                                   << ": truncated after " << i << " of " << count << " vertices");
    out.points[i] = Vec3(rec[0], rec[1], rec[2]);
    out.radius_m[i] = rec[3];
    out.bisector_angle_rad[i] = rec[4];
  }
  return out;
}

}  // namespace skelcap
