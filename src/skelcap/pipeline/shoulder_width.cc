#include "skelcap/pipeline/shoulder_width.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "skelcap/core/error.h"

namespace skelcap {

void ShoulderWidthOptions::Check() const {
  SKELCAP_REQUIRE(low_fraction > 0.0 && low_fraction < 1.0,
                  "ShoulderWidthOptions.low_fraction must be in (0, 1), got " << low_fraction);
  SKELCAP_REQUIRE(high_fraction > 0.0 && high_fraction < 1.0 && high_fraction >= low_fraction,
                  "ShoulderWidthOptions.high_fraction must be in [low_fraction, 1), got " << high_fraction);
  SKELCAP_REQUIRE(planes >= 1, "ShoulderWidthOptions.planes must be >= 1, got " << planes);
  SKELCAP_REQUIRE(flesh_fraction >= 0.0 && flesh_fraction < 0.5,
                  "ShoulderWidthOptions.flesh_fraction must be in [0, 0.5), got " << flesh_fraction);
}

namespace {

int Find(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) {
    (*parent)[i] = (*parent)[(*parent)[i]];
    i = (*parent)[i];
  }
  return i;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

HullSection CutHull(const HullMesh& mesh, double z_m) {
  HullSection section;
  // Outline points: one per mesh edge crossing the plane, keyed by the edge.
  std::unordered_map<uint64_t, int> node_of_edge;
  std::vector<Vec3> nodes;
  std::vector<int> parent;
  std::vector<std::pair<int, int>> segments;
  struct Crossing {
    double along;
    int node;
  };
  std::vector<Crossing> crossings;
  for (const std::vector<int>& face : mesh.faces) {
    crossings.clear();
    const Vec3 n = NewellVector(mesh.vertices, face);
    const Vec3 line = n.cross(Vec3::UnitZ());
    for (size_t k = 0; k < face.size(); ++k) {
      const int i = face[k];
      const int j = face[(k + 1) % face.size()];
      const Vec3& a = mesh.vertices[i];
      const Vec3& b = mesh.vertices[j];
      if ((a.z() < z_m) == (b.z() < z_m)) continue;
      const uint64_t key = (static_cast<uint64_t>(std::min(i, j)) << 32) | static_cast<uint32_t>(std::max(i, j));
      auto [it, inserted] = node_of_edge.emplace(key, static_cast<int>(nodes.size()));
      if (inserted) {
        const double t = (z_m - a.z()) / (b.z() - a.z());
        nodes.push_back(a + t * (b - a));
        parent.push_back(it->second);
      }
      crossings.push_back({nodes[it->second].dot(line), it->second});
    }
    std::sort(crossings.begin(), crossings.end(),
              [](const Crossing& x, const Crossing& y) { return x.along < y.along; });
    for (size_t k = 0; k + 1 < crossings.size(); k += 2)
      segments.emplace_back(crossings[k].node, crossings[k + 1].node);
  }
  if (nodes.empty()) return section;
  for (const auto& [a, b] : segments) {
    const int ra = Find(&parent, a);
    const int rb = Find(&parent, b);
    if (ra != rb) parent[ra] = rb;
  }
  std::unordered_map<int, double> outline;
  for (size_t i = 0; i < nodes.size(); ++i) outline.emplace(Find(&parent, static_cast<int>(i)), 0.0);
  for (const auto& [a, b] : segments) {
    Vec3 d = nodes[a] - nodes[b];
    d.z() = 0.0;
    outline[Find(&parent, a)] += d.norm();
  }
  section.pieces = static_cast<int>(outline.size());
  int longest = -1;
  for (const auto& [root, length] : outline) {
    if (length > section.outline_m || longest < 0) {
      section.outline_m = length;
      longest = root;
    }
  }
  std::vector<int> piece;
  for (size_t i = 0; i < nodes.size(); ++i)
    if (Find(&parent, static_cast<int>(i)) == longest) piece.push_back(static_cast<int>(i));
  double best = -1.0;
  for (size_t p = 0; p < piece.size(); ++p) {
    for (size_t q = p + 1; q < piece.size(); ++q) {
      const double dx = nodes[piece[p]].x() - nodes[piece[q]].x();
      const double dy = nodes[piece[p]].y() - nodes[piece[q]].y();
      const double d2 = dx * dx + dy * dy;
      if (d2 > best) {
        best = d2;
        section.end_a = nodes[piece[p]];
        section.end_b = nodes[piece[q]];
      }
    }
  }
  section.breadth_m = best > 0.0 ? std::sqrt(best) : 0.0;
  return section;
}

ShoulderWidthResult MeasureShoulderWidth(const std::vector<HullMesh>& hulls, double height_m,
                                         const ShoulderWidthOptions& options) {
  options.Check();
  SKELCAP_REQUIRE(height_m > 0.0, "MeasureShoulderWidth: the height must be > 0, got " << height_m);
  ShoulderWidthResult result;
  for (const HullMesh& mesh : hulls) {
    if (mesh.empty()) continue;
    std::vector<double> breadths;
    for (int k = 0; k < options.planes; ++k) {
      const double f = options.planes == 1
                           ? options.low_fraction
                           : options.low_fraction + (options.high_fraction - options.low_fraction) * k /
                                                        (options.planes - 1);
      const HullSection s = CutHull(mesh, f * height_m);
      if (s.breadth_m > 0.0) breadths.push_back(s.breadth_m);
    }
    if (!breadths.empty()) result.breadth_m.push_back(Median(breadths));
  }
  std::ostringstream os;
  if (result.breadth_m.empty()) {
    os << "no hull of " << hulls.size() << " has a section at " << options.low_fraction << "-"
       << options.high_fraction << " of the height " << height_m << " m";
    result.message = os.str();
    return result;
  }
  result.ok = true;
  result.breadth = Median(result.breadth_m);
  result.bar_m = result.breadth - options.flesh_fraction * height_m;
  os.precision(3);
  os << "shoulders' breadth " << result.breadth << " m (median of " << result.breadth_m.size()
     << " hulls), bar " << result.bar_m << " m";
  result.message = os.str();
  return result;
}

}  // namespace skelcap
