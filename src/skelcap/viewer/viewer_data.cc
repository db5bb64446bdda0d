#include "skelcap/viewer/viewer_data.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "skelcap/core/error.h"
#include "skelcap/core/joints.h"
#include "skelcap/io/capture.h"
#include "skelcap/io/joint_table.h"
#include "skelcap/medial/medial_ply.h"
#include "skelcap/viewer/track_output.h"

namespace skelcap {
namespace fs = std::filesystem;
using nlohmann::json;

void ViewerDataOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(fps) && fps > 0.0, "viewer: fps must be > 0, got " << fps);
  SKELCAP_REQUIRE(max_hull_triangles > 0,
                  "viewer: max_hull_triangles must be > 0, got " << max_hull_triangles);
  SKELCAP_REQUIRE(max_medial_points > 0,
                  "viewer: max_medial_points must be > 0, got " << max_medial_points);
}

std::string ViewerDataSummary::Report() const {
  if (!built) return "viewer data: not built";
  std::ostringstream o;
  o << "viewer data: " << frames << " frames (" << frames_with_pose << " with a pose), " << cameras
    << " cameras, truth on " << truth_frames << " frames";
  if (mean_error_mm >= 0) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", mean_error_mm);
    o << " (mean error " << buf << " mm)";
  }
  o << ", hulls on " << hull_frames << " frames (" << hull_triangles << " triangles)";
  o << ", medial points on " << medial_frames << " frames (" << medial_points << " points)";
  return o.str();
}

namespace {

std::string FrameFileName(int frame_number, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.%s", frame_number, ext);
  return buf;
}

void AppendJoints(const JointPositions& p, json* flat) {
  for (const Vec3& v : p)
    for (int k = 0; k < 3; ++k) flat->push_back(ToViewerUnits(v[k]));
}

void AppendZeros(json* flat) {
  for (int k = 0; k < 3 * kNumJoints; ++k) flat->push_back(0);
}

double Round6(double x) { return std::round(x * 1e6) / 1e6; }

json CameraJson(const Camera& c) {
  const Mat3 R = c.cam_from_world.rotation;
  const Vec3 t = c.cam_from_world.translation;
  const Vec3 centre = c.Centre();
  json j;
  j["name"] = c.name;
  j["width"] = c.width;
  j["height"] = c.height;
  j["fx"] = Round6(c.fx);
  j["fy"] = Round6(c.fy);
  j["cx"] = Round6(c.cx);
  j["cy"] = Round6(c.cy);
  j["skew"] = Round6(c.skew);
  j["model"] = DistortionModelName(c.model);
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(Round6(R(i, k)));
  j["R"] = r;
  j["t"] = {Round6(t.x()), Round6(t.y()), Round6(t.z())};
  j["centre"] = {Round6(centre.x()), Round6(centre.y()), Round6(centre.z())};
  return j;
}

// The smallest stride k such that the frames 0, k, 2k, ... that have an item
// sum to at most `budget`.
int StrideWithin(const std::vector<int64_t>& sizes, int64_t budget) {
  for (int k = 1;; ++k) {
    int64_t total = 0;
    for (size_t i = 0; i < sizes.size(); i += k) total += sizes[i];
    if (total <= budget || k >= static_cast<int>(sizes.size())) return k;
  }
}

}  // namespace

HullMesh ReadHullPly(const fs::path& path) {
  std::ifstream in(path);
  SKELCAP_REQUIRE(in, path.string() << ": cannot open the hull PLY");
  std::string line;
  int line_no = 0;
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  SKELCAP_REQUIRE(next() && line == "ply", path.string()
                                               << ": not a PLY file (no 'ply' first line)");
  SKELCAP_REQUIRE(next() && line == "format ascii 1.0",
                  path.string() << ":" << line_no
                                << ": expected 'format ascii 1.0' (skelcap hull PLY), got '" << line
                                << "'");
  int64_t num_vertices = -1, num_faces = -1;
  int face_extra = 0;  // int properties after the vertex list
  bool in_faces = false;
  while (true) {
    SKELCAP_REQUIRE(next(), path.string() << ": the header has no end_header line");
    if (line == "end_header") break;
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "comment") continue;
    if (word == "element") {
      std::string name;
      int64_t count = -1;
      ss >> name >> count;
      SKELCAP_REQUIRE(count >= 0, path.string() << ":" << line_no << ": bad element count");
      if (name == "vertex") {
        num_vertices = count;
      } else if (name == "face") {
        num_faces = count;
        in_faces = true;
      } else {
        SKELCAP_THROW(path.string() << ":" << line_no << ": unexpected element '" << name << "'");
      }
    } else if (word == "property") {
      if (in_faces && line.find("list") == std::string::npos) ++face_extra;
    } else {
      SKELCAP_THROW(path.string() << ":" << line_no << ": unexpected header line '" << line << "'");
    }
  }
  SKELCAP_REQUIRE(num_vertices >= 0 && num_faces >= 0,
                  path.string() << ": the header needs 'element vertex' and 'element face'");
  HullMesh mesh;
  mesh.vertices.resize(num_vertices);
  for (int64_t i = 0; i < num_vertices; ++i) {
    SKELCAP_REQUIRE(next(), path.string()
                                << ": truncated: " << i << " of " << num_vertices << " vertices");
    std::istringstream ss(line);
    Vec3 v;
    SKELCAP_REQUIRE(ss >> v.x() >> v.y() >> v.z() && v.allFinite(),
                    path.string() << ":" << line_no << ": a vertex needs three finite numbers");
    mesh.vertices[i] = v;
  }
  mesh.faces.resize(num_faces);
  for (int64_t i = 0; i < num_faces; ++i) {
    SKELCAP_REQUIRE(next(), path.string()
                                << ": truncated: " << i << " of " << num_faces << " faces");
    std::istringstream ss(line);
    int n = 0;
    SKELCAP_REQUIRE(ss >> n && n >= 3,
                    path.string() << ":" << line_no << ": a face needs 3 or more vertices");
    auto& f = mesh.faces[i];
    f.resize(n);
    for (int k = 0; k < n; ++k) {
      SKELCAP_REQUIRE(ss >> f[k] && f[k] >= 0 && f[k] < num_vertices,
                      path.string() << ":" << line_no << ": vertex index missing or out of range");
    }
    if (face_extra == 3) {
      ConeFaceLabel l;
      SKELCAP_REQUIRE(ss >> l.camera >> l.contour >> l.edge,
                      path.string()
                          << ":" << line_no << ": the face labels camera/contour/edge are missing");
      mesh.face_labels.push_back(l);
    }
  }
  return mesh;
}

