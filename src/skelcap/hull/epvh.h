// The exact polyhedral visual hull by EPVH (Franco and Boyer 2003, 2009;
// paper §3), internal to hull/: ComputeVisualHull runs it when
// HullOptions::method is HullMethod::kEpvh.
//
// The cones, planes, box, bins and every predicate are those of the
// face-by-face builder (cone_set.h, plane_predicates.h), so both methods take
// the same exact decisions and give the same mesh:
//  1. Viewing edges (viewing_edges.h): for every contour vertex, the parts of
//     its viewing ray inside every other cone.
//  2. Cone-cone edges, walked: a hull vertex is the meeting point of three
//     planes {x, y, z} (simulation of simplicity makes every vertex simple),
//     and the hull has exactly one edge on each of the lines x∩y, x∩z, y∩z
//     at it, leaving towards the side of the third plane that the faces
//     keep (the wedge side of a neighbouring face of the same contour:
//     inside it at a convex contour vertex, outside at a reflex one; any
//     other plane: its inside). From each viewing-edge end the two other
//     lines are walked: along the line x∩y from the vertex, the edge ends at
//     the nearest of (a) the line's interval end (the far wedge sides of x
//     and y, the box and near planes) and (b) the first crossing of another
//     camera's cone face (a triple point). Those crossings are found per
//     camera in its image: the projected segment is traversed through a 2D
//     grid of the camera's contour edges (cells in order along the segment,
//     the segment shortened at every crossing found), with a 1e-6 px
//     pre-test, then the exact tests (the vertex strictly between the two
//     ends, inside the crossed face's wedge). A walked edge lies inside
//     every cone by construction: no inside test is asked; the nearest
//     crossing must leave its cone (else kFailed). Every new vertex starts
//     its two other lines; a visited set (vertex, line) walks each edge once.
//  3. Faces: every edge is handed to its two planes, oriented as the
//     face-by-face builder orients its segments, and the mesh is assembled
//     by the same code (AssembleHull), which depends only on the set of edges.
// Limitation: a connected part of the hull without any viewing edge (every
// vertex a triple point or on the box) is not reached by the walk. None
// occurs on the synthetic test scenes, but the 0.7 px walk has 207 such parts
// on 147 of its 414 frames (convex, 0.02-39 mm across, up to 85 mm from the
// rest of the hull): there the EPVH mesh is the face-by-face mesh without
// them, which is why kFaceByFace stays HullOptions' default (docs/results/hull.md,
// sessions 8 and 9). Every such part measured (session 13: the walk, the
// kick, the real capture) is too small to hold a kept medial centre, so
// `skelcap track` uses kEpvh with MedialOptions::drop_small_parts, which
// gives it face by face's medial points.
#pragma once

#include <string>
#include <vector>

#include "skelcap/hull/cone_set.h"
#include "skelcap/hull/viewing_edges.h"

namespace skelcap::hull_internal {

// A hull edge on the line of planes a < b, from the vertex (a, b, x) to the
// vertex (a, b, y), x before y along u = na x nb.
struct LineEdge {
  int a, b, x, y;
};

// Stage 1 on a built ConeSet: the viewing edges. Fills res's counters; the
// public ViewingEdge records (labels, end points) only when make_records;
// each edge's planes appended to *planes when planes != nullptr. Returns
// false when a ray could not be decided (*problem says why).
bool ClipViewingRays(const ConeSet& cs, bool make_records, ViewingEdgesResult* res,
                     std::vector<LineEdge>* planes, std::string* problem);

// The whole hull by EPVH into *res (status, mesh, counters, timings), with
// the input already checked by ComputeVisualHull.
void ComputeEpvhHull(const std::vector<Camera>& cameras,
                     const std::vector<Silhouette>& silhouettes, const HullOptions& options,
                     HullResult* res);

}  // namespace skelcap::hull_internal
