// Test scenes for the hull stage (header only; used by the hull tests and the
// benchmark, not by the library): cameras around a target, exact polygonal
// silhouettes of convex solids (cube, octahedron, polygonized sphere), the
// CapsuleWalker stick figure rendered and traced into silhouettes, and the
// checks every hull must pass (vertex on planes, projection IoU).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <Eigen/SVD>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skelcap/core/camera.h"
#include "skelcap/core/polygon.h"
#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"
#include "skelcap/silhouette/contour.h"
#include "skelcap/silhouette/silhouette_extractor.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/mesh_sequence.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/camera_rig.h"
#include "skelcap/synth/rasterizer.h"
#include "skelcap/synth/test_meshes.h"

namespace skelcap::hull_test {

// A pinhole camera at `centre` looking at `target` (world z up; image y down).
inline Camera LookAt(const Vec3& centre, const Vec3& target, int width = 780, int height = 580,
                     double f = 700.0, double roll = 0.0) {
  Camera cam;
  cam.name = "cam";
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = f;
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  const Vec3 z = (target - centre).normalized();
  Vec3 up = Vec3::UnitZ();
  if (std::abs(z.dot(up)) > 0.99) up = Vec3::UnitX();
  Vec3 x = z.cross(up).normalized();  // right
  Vec3 y = z.cross(x);                // down
  const Vec3 xr = std::cos(roll) * x + std::sin(roll) * y;
  const Vec3 yr = z.cross(xr);
  Mat3 r;
  r.row(0) = xr;
  r.row(1) = yr;
  r.row(2) = z;
  cam.cam_from_world = Rigid3(r, -r * centre);
  return cam;
}

// n cameras in general position on a sphere of `radius` around `target`
// (deterministic: seed), heights in [-0.6, 0.8] radius, random roll.
inline std::vector<Camera> GeneralCameras(int n, const Vec3& target, double radius,
                                          unsigned seed = 1, double f = 700.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * M_PI * (i + 0.35 * u(rng)) / n;
    const double el = -0.5 + 1.2 * u(rng);
    const Vec3 c = target + radius * Vec3(std::cos(az) * std::cos(el),
                                          std::sin(az) * std::cos(el), std::sin(el));
    cams.push_back(LookAt(c, target + 0.05 * radius * Vec3(u(rng) - 0.5, u(rng) - 0.5, 0), 780,
                          580, f, 0.4 * (u(rng) - 0.5)));
    cams.back().name = "cam" + std::to_string(i);
  }
  return cams;
}

// Convex hull (Andrew's monotone chain) with positive shoelace area.
inline std::vector<Vec2> ConvexHull2(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Vec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  if (SignedArea(h) < 0) std::reverse(h.begin(), h.end());
  return h;
}

// Silhouette of the convex hull of `points` (exact projection of a convex solid).
inline Silhouette ConvexSilhouette(const Camera& cam, const std::vector<Vec3>& points) {
  std::vector<Vec2> px;
  for (const Vec3& x : points) px.push_back(cam.ProjectIdeal(x));
  Silhouette s;
  s.contours.push_back({ConvexHull2(px), false});
  return s;
}

inline std::vector<Vec3> CubeVertices(const Vec3& centre, double half) {
  std::vector<Vec3> v;
  for (int i = 0; i < 8; ++i)
    v.push_back(centre + half * Vec3(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1));
  return v;
}
inline std::vector<Vec3> OctahedronVertices(const Vec3& centre, double r) {
  std::vector<Vec3> v;
  for (int a = 0; a < 3; ++a)
    for (int s = -1; s <= 1; s += 2) {
      Vec3 d = Vec3::Zero();
      d[a] = s * r;
      v.push_back(centre + d);
    }
  return v;
}

// The exact outline of a sphere in `cam`, polygonized with n vertices on it.
inline Silhouette SphereSilhouette(const Camera& cam, const Vec3& centre, double r, int n) {
  const Vec3 C = cam.Centre();
  const Vec3 w = (centre - C).normalized();
  const double dist = (centre - C).norm();
  const double sa = r / dist, ca = std::sqrt(1 - sa * sa);
  Vec3 u = w.cross(Vec3::UnitZ());
  if (u.norm() < 1e-6) u = w.cross(Vec3::UnitX());
  u.normalize();
  const Vec3 v = w.cross(u);
  std::vector<Vec2> px;
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * M_PI * k / n;
    const Vec3 d = ca * w + sa * (std::cos(phi) * u + std::sin(phi) * v);
    px.push_back(cam.ProjectIdeal(C + dist * d));
  }
  if (SignedArea(px) < 0) std::reverse(px.begin(), px.end());
  Silhouette s;
  s.contours.push_back({px, false});
  return s;
}

