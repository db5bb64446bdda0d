// Small geometric helpers shared by several stages.
#pragma once

#include "skelcap/core/types.h"

namespace skelcap {

// Distance from p to the segment [a, b] (to a when a == b), metres.
double PointSegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b);

}  // namespace skelcap
