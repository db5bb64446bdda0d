#include "skelcap/synth/makehuman.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <queue>
#include <sstream>
#include <unordered_map>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// File (decimetres, y up) -> world (metres, z up).
Vec3 WorldFromFile(const Vec3& p) { return 0.1 * Vec3(p.x(), -p.z(), p.y()); }

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  SKELCAP_REQUIRE(in, path.string() << ": cannot open (MakeHuman asset)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json ReadJson(const std::filesystem::path& path) {
  try {
    return nlohmann::json::parse(ReadText(path));
  } catch (const nlohmann::json::exception& e) {
    SKELCAP_THROW(path.string() << ": invalid JSON: " << e.what());
  }
}

struct Obj {
  std::vector<Vec3> vertices;                // all groups, file units
  std::vector<std::vector<int>> body_faces;  // 0-based indices into vertices
};

Obj ReadObj(const std::filesystem::path& path, const std::string& group) {
  const std::string text = ReadText(path);
  Obj obj;
  std::string current;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      std::istringstream ls(line.substr(2));
      Vec3 p;
      SKELCAP_REQUIRE(ls >> p.x() >> p.y() >> p.z(), path.string()
                                                         << ":" << line_no << ": bad vertex line");
      obj.vertices.push_back(p);
    } else if (line[0] == 'g' && line[1] == ' ') {
      current = line.substr(2);
      while (!current.empty() && std::isspace(static_cast<unsigned char>(current.back())))
        current.pop_back();
    } else if (line[0] == 'f' && line[1] == ' ' && current == group) {
      std::istringstream ls(line.substr(2));
      std::string tok;
      std::vector<int> face;
      while (ls >> tok) {
        int idx = 0;
        const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), idx);
        SKELCAP_REQUIRE(ec == std::errc() && idx != 0,
                        path.string() << ":" << line_no << ": bad face index '" << tok << "'");
        // OBJ indices are 1-based; negative ones count back from the last vertex.
        idx = idx > 0 ? idx - 1 : static_cast<int>(obj.vertices.size()) + idx;
        face.push_back(idx);
      }
      SKELCAP_REQUIRE(face.size() >= 3,
                      path.string() << ":" << line_no << ": a face needs 3 or more vertices");
      obj.body_faces.push_back(std::move(face));
    }
  }
  for (const auto& f : obj.body_faces)
    for (int i : f)
      SKELCAP_REQUIRE(i >= 0 && i < static_cast<int>(obj.vertices.size()),
                      path.string() << ": face index " << i + 1 << " out of range");
  SKELCAP_REQUIRE(!obj.body_faces.empty(), path.string()
                                               << ": no faces in group '" << group << "'");
  return obj;
}

}  // namespace

int MakeHumanBody::FindBone(std::string_view name) const {
  for (size_t i = 0; i < bones.size(); ++i)
    if (bones[i].name == name) return static_cast<int>(i);
  return -1;
}

int MakeHumanBody::Bone(std::string_view name) const {
  const int b = FindBone(name);
  SKELCAP_REQUIRE(b >= 0, "MakeHuman rig: no bone '" << name << "'");
  return b;
}

bool MakeHumanBody::IsInSubtree(int b, int ancestor) const {
  for (; b >= 0; b = bones[b].parent)
    if (b == ancestor) return true;
  return false;
}

int DominantBone(const SkinWeights& w, int v) {
  int best = -1;
  double best_w = -1;
  for (int k = w.begin[v]; k < w.begin[v + 1]; ++k)
    if (w.weight[k] > best_w) {
      best_w = w.weight[k];
      best = w.bone[k];
    }
  return best;
}

Vec3 SubtreeVertexCentroid(const MakeHumanBody& body, int bone) {
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (int v = 0; v < static_cast<int>(body.rest_vertices.size()); ++v)
    if (body.IsInSubtree(DominantBone(body.weights, v), bone)) {
      sum += body.rest_vertices[v];
      ++n;
    }
  SKELCAP_REQUIRE(n > 0, "MakeHuman body: no vertex is dominated by bone '"
                             << body.bones[bone].name << "' or its descendants");
  return sum / n;
}

