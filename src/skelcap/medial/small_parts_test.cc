#include "skelcap/medial/small_parts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "skelcap/hull/hull_test_scenes.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/medial/point_in_solid.h"
#include "skelcap/medial/test_shapes.h"

namespace skelcap {
namespace {

// Appends `part` to `mesh` (its vertices after mesh's, faces re-indexed).
void Append(const HullMesh& part, HullMesh* mesh) {
  const int base = static_cast<int>(mesh->vertices.size());
  for (const Vec3& v : part.vertices) mesh->vertices.push_back(v);
  for (std::vector<int> f : part.faces) {
    for (int& v : f) v += base;
    mesh->faces.push_back(f);
  }
}

// The regular tetrahedron on alternate corners of a cube of side a centred
// at c: circumradius a sqrt(3) / 2, also its smallest enclosing ball.
HullMesh CubeTetrahedron(double a, const Vec3& c) {
  HullMesh m;
  const double h = 0.5 * a;
  m.vertices = {c + Vec3(h, h, h), c + Vec3(h, -h, -h), c + Vec3(-h, h, -h), c + Vec3(-h, -h, h)};
  // Outward (counter-clockwise seen from outside): checked by the volume.
  m.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  if (m.Volume() < 0)
    for (auto& f : m.faces) std::swap(f[1], f[2]);
  return m;
}

HullMesh Box(const Vec3& lo, const Vec3& hi) { return testing::MakeBoxHull(lo, hi); }

// Kept medial points inside the closed mesh `part` (a part of `mesh`).
int CentresInside(const MedialPoints& pts, const HullMesh& part) {
  MeshInsideTest inside;
  inside.Build(part);
  int n = 0;
  for (const Vec3& p : pts.points) n += inside.Contains(p) ? 1 : 0;
  return n;
}

TEST(SmallParts, ATinyPartIsLeftOutAndTheRestKeptInOrder) {
  // A tiny tetrahedron (1 mm) between the two halves of a body-sized mesh:
  // the output is the mesh without it, vertices and faces in their order.
  const HullMesh a = Box(Vec3(0, 0, 0), Vec3(0.3, 0.2, 0.5));
  const HullMesh tiny = CubeTetrahedron(0.001, Vec3(0.5, 0, 0.2));
  const HullMesh b = Box(Vec3(0.7, 0, 0), Vec3(0.9, 0.2, 0.4));
  HullMesh mesh, expected;
  Append(a, &mesh);
  Append(tiny, &mesh);
  Append(b, &mesh);
  Append(a, &expected);
  Append(b, &expected);
  mesh.face_labels.resize(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) mesh.face_labels[f].edge = static_cast<int>(f);
  mesh.vertex_generators.resize(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) mesh.vertex_generators[v][0].edge = static_cast<int>(v);

  SmallPartFilter filter;
  HullMesh out;
  const SmallPartsSummary s = filter.Filter(mesh, 0.02, &out);
  EXPECT_EQ(s.parts, 3);
  EXPECT_EQ(s.small_parts, 1);
  EXPECT_EQ(s.small_vertices, 4);
  EXPECT_EQ(s.small_faces, 4);
  EXPECT_NEAR(s.largest_small_radius_m, 0.001 * std::sqrt(3.0) / 2, 1e-12);
  EXPECT_EQ(out.vertices, expected.vertices);
  EXPECT_EQ(out.faces, expected.faces);
  ASSERT_EQ(out.face_labels.size(), out.faces.size());
  ASSERT_EQ(out.vertex_generators.size(), out.vertices.size());
  // The labels and generators that stay are the kept faces' and vertices'.
  EXPECT_EQ(out.face_labels[a.faces.size()].edge, static_cast<int>(a.faces.size() + 4));
  EXPECT_EQ(out.vertex_generators[a.vertices.size()][0].edge, static_cast<int>(a.vertices.size() + 4));

  // Nothing small: *out untouched.
  HullMesh untouched;
  untouched.vertices.push_back(Vec3(1, 2, 3));
  const SmallPartsSummary none = filter.Filter(expected, 0.02, &untouched);
  EXPECT_EQ(none.parts, 2);
  EXPECT_EQ(none.small_parts, 0);
  ASSERT_EQ(untouched.vertices.size(), 1u);
  // A negative radius: nothing is small.
  EXPECT_EQ(filter.Filter(mesh, -1.0, &out).small_parts, 0);
}

TEST(SmallParts, TheBallDecidesNotTheThickness) {
  SmallPartFilter filter;
  HullMesh out;
  const double r = 0.02;
  const HullMesh body = Box(Vec3(-0.3, -0.3, 0), Vec3(0.3, 0.3, 1.0));
  auto small_with = [&](const HullMesh& part) {
    HullMesh mesh = body;
    Append(part, &mesh);
    return filter.Filter(mesh, r, &out).small_parts;
  };
  // A regular tetrahedron just inside / just outside the radius (its
  // smallest enclosing ball is its circumsphere, found from the box centre).
  const double a_at_r = 2 * r / std::sqrt(3.0);
  EXPECT_EQ(small_with(CubeTetrahedron(0.999 * a_at_r, Vec3(1, 0, 0.5))), 1);
  EXPECT_EQ(small_with(CubeTetrahedron(1.001 * a_at_r, Vec3(1, 0, 0.5))), 0);
  // A sliver 1 mm thick and 5 cm wide is thinner than 2r, so it holds no
  // ball of radius r, but it is kept: Voronoi balls of radius r can be
  // centred in it (they poke out of it; AThinPartCanHoldCentresOfTheRadius).
  EXPECT_EQ(small_with(Box(Vec3(1, 0, 0.5), Vec3(1.05, 0.05, 0.501))), 0);
  // A flat 2.6 cm x 2.6 cm x 1 mm plate: its corners are 1.84 cm from its
  // centre.
  EXPECT_EQ(small_with(Box(Vec3(1, 0, 0.5), Vec3(1.026, 0.026, 0.501))), 1);
  // The box's longest side above 2r: not small, whatever its other sides.
  EXPECT_EQ(small_with(Box(Vec3(1, 0, 0.5), Vec3(1.0401, 0.001, 0.501))), 0);
  // A flat obtuse tetrahedron whose box centre is 2.014 cm from its farthest
  // vertex: the Badoiu-Clarkson steps find a ball within r (its smallest
  // one, 1.95 cm, is centred on the long edge's middle).
  {
    HullMesh t;
    const Vec3 o(1.0, 0, 0.5);
    t.vertices = {o, o + Vec3(0.039, 0, 0), o + Vec3(0.0195, 0.01, 0), o + Vec3(0.0195, 0, 0.001)};
    t.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    if (t.Volume() < 0)
      for (auto& f : t.faces) std::swap(f[1], f[2]);
    EXPECT_EQ(small_with(t), 1);
  }
  // A cavity's wall (a small shell turned inside out) is never dropped:
  // dropping it would fill the cavity.
  {
    HullMesh cavity = CubeTetrahedron(0.001, Vec3(0, 0, 0.5));
    for (auto& f : cavity.faces) std::swap(f[1], f[2]);
    EXPECT_EQ(small_with(cavity), 0);
  }
}

TEST(SmallParts, NoCentreOfTheRadiusIsInsideASmallPartAndALargerOneHoldsSome) {
  // Spheres sampled as the medial stage samples a hull, beside a body-sized
  // box: a sphere of radius 0.95 r is small and, kept in the mesh, holds no
  // kept centre (the claim); one of radius 1.3 r is not small and holds kept
  // centres (so no radius above r would be a safe test).
  const double r = 0.02;
  MedialOptions mo;
  mo.min_radius_m = r;
  MedialAxisExtractor extractor(mo);
  SmallPartFilter filter;
  HullMesh out;
  for (double f : {0.6, 0.8, 0.95, 1.3}) {
    const HullMesh sphere = testing::MakeUvSphereHull(f * r, 10, 16, Vec3(0.6, 0, 0.5));
    HullMesh mesh = Box(Vec3(-0.2, -0.15, 0), Vec3(0.2, 0.15, 1.0));
    Append(sphere, &mesh);
    const SmallPartsSummary s = filter.Filter(mesh, r, &out);
    MedialPoints pts;
    extractor.Extract(mesh, &pts);
    const int inside = CentresInside(pts, sphere);
    if (f < 1.0) {
      EXPECT_EQ(s.small_parts, 1) << f;
      EXPECT_EQ(inside, 0) << f;
    } else {
      EXPECT_EQ(s.small_parts, 0) << f;
      EXPECT_GT(inside, 0) << f;
    }
  }
}

TEST(SmallParts, AThinPartCanHoldCentresOfTheRadius) {
  // Why the test is not "thinner than 2r": a plate 1 mm thick holds no ball
  // of radius r, but Voronoi centres of radius > r lie inside it, their
  // balls poking out between its samples.
  const double r = 0.02;
  MedialOptions mo;
  mo.min_radius_m = r;
  MedialAxisExtractor extractor(mo);
  SmallPartFilter filter;
  HullMesh out;
  int total = 0;
  for (double side : {0.045, 0.06, 0.08, 0.1, 0.15}) {
    const HullMesh plate = Box(Vec3(0.6, 0, 0.5), Vec3(0.6 + side, side, 0.501));
    HullMesh mesh = Box(Vec3(-0.2, -0.15, 0), Vec3(0.2, 0.15, 1.0));
    Append(plate, &mesh);
    EXPECT_EQ(filter.Filter(mesh, r, &out).small_parts, 0) << side;
    MedialPoints pts;
    extractor.Extract(mesh, &pts);
    const int inside = CentresInside(pts, plate);
    std::printf("plate %.3f m: %d kept centres inside\n", side, inside);
    total += inside;
  }
  EXPECT_GT(total, 0);
}

TEST(SmallParts, TheExtractorGivesTheMeshWithoutItsSmallPartsTheSamePoints) {
  const HullMesh body = testing::MakeCylinderHull(0.08, 0.6, 24);
  HullMesh mesh = body;
  Append(CubeTetrahedron(0.004, Vec3(0.1, 0.0, 0.1)), &mesh);
  Append(CubeTetrahedron(0.01, Vec3(-0.09, 0.03, -0.2)), &mesh);
  MedialOptions mo;
  mo.drop_small_parts = true;
  MedialAxisExtractor with(mo);
  MedialPoints a, b;
  const MedialSummary sa = with.Extract(mesh, &a);
  const MedialSummary sb = with.Extract(body, &b);
  EXPECT_EQ(sa.small_parts.parts, 3);
  EXPECT_EQ(sa.small_parts.small_parts, 2);
  EXPECT_EQ(sb.small_parts.small_parts, 0);
  ASSERT_GT(b.size(), 0u);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.radius_m, b.radius_m);
  EXPECT_EQ(sa.num_surface_points, sb.num_surface_points);
  EXPECT_NE(sa.BriefReport().find("2 of 3 hull parts left out as small"), std::string::npos);
  // Off (the default), the parts are sampled: other surface points.
  MedialAxisExtractor without{MedialOptions{}};
  MedialPoints c;
  const MedialSummary sc = without.Extract(mesh, &c);
  EXPECT_EQ(sc.small_parts.parts, 0);  // not run
  EXPECT_EQ(sc.num_surface_points, sb.num_surface_points + 8);
  // Without the vertices as surface points the proof does not hold: none.
  mo.sampling.include_vertices = false;
  MedialAxisExtractor no_vertices(mo);
  EXPECT_EQ(no_vertices.Extract(mesh, &c).small_parts.small_parts, 0);
  // The thinning's separation shrinks the radius: the 1 cm tetrahedron
  // (radius 8.7 mm) is small at 2 cm - 1 cm, not at 2 cm - 1.2 cm.
  mo.sampling.include_vertices = true;
  mo.sampling.min_separation_m = 0.01;
  MedialAxisExtractor sep10(mo);
  EXPECT_EQ(sep10.Extract(mesh, &c).small_parts.small_parts, 2);
  mo.sampling.min_separation_m = 0.012;
  MedialAxisExtractor sep12(mo);
  EXPECT_EQ(sep12.Extract(mesh, &c).small_parts.small_parts, 1);
}

TEST(SmallParts, StandardWalkFramesGiveTheSameMedialPointsFromBothHullMethods) {
  // Frames 92 and 368 each have one hull part without viewing edges (a
  // tetrahedron ~1 mm across) that EPVH leaves out. MEDIAL_PARTS_STEP=1
  // runs all 414 frames and prints the frames whose points differ.
  static const hull_test::WalkScenes walk(SKELCAP_TEST_DATA_DIR);
  const char* env = std::getenv("MEDIAL_PARTS_STEP");
  const int step = env ? std::atoi(env) : 92;
  const int first = env ? 0 : 92;
  HullOptions fbf, epvh;
  epvh.method = HullMethod::kEpvh;
  MedialOptions on;
  on.drop_small_parts = true;
  MedialAxisExtractor with(on), without{MedialOptions{}};
  int frames = 0, differ_on = 0, differ_off = 0, dropped = 0;
  for (int frame = first; frame < walk.NumFrames(); frame += step) {
    const auto sc = walk.Frame(frame);
    const HullResult a = ComputeVisualHull(sc.cameras, sc.silhouettes, fbf);
    const HullResult b = ComputeVisualHull(sc.cameras, sc.silhouettes, epvh);
    ASSERT_TRUE(a.ok() && b.ok()) << frame;
    MedialPoints pa, pb;
    const MedialSummary sa = ExtractHullMedial(a, sc.cameras, sc.silhouettes, &with, &pa).summary;
    ExtractHullMedial(b, sc.cameras, sc.silhouettes, &with, &pb);
    const bool same = pa.points == pb.points && pa.radius_m == pb.radius_m &&
                      pa.bisector_angle_rad == pb.bisector_angle_rad;
    EXPECT_TRUE(same) << "walk frame " << frame;
    if (!same) std::printf("walk frame %d: the medial points differ\n", frame), ++differ_on;
    dropped += sa.small_parts.small_parts;
    ExtractHullMedial(a, sc.cameras, sc.silhouettes, &without, &pa);
    ExtractHullMedial(b, sc.cameras, sc.silhouettes, &without, &pb);
    differ_off += pa.points != pb.points;
    ++frames;
  }
  std::printf("%d frames: %d differ with drop_small_parts, %d without; %d small parts dropped\n",
              frames, differ_on, differ_off, dropped);
  if (!env) {
    // Without the option the two frames' points differ: the test can fail.
    EXPECT_EQ(differ_off, 2);
    EXPECT_GE(dropped, 2);
  }
}

}  // namespace
}  // namespace skelcap
