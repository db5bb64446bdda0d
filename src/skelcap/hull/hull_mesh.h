// HullMesh: the exact polyhedral visual hull as a closed, oriented, 2-manifold
// polygonal mesh (paper §3, Fig. 3(a)). World coordinates, metres.
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include "skelcap/core/types.h"

namespace skelcap {

// The viewing-cone face a hull face lies on: camera index, contour index in
// that camera's Silhouette, and edge index e (edge from point e to e+1).
struct ConeFaceLabel {
  int camera = -1;
  int contour = -1;
  int edge = -1;
};

struct HullMesh {
  // #V points in world coordinates.
  std::vector<Vec3> vertices;
  // #F polygons, vertex indices counter-clockwise seen from outside (the
  // right-hand normal points out of the hull). Faces are planar and simple.
  std::vector<std::vector<int>> faces;
  // #F: the cone face each face lies on.
  std::vector<ConeFaceLabel> face_labels;
  // #V: the three cone faces whose planes meet at the vertex (a contour
  // vertex's viewing ray counts as its two adjacent cone faces).
  std::vector<std::array<ConeFaceLabel, 3>> vertex_generators;

  bool empty() const { return faces.empty(); }
  // Signed volume (m^3, > 0 for a correctly oriented closed mesh).
  double Volume() const;
  // Total face area (m^2).
  double Area() const;
  // Triangulation of every face (fan for convex faces, ear clipping for the
  // others): #T x 3 vertex indices, outward (counter-clockwise) orientation.
  std::vector<std::array<int, 3>> Triangles() const;
};

// Newell's vector of a planar polygon: sum over its edges of v_k x v_k+1 (world
// coordinates, no reference point), = twice the area times the unit normal,
// pointing out of the hull for a face of HullMesh. Exact in direction for any
// simple planar polygon, convex or not.
Vec3 NewellVector(const std::vector<Vec3>& vertices, const std::vector<int>& face);

// Writers; throw skelcap::Error naming the file when it cannot be written.
// Files are written to a temporary name and renamed, so a failed write leaves
// no half-written file.
void WritePly(const std::filesystem::path& path, const HullMesh& mesh);
void WriteObj(const std::filesystem::path& path, const HullMesh& mesh);

}  // namespace skelcap
