#include "skelcap/synth/test_meshes.h"

#include <cmath>
#include <map>
#include <numbers>
#include <utility>

#include "skelcap/core/error.h"

namespace skelcap {

TestMesh MakeIcosphere(int level) {
  SKELCAP_REQUIRE(level >= 0 && level <= 7, "icosphere: level " << level << " outside [0, 7]");
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  TestMesh m;
  m.vertices = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  for (Vec3& v : m.vertices) v.normalize();
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      const int id = static_cast<int>(m.vertices.size()) - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(m.triangles.size() * 4);
    for (const auto& t : m.triangles) {
      const int a = mid(t[0], t[1]), b = mid(t[1], t[2]), c = mid(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({t[1], b, a});
      next.push_back({t[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  return m;
}

TestMesh MakeCube() {
  TestMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
  }
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

void CapsuleWalkerOptions::Check() const {
  SKELCAP_REQUIRE(num_frames >= 1, "capsule walker: num_frames = " << num_frames << " < 1");
  SKELCAP_REQUIRE(fps > 0.0, "capsule walker: fps = " << fps << " must be > 0");
  SKELCAP_REQUIRE(height_m >= 1.0 && height_m <= 2.5,
                  "capsule walker: height_m = " << height_m << " outside [1, 2.5]");
  SKELCAP_REQUIRE(circle_radius_m >= 0.0 && speed_m_s >= 0.0,
                  "capsule walker: circle_radius_m and speed_m_s must be >= 0");
  SKELCAP_REQUIRE(rings >= 2 && rings <= 32 && segments >= 3 && segments <= 64,
                  "capsule walker: rings " << rings << " / segments " << segments
                                           << " outside [2, 32] / [3, 64]");
}

namespace {
constexpr int kToeL = kNumJoints;  // extra end points of the feet
constexpr int kToeR = kNumJoints + 1;
constexpr int kHeadTop = kNumJoints + 2;
constexpr int kHeadLow = kNumJoints + 3;
}  // namespace

CapsuleWalker::CapsuleWalker(const CapsuleWalkerOptions& options) : options_(options) {
  options_.Check();
  using M = BodyMaterial;
  capsules_ = {{kPelvis, kNeck, 0.14, M::kShirt},     {kNeck, kHead, 0.05, M::kSkin},
               {kHeadLow, kHeadTop, 0.105, M::kSkin}, {kLShoulder, kRShoulder, 0.06, M::kShirt},
               {kLHip, kRHip, 0.1, M::kTrousers},     {kLShoulder, kLElbow, 0.05, M::kShirt},
               {kLElbow, kLWrist, 0.04, M::kSkin},    {kRShoulder, kRElbow, 0.05, M::kShirt},
               {kRElbow, kRWrist, 0.04, M::kSkin},    {kLHip, kLKnee, 0.08, M::kTrousers},
               {kLKnee, kLAnkle, 0.06, M::kTrousers}, {kRHip, kRKnee, 0.08, M::kTrousers},
               {kRKnee, kRAnkle, 0.06, M::kTrousers}, {kLAnkle, kToeL, 0.045, M::kShoes},
               {kRAnkle, kToeR, 0.045, M::kShoes}};
  // Unit capsule: pole at end a, `rings` latitude rings around a (the last
  // one its equator), the same mirrored around b, pole at b.
  const int n = options_.rings, s = options_.segments;
  template_.push_back({0, -1.0, 0.0, 0.0});
  for (int end = 0; end < 2; ++end) {
    for (int i = 0; i < n; ++i) {
      const int k = end == 0 ? i + 1 : n - 1 - i;  // latitude step from the pole
      const double lat = 0.5 * std::numbers::pi * k / n;
      for (int j = 0; j < s; ++j) {
        const double lon = 2.0 * std::numbers::pi * j / s;
        template_.push_back({end, (end == 0 ? -1.0 : 1.0) * std::cos(lat), std::sin(lat), lon});
      }
    }
  }
  template_.push_back({1, 1.0, 0.0, 0.0});
  const int per = static_cast<int>(template_.size());
  const int last = per - 1;
  std::vector<std::pair<std::array<int, 3>, bool>> tris;  // (triangle, top hemisphere)
  for (int j = 0; j < s; ++j) tris.push_back({{0, 1 + (j + 1) % s, 1 + j}, false});
  for (int r = 0; r + 1 < 2 * n; ++r) {
    const int a0 = 1 + r * s, b0 = 1 + (r + 1) * s;
    for (int j = 0; j < s; ++j) {
      const int j1 = (j + 1) % s;
      const bool top = r >= n;
      tris.push_back({{a0 + j, a0 + j1, b0 + j1}, top});
      tris.push_back({{a0 + j, b0 + j1, b0 + j}, top});
    }
  }
  const int top_ring = 1 + (2 * n - 1) * s;
  for (int j = 0; j < s; ++j) tris.push_back({{top_ring + j, top_ring + (j + 1) % s, last}, true});
  for (size_t c = 0; c < capsules_.size(); ++c) {
    const int base = static_cast<int>(c) * per;
    for (const auto& [t, top] : tris) {
      triangles_.push_back({base + t[0], base + t[1], base + t[2]});
      const bool hair = capsules_[c].joint_b == kHeadTop && top;
      materials_.push_back(hair ? BodyMaterial::kHair : capsules_[c].material);
    }
  }
}

JointPositions CapsuleWalker::Joints(int frame, Vec3* toe_l, Vec3* toe_r) const {
  const double k = options_.height_m / 1.75;  // proportions of a 1.75 m figure
  const double t = frame / options_.fps;
  const double arc = options_.speed_m_s * t;
  Vec3 root(0, 0, 0), heading(1, 0, 0);
  if (options_.circle_radius_m > 0.0) {
    const double a = arc / options_.circle_radius_m;
    root = Vec3(options_.circle_radius_m * std::cos(a), options_.circle_radius_m * std::sin(a), 0);
    heading = Vec3(-std::sin(a), std::cos(a), 0);
  }
  const Vec3 up = Vec3::UnitZ();
  const Vec3 left = up.cross(heading);
  // Swing in the sagittal plane: direction at angle th from straight down.
  auto dir = [&](double th) { return Vec3(std::sin(th) * heading - std::cos(th) * up); };
  const double phase = 2.0 * std::numbers::pi * 0.9 * t;  // 0.9 strides per second
  const double swing = 0.35 * std::sin(phase);
  JointPositions j;
  j[kLHip] = root + k * (0.92 * up + 0.09 * left);
  j[kRHip] = root + k * (0.92 * up - 0.09 * left);
  j[kPelvis] = 0.5 * (j[kLHip] + j[kRHip]);
  j[kNeck] = root + k * 1.47 * up;
  j[kHead] = root + k * 1.63 * up;
  j[kLShoulder] = root + k * (1.42 * up + 0.19 * left);
  j[kRShoulder] = root + k * (1.42 * up - 0.19 * left);
  const double bend_l = 0.5 * std::max(0.0, std::sin(phase + 1.2));
  const double bend_r = 0.5 * std::max(0.0, -std::sin(phase + 1.2));
  j[kLKnee] = j[kLHip] + k * 0.42 * dir(swing);
  j[kLAnkle] = j[kLKnee] + k * 0.415 * dir(swing - bend_l);
  j[kRKnee] = j[kRHip] + k * 0.42 * dir(-swing);
  j[kRAnkle] = j[kRKnee] + k * 0.415 * dir(-swing - bend_r);
  j[kLElbow] = j[kLShoulder] + k * 0.29 * dir(-0.8 * swing) + k * 0.03 * left;
  j[kLWrist] = j[kLElbow] + k * 0.26 * dir(-0.8 * swing + 0.3);
  j[kRElbow] = j[kRShoulder] + k * 0.29 * dir(0.8 * swing) - k * 0.03 * left;
  j[kRWrist] = j[kRElbow] + k * 0.26 * dir(0.8 * swing + 0.3);
  *toe_l = j[kLAnkle] + k * (0.14 * heading - 0.04 * up);
  *toe_r = j[kRAnkle] + k * (0.14 * heading - 0.04 * up);
  return j;
}

void CapsuleWalker::Pose(int frame, std::vector<Vec3>* vertices_in_world,
                         JointPositions* joints) const {
  SKELCAP_REQUIRE(frame >= 0 && frame < options_.num_frames, "capsule walker: frame "
                                                                 << frame << " outside [0, "
                                                                 << options_.num_frames << ")");
  Vec3 toe_l, toe_r;
  const JointPositions j = Joints(frame, &toe_l, &toe_r);
  const double k = options_.height_m / 1.75;
  auto point = [&](int id) -> Vec3 {
    if (id < kNumJoints) return j[id];
    if (id == kToeL) return toe_l;
    if (id == kToeR) return toe_r;
    return j[kHead] + k * (id == kHeadTop ? 0.015 : -0.02) * Vec3::UnitZ();
  };
  vertices_in_world->clear();
  vertices_in_world->reserve(capsules_.size() * template_.size());
  for (const Capsule& c : capsules_) {
    const Vec3 a = point(c.joint_a), b = point(c.joint_b);
    const Vec3 axis = (b - a).normalized();
    const Vec3 u =
        (std::abs(axis.z()) < 0.9 ? axis.cross(Vec3::UnitZ()) : axis.cross(Vec3::UnitX()))
            .normalized();
    const Vec3 w = axis.cross(u);
    const double r = c.radius_m * k;
    for (const TemplateVertex& tv : template_) {
      const Vec3 radial = std::cos(tv.lon) * u + std::sin(tv.lon) * w;
      vertices_in_world->push_back((tv.end ? b : a) + r * (tv.axial * axis + tv.radial * radial));
    }
  }
  if (joints) *joints = j;
}

BodyDimensions CapsuleWalker::Dimensions() const {
  Vec3 tl, tr;
  const JointPositions j = Joints(0, &tl, &tr);
  BodyDimensions d;
  d.height_m = options_.height_m;
  for (int i = 0; i < kNumModelSegments; ++i)
    d.segment_length_m[i] = (j[kModelSegmentJoints[i][0]] - j[kModelSegmentJoints[i][1]]).norm();
  return d;
}

}  // namespace skelcap
