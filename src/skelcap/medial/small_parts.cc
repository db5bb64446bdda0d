#include "skelcap/medial/small_parts.h"

#include <algorithm>
#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

int Find(std::vector<int>& parent, int v) {
  while (parent[v] != v) {
    parent[v] = parent[parent[v]];
    v = parent[v];
  }
  return v;
}

double FarthestSquared(const std::vector<Vec3>& pts, const Vec3& c, int* far) {
  double best = -1.0;
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    const double d2 = (pts[i] - c).squaredNorm();
    if (d2 > best) best = d2, *far = i;
  }
  return best;
}

// The radius of a ball holding every point of `pts` (non-empty): the
// bounding box's centre, then Badoiu-Clarkson steps while the radius is
// above r; returns early as soon as one ball is within r (the caller only
// asks "within r?"). +inf when the box's longest side is above 2r.
double EnclosingRadius(const std::vector<Vec3>& pts, double r) {
  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  // The smallest enclosing ball's radius is at least half the diameter,
  // hence at least half the box's longest side.
  if (0.5 * (hi - lo).maxCoeff() > r) return HUGE_VAL;
  Vec3 c = 0.5 * (lo + hi);
  int far = 0;
  double best = std::sqrt(FarthestSquared(pts, c, &far));
  for (int i = 1; i <= 64 && best > r; ++i) {
    c += (pts[far] - c) / (i + 1.0);
    best = std::min(best, std::sqrt(FarthestSquared(pts, c, &far)));
  }
  return best;
}

}  // namespace

SmallPartsSummary SmallPartFilter::Filter(const HullMesh& mesh, double radius_m, HullMesh* out) {
  SKELCAP_CHECK(out != nullptr && out != &mesh);
  SmallPartsSummary s;
  const int nv = static_cast<int>(mesh.vertices.size());
  parent_.resize(nv);
  for (int v = 0; v < nv; ++v) parent_[v] = v;
  for (const std::vector<int>& f : mesh.faces)
    for (size_t k = 1; k < f.size(); ++k) {
      const int a = Find(parent_, f[0]), b = Find(parent_, f[k]);
      if (a != b) parent_[std::max(a, b)] = std::min(a, b);
    }
  // Parts in the order of their first vertex; vertices in no face are in
  // none (part -1).
  part_of_.assign(nv, -1);
  std::vector<int>& used = new_index_;  // scratch: the vertex is in a face
  used.assign(nv, 0);
  for (const std::vector<int>& f : mesh.faces)
    for (int v : f) used[v] = 1;
  for (int v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    const int root = Find(parent_, v);
    if (part_of_[root] < 0) part_of_[root] = s.parts++;
    part_of_[v] = part_of_[root];
  }
  if (s.parts == 0) return s;
  // Vertices per part (CSR).
  part_first_.assign(s.parts + 1, 0);
  for (int v = 0; v < nv; ++v)
    if (part_of_[v] >= 0) ++part_first_[part_of_[v] + 1];
  for (int p = 0; p < s.parts; ++p) part_first_[p + 1] += part_first_[p];
  part_vertices_.resize(part_first_[s.parts]);
  {
    std::vector<int>& fill = new_index_;  // scratch again
    fill.assign(part_first_.begin(), part_first_.end() - 1);
    for (int v = 0; v < nv; ++v)
      if (part_of_[v] >= 0) part_vertices_[fill[part_of_[v]]++] = v;
  }
  // Signed volume per part: (1/3) sum over faces of p0 . (Newell area
  // vector), exact for planar faces, convex or not.
  part_volume_.assign(s.parts, 0.0);
  for (const std::vector<int>& f : mesh.faces) {
    if (f.size() < 3) continue;
    const Vec3 area = NewellVector(mesh.vertices, f);
    part_volume_[part_of_[f[0]]] += mesh.vertices[f[0]].dot(0.5 * area) / 3.0;
  }
  part_small_.assign(s.parts, 0);
  if (radius_m >= 0.0) {
    for (int p = 0; p < s.parts; ++p) {
      if (!(part_volume_[p] > 0.0)) continue;
      scratch_.clear();
      for (int k = part_first_[p]; k < part_first_[p + 1]; ++k)
        scratch_.push_back(mesh.vertices[part_vertices_[k]]);
      const double radius = EnclosingRadius(scratch_, radius_m);
      if (radius * (1.0 + 1e-12) > radius_m) continue;
      part_small_[p] = 1;
      ++s.small_parts;
      s.small_vertices += part_first_[p + 1] - part_first_[p];
      s.largest_small_radius_m = std::max(s.largest_small_radius_m, radius);
    }
  }
  if (s.small_parts == 0) return s;

  // The mesh without the small parts, in the original order.
  new_index_.assign(nv, -1);
  const bool has_generators = mesh.vertex_generators.size() == mesh.vertices.size();
  const bool has_labels = mesh.face_labels.size() == mesh.faces.size();
  out->vertices.clear();
  out->vertex_generators.clear();
  for (int v = 0; v < nv; ++v) {
    if (part_of_[v] >= 0 && part_small_[part_of_[v]]) continue;
    new_index_[v] = static_cast<int>(out->vertices.size());
    out->vertices.push_back(mesh.vertices[v]);
    if (has_generators) out->vertex_generators.push_back(mesh.vertex_generators[v]);
  }
  // Inner face vectors are reused (their capacity kept) across calls.
  size_t nf = 0;
  out->face_labels.clear();
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::vector<int>& face = mesh.faces[f];
    if (!face.empty() && part_small_[part_of_[face[0]]]) {
      ++s.small_faces;
      continue;
    }
    if (out->faces.size() <= nf) out->faces.emplace_back();
    std::vector<int>& g = out->faces[nf++];
    g.resize(face.size());
    for (size_t k = 0; k < face.size(); ++k) g[k] = new_index_[face[k]];
    if (has_labels) out->face_labels.push_back(mesh.face_labels[f]);
  }
  out->faces.resize(nf);
  return s;
}

}  // namespace skelcap
