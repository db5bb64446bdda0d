// Medial points of a synthetic human frame against the true bones (issue 6):
// MakeHuman walk, frame 0, exact masks -> visual hull -> medial points (the
// chain of pipeline/track.cc: a mesh that fails its closed check gives its
// vertices, tested against the silhouettes). Measured figures are in
// docs/results/medial.md; the thresholds here are below them with margin.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>

#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/medial/bone_distance.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/synth/actor.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

class HumanMedialTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "human_medial_test";
    fs::remove_all(dir);
    WriteSyntheticCapture(synth_test::WalkMasks(1, 0, 1), SKELCAP_TEST_DATA_DIR, dir);
    Capture capture = Capture::Open(dir);
    CaptureSilhouettes source(&capture, CaptureSilhouetteOptions{});
    cameras_ = new std::vector<Camera>(capture.cameras());
    silhouettes_ = new std::vector<Silhouette>(cameras_->size());
    for (size_t c = 0; c < cameras_->size(); ++c) {
      (*silhouettes_)[c] =
          UndistortSilhouette(source.Get(0, static_cast<int>(c)).silhouette, (*cameras_)[c]);
    }
    hull_ = new HullResult(ComputeVisualHull(*cameras_, *silhouettes_));
    truth_ = new JointPositions(*capture.GroundTruth().rows.at(0).joints);
  }
  static void TearDownTestSuite() {
    delete cameras_;
    delete silhouettes_;
    delete hull_;
    delete truth_;
  }

  static BoneDistanceStats Measure(const MedialOptions& options) {
    EXPECT_FALSE(hull_->mesh.vertices.empty()) << hull_->message;
    MedialAxisExtractor extractor(options);
    MedialPoints medial;
    ExtractHullMedial(*hull_, *cameras_, *silhouettes_, &extractor, &medial);
    return MedialDistanceToBones(medial, *truth_, 0.03);
  }

  static std::vector<Camera>* cameras_;
  static std::vector<Silhouette>* silhouettes_;
  static HullResult* hull_;
  static JointPositions* truth_;
};
std::vector<Camera>* HumanMedialTest::cameras_ = nullptr;
std::vector<Silhouette>* HumanMedialTest::silhouettes_ = nullptr;
HullResult* HumanMedialTest::hull_ = nullptr;
JointPositions* HumanMedialTest::truth_ = nullptr;

int WithinOf(const BoneDistanceStats& s, const char* bone) {
  for (int k = 0; k < kNumBones; ++k) {
    if (std::string(kBoneNames[k]) == bone) return s.within[k];
  }
  return -1;
}

// Where the points farther than 3 cm from their (nearest) bone are: past one
// of its end joints (hands, feet, the top of the head) or alongside it.
std::string MissReport(const MedialPoints& medial, const JointPositions& joints) {
  std::array<int, kNumBones> past_a{}, past_b{}, alongside{};
  for (const Vec3& p : medial.points) {
    double best = 1e300, best_t = 0;
    int bone = 0;
    for (int k = 0; k < kNumBones; ++k) {
      const Vec3& a = joints[kBoneJoints[k][0]];
      const Vec3& b = joints[kBoneJoints[k][1]];
      const double t = (p - a).dot(b - a) / (b - a).squaredNorm();
      const double d = (p - (a + std::clamp(t, 0.0, 1.0) * (b - a))).norm();
      if (d < best) {
        best = d;
        best_t = t;
        bone = k;
      }
    }
    if (best <= 0.03) continue;
    if (best_t < 0) {
      ++past_a[bone];
    } else if (best_t > 1) {
      ++past_b[bone];
    } else {
      ++alongside[bone];
    }
  }
  std::string out;
  char line[160];
  for (int k = 0; k < kNumBones; ++k) {
    std::snprintf(line, sizeof(line),
                  "  %-12s misses: %4d past %-10s %4d past %-10s %4d alongside\n", kBoneNames[k],
                  past_a[k], kJointNames[kBoneJoints[k][0]], past_b[k],
                  kJointNames[kBoneJoints[k][1]], alongside[k]);
    out += line;
  }
  return out;
}

