#include "skelcap/synth/actor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "skelcap/core/error.h"
#include "skelcap/io/bvh.h"

namespace skelcap {
namespace {

const std::filesystem::path kData = SKELCAP_TEST_DATA_DIR;

// The standard walk capture, loaded once for the whole binary.
const SyntheticActor& Walk() {
  static const SyntheticActor actor(ActorOptions{}, kData);
  return actor;
}

// Ray parity: the number of triangles crossed by the ray p + t d (t > 0).
int Crossings(const Vec3& p, const Vec3& d, const std::vector<Vec3>& v,
              const std::vector<std::array<int, 3>>& tris) {
  int n = 0;
  for (const auto& t : tris) {
    // Moller-Trumbore.
    const Vec3 e1 = v[t[1]] - v[t[0]], e2 = v[t[2]] - v[t[0]];
    const Vec3 q = d.cross(e2);
    const double det = e1.dot(q);
    if (std::abs(det) < 1e-15) continue;
    const Vec3 s = p - v[t[0]];
    const double a = s.dot(q) / det;
    if (a < 0 || a > 1) continue;
    const Vec3 r = s.cross(e1);
    const double b = d.dot(r) / det;
    if (b < 0 || a + b > 1) continue;
    if (e2.dot(r) / det > 0) ++n;
  }
  return n;
}

TEST(ActorTest, StandardWalkResampledTo27Fps) {
  const SyntheticActor& a = Walk();
  const BvhMotion m = ReadBvh(kData / "motions/cmu/104_22.bvh");
  // Skipping the T-pose frame, the clip lasts (N - 2) BVH frame times.
  const double duration = (m.NumFrames() - 2) * m.frame_time_s;
  EXPECT_DOUBLE_EQ(a.Fps(), 27.0);
  // Resampling keeps the duration: the last output frame is within one
  // output period of the end.
  EXPECT_LE((a.NumFrames() - 1) / a.Fps(), duration + 1e-9);
  EXPECT_GT(a.NumFrames() / a.Fps(), duration);
  EXPECT_GE(a.NumFrames(), 400);
  EXPECT_EQ(a.NumVertices(), 13380);
  EXPECT_EQ(a.Triangles().size(), a.TriangleMaterials().size());
}

TEST(ActorTest, ResamplingKeepsFrameZeroAndInterpolates) {
  ActorOptions o;
  o.fps = 120;  // the BVH rate: output frame f is BVH frame f + 1
  o.num_frames = 40;
  const SyntheticActor native(o, kData);
  JointPositions j27, j120a, j120b;
  Walk().Pose(0, nullptr, &j27);
  native.Pose(0, nullptr, &j120a);
  // The trajectory is centred over the output frames, so the two differ by a
  // horizontal shift.
  const Vec3 shift = j27[kPelvis] - j120a[kPelvis];
  EXPECT_NEAR(shift.z(), 0.0, 1e-9);
  for (int k = 0; k < kNumJoints; ++k) EXPECT_LT((j27[k] - shift - j120a[k]).norm(), 1e-9) << k;
  // 27 fps frame 3 is at 120 fps frame 13.333: between frames 13 and 14.
  Walk().Pose(3, nullptr, &j27);
  native.Pose(13, nullptr, &j120a);
  native.Pose(14, nullptr, &j120b);
  for (int k = 0; k < kNumJoints; ++k) {
    const Vec3 lerp = j120a[k] + (j120b[k] - j120a[k]) / 3.0 + shift;
    EXPECT_LT((j27[k] - lerp).norm(), 2e-3) << kJointNames[k];
  }
}

TEST(ActorTest, FrameRangeSelectsOutputFrames) {
  ActorOptions o;
  o.first_frame = 100;
  o.num_frames = 5;
  const SyntheticActor part(o, kData);
  EXPECT_EQ(part.NumFrames(), 5);
  // Same motion; only the horizontal centring of the trajectory may differ.
  JointPositions a, b;
  part.Pose(2, nullptr, &a);
  Walk().Pose(102, nullptr, &b);
  const Vec3 shift = b[kPelvis] - a[kPelvis];
  for (int k = 0; k < kNumJoints; ++k) EXPECT_LT((a[k] + shift - b[k]).norm(), 1e-9);
  o.num_frames = 100000;
  EXPECT_THROW(SyntheticActor(o, kData), Error);
}

TEST(ActorTest, StandsOnTheFloor) {
  const SyntheticActor& a = Walk();
  std::vector<Vec3> v;
  a.Pose(0, &v, nullptr);
  double lowest = 1e9;
  for (const Vec3& p : v) lowest = std::min(lowest, p.z());
  EXPECT_NEAR(lowest, 0.0, 1e-9);
  // The same offset for every frame: the feet stay near the floor while
  // walking (retargeting onto other leg proportions may sink them a little).
  for (int f = 0; f < a.NumFrames(); f += 10) {
    a.Pose(f, &v, nullptr);
    double lo = 1e9;
    for (const Vec3& p : v) lo = std::min(lo, p.z());
    EXPECT_GT(lo, -0.06) << f;
    EXPECT_LT(lo, 0.06) << f;
  }
}

TEST(ActorTest, TruthJointsAreInsideTheBody) {
  const SyntheticActor& a = Walk();
  std::vector<Vec3> v;
  JointPositions j;
  const std::array<Vec3, 3> dirs = {Vec3(0.31, 0.52, 0.79).normalized(),
                                    Vec3(-0.7, 0.1, -0.7).normalized(),
                                    Vec3(0.2, -0.95, 0.1).normalized()};
  for (int f : {0, a.NumFrames() / 3, a.NumFrames() / 2, a.NumFrames() - 1}) {
    a.Pose(f, &v, &j);
    for (int k = 0; k < kNumJoints; ++k) {
      int odd = 0;
      for (const Vec3& d : dirs) odd += Crossings(j[k], d, v, a.Triangles()) % 2;
      EXPECT_GE(odd, 2) << kJointNames[k] << " frame " << f;
    }
  }
}

TEST(ActorTest, DimensionsMatchHeightAndJoints) {
  const BodyDimensions d = Walk().Dimensions();
  EXPECT_NEAR(d.height_m, 1.75, 1e-9);
  // Left and right are mirror images.
  EXPECT_NEAR(d.segment_length_m[4], d.segment_length_m[6], 1e-4);
  EXPECT_NEAR(d.segment_length_m[8], d.segment_length_m[10], 1e-4);
  // The limb segments are the posed distances between truth joints.
  JointPositions j;
  Walk().Pose(77, nullptr, &j);
  EXPECT_NEAR((j[kLHip] - j[kLKnee]).norm(), d.segment_length_m[8], 1e-9);
  EXPECT_NEAR((j[kRElbow] - j[kRWrist]).norm(), d.segment_length_m[7], 1e-9);
  EXPECT_NEAR((j[kLHip] - j[kRHip]).norm(), d.segment_length_m[2], 1e-9);
  for (double len : d.segment_length_m) EXPECT_GT(len, 0.1);
}

TEST(ActorTest, HeightAndSegmentScales) {
  ActorOptions o;
  o.height_m = 1.6;
  o.num_frames = 3;
  o.segment_scale[8] = o.segment_scale[10] = 1.2;  // thighs
  o.segment_scale[1] = 0.9;                        // shoulders
  const SyntheticActor tall(o, kData);
  const BodyDimensions d = tall.Dimensions(), d0 = Walk().Dimensions();
  EXPECT_NEAR(d.height_m, 1.6, 1e-9);
  // Proportions change by the factors (the height is then normalised).
  EXPECT_NEAR(d.segment_length_m[8] / d.segment_length_m[9],
              1.2 * d0.segment_length_m[8] / d0.segment_length_m[9], 1e-9);
  EXPECT_NEAR(d.segment_length_m[1] / d.segment_length_m[2],
              0.9 * d0.segment_length_m[1] / d0.segment_length_m[2], 1e-9);
  std::vector<Vec3> v;
  tall.Pose(0, &v, nullptr);
  double lowest = 1e9;
  for (const Vec3& p : v) lowest = std::min(lowest, p.z());
  EXPECT_NEAR(lowest, 0.0, 1e-9);
}

TEST(ActorTest, MaterialsFollowTheBody) {
  const SyntheticActor& a = Walk();
  std::vector<Vec3> v;
  JointPositions j;
  a.Pose(0, &v, &j);
  std::array<int, 5> count{};
  std::array<double, 5> zmin, zmax;
  zmin.fill(1e9);
  zmax.fill(-1e9);
  for (size_t t = 0; t < a.Triangles().size(); ++t) {
    const int m = static_cast<int>(a.TriangleMaterials()[t]);
    const double z = v[a.Triangles()[t][0]].z();
    ++count[m];
    zmin[m] = std::min(zmin[m], z);
    zmax[m] = std::max(zmax[m], z);
  }
  for (int m = 0; m < 5; ++m) EXPECT_GT(count[m], 500) << m;
  const auto z = [&](Joint k) { return j[k].z(); };
  EXPECT_LT(zmax[static_cast<int>(BodyMaterial::kShoes)], z(kLKnee));
  EXPECT_GT(zmin[static_cast<int>(BodyMaterial::kHair)], z(kNeck));
  EXPECT_GT(zmin[static_cast<int>(BodyMaterial::kShirt)], z(kPelvis));
  EXPECT_LT(zmax[static_cast<int>(BodyMaterial::kTrousers)], z(kNeck));
}

TEST(ActorTest, BadOptionsAndFilesThrow) {
  ActorOptions o;
  o.height_m = 3;
  EXPECT_THROW(o.Check(), Error);
  o = ActorOptions{};
  o.segment_scale[5] = 0.1;
  try {
    o.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("l_forearm"), std::string::npos) << e.what();
  }
  o = ActorOptions{};
  o.fps = 0;
  EXPECT_THROW(o.Check(), Error);
  o = ActorOptions{};
  o.motion_bvh = "/nonexistent/walk.bvh";
  try {
    SyntheticActor bad(o, kData);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/walk.bvh"), std::string::npos);
  }
  EXPECT_THROW(Walk().Pose(Walk().NumFrames(), nullptr, nullptr), Error);
}

}  // namespace
}  // namespace skelcap