// The convex scenes of the hull tests (visual_hull_test, viewing_edges_test,
// epvh_test): exact polygon silhouettes seen by n general cameras (3 m away).
struct ConvexScene {
  std::vector<Camera> cameras;
  std::vector<Silhouette> silhouettes;
};
// A cube (centre (0.1, -0.2, 1.0), half side 0.4 m), cameras of seed 10 + n.
inline ConvexScene CubeScene(int n) {
  const Vec3 centre(0.1, -0.2, 1.0);
  ConvexScene sc;
  sc.cameras = GeneralCameras(n, centre, 3.0, 10 + n);
  for (const Camera& c : sc.cameras) sc.silhouettes.push_back(ConvexSilhouette(c, CubeVertices(centre, 0.4)));
  return sc;
}
// A sphere (centre (0, 0.1, 1.2), radius 0.5 m, outlines of 24 vertices)
// or an octahedron (same centre, radius 0.5 m), cameras of seed 100 + n.
inline ConvexScene SphereScene(int n, bool octahedron = false) {
  const Vec3 centre(0.0, 0.1, 1.2);
  ConvexScene sc;
  sc.cameras = GeneralCameras(n, centre, 3.0, 100 + n);
  for (const Camera& c : sc.cameras)
    sc.silhouettes.push_back(octahedron ? ConvexSilhouette(c, OctahedronVertices(centre, 0.5))
                                        : SphereSilhouette(c, centre, 0.5, 24));
  return sc;
}
// Two spheres (radius 0.25 m at (-0.6, 0, 1) and (0.6, 0.1, 1.1)) seen from
// 5 m above by four cameras, so that they never overlap in any view: the
// hull has two parts.
inline ConvexScene TwoSpheresScene() {
  const Vec3 a(-0.6, 0, 1), b(0.6, 0.1, 1.1);
  ConvexScene sc;
  for (int i = 0; i < 4; ++i) {
    const double az = 0.3 + i * M_PI / 2;
    sc.cameras.push_back(LookAt(Vec3(0.7 * std::cos(az), 0.7 * std::sin(az), 5.0), Vec3(0, 0, 1),
                                780, 580, 500));
  }
  for (const Camera& c : sc.cameras) {
    Silhouette s = SphereSilhouette(c, a, 0.25, 64);
    s.contours.push_back(SphereSilhouette(c, b, 0.25, 20).contours[0]);
    sc.silhouettes.push_back(s);
  }
  return sc;
}

// A square ring (a flat box 0.8 x 0.8 x 0.2 m around (0, 0, 1)) seen along
// its axis by camera 0, which also sees the square hole (0.3 m, its contour
// reversed, is_hole), and from the side by cameras 1 and 2: the hull is a box
// with a square tunnel (genus 1).
inline void TunnelScene(std::vector<Camera>* cams, std::vector<Silhouette>* sils) {
  const Vec3 centre(0, 0, 1);
  *cams = {LookAt(Vec3(0.01, 0.02, 4.0), centre), LookAt(Vec3(3.0, 0.2, 1.1), centre),
           LookAt(Vec3(-0.3, 3.0, 0.9), centre)};
  sils->clear();
  std::vector<Vec3> outer = CubeVertices(centre, 0.4);
  for (Vec3& v : outer) v.z() = centre.z() + (v.z() - centre.z()) * 0.25;
  for (const Camera& c : *cams) sils->push_back(ConvexSilhouette(c, outer));
  Silhouette hole = ConvexSilhouette((*cams)[0], CubeVertices(centre, 0.15));
  std::reverse(hole.contours[0].points.begin(), hole.contours[0].points.end());
  hole.contours[0].is_hole = true;
  (*sils)[0].contours.push_back(hole.contours[0]);
}

// Largest distance of a hull vertex to the planes of its three generating cone
// faces (metres); box and near-plane generators are skipped.
inline double MaxVertexPlaneDistance(const HullMesh& mesh, const std::vector<Camera>& cams,
                                     const std::vector<Silhouette>& sils) {
  double worst = 0;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (const ConeFaceLabel& l : mesh.vertex_generators[v]) {
      if (l.camera < 0 || l.contour < 0) continue;
      const auto& pts = sils[l.camera].contours[l.contour].points;
      const Vec3 dp = cams[l.camera].RayDirectionIdeal(pts[l.edge]);
      const Vec3 dq = cams[l.camera].RayDirectionIdeal(pts[(l.edge + 1) % pts.size()]);
      const Vec3 n = dp.cross(dq).normalized();
      worst = std::max(worst, std::abs(n.dot(mesh.vertices[v] - cams[l.camera].Centre())));
    }
  }
  return worst;
}

