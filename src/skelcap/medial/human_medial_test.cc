// Medial points of a synthetic human frame against the true bones (issue 6):
// MakeHuman walk, frame 0, exact masks -> visual hull -> medial points (the
// chain of pipeline/track.cc: a mesh that fails its closed check gives its
// vertices, tested against the silhouettes). Measured figures are in
// docs/results/medial.md; the thresholds here are below them with margin.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/medial/bone_distance.h"
#include "skelcap/medial/hull_medial.h"
#include "skelcap/medial/medial_axis.h"
#include "skelcap/silhouette/capture_silhouettes.h"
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

TEST_F(HumanMedialTest, EveryLimbHasPointsOnItsBoneAtTheDefaults) {
  const BoneDistanceStats s = Measure(MedialOptions{});
  std::printf("hull: %s\ndefault pruning, points within 3 cm of the true bones:\n%s",
              hull_->Report().c_str(), s.Report().c_str());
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

}  // namespace
}  // namespace skelcap
