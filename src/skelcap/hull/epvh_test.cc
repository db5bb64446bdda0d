// HullMethod::kEpvh against the face-by-face hull: the same mesh, vertex for
// vertex (bit for bit), face for face, label for label, so in particular the
// same cone-cone edges (edges whose two vertices share cone faces of two
// cameras) with the same end points.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <map>
#include <numeric>
#include <set>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"

namespace skelcap {
namespace {

using hull_test::GeneralCameras;

bool SameLabel(const ConeFaceLabel& x, const ConeFaceLabel& y) {
  return x.camera == y.camera && x.contour == y.contour && x.edge == y.edge;
}

// Mesh edges on the line of two cone faces of different cameras, as
// unordered vertex pairs.
std::set<std::pair<int, int>> ConeConeEdges(const HullMesh& m) {
  std::set<std::pair<int, int>> out;
  for (size_t f = 0; f < m.faces.size(); ++f)
    for (size_t k = 0; k < m.faces[f].size(); ++k) {
      const int u = m.faces[f][k], v = m.faces[f][(k + 1) % m.faces[f].size()];
      int cams = 0, first = -2;
      for (const ConeFaceLabel& g : m.vertex_generators[u])
        for (const ConeFaceLabel& h : m.vertex_generators[v])
          if (SameLabel(g, h) && g.contour >= 0 && g.camera != first) ++cams, first = g.camera;
      if (cams >= 2) out.insert(std::minmax(u, v));
    }
  return out;
}

using VKey = std::array<int, 9>;  // a vertex: its three generating cone faces
VKey KeyOf(const std::array<ConeFaceLabel, 3>& g) {
  return {g[0].camera, g[0].contour, g[0].edge, g[1].camera, g[1].contour,
          g[1].edge, g[2].camera, g[2].contour, g[2].edge};
}
// A face as the cycle of its vertex keys from the smallest, with its label.
using FKey = std::pair<std::vector<VKey>, std::array<int, 3>>;
FKey FaceKey(const HullMesh& m, size_t f) {
  std::vector<VKey> c;
  for (int v : m.faces[f]) c.push_back(KeyOf(m.vertex_generators[v]));
  std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  const ConeFaceLabel& l = m.face_labels[f];
  return {c, {l.camera, l.contour, l.edge}};
}
// Per face: does its connected part of the mesh hold a vertex on a viewing
// ray (two cone faces of one camera among its generators)?
std::vector<bool> PartHasViewingEdge(const HullMesh& m, int* parts_without) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& f : m.faces)
    for (int v : f) parent[root(v)] = root(f[0]);
  std::vector<char> ray(m.vertices.size(), 0);
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    const auto& g = m.vertex_generators[v];
    for (int x = 0; x < 3; ++x)
      for (int y = x + 1; y < 3; ++y)
        if (g[x].contour >= 0 && g[y].contour >= 0 && g[x].camera == g[y].camera) ray[root(v)] = 1;
  }
  std::set<int> without;
  std::vector<bool> out;
  for (const auto& f : m.faces) {
    out.push_back(ray[root(f[0])]);
    if (!ray[root(f[0])]) without.insert(root(f[0]));
  }
  *parts_without = static_cast<int>(without.size());
  return out;
}

