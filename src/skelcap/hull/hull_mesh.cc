#include "skelcap/hull/hull_mesh.h"

#include <algorithm>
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

Vec3 NewellVector(const std::vector<Vec3>& vertices, const std::vector<int>& face) {
  Vec3 n = Vec3::Zero();
  for (size_t k = 0; k < face.size(); ++k)
    n += vertices[face[k]].cross(vertices[face[(k + 1) % face.size()]]);
  return n;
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

namespace {

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Ear clipping of one simple planar polygon, in the plane's 2D projection
// (drop the dominant axis of its normal). O(n^2); hull faces are small.
void EarClip(const std::vector<Vec3>& vertices, const std::vector<int>& f,
             std::vector<std::array<int, 3>>* tris) {
  const Vec3 n = NewellVector(vertices, f);
  int drop = 0;
  n.cwiseAbs().maxCoeff(&drop);
  const int ax = (drop + 1) % 3, ay = (drop + 2) % 3;
  const double sign = n[drop] >= 0 ? 1.0 : -1.0;
  std::vector<Eigen::Vector2d> p(f.size());
  for (size_t k = 0; k < f.size(); ++k)
    p[k] = Eigen::Vector2d(vertices[f[k]][ax], sign * vertices[f[k]][ay]);
  std::vector<int> idx(f.size());
  for (size_t k = 0; k < f.size(); ++k) idx[k] = static_cast<int>(k);
  size_t guard = 0;
  while (idx.size() > 3 && guard++ < 4 * f.size() * f.size()) {
    bool clipped = false;
    const size_t m = idx.size();
    for (size_t k = 0; k < m; ++k) {
      const int a = idx[(k + m - 1) % m], b = idx[k], c = idx[(k + 1) % m];
      if (Cross2(p[b] - p[a], p[c] - p[b]) <= 0) continue;  // reflex or flat
      bool empty = true;
      for (size_t j = 0; j < m && empty; ++j) {
        const int q = idx[j];
        if (q == a || q == b || q == c) continue;
        empty = !(Cross2(p[b] - p[a], p[q] - p[a]) >= 0 && Cross2(p[c] - p[b], p[q] - p[b]) >= 0 &&
                  Cross2(p[a] - p[c], p[q] - p[c]) >= 0);
      }
      if (!empty) continue;
      tris->push_back({f[a], f[b], f[c]});
      idx.erase(idx.begin() + static_cast<long>(k));
      clipped = true;
      break;
    }
    if (!clipped) break;
  }
  // Whatever is left (degenerate rounding cases) is fanned.
  for (size_t k = 1; k + 1 < idx.size(); ++k) tris->push_back({f[idx[0]], f[idx[k]], f[idx[k + 1]]});
}

}  // namespace

std::vector<std::array<int, 3>> HullMesh::Triangles() const {
  std::vector<std::array<int, 3>> tris;
  size_t n = 0;
  for (const auto& f : faces) n += f.size() >= 3 ? f.size() - 2 : 0;
  tris.reserve(n);
  std::vector<int> g;
  for (const auto& f0 : faces) {
    if (f0.size() < 3) continue;
    // Vertices that coincide with the previous one (distinct hull vertices
    // of nearly coincident planes, ~1e-15 m apart) only add zero-area
    // triangles and confuse the convexity and ear tests: skip them.
    double extent = 0;
    for (int v : f0) extent = std::max(extent, (vertices[v] - vertices[f0[0]]).norm());
    const double eps = 1e-9 * extent;
    g.clear();
    for (int v : f0)
      if (g.empty() || (vertices[v] - vertices[g.back()]).norm() > eps) g.push_back(v);
    while (g.size() > 1 && (vertices[g.back()] - vertices[g.front()]).norm() <= eps) g.pop_back();
    // Collinear vertices, straight through or turning back (zero-width
    // spikes of sliver faces), do not change the face's area: drop them too.
    for (bool changed = true; changed && g.size() >= 3;) {
      changed = false;
      for (size_t k = 0; k < g.size() && g.size() >= 3; ++k) {
        const Vec3& a = vertices[g[(k + g.size() - 1) % g.size()]];
        const Vec3& b = vertices[g[k]];
        const Vec3& c = vertices[g[(k + 1) % g.size()]];
        const Vec3 u = b - a, w = c - b;
        if (u.cross(w).norm() <= 1e-9 * u.norm() * w.norm() || w.norm() <= eps) {
          g.erase(g.begin() + static_cast<long>(k));
          changed = true;
          break;
        }
      }
    }
    if (g.size() < 3) continue;
    const std::vector<int>& f = g;
    // Convex faces (the common case) are fanned; others are ear-clipped.
    const Vec3 nrm = NewellVector(vertices, f);
    bool convex = true;
    for (size_t k = 0; k < f.size() && convex; ++k) {
      const Vec3& a = vertices[f[k]];
      const Vec3& b = vertices[f[(k + 1) % f.size()]];
      const Vec3& c = vertices[f[(k + 2) % f.size()]];
      const Vec3 t = (b - a).cross(c - b);
      convex = t.dot(nrm) >= -1e-9 * t.norm() * nrm.norm();
    }
    if (convex) {
      for (size_t k = 1; k + 1 < f.size(); ++k) tris.push_back({f[0], f[k], f[k + 1]});
    } else {
      EarClip(vertices, f, &tris);
    }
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
