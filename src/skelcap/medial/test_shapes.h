// Closed analytic meshes and a capsule stick figure for the medial-axis tests
// and benchmark (header-only; not part of the library's API). Every mesh is a
// closed oriented HullMesh (faces counter-clockwise seen from outside) with
// planar faces; face_labels and vertex_generators are left empty.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "skelcap/core/geometry.h"
#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"

namespace skelcap::testing {

inline constexpr double kTestPi = 3.14159265358979323846;

// Closed polygonal cylinder of `radius` (vertex circumradius) around the z
// axis, z in [-height/2, height/2]: two n-gon caps and n side quads.
inline HullMesh MakeCylinderHull(double radius, double height, int segments) {
  HullMesh m;
  for (int ring = 0; ring < 2; ++ring) {
    const double z = ring == 0 ? -0.5 * height : 0.5 * height;
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * kTestPi * i / segments;
      m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
    }
  }
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.faces.push_back({i, j, segments + j, segments + i});
  }
  std::vector<int> bottom, top;
  for (int i = 0; i < segments; ++i) {
    bottom.push_back(segments - 1 - i);
    top.push_back(segments + i);
  }
  m.faces.push_back(bottom);
  m.faces.push_back(top);
  return m;
}

// UV sphere: two poles, `rings` - 1 latitude rings of `segments` vertices,
// triangles at the poles, planar trapezoids elsewhere. All vertices lie on
// the sphere of `radius` around `centre`.
inline HullMesh MakeUvSphereHull(double radius, int rings, int segments,
                                 const Vec3& centre = Vec3::Zero()) {
  HullMesh m;
  m.vertices.push_back(centre + Vec3(0, 0, -radius));  // south pole: 0
  for (int r = 1; r < rings; ++r) {
    const double lat = -0.5 * kTestPi + kTestPi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double lon = 2.0 * kTestPi * s / segments;
      m.vertices.push_back(centre + radius * Vec3(std::cos(lat) * std::cos(lon),
                                                  std::cos(lat) * std::sin(lon), std::sin(lat)));
    }
  }
  const int north = static_cast<int>(m.vertices.size());
  m.vertices.push_back(centre + Vec3(0, 0, radius));
  auto ring_vertex = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) {
    m.faces.push_back({0, ring_vertex(1, s + 1), ring_vertex(1, s)});
    for (int r = 1; r + 1 < rings; ++r)
      m.faces.push_back({ring_vertex(r, s), ring_vertex(r, s + 1), ring_vertex(r + 1, s + 1),
                         ring_vertex(r + 1, s)});
    m.faces.push_back({ring_vertex(rings - 1, s), ring_vertex(rings - 1, s + 1), north});
  }
  return m;
}

// Axis-aligned box [lo, hi] as 6 quads.
inline HullMesh MakeBoxHull(const Vec3& lo, const Vec3& hi) {
  HullMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
  m.faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  return m;
}

// A capsule (segment a-b, radius r) tessellated at about `spacing` metres:
// hemispherical caps and a cylinder of rings, planar quads, triangle fans at
// the two poles.
inline HullMesh MakeCapsuleHull(const Vec3& a, const Vec3& b, double r, double spacing) {
  const Vec3 axis = (b - a).normalized();
  const Vec3 helper = std::abs(axis.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 e1 = axis.cross(helper).normalized();
  const Vec3 e2 = axis.cross(e1);
  const double len = (b - a).norm();
  const int segments = std::max(6, static_cast<int>(std::ceil(2 * kTestPi * r / spacing)));
  const int cap_rings = std::max(2, static_cast<int>(std::ceil(0.5 * kTestPi * r / spacing)));
  const int body_rings = std::max(1, static_cast<int>(std::ceil(len / spacing)));
  // Profile: (axial offset from a, radial distance), from the pole below a to
  // the pole above b, excluding the poles.
  std::vector<std::array<double, 2>> profile;
  for (int k = 1; k <= cap_rings; ++k) {
    const double t = -0.5 * kTestPi + 0.5 * kTestPi * k / cap_rings;
    profile.push_back({r * std::sin(t), r * std::cos(t)});
  }
  for (int k = 1; k <= body_rings; ++k) profile.push_back({len * k / body_rings, r});
  for (int k = 1; k < cap_rings; ++k) {
    const double t = 0.5 * kTestPi * k / cap_rings;
    profile.push_back({len + r * std::sin(t), r * std::cos(t)});
  }
  HullMesh m;
  m.vertices.push_back(a - r * axis);
  for (const auto& pr : profile)
    for (int s = 0; s < segments; ++s) {
      const double ang = 2.0 * kTestPi * s / segments;
      m.vertices.push_back(a + pr[0] * axis + pr[1] * (std::cos(ang) * e1 + std::sin(ang) * e2));
    }
  const int top = static_cast<int>(m.vertices.size());
  m.vertices.push_back(b + r * axis);
  const int nr = static_cast<int>(profile.size());
  auto v = [&](int ring, int s) { return 1 + ring * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) {
    m.faces.push_back({0, v(0, s + 1), v(0, s)});
    for (int k = 0; k + 1 < nr; ++k)
      m.faces.push_back({v(k, s), v(k, s + 1), v(k + 1, s + 1), v(k + 1, s)});
    m.faces.push_back({v(nr - 1, s), v(nr - 1, s + 1), top});
  }
  return m;
}

// Appends `src` to `dst` (disjoint parts stay separate components).
inline void AppendHull(const HullMesh& src, HullMesh* dst) {
  const int offset = static_cast<int>(dst->vertices.size());
  dst->vertices.insert(dst->vertices.end(), src.vertices.begin(), src.vertices.end());
  for (auto f : src.faces) {
    for (int& i : f) i += offset;
    dst->faces.push_back(f);
  }
}

struct Capsule {
  std::string name;
  Vec3 a, b;
  double radius_m;
};

// A 1.75 m stick figure in a walking-like pose (left arm forward and bent,
// right leg back): 12 capsules on the 12 segments of the skeletal model, with
// radii close to a person's visual hull. Capsules overlap at the joints, so
// the solid is their union.
inline std::vector<Capsule> StickFigureCapsules() {
  const Vec3 pelvis(0, 0, 0.95), neck(0, 0, 1.45), head(0, 0.02, 1.62);
  const Vec3 ls(0.18, 0, 1.42), rs(-0.18, 0, 1.42), lh(0.1, 0, 0.92), rh(-0.1, 0, 0.92);
  const Vec3 le(0.24, 0.12, 1.17), lw(0.26, 0.36, 1.12), re(-0.26, -0.04, 1.15),
      rw(-0.30, -0.02, 0.90);
  const Vec3 lk(0.11, 0.12, 0.52), la(0.12, 0.05, 0.10), rk(-0.11, -0.10, 0.52),
      ra(-0.12, -0.30, 0.16);
  return {{"spine", pelvis, neck, 0.13},  {"shoulders", ls, rs, 0.06},
          {"hips", lh, rh, 0.09},         {"head", neck + Vec3(0, 0, 0.1), head, 0.1},
          {"l_upper_arm", ls, le, 0.055}, {"l_forearm", le, lw, 0.05},
          {"r_upper_arm", rs, re, 0.055}, {"r_forearm", re, rw, 0.05},
          {"l_thigh", lh, lk, 0.085},     {"l_shin", lk, la, 0.065},
          {"r_thigh", rh, rk, 0.085},     {"r_shin", rk, ra, 0.065}};
}

}  // namespace skelcap::testing