// EPVH against the face-by-face hull. EPVH walks the edges from the viewing
// edges, so it gives the face-by-face mesh without its parts that hold no
// viewing edge (hull/epvh.h): those are checked to be exactly the
// difference (vertex keys, positions bit for bit, faces and labels), and when
// there is none the two meshes are checked identical array for array.
// Returns the number of such parts.
// `options`: both methods' other options.
int ExpectSameHull(const std::vector<Camera>& cams, const std::vector<Silhouette>& sils,
                   const std::string& what, size_t* num_cone_cone_edges = nullptr,
                   const HullOptions& options = HullOptions()) {
  SCOPED_TRACE(what);
  HullOptions fo = options, eo = options;
  fo.method = HullMethod::kFaceByFace;
  eo.method = HullMethod::kEpvh;
  const HullResult f = ComputeVisualHull(cams, sils, fo);
  const HullResult e = ComputeVisualHull(cams, sils, eo);
  if (getenv("HULL_VERBOSE")) printf("%s\n  %s\n  %s\n", what.c_str(), f.Report().c_str(), e.Report().c_str());
  EXPECT_EQ(e.method, HullMethod::kEpvh);
  const HullMesh& a = f.mesh;
  const HullMesh& b = e.mesh;
  int without = 0;
  const std::vector<bool> keep = PartHasViewingEdge(a, &without);
  if (without > 0) {
    if (getenv("HULL_VERBOSE")) printf("  %d part(s) without a viewing edge\n", without);
    EXPECT_TRUE(f.ok()) << f.Report();
    EXPECT_TRUE(e.ok()) << e.Report();
    EXPECT_EQ(e.num_parts, f.num_parts - without);
    std::map<VKey, Vec3> va, vb;
    std::set<FKey> fa, fb;
    for (size_t k = 0; k < a.faces.size(); ++k) {
      if (!keep[k]) continue;
      fa.insert(FaceKey(a, k));
      for (int v : a.faces[k]) va[KeyOf(a.vertex_generators[v])] = a.vertices[v];
    }
    for (size_t k = 0; k < b.faces.size(); ++k) {
      fb.insert(FaceKey(b, k));
      for (int v : b.faces[k]) vb[KeyOf(b.vertex_generators[v])] = b.vertices[v];
    }
    EXPECT_EQ(vb.size(), b.vertices.size());
    EXPECT_TRUE(va == vb) << "vertices (keys and positions) differ";  // bit for bit
    EXPECT_TRUE(fa == fb) << "faces differ";
    return without;
  }
  EXPECT_EQ(e.status, f.status) << f.Report() << "\n" << e.Report();
  EXPECT_EQ(e.num_parts, f.num_parts);
  EXPECT_EQ(b.vertices.size(), a.vertices.size());
  EXPECT_EQ(b.faces.size(), a.faces.size());
  if (a.vertices.size() != b.vertices.size() || a.faces.size() != b.faces.size()) return without;
  int wrong_vertices = 0, wrong_generators = 0, wrong_faces = 0, wrong_labels = 0;
  for (size_t v = 0; v < a.vertices.size(); ++v) {
    wrong_vertices += a.vertices[v] != b.vertices[v];  // bit for bit
    for (int k = 0; k < 3; ++k)
      wrong_generators += !SameLabel(a.vertex_generators[v][k], b.vertex_generators[v][k]);
  }
  for (size_t k = 0; k < a.faces.size(); ++k) {
    wrong_faces += a.faces[k] != b.faces[k];
    wrong_labels += !SameLabel(a.face_labels[k], b.face_labels[k]);
  }
  EXPECT_EQ(wrong_vertices, 0);
  EXPECT_EQ(wrong_generators, 0);
  EXPECT_EQ(wrong_faces, 0);
  EXPECT_EQ(wrong_labels, 0);
  const auto ca = ConeConeEdges(a), cb = ConeConeEdges(b);
  EXPECT_EQ(ca, cb);
  if (num_cone_cone_edges) *num_cone_cone_edges = ca.size();
  return without;
}

TEST(Epvh, CubeSeenByThreeToEightCamerasGivesTheFaceByFaceHull) {
  for (int n = 3; n <= 8; ++n) {
    const auto sc = hull_test::CubeScene(n);
    size_t cc = 0;
    EXPECT_EQ(ExpectSameHull(sc.cameras, sc.silhouettes, "cube, " + std::to_string(n) + " cameras", &cc), 0);
    EXPECT_GT(cc, 0u);
  }
}

TEST(Epvh, SpheresAndOctahedraGiveTheFaceByFaceHull) {
  for (int n = 2; n <= 8; ++n) {
    const auto sphere = hull_test::SphereScene(n);
    EXPECT_EQ(ExpectSameHull(sphere.cameras, sphere.silhouettes, "sphere, " + std::to_string(n) + " cameras"), 0);
    const auto octa = hull_test::SphereScene(n, true);
    EXPECT_EQ(ExpectSameHull(octa.cameras, octa.silhouettes, "octahedron, " + std::to_string(n) + " cameras"), 0);
  }
}

