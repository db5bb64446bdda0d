// Hull parts too small to hold a kept Voronoi centre, and the mesh without
// them (MedialOptions::drop_small_parts).
//
// A part is a connected component of a closed hull mesh (faces joined by
// shared vertices). A part is *small* for a radius r when some ball of
// radius r holds all its vertices and its signed volume is positive (an
// outer shell, not the wall of a cavity).
//
// Claim: when every vertex of a small part P is a surface point of the
// triangulation, no Voronoi centre C with radius rho(C) > r lies inside P,
// so P gives the medial stage no point of its own.
// Proof: C is the centre of an empty Delaunay ball (no surface point is
// nearer to C than rho(C)). Let (o, R) be a ball holding P's vertices v_i,
// R <= r. A point C inside P lies in their convex hull, C = sum l_i v_i
// with l_i >= 0, sum l_i = 1, and
//   sum l_i |C - v_i|^2 = sum l_i |v_i - o|^2 - |C - o|^2 <= R^2,
// so some vertex is within R <= r of C: rho(C) <= r.
// A thinning that drops a vertex keeps a point within its separation d of
// it, which weakens the bound to R + d (MedialAxisExtractor asks for
// R <= min_radius_m - min_separation_m). Nothing in the argument depends on
// the resampling spacing: the Delaunay ball of a centre inside a thin but
// wide part can poke out of it between face samples (a 3 cm grid leaves
// empty discs of radius up to 2.1 cm), which is why the test is on the
// part's vertices' enclosing ball, not on its thickness (a part thinner
// than 2r holds no ball of radius r, but can hold Voronoi centres of that
// radius).
//
// The ball tried: the bounding box's centre with the farthest vertex's
// distance; when that is above r and the box's longest side is at most 2r
// (else no ball of radius r holds the part), up to 64 Badoiu-Clarkson steps
// towards the smallest enclosing ball, each centre with its own farthest
// distance. Any centre gives a valid enclosing ball, so the test is
// conservative whatever the iteration reaches; distances are compared
// with a relative margin of 1e-12 against rounding.
#pragma once

#include <vector>

#include "skelcap/hull/hull_mesh.h"

namespace skelcap {

struct SmallPartsSummary {
  int parts = 0;        // connected components of the mesh (faces by shared vertices)
  int small_parts = 0;  // of which small (left out of *out)
  int small_vertices = 0;
  int small_faces = 0;
  // The largest enclosing-ball radius found among the small parts (metres).
  double largest_small_radius_m = 0.0;
};

// Reusable: keeps its buffers between calls (no allocation once warm, as
// long as *out is reused too).
class SmallPartFilter {
 public:
  // Finds the parts of `mesh` (faces must index valid vertices; a vertex in
  // no face is in no part and is kept) and the small ones for
  // radius_m (< 0: none is small). When at least one is small, *out is
  // replaced by the mesh without them: the other vertices and faces in their
  // order (faces re-indexed), their face_labels and vertex_generators when
  // the mesh has them; otherwise *out is not touched.
  SmallPartsSummary Filter(const HullMesh& mesh, double radius_m, HullMesh* out);

 private:
  std::vector<int> parent_;      // union-find over vertices
  std::vector<int> part_of_;     // root -> part index, then vertex -> part
  std::vector<int> part_first_;  // CSR: the vertices of each part
  std::vector<int> part_vertices_;
  std::vector<double> part_volume_;
  std::vector<char> part_small_;
  std::vector<int> new_index_;  // vertex -> index in *out, -1 if dropped
  std::vector<Vec3> scratch_;
};

}  // namespace skelcap