// Pixel-centre rasterization of the hull's projection and of the silhouette in
// `cam`; returns intersection over union.
inline double ProjectionIoU(const HullMesh& mesh, const Camera& cam, const Silhouette& sil) {
  cv::Mat1b a(cam.height, cam.width, uchar(0)), b(cam.height, cam.width, uchar(0));
  std::vector<Vec2> px(mesh.vertices.size());
  for (size_t i = 0; i < px.size(); ++i) px[i] = cam.ProjectIdeal(mesh.vertices[i]);
  for (const auto& t : mesh.Triangles())
    RasterizeTriangle(px[t[0]], px[t[1]], px[t[2]], cam.width, cam.height,
                      [&](int c, int r, double, double, double) { a(r, c) = 255; });
  // The silhouette by the exact even-odd rule at pixel centres, row by row.
  std::vector<double> xs;
  for (int r = 0; r < cam.height; ++r) {
    RowCrossings(sil, r, &xs);
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k])));
      const int c1 = std::min(cam.width - 1, static_cast<int>(std::floor(xs[k + 1])));
      for (int c = c0; c <= c1; ++c)
        if (c > xs[k] && c < xs[k + 1]) b(r, c) = 255;
    }
  }
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

// A synthetic human capture: the CapsuleWalker stick figure (synth) at
// `frame`, seen by the default 6-camera 780x580 ring, rendered to masks and
// traced into crack contours simplified by Douglas-Peucker at `tolerance_px`
// (the silhouette stage's default is 0.7 px).
struct HumanScene {
  std::vector<Camera> cameras;
  std::vector<Silhouette> silhouettes;
  int contour_vertices = 0;
};
inline HumanScene MakeHumanScene(int frame, double tolerance_px, int num_cameras = 6) {
  HumanScene sc;
  CapsuleWalkerOptions wo;
  wo.num_frames = std::max(frame + 1, 1);
  const CapsuleWalker walker(wo);
  std::vector<Vec3> verts;
  JointPositions joints;
  walker.Pose(frame, &verts, &joints);
  CameraRigOptions ro;
  ro.num_cameras = num_cameras;
  sc.cameras = MakeCameraRing(ro, CaptureVolume());
  RasterOptions rop;
  rop.z_buffer = false;
  for (const Camera& cam : sc.cameras) {
    RasterBuffers buf;
    buf.Reset(cam.width, cam.height, false);
    RasterizeMesh(cam, verts, walker.Triangles(), rop, &buf);
    std::vector<CrackContour> cracks;
    TraceCrackContours(buf.mask, &cracks);
    Silhouette sil;
    for (const CrackContour& c : cracks) {
      Contour ct = c.ToContour();
      if (tolerance_px > 0) ct.points = SimplifyClosedPolygon(ct.points, tolerance_px);
      sc.contour_vertices += static_cast<int>(ct.points.size());
      sil.contours.push_back(std::move(ct));
    }
    sc.silhouettes.push_back(std::move(sil));
  }
  return sc;
}

// The standard synthetic walk (what `skelcap synth` writes by default): the
// MakeHuman body moved by data/motions/cmu/104_22.bvh (414 frames), the
// default 6-camera 780x580 ring around the swept volume, exact masks
// (pixel centre inside the projected body) turned into silhouettes by the
// silhouette stage (crack contours, Douglas-Peucker at tolerance_px), as
// `skelcap hull` reads them from the capture's mask/ folder.
class WalkScenes {
 public:
  explicit WalkScenes(const std::filesystem::path& data_dir) {
    ActorOptions ao;
    ao.motion_bvh = data_dir / "motions" / "cmu" / "104_22.bvh";
    actor_ = std::make_unique<SyntheticActor>(ao, data_dir);
    const ActorSequence seq(actor_.get());
    cameras_ = MakeCameraRing(CameraRigOptions{}, SweptVolume(seq, SynthOptions{}.volume_margin_m));
  }
  int NumFrames() const { return actor_->NumFrames(); }
  const std::vector<Camera>& cameras() const { return cameras_; }
  // keep_contours_disjoint: SilhouetteOptions' (false = plain per-contour
  // Douglas-Peucker, whose polygons may cross or touch at >= 1 px).
  HumanScene Frame(int frame, double tolerance_px = 0.7, bool keep_contours_disjoint = true) const {
    HumanScene sc;
    sc.cameras = cameras_;
    std::vector<Vec3> verts;
    actor_->Pose(frame, &verts, nullptr);
    RasterOptions ro;
    ro.z_buffer = false;
    SilhouetteOptions so;
    so.simplify_tolerance_px = tolerance_px;
    so.keep_contours_disjoint = keep_contours_disjoint;
    for (const Camera& cam : cameras_) {
      RasterBuffers buf;
      buf.Reset(cam.width, cam.height, false);
      RasterizeMesh(cam, verts, actor_->Triangles(), ro, &buf);
      SilhouetteResult sr;
      SilhouetteFromMask(buf.mask, so, &sr);
      for (const Contour& c : sr.silhouette.contours)
        sc.contour_vertices += static_cast<int>(c.points.size());
      sc.silhouettes.push_back(std::move(sr.silhouette));
    }
    return sc;
  }

