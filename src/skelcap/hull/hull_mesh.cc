#include "skelcap/hull/hull_mesh.h"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <system_error>

#include "skelcap/core/error.h"

namespace skelcap {

double HullMesh::Volume() const {
  if (vertices.empty()) return 0.0;
  // Tetrahedra from a point near the mesh, not the origin: the mesh may be far
  // from the world origin and the cancellation would cost digits.
  Vec3 ref = Vec3::Zero();
  for (const Vec3& v : vertices) ref += v;
  ref /= static_cast<double>(vertices.size());
  double six_v = 0.0;
  for (const auto& f : faces) {
    if (f.size() < 3) continue;
    const Vec3 a = vertices[f[0]] - ref;
    for (size_t k = 1; k + 1 < f.size(); ++k) {
      const Vec3 b = vertices[f[k]] - ref;
      const Vec3 c = vertices[f[k + 1]] - ref;
      six_v += a.dot(b.cross(c));
    }
  }
  return six_v / 6.0;
}

double HullMesh::Area() const {
  double area = 0.0;
  for (const auto& f : faces) {
    if (f.size() < 3) continue;
    // Newell's vector: exact for planar polygons, fan-independent.
    Vec3 n = Vec3::Zero();
    const Vec3& o = vertices[f[0]];
    for (size_t k = 0; k < f.size(); ++k) {
      const Vec3 a = vertices[f[k]] - o;
      const Vec3 b = vertices[f[(k + 1) % f.size()]] - o;
      n += a.cross(b);
    }
    area += 0.5 * n.norm();
  }
  return area;
}

std::vector<std::array<int, 3>> HullMesh::Triangles() const {
  std::vector<std::array<int, 3>> tris;
  size_t n = 0;
  for (const auto& f : faces) n += f.size() >= 3 ? f.size() - 2 : 0;
  tris.reserve(n);
  for (const auto& f : faces) {
    for (size_t k = 1; k + 1 < f.size(); ++k) tris.push_back({f[0], f[k], f[k + 1]});
  }
  return tris;
}

namespace {

// Writes through a temporary file renamed over `path` at the end.
template <typename WriteBody>
void WriteAtomically(const std::filesystem::path& path, WriteBody&& body) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp);
    SKELCAP_REQUIRE(out.good(), path.string() << ": cannot open the file for writing");
    out << std::setprecision(17);
    body(out);
    out.flush();
    if (!out.good()) {
      out.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      SKELCAP_THROW(path.string() << ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    SKELCAP_THROW(path.string() << ": cannot rename the temporary file into place");
  }
}

}  // namespace

void WritePly(const std::filesystem::path& path, const HullMesh& mesh) {
  const bool labelled = mesh.face_labels.size() == mesh.faces.size();
  WriteAtomically(path, [&](std::ofstream& out) {
    out << "ply\nformat ascii 1.0\n";
    out << "comment skelcap visual hull (metres, world frame z up)\n";
    out << "element vertex " << mesh.vertices.size() << "\n";
    out << "property double x\nproperty double y\nproperty double z\n";
    out << "element face " << mesh.faces.size() << "\n";
    out << "property list uchar int vertex_indices\n";
    if (labelled) out << "property int camera\nproperty int contour\nproperty int edge\n";
    out << "end_header\n";
    for (const Vec3& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (size_t i = 0; i < mesh.faces.size(); ++i) {
      const auto& f = mesh.faces[i];
      SKELCAP_REQUIRE(f.size() < 256, path.string() << ": face " << i << " has " << f.size()
                                                    << " vertices; PLY uchar lists hold 255");
      out << f.size();
      for (int v : f) out << ' ' << v;
      if (labelled) {
        const ConeFaceLabel& l = mesh.face_labels[i];
        out << ' ' << l.camera << ' ' << l.contour << ' ' << l.edge;
      }
      out << '\n';
    }
  });
}

void WriteObj(const std::filesystem::path& path, const HullMesh& mesh) {
  WriteAtomically(path, [&](std::ofstream& out) {
    out << "# skelcap visual hull (metres, world frame z up)\n";
    for (const Vec3& v : mesh.vertices) out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (const auto& f : mesh.faces) {
      out << 'f';
      for (int v : f) out << ' ' << v + 1;
      out << '\n';
    }
  });
}

}  // namespace skelcap
