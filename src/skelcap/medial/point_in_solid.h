// Point-in-solid tests for the medial-axis stage (paper §3, step 1: "we only
// consider centers lying inside the mesh").
//
// InsideTest is the interface the medial extractor calls, once per frame,
// with all candidate Voronoi centres in one batch (no virtual call per point).
// MeshInsideTest is the exact test for a closed mesh such as the HullMesh;
// callers with another description of the solid (an analytic shape, a union
// of primitives) implement the interface themselves.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

class InsideTest {
 public:
  virtual ~InsideTest() = default;
  // inside[i] = 1 when points[i] is inside the solid, else 0. Points exactly
  // on the boundary may go either way. inside.size() == points.size().
  // Must be safe to call concurrently (const).
  virtual void Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const = 0;
};

// Exact ray-parity test against a closed (watertight) oriented mesh, or a
// union of disjoint closed meshes.
//
// A ray is cast from the query point along the axis (x, y or z) in which the
// mesh's bounding box is thinnest; the point is inside when the ray crosses the
// surface an odd number of times. The fan triangles of the faces are binned in
// a uniform 2D grid over the other two axes, so a query visits only the
// triangles of one grid cell. Exactness: the query point is symbolically
// perturbed by (eps, eps^2) in the grid plane (simulation of simplicity), so a
// ray through an edge or a vertex is counted exactly once, and every sign is
// evaluated with CGAL's exact-predicates kernel (Epick orientation_2/_3, which
// are exact for double input). Rounding therefore cannot make the count
// inconsistent; only points within rounding distance of the surface itself can
// go either way. No assumption is made on face orientation.
//
// Cost: Build is O(#T + grid cells); a query visits the triangles whose
// projected bounding box overlaps its cell.
class MeshInsideTest : public InsideTest {
 public:
  MeshInsideTest() = default;
  // Same as default-constructing then Build(mesh).
  explicit MeshInsideTest(const HullMesh& mesh) { Build(mesh); }

  // (Re)builds the acceleration grid from mesh.faces (fan-triangulated) and
  // mesh.vertices. Keeps the capacity of its buffers, so rebuilding for a new
  // frame of similar size allocates nothing. The mesh is copied in the form
  // needed; it need not outlive this object. cells_per_triangle sets the grid
  // size (#cells ~ cells_per_triangle * #T), in [0.1, 16].
  void Build(const HullMesh& mesh, double cells_per_triangle = 1.0);

  // True when `point_in_world` is inside the mesh. False for an empty mesh.
  bool Contains(const Vec3& point_in_world) const;
  void Classify(std::span<const Vec3> points, std::span<uint8_t> inside) const override;

  // Reference implementation for tests: the same exact parity over every
  // triangle, without the grid (O(#T) per query).
  bool ContainsBruteForce(const Vec3& point_in_world) const;

  // Fan triangles kept (those seen edge-on from the ray axis are dropped).
  int num_triangles() const { return static_cast<int>(tris_.size()); }
  int ray_axis() const { return axis_; }  // 0 = x, 1 = y, 2 = z

 private:
  // One fan triangle in permuted coordinates (u, v, w), w = the ray axis; the
  // (u, v, w) frame is a cyclic permutation of (x, y, z), so orientations are
  // preserved.
  struct Tri {
    Vec3 a, b, c;
    double umin, umax, vmin, vmax, wmin;
    int orient_uv;  // sign of orient2d(a, b, c) in (u, v): +1 or -1
  };
  // A triangle's box in floats rounded outwards (umin <= the true minimum,
  // ...), so that a query outside it is outside the true box, and wmax: a
  // query above every vertex of the triangle (q.w > wmax) is above its plane,
  // so the ray (towards +w) misses it. 20 bytes (boxes_[i] for tris_[i]):
  // most triangles of a cell are rejected here without touching the
  // 120-byte triangle.
  struct TriBox {
    float umin, umax, vmin, vmax, wmax;
  };
  // Parity contribution of one triangle for the query point q (permuted):
  // the exact test (box reject, three perturbed edge tests, the plane side).
  static bool Crosses(const Tri& t, const Vec3& q);
  // The same for a q inside the triangle's (u, v) box and not above it
  // (q.w <= wmax): the edge tests, and the plane side only when q is not
  // strictly below every vertex (q.w < wmin: below the plane, crossed).
  static bool CrossesInBox(const Tri& t, const Vec3& q);
  Vec3 Permute(const Vec3& p) const;

  int axis_ = 2;
  std::vector<Tri> tris_;
  std::vector<TriBox> boxes_;
  // Uniform grid over (u, v): cell (i, j) holds tri indices
  // cell_tris_[cell_start_[k] .. cell_start_[k + 1]), k = j * nu_ + i.
  double u0_ = 0.0, v0_ = 0.0, inv_du_ = 0.0, inv_dv_ = 0.0;
  int nu_ = 0, nv_ = 0;
  std::vector<int> cell_start_;
  std::vector<int> cell_tris_;
  std::vector<int> cell_fill_;  // scratch for Build
};

}  // namespace skelcap
