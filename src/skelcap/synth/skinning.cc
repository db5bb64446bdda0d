#include "skelcap/synth/skinning.h"

#include "skelcap/core/error.h"

namespace skelcap {

void SkinLinearBlend(const std::vector<Vec3>& rest_vertices, const SkinWeights& weights,
                     const std::vector<Rigid3>& posed_from_rest,
                     std::vector<Vec3>* posed_vertices) {
  SKELCAP_CHECK(weights.NumVertices() == static_cast<int>(rest_vertices.size()));
  posed_vertices->resize(rest_vertices.size());
  const int nv = static_cast<int>(rest_vertices.size());
  for (int v = 0; v < nv; ++v) {
    // Blending the matrices first costs 12 multiply-adds per influence.
    Mat3 r = Mat3::Zero();
    Vec3 t = Vec3::Zero();
    for (int k = weights.begin[v]; k < weights.begin[v + 1]; ++k) {
      const Rigid3& m = posed_from_rest[weights.bone[k]];
      const double w = weights.weight[k];
      r.noalias() += w * m.rotation;
      t.noalias() += w * m.translation;
    }
    (*posed_vertices)[v] = r * rest_vertices[v] + t;
  }
}

}  // namespace skelcap