 private:
  std::unique_ptr<SyntheticActor> actor_;
  std::vector<Camera> cameras_;
};

// The Middlebury dino (data/dino, see its README): cameras from
// dinoSR_par.txt and silhouettes by the data set's recipe (threshold 0.19 --
// stored --, dilate 10, erode 7), traced as crack contours and simplified at
// `tolerance_px`. good_only: the 15 views of dinoSR_good_silhouette_images.txt.
inline HumanScene LoadDino(const std::filesystem::path& dir, bool good_only,
                           double tolerance_px = 0.7) {
  HumanScene sc;
  std::vector<std::string> good;
  {
    std::ifstream g(dir / "dinoSR_good_silhouette_images.txt");
    std::string line;
    while (std::getline(g, line))
      if (!line.empty()) good.push_back(line.substr(0, line.find_first_of(" \r")));
  }
  std::ifstream in(dir / "dinoSR_par.txt");
  int n = 0;
  in >> n;
  for (int i = 0; i < n; ++i) {
    std::string name;
    Mat3 K, R;
    Vec3 t;
    in >> name;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> K(r, c);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> R(r, c);
    in >> t.x() >> t.y() >> t.z();
    if (good_only && std::find(good.begin(), good.end(), name) == good.end()) continue;
    Camera cam;
    cam.name = name;
    cam.width = 640;
    cam.height = 480;
    cam.SetK(K);
    // The file's rotations are orthonormal to ~1e-6 only; project onto SO(3).
    Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
    cam.cam_from_world = Rigid3(R, t);
    const std::string stem = name.substr(0, name.size() - 4);
    cv::Mat m = cv::imread((dir / "masks" / (stem + "_t019.png")).string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) continue;
    cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(21, 21)));
    cv::erode(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(15, 15)));
    std::vector<CrackContour> cracks;
    TraceCrackContours(m, &cracks);
    Silhouette sil;
    for (const CrackContour& c : cracks) {
      Contour ct = c.ToContour();
      if (tolerance_px > 0) ct.points = SimplifyClosedPolygon(ct.points, tolerance_px);
      sc.contour_vertices += static_cast<int>(ct.points.size());
      sil.contours.push_back(std::move(ct));
    }
    sc.cameras.push_back(cam);
    sc.silhouettes.push_back(std::move(sil));
  }
  return sc;
}

// Flat-shaded picture of a mesh seen by `cam` (grey by the facing ratio,
// white background).
inline cv::Mat3b RenderFlat(const HullMesh& mesh, const Camera& cam) {
  RasterBuffers buf;
  buf.Reset(cam.width, cam.height, true);
  const auto tris = mesh.Triangles();
  RasterOptions ro;
  ro.near_m = 1e-4;
  RasterizeMesh(cam, mesh.vertices, tris, ro, &buf);
  cv::Mat3b img(cam.height, cam.width, cv::Vec3b(255, 255, 255));
  const Vec3 C = cam.Centre();
  for (int r = 0; r < cam.height; ++r)
    for (int c = 0; c < cam.width; ++c) {
      const int t = buf.triangle(r, c);
      if (t < 0) continue;
      const Vec3& a = mesh.vertices[tris[t][0]];
      const Vec3 nrm = (mesh.vertices[tris[t][1]] - a).cross(mesh.vertices[tris[t][2]] - a).normalized();
      const double shade = std::abs(nrm.dot((C - a).normalized()));
      const uchar g = static_cast<uchar>(40 + 200 * shade);
      img(r, c) = cv::Vec3b(g, static_cast<uchar>(g * 0.95), static_cast<uchar>(g * 0.85));
    }
  return img;
}

}  // namespace skelcap::hull_test
