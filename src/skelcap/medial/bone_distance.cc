#include "skelcap/medial/bone_distance.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "skelcap/core/error.h"
#include "skelcap/core/geometry.h"

namespace skelcap {

BoneDistanceStats MedialDistanceToBones(const MedialPoints& medial, const JointPositions& joints,
                                        double tolerance_m) {
  SKELCAP_REQUIRE(tolerance_m > 0.0,
                  "MedialDistanceToBones: tolerance_m = " << tolerance_m << " must be > 0");
  BoneDistanceStats s;
  s.tolerance_m = tolerance_m;
  for (const Vec3& p : medial.points) {
    double best = std::numeric_limits<double>::infinity();
    int bone = 0;
    for (int k = 0; k < kNumBones; ++k) {
      const double d = PointSegmentDistance(p, joints[kBoneJoints[k][0]], joints[kBoneJoints[k][1]]);
      if (d < best) {
        best = d;
        bone = k;
      }
    }
    ++s.num_points;
    ++s.points[bone];
    if (best <= tolerance_m) {
      ++s.num_within;
      ++s.within[bone];
    }
  }
  return s;
}

std::string BoneDistanceStats::Report() const {
  std::string out;
  char line[128];
  for (int k = 0; k < kNumBones; ++k) {
    std::snprintf(line, sizeof(line), "  %-12s %5d points, %5.1f %% within %.0f mm\n",
                  kBoneNames[k], points[k], points[k] ? 100.0 * within[k] / points[k] : 0.0,
                  1e3 * tolerance_m);
    out += line;
  }
  std::snprintf(line, sizeof(line), "  %-12s %5d points, %5.1f %% within %.0f mm\n", "all",
                num_points, 100.0 * FractionWithin(), 1e3 * tolerance_m);
  out += line;
  return out;
}

}  // namespace skelcap