TEST_F(HumanMedialTest, EveryLimbHasPointsOnItsBoneAtTheDefaults) {
  const BoneDistanceStats s = Measure(MedialOptions{});
  std::printf("hull: %s\ndefault pruning, points within 3 cm of the true bones:\n%s",
              hull_->Report().c_str(), s.Report().c_str());
  {
    MedialAxisExtractor extractor{MedialOptions{}};
    MedialPoints medial;
    ExtractHullMedial(*hull_, *cameras_, *silhouettes_, &extractor, &medial);
    std::printf("%s", MissReport(medial, *truth_).c_str());
  }
  for (const char* limb : {"l_upper_arm", "l_forearm", "r_upper_arm", "r_forearm", "l_thigh",
                           "l_shin", "r_thigh", "r_shin"}) {
    EXPECT_GE(WithinOf(s, limb), 10) << limb;
  }
  // Measured 52 % on this frame (1964 points; the torso is a medial sheet:
  // 43 %); the 95 % is not reached on a human (docs/results/medial.md).
  EXPECT_GT(s.FractionWithin(), 0.40);
}

TEST_F(HumanMedialTest, ThePapersFourCentimetreRadiusLosesTheForearms) {
  MedialOptions paper;
  paper.min_radius_m = 0.04;
  const BoneDistanceStats s = Measure(paper);
  std::printf("4 cm radius:\n%s", s.Report().c_str());
  EXPECT_LT(WithinOf(s, "l_forearm") + WithinOf(s, "r_forearm"), 10);
}

// The same figure on the exact body: the posed MakeHuman mesh itself (frame 0
// of the same capture set-up, its 13 380 vertices + the 3 cm face resampling,
// inside test on the mesh), not the visual hull. What is still off the bones
// here is the medial axis of a human shape against the rig's bone lines; the
// difference to the hull figure is what the visual hull adds
// (docs/results/medial.md, session 4).
TEST_F(HumanMedialTest, TheExactBodyMeshSeparatesTheHullFromTheShape) {
  const SynthOptions options = synth_test::WalkMasks(1, 0, 1);
  const SyntheticActor actor(options.actor, SKELCAP_TEST_DATA_DIR);
  HullMesh body;
  JointPositions joints;
  actor.Pose(0, &body.vertices, &joints);
  for (const auto& t : actor.Triangles()) body.faces.push_back({t[0], t[1], t[2]});
  // The actor's truth is the capture's (same options, same frame).
  for (size_t j = 0; j < joints.size(); ++j)
    EXPECT_LT((joints[j] - (*truth_)[j]).norm(), 1e-9) << "joint " << j;
  MedialAxisExtractor extractor{MedialOptions{}};
  MedialPoints medial;
  const MedialSummary summary = extractor.Extract(body, &medial);
  const BoneDistanceStats exact = MedialDistanceToBones(medial, joints, 0.03);
  const BoneDistanceStats hull = Measure(MedialOptions{});
  std::printf("exact body mesh: %s\npoints within 3 cm of the true bones:\n%s%s",
              summary.BriefReport().c_str(), exact.Report().c_str(),
              MissReport(medial, joints).c_str());
  std::printf("visual hull (the same frame): %.1f %% of %d points\n", 100.0 * hull.FractionWithin(),
              hull.num_points);
  ASSERT_EQ(summary.status, MedialStatus::kOk) << summary.message;
  for (const char* limb : {"l_upper_arm", "l_forearm", "r_upper_arm", "r_forearm", "l_thigh",
                           "l_shin", "r_thigh", "r_shin"}) {
    EXPECT_GE(WithinOf(exact, limb), 10) << limb;
  }
  // The exact shape's medial points are closer to the bones than the hull's.
  EXPECT_GT(exact.FractionWithin(), hull.FractionWithin());
}

