// Linear blend skinning (LBS): each vertex moves by the weighted blend of its
// bones' rigid motions,  v' = sum_b w_vb * (R_b v + t_b).
#pragma once

#include <vector>

#include "skelcap/core/types.h"
#include "skelcap/synth/makehuman.h"

namespace skelcap {

// posed_from_rest[b] is bone b's rigid motion from the rest pose to the
// posed world (#B); rest_vertices (#V) and weights (#V rows) as in
// MakeHumanBody. Resizes *posed_vertices to #V; allocates nothing when it
// already has that size.
void SkinLinearBlend(const std::vector<Vec3>& rest_vertices, const SkinWeights& weights,
                     const std::vector<Rigid3>& posed_from_rest, std::vector<Vec3>* posed_vertices);

}  // namespace skelcap
