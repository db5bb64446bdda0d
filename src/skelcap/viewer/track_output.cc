#include "skelcap/viewer/track_output.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "skelcap/core/error.h"

namespace skelcap {
namespace fs = std::filesystem;
using nlohmann::json;

JointTable ReadTrackJoints(const fs::path& track_dir) {
  const fs::path joints_path = track_dir / "joints3d.csv";
  SKELCAP_REQUIRE(fs::is_regular_file(joints_path),
                  track_dir.string()
                      << ": not a track output folder (no joints3d.csv; run skelcap track)");
  return ReadJointTable(joints_path);
}

std::map<int, TrackFrameStatus> ReadTrackStatuses(const fs::path& path) {
  std::map<int, TrackFrameStatus> out;
  if (!fs::exists(path)) return out;
  std::ifstream in(path);
  SKELCAP_REQUIRE(in, path.string() << ": cannot open");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line == "\r") continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      SKELCAP_THROW(path.string() << ":" << n << ": not a JSON object: " << e.what());
    }
    SKELCAP_REQUIRE(j.is_object() && j.contains("frame") && j["frame"].is_number_integer() &&
                        j.contains("status") && j["status"].is_string(),
                    path.string() << ":" << n
                                  << ": a poses.jsonl line needs an integer 'frame' and a "
                                  << "string 'status'");
    TrackFrameStatus s;
    s.status = j["status"].get<std::string>();
    if (j.contains("message") && j["message"].is_string())
      s.message = j["message"].get<std::string>();
    out[j["frame"].get<int>()] = std::move(s);
  }
  return out;
}

}  // namespace skelcap