// Leaving the hull's convex vertices out of the triangulation keeps a subset
// of the centres, each bit-identical to one of all the points (same
// tetrahedron), and most of them: a centre of the smaller triangulation whose
// sphere holds a left-out vertex is not a Delaunay centre and is dropped.
TEST_F(HumanMedialTest, LeavingOutConvexVerticesKeepsMostCentresUnmoved) {
  ASSERT_FALSE(hull_->mesh.vertices.empty()) << hull_->message;
  MedialOptions off;
  MedialOptions on;
  on.leave_out_convex_vertices = true;
  MedialAxisExtractor all(off), fewer(on);
  MedialPoints a, b;
  const MedialSummary sa = all.Extract(hull_->mesh, &a);
  const MedialSummary sb = fewer.Extract(hull_->mesh, &b);
  ASSERT_GT(a.size(), 500u);
  EXPECT_EQ(sa.num_left_out_vertices, 0);
  EXPECT_GT(sb.num_left_out_vertices, static_cast<int>(hull_->mesh.vertices.size()) / 5);
  EXPECT_EQ(sb.num_surface_points + sb.num_left_out_vertices, sa.num_surface_points);
  EXPECT_GT(sb.num_dropped_by_left_out, 0);
  std::set<std::tuple<double, double, double, double, double>> centres;
  for (size_t i = 0; i < a.size(); ++i)
    centres.emplace(a.points[i].x(), a.points[i].y(), a.points[i].z(), a.radius_m[i],
                    a.bisector_angle_rad[i]);
  int unmatched = 0;
  for (size_t i = 0; i < b.size(); ++i)
    unmatched += !centres.count({b.points[i].x(), b.points[i].y(), b.points[i].z(), b.radius_m[i],
                                 b.bisector_angle_rad[i]});
  EXPECT_LE(unmatched, 2) << "of " << b.size();
  EXPECT_GE(b.size(), a.size() * 9 / 10);
  EXPECT_LT(b.size(), a.size());
  // The warm extractor gives the same again.
  MedialPoints c;
  fewer.Extract(hull_->mesh, &c);
  EXPECT_EQ(c.points, b.points);
}

// Without the drop (drop_centres_holding_left_out false) the same
// triangulation's centres are all kept: those of the drop plus the inside ones
// whose sphere holds a left-out vertex, about as many as all the points give.
TEST_F(HumanMedialTest, KeepingTheCentresHoldingALeftOutVertexAddsTheDroppedOnes) {
  ASSERT_FALSE(hull_->mesh.vertices.empty()) << hull_->message;
  MedialOptions drop;
  drop.leave_out_convex_vertices = true;
  MedialOptions keep = drop;
  keep.drop_centres_holding_left_out = false;
  MedialPoints a, b, c;
  const MedialSummary sa = ExtractMedialPoints(hull_->mesh, MedialOptions{}, &a);
  const MedialSummary sb = ExtractMedialPoints(hull_->mesh, drop, &b);
  const MedialSummary sc = ExtractMedialPoints(hull_->mesh, keep, &c);
  ASSERT_GT(sb.num_dropped_by_left_out, 0);
  EXPECT_EQ(sc.num_left_out_vertices, sb.num_left_out_vertices);
  EXPECT_EQ(sc.num_dropped_by_left_out, 0);
  EXPECT_EQ(sc.num_after_angle, sb.num_after_angle);
  // The dropped candidates are counted before the inside test: the inside
  // ones among them are kept now.
  EXPECT_GT(c.size(), b.size());
  EXPECT_LE(c.size(), b.size() + static_cast<size_t>(sb.num_dropped_by_left_out));
  std::set<std::tuple<double, double, double>> kept;
  for (const Vec3& p : c.points) kept.emplace(p.x(), p.y(), p.z());
  int missing = 0;
  for (const Vec3& p : b.points) missing += !kept.count({p.x(), p.y(), p.z()});
  EXPECT_EQ(missing, 0);
  // Within 3 % of all the points' count (the drop keeps ~96 %).
  EXPECT_GE(c.size() * 100, a.size() * 97) << sa.num_kept;
  EXPECT_LE(c.size() * 100, a.size() * 103) << sa.num_kept;
}

}  // namespace
}  // namespace skelcap