void StretchSegment(const Vec3& start, const Vec3& end, double factor,
                    const std::vector<int>& stretch_bones, const std::vector<int>& moved_roots,
                    MakeHumanBody* body) {
  SKELCAP_REQUIRE(factor > 0, "StretchSegment: factor must be > 0, is " << factor);
  const Vec3 d = end - start;
  SKELCAP_REQUIRE(d.norm() > 1e-12, "StretchSegment: the segment has zero length");
  const int nb = static_cast<int>(body->bones.size());
  // Affine map x -> a * x + t of every bone.
  std::vector<Mat3> a(nb, Mat3::Identity());
  std::vector<Vec3> t(nb, Vec3::Zero());
  const Vec3 u = d.normalized();
  const Mat3 s = Mat3::Identity() + (factor - 1) * u * u.transpose();
  for (int b : stretch_bones) {
    SKELCAP_REQUIRE(b >= 0 && b < nb, "StretchSegment: bone index " << b << " out of range");
    a[b] = s;
    t[b] = start - s * start;
  }
  for (int r : moved_roots) {
    SKELCAP_REQUIRE(r >= 0 && r < nb, "StretchSegment: bone index " << r << " out of range");
    for (int b = 0; b < nb; ++b)
      if (body->IsInSubtree(b, r)) t[b] += (factor - 1) * d;
  }
  for (int b = 0; b < nb; ++b) {
    body->bones[b].head = a[b] * body->bones[b].head + t[b];
    body->bones[b].tail = a[b] * body->bones[b].tail + t[b];
  }
  const SkinWeights& w = body->weights;
  for (int v = 0; v < static_cast<int>(body->rest_vertices.size()); ++v) {
    Mat3 m = Mat3::Zero();
    Vec3 o = Vec3::Zero();
    for (int k = w.begin[v]; k < w.begin[v + 1]; ++k) {
      m += w.weight[k] * a[w.bone[k]];
      o += w.weight[k] * t[w.bone[k]];
    }
    body->rest_vertices[v] = m * body->rest_vertices[v] + o;
  }
}

