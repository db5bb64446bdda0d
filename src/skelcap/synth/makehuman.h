// The MakeHuman body (data/makehuman, CC0): base mesh hm08, default rig and
// skin weights, loaded into the skelcap world axes.
//
// Files (see data/makehuman/SOURCE.md):
//  - base.obj: 19158 vertices in decimetres, y up, facing +z, the body's left
//    at +x, and quads in named groups. Only the group "body" is kept (13380
//    vertices, 13378 quads -> 26756 triangles). The other groups are helper
//    geometry and are dropped: helper-tights, helper-skirt, helper-hair,
//    helper-l-eye, helper-r-eye, helper-genital, helper-upper-teeth,
//    helper-lower-teeth, helper-l/r-eyelashes-1/2, helper-tongue and the 125
//    joint-* cubes (whose vertices are still read: the rig's joints are
//    means of them).
//  - default.mhskel (JSON): 163 bones {head, tail, parent}; "joints" maps each
//    head/tail name to a list of base.obj vertex indices (mostly a joint cube)
//    whose mean is that point.
//  - default_weights.mhw (JSON): weights[bone] = [[vertex, weight], ...].
//
// After loading, everything is in the world axes: metres (x 0.1), z up
// (world = Rx(+90 deg) * file: file y -> world z, file z -> world -y), so the
// body faces -y and its left side is +x. The rest pose is MakeHuman's A-pose.
// It is not yet put on the floor (SyntheticActor does that).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "skelcap/core/types.h"

namespace skelcap {

struct MakeHumanBone {
  std::string name;
  int parent = -1;           // index into MakeHumanBody::bones, -1 for "root"
  Vec3 head = Vec3::Zero();  // rest head (the joint the bone rotates about), world axes, m
  Vec3 tail = Vec3::Zero();  // rest tail, world axes, m
};

// Sparse per-vertex skin weights in CSR form: the influences of vertex v are
// bone[begin[v] .. begin[v+1]) with weight[...]; each vertex's weights sum to 1.
struct SkinWeights {
  std::vector<int> begin;  // #V + 1
  std::vector<int> bone;
  std::vector<double> weight;
  int NumVertices() const { return begin.empty() ? 0 : static_cast<int>(begin.size()) - 1; }
};

struct MakeHumanBody {
  std::vector<Vec3> rest_vertices;            // #V body vertices, world axes, m
  std::vector<std::array<int, 3>> triangles;  // #T x 3 indices into rest_vertices
  std::vector<MakeHumanBone> bones;           // parents before children; bones[0] = root
  SkinWeights weights;                        // over rest_vertices and bones
  // Index of the bone called `name`, or -1.
  int FindBone(std::string_view name) const;
  // Index of the bone called `name`; throws skelcap::Error when absent.
  int Bone(std::string_view name) const;
  // True when bone `b` is `ancestor` or one of its descendants.
  bool IsInSubtree(int b, int ancestor) const;
};

// Loads base.obj (group "body"), default.mhskel and default_weights.mhw from
// `dir`. Throws skelcap::Error naming the file (and line or key) on bad input.
MakeHumanBody LoadMakeHuman(const std::filesystem::path& dir);

// Index of the bone with the largest weight at vertex v.
int DominantBone(const SkinWeights& weights, int v);

// Mean rest position of the body vertices whose dominant bone is `bone` or
// one of its descendants (e.g. the centre of the head for "head").
Vec3 SubtreeVertexCentroid(const MakeHumanBody& body, int bone);

// Changes the body's rest proportions: lengthens the segment start -> end by
// `factor` (> 0). Bones in `stretch_bones` are stretched along the unit
// direction u = (end - start) / |end - start| about `start`,
//   S(x) = start + (I + (factor - 1) u u^T) (x - start);
// every bone in the subtrees of `moved_roots` is translated by
// (factor - 1) (end - start); other bones stay. Bone heads and tails follow
// their bone's map; a vertex moves by the skin-weighted blend of its bones'
// maps, so the skin stays smooth across joints. Throws skelcap::Error when a
// bone index is out of range or the segment has zero length.
void StretchSegment(const Vec3& start, const Vec3& end, double factor,
                    const std::vector<int>& stretch_bones, const std::vector<int>& moved_roots,
                    MakeHumanBody* body);

}  // namespace skelcap