TEST(Epvh, TunnelTwoPartsAndEmpty) {
  std::vector<Camera> cams;
  std::vector<Silhouette> sils;
  hull_test::TunnelScene(&cams, &sils);
  size_t cc = 0;
  EXPECT_EQ(ExpectSameHull(cams, sils, "tunnel", &cc), 0);
  EXPECT_GT(cc, 0u);
  const auto two = hull_test::TwoSpheresScene();
  EXPECT_EQ(ExpectSameHull(two.cameras, two.silhouettes, "two spheres"), 0);
  const auto c3 = GeneralCameras(3, Vec3(0, 0, 1), 3.0, 5);
  std::vector<Silhouette> apart;
  apart.push_back(hull_test::SphereSilhouette(c3[0], Vec3(0.8, 0, 1), 0.2, 16));
  apart.push_back(hull_test::SphereSilhouette(c3[1], Vec3(-0.8, 0.5, 1), 0.2, 16));
  apart.push_back(hull_test::SphereSilhouette(c3[2], Vec3(0, -0.9, 1.5), 0.2, 16));
  EXPECT_EQ(ExpectSameHull(c3, apart, "apart (empty)"), 0);
  HullOptions eo;
  eo.method = HullMethod::kEpvh;
  EXPECT_EQ(ComputeVisualHull(c3, apart, eo).status, HullStatus::kEmpty);
}

// A user box that cuts the body: viewing rays of one camera end on
// different box planes from one contour vertex to the next (EPVH clips each
// ray by the two shared planes that ended the camera's previous ray when
// every other one holds both ends strictly inside, else by all of them;
// viewing_edges.cc), and faces lie on the box.
TEST(Epvh, AUserBoxThatCutsTheBodyGivesTheFaceByFaceHull) {
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  const auto sc = walk.Frame(0, 0.7);
  const HullResult whole = ComputeVisualHull(sc.cameras, sc.silhouettes, HullOptions());
  ASSERT_TRUE(whole.ok()) << whole.Report();
  Vec3 lo = whole.mesh.vertices[0], hi = lo;
  for (const Vec3& v : whole.mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const Vec3 size = hi - lo;
  // Boxes cutting one, two, three or six sides (fractions of the body's
  // bounding box).
  const std::array<std::pair<Vec3, Vec3>, 4> cuts = {{
      {Vec3(-1, -1, -1), Vec3(2, 2, 0.5)},
      {Vec3(0.3, -1, -1), Vec3(2, 0.6, 2)},
      {Vec3(-1, 0.2, 0.25), Vec3(0.7, 2, 0.8)},
      {Vec3(0.1, 0.15, 0.1), Vec3(0.9, 0.85, 0.9)},
  }};
  for (size_t k = 0; k < cuts.size(); ++k) {
    HullOptions o;
    o.bounding_box.min = lo + cuts[k].first.cwiseProduct(size);
    o.bounding_box.max = lo + cuts[k].second.cwiseProduct(size);
    const HullResult cut = ComputeVisualHull(sc.cameras, sc.silhouettes, o);
    int on_box = 0;
    for (const ConeFaceLabel& l : cut.mesh.face_labels) on_box += l.camera < 0 && l.edge >= 0;
    EXPECT_GT(on_box, 0) << "box " << k << " does not cut the hull";
    EXPECT_EQ(ExpectSameHull(sc.cameras, sc.silhouettes, "walk frame 0, box " + std::to_string(k),
                             nullptr, o),
              0);
  }
}

TEST(Epvh, StandardWalkFramesGiveTheFaceByFaceHullWithoutItsPartsWithoutViewingEdges) {
  // HULL_EPVH_STEP=1 runs all 414 frames. Frames 0, 92, 184, 276, 368:
  // 92 and 368 have one such part each (a tetrahedron of four triple
  // points, about 1 mm across), the others none.
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  const int step = getenv("HULL_EPVH_STEP") ? atoi(getenv("HULL_EPVH_STEP")) : 92;
  const double tol = getenv("HULL_EPVH_TOL") ? atof(getenv("HULL_EPVH_TOL")) : 0.7;
  int frames = 0, with_missing = 0, missing = 0;
  for (int frame = 0; frame < walk.NumFrames(); frame += step) {
    const auto sc = walk.Frame(frame, tol);
    const int m = ExpectSameHull(sc.cameras, sc.silhouettes, "walk frame " + std::to_string(frame));
    ++frames, with_missing += m > 0, missing += m;
  }
  printf("%d frames, %d with parts without viewing edges (%d parts)\n", frames, with_missing, missing);
  if (step == 92 && tol == 0.7) {
    EXPECT_EQ(missing, 2);
  }
}

}  // namespace
}  // namespace skelcap