namespace {
MakeHumanBody LoadMakeHumanUnchecked(const std::filesystem::path& dir) {
  const auto obj_path = dir / "base.obj";
  const auto skel_path = dir / "default.mhskel";
  const auto weights_path = dir / "default_weights.mhw";
  const Obj obj = ReadObj(obj_path, "body");
  MakeHumanBody body;

  // Body vertices, compacted in file order.
  std::vector<int> compact(obj.vertices.size(), -1);
  for (const auto& f : obj.body_faces)
    for (int i : f) compact[i] = 0;
  for (size_t i = 0; i < obj.vertices.size(); ++i)
    if (compact[i] == 0) {
      compact[i] = static_cast<int>(body.rest_vertices.size());
      body.rest_vertices.push_back(WorldFromFile(obj.vertices[i]));
    }
  for (const auto& f : obj.body_faces)
    for (size_t k = 1; k + 1 < f.size(); ++k)
      body.triangles.push_back({compact[f[0]], compact[f[k]], compact[f[k + 1]]});

  // Rig: joints are means of vertex groups; bones sorted parents first.
  const nlohmann::json skel = ReadJson(skel_path);
  SKELCAP_REQUIRE(skel.contains("bones") && skel.contains("joints"),
                  skel_path.string() << ": missing 'bones' or 'joints'");
  auto joint_point = [&](const std::string& key) {
    SKELCAP_REQUIRE(skel.at("joints").contains(key),
                    skel_path.string() << ": joint '" << key << "' is not in 'joints'");
    const auto& list = skel.at("joints").at(key);
    SKELCAP_REQUIRE(list.is_array() && !list.empty(),
                    skel_path.string() << ": joint '" << key << "' has no vertices");
    Vec3 sum = Vec3::Zero();
    for (const auto& v : list) {
      const int i = v.get<int>();
      SKELCAP_REQUIRE(i >= 0 && i < static_cast<int>(obj.vertices.size()),
                      skel_path.string()
                          << ": joint '" << key << "': vertex " << i << " is not in base.obj");
      sum += obj.vertices[i];
    }
    return WorldFromFile(sum / static_cast<double>(list.size()));
  };
  std::map<std::string, std::vector<std::string>> children;
  std::string root_name;
  for (const auto& [name, b] : skel.at("bones").items()) {
    if (b.at("parent").is_null()) {
      SKELCAP_REQUIRE(root_name.empty(), skel_path.string() << ": two root bones");
      root_name = name;
    } else {
      children[b.at("parent").get<std::string>()].push_back(name);
    }
  }
  SKELCAP_REQUIRE(!root_name.empty(), skel_path.string() << ": no root bone");
  std::unordered_map<std::string, int> index;
  std::queue<std::pair<std::string, int>> todo;
  todo.push({root_name, -1});
  while (!todo.empty()) {
    const auto [name, parent] = todo.front();
    todo.pop();
    const auto& b = skel.at("bones").at(name);
    MakeHumanBone bone;
    bone.name = name;
    bone.parent = parent;
    bone.head = joint_point(b.at("head").get<std::string>());
    bone.tail = joint_point(b.at("tail").get<std::string>());
    index[name] = static_cast<int>(body.bones.size());
    body.bones.push_back(bone);
    for (const auto& c : children[name]) todo.push({c, index[name]});
  }
  SKELCAP_REQUIRE(body.bones.size() == skel.at("bones").size(),
                  skel_path.string() << ": some bones are not connected to the root");

  // Skin weights restricted to the body vertices, normalised per vertex.
  const nlohmann::json mhw = ReadJson(weights_path);
  SKELCAP_REQUIRE(mhw.contains("weights"), weights_path.string() << ": missing 'weights'");
  const int nv = static_cast<int>(body.rest_vertices.size());
  std::vector<std::vector<std::pair<int, double>>> per_vertex(nv);
  for (const auto& [bone_name, list] : mhw.at("weights").items()) {
    const auto it = index.find(bone_name);
    SKELCAP_REQUIRE(it != index.end(), weights_path.string() << ": weights of bone '" << bone_name
                                                             << "', which is not in the rig");
    for (const auto& pair : list) {
      const int v = pair.at(0).get<int>();
      const double w = pair.at(1).get<double>();
      SKELCAP_REQUIRE(v >= 0 && v < static_cast<int>(obj.vertices.size()),
                      weights_path.string()
                          << ": bone '" << bone_name << "': vertex " << v << " is not in base.obj");
      if (compact[v] >= 0 && w > 0) per_vertex[compact[v]].push_back({it->second, w});
    }
  }
  SkinWeights& sw = body.weights;
  sw.begin.assign(1, 0);
  for (int v = 0; v < nv; ++v) {
    double sum = 0;
    for (const auto& [b, w] : per_vertex[v]) sum += w;
    SKELCAP_REQUIRE(sum > 0, weights_path.string() << ": body vertex " << v << " has no weight");
    for (const auto& [b, w] : per_vertex[v]) {
      sw.bone.push_back(b);
      sw.weight.push_back(w / sum);
    }
    sw.begin.push_back(static_cast<int>(sw.bone.size()));
  }
  return body;
}
}  // namespace

MakeHumanBody LoadMakeHuman(const std::filesystem::path& dir) {
  try {
    return LoadMakeHumanUnchecked(dir);
  } catch (const nlohmann::json::exception& e) {
    // A value of the wrong type or a missing key deep in the rig or weights.
    SKELCAP_THROW(dir.string() << ": unexpected structure in default.mhskel or "
                                  "default_weights.mhw: "
                               << e.what());
  }
}

}  // namespace skelcap