ViewerData BuildViewerData(const fs::path& track_dir, const ViewerDataOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path joints_path = track_dir / "joints3d.csv";
  const JointTable table = ReadTrackJoints(track_dir);
  const int F = static_cast<int>(table.rows.size());

  ViewerData out;
  ViewerDataSummary& s = out.summary;
  json& d = out.json;
  d["format"] = "skelcap-viewer-data";
  d["version"] = 1;
  d["title"] = fs::absolute(track_dir).lexically_normal().filename().string();
  if (d["title"].get<std::string>().empty())
    d["title"] = fs::absolute(track_dir).lexically_normal().parent_path().filename().string();
  d["length_scale_m"] = 1e-4;
  d["fps"] = options.fps;
  d["joint_names"] = json::array();
  for (const char* n : kJointNames) d["joint_names"].push_back(n);
  d["segments"] = json::array();
  d["segment_names"] = json::array();
  for (int i = 0; i < kNumModelSegments; ++i) {
    d["segments"].push_back(
        {static_cast<int>(kModelSegmentJoints[i][0]), static_cast<int>(kModelSegmentJoints[i][1])});
    d["segment_names"].push_back(kModelSegmentNames[i]);
  }

  std::map<int, int> index_of_frame;
  json frames = json::array(), has_pose = json::array(), joints = json::array();
  for (int i = 0; i < F; ++i) {
    const auto& row = table.rows[i];
    index_of_frame[row.frame] = i;
    frames.push_back(row.frame);
    has_pose.push_back(row.joints ? 1 : 0);
    if (row.joints) {
      AppendJoints(*row.joints, &joints);
      ++s.frames_with_pose;
    } else {
      AppendZeros(&joints);
    }
  }
  d["frames"] = std::move(frames);
  d["has_pose"] = std::move(has_pose);
  d["joints"] = std::move(joints);
  s.frames = F;

  // Statuses.
  std::vector<std::string> status(F), message(F);
  const fs::path poses_path = track_dir / "poses.jsonl";
  if (fs::is_regular_file(poses_path)) {
    for (auto& [frame, p] : ReadTrackStatuses(poses_path)) {
      const auto it = index_of_frame.find(frame);
      SKELCAP_REQUIRE(it != index_of_frame.end(), poses_path.string()
                                                      << ": frame " << frame << " is not in "
                                                      << joints_path.string());
      status[it->second] = p.status;
      message[it->second] = p.message;
    }
  } else {
    s.notes.push_back(
        "no poses.jsonl: frame statuses unknown (only frames without a pose are marked)");
  }
  d["status"] = status;
  d["message"] = message;

  // Report line.
  const fs::path report_path = track_dir / "report.json";
  if (fs::is_regular_file(report_path)) {
    std::ifstream in(report_path);
    try {
      const json r = json::parse(in);
      std::ostringstream o;
      o << "track: " << r.value("frames", 0) << " frames, " << r.value("frames_with_pose", 0)
        << " with a pose, " << r.value("lost_frames", 0) << " lost, "
        << r.value("reinitialized_frames", 0) << " re-initialized, "
        << r.value("hull_failed_frames", 0) << " hull failures";
      d["summary_line"] = o.str();
    } catch (const json::exception& e) {
      SKELCAP_THROW(report_path.string() << ": not JSON: " << e.what());
    }
  }

  // Capture: cameras and truth.
  d["cameras"] = json::array();
  d["truth"] = nullptr;
  d["error_mm"] = nullptr;
  if (!options.capture_dir.empty()) {
    CaptureOptions copts;
    copts.count_video_frames = false;  // only the calibration and gt are used
    const Capture capture = Capture::Open(options.capture_dir, copts);
    for (const Camera& c : capture.cameras()) d["cameras"].push_back(CameraJson(c));
    s.cameras = capture.num_cameras();
    if (capture.has_gt()) {
      std::map<int, const JointPositions*> truth_of;
      for (const auto& row : capture.GroundTruth().rows)
        if (row.joints) truth_of[row.frame] = &*row.joints;
      json has = json::array(), tj = json::array(), err = json::array();
      double sum = 0.0;
      int n = 0;
      for (int i = 0; i < F; ++i) {
        const auto it = truth_of.find(table.rows[i].frame);
        if (it == truth_of.end()) {
          has.push_back(0);
          AppendZeros(&tj);
          err.push_back(nullptr);
          continue;
        }
        has.push_back(1);
        AppendJoints(*it->second, &tj);
        ++s.truth_frames;
        if (table.rows[i].joints) {
          double e = 0.0;
          for (int j = 0; j < kNumJoints; ++j)
            e += ((*table.rows[i].joints)[j] - (*it->second)[j]).norm();
          e = 1000.0 * e / static_cast<double>(kNumJoints);
          err.push_back(std::round(e * 10.0) / 10.0);
          sum += e;
          ++n;
        } else {
          err.push_back(nullptr);
        }
      }
      if (s.truth_frames > 0) {
        d["truth"] = {{"has", std::move(has)}, {"joints", std::move(tj)}};
        d["error_mm"] = std::move(err);
        if (n > 0) s.mean_error_mm = sum / n;
      } else {
        s.notes.push_back("the capture's truth has none of the tracked frames");
      }
    }
  }

  // Hull meshes.
  d["hulls"] = nullptr;
  const fs::path hull_dir = track_dir / "hulls";
  if (options.include_hulls && fs::is_directory(hull_dir)) {
    std::vector<std::optional<std::pair<std::vector<Vec3>, std::vector<std::array<int, 3>>>>>
        meshes(F);
    std::vector<int64_t> sizes(F, 0);
    int present = 0;
    for (int i = 0; i < F; ++i) {
      const fs::path p = hull_dir / FrameFileName(table.rows[i].frame, "ply");
      if (!fs::is_regular_file(p)) continue;
      HullMesh m = ReadHullPly(p);
      auto tris = m.Triangles();
      sizes[i] = static_cast<int64_t>(tris.size());
      meshes[i].emplace(std::move(m.vertices), std::move(tris));
      ++present;
    }
    if (present > 0) {
      const int stride = StrideWithin(sizes, options.max_hull_triangles);
      s.hull_stride = stride;
      json hulls = json::array();
      for (int i = 0; i < F; ++i) {
        if (!meshes[i] || i % stride != 0) {
          hulls.push_back(nullptr);
          continue;
        }
        json v = json::array(), t = json::array();
        for (const Vec3& p : meshes[i]->first)
          for (int k = 0; k < 3; ++k) v.push_back(ToViewerUnits(p[k]));
        for (const auto& tri : meshes[i]->second)
          for (int k = 0; k < 3; ++k) t.push_back(tri[k]);
        hulls.push_back({{"v", std::move(v)}, {"t", std::move(t)}});
        ++s.hull_frames;
        s.hull_triangles += sizes[i];
      }
      d["hulls"] = std::move(hulls);
      if (stride > 1)
        s.notes.push_back("hull meshes of every " + std::to_string(stride) +
                          "th frame only (all frames together exceed the budget of " +
                          std::to_string(options.max_hull_triangles) + " triangles)");
    }
  }

  // Medial points.
  d["medial"] = nullptr;
  const fs::path medial_dir = track_dir / "medial";
  if (options.include_medial && fs::is_directory(medial_dir)) {
    std::vector<std::optional<std::vector<Vec3>>> points(F);
    std::vector<int64_t> sizes(F, 0);
    int present = 0;
    for (int i = 0; i < F; ++i) {
      const fs::path p = medial_dir / FrameFileName(table.rows[i].frame, "ply");
      if (!fs::is_regular_file(p)) continue;
      points[i] = ReadMedialPly(p).points;
      sizes[i] = static_cast<int64_t>(points[i]->size());
      ++present;
    }
    if (present > 0) {
      const int stride = StrideWithin(sizes, options.max_medial_points);
      s.medial_stride = stride;
      json medial = json::array();
      for (int i = 0; i < F; ++i) {
        if (!points[i] || i % stride != 0) {
          medial.push_back(nullptr);
          continue;
        }
        json v = json::array();
        for (const Vec3& p : *points[i])
          for (int k = 0; k < 3; ++k) v.push_back(ToViewerUnits(p[k]));
        medial.push_back(std::move(v));
        ++s.medial_frames;
        s.medial_points += sizes[i];
      }
      d["medial"] = std::move(medial);
      if (stride > 1)
        s.notes.push_back("medial points of every " + std::to_string(stride) +
                          "th frame only (all frames together exceed the budget of " +
                          std::to_string(options.max_medial_points) + " points)");
    }
  }

  d["notes"] = s.notes;
  s.built = true;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace skelcap
