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
#include <string>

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

}  // namespace
}  // namespace skelcap
