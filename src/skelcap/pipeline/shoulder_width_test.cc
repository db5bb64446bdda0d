#include "skelcap/pipeline/shoulder_width.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "skelcap/body/model_perturbation.h"
#include "skelcap/core/error.h"
#include "skelcap/hull/visual_hull.h"
#include "skelcap/io/capture.h"
#include "skelcap/pipeline/track.h"
#include "skelcap/silhouette/capture_silhouettes.h"
#include "skelcap/synth/synth.h"
#include "skelcap/synth/test_captures.h"

namespace skelcap {
namespace {

namespace fs = std::filesystem;

// An axis-aligned box [x0, x1] x [y0, y1] x [z0, z1] appended to `mesh` as
// six outward quads.
void AddBox(HullMesh* mesh, const Vec3& lo, const Vec3& hi) {
  const int b = static_cast<int>(mesh->vertices.size());
  for (int k = 0; k < 8; ++k)
    mesh->vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) mesh->faces.push_back({b + q[0], b + q[1], b + q[2], b + q[3]});
}

TEST(ShoulderWidthTest, ACutThroughABoxIsItsRectangle) {
  HullMesh mesh;
  AddBox(&mesh, Vec3(-0.1, -0.2, 0.0), Vec3(0.1, 0.2, 1.5));
  ASSERT_GT(mesh.Volume(), 0.0);  // outward faces
  const HullSection s = CutHull(mesh, 1.2);
  EXPECT_EQ(s.pieces, 1);
  EXPECT_NEAR(s.outline_m, 2 * (0.2 + 0.4), 1e-12);
  EXPECT_NEAR(s.breadth_m, std::hypot(0.2, 0.4), 1e-12);  // the rectangle's diagonal
  EXPECT_NEAR(s.end_a.z(), 1.2, 1e-12);
  // Above or below the box: no section.
  EXPECT_EQ(CutHull(mesh, 1.6).breadth_m, 0.0);
  EXPECT_EQ(CutHull(mesh, -0.1).pieces, 0);
}

TEST(ShoulderWidthTest, TheLongestPieceIsMeasured) {
  HullMesh mesh;
  AddBox(&mesh, Vec3(-0.1, -0.2, 0.0), Vec3(0.1, 0.2, 1.5));  // the torso
  AddBox(&mesh, Vec3(0.5, 0.6, 1.0), Vec3(0.55, 0.65, 1.3));  // a hand apart from it
  const HullSection s = CutHull(mesh, 1.2);
  EXPECT_EQ(s.pieces, 2);
  EXPECT_NEAR(s.breadth_m, std::hypot(0.2, 0.4), 1e-12);
  // The measurement: the median over the planes and hulls, minus the flesh.
  ShoulderWidthOptions o;
  const double h = 1.5;
  const ShoulderWidthResult r = MeasureShoulderWidth({HullMesh(), mesh, mesh}, h, o);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.breadth_m.size(), 2u);  // the empty hull skipped
  EXPECT_NEAR(r.breadth, std::hypot(0.2, 0.4), 1e-12);
  EXPECT_NEAR(r.bar_m, std::hypot(0.2, 0.4) - o.flesh_fraction * h, 1e-12);
  // Nothing at the shoulders' height: not ok, no error.
  const ShoulderWidthResult none = MeasureShoulderWidth({mesh}, 3.0, o);
  EXPECT_FALSE(none.ok);
  EXPECT_FALSE(none.message.empty());
  // Bad options and heights throw.
  EXPECT_THROW(MeasureShoulderWidth({mesh}, 0.0, o), Error);
  o.high_fraction = 0.5;  // below low_fraction
  EXPECT_THROW(MeasureShoulderWidth({mesh}, h, o), Error);
  o = ShoulderWidthOptions();
  o.planes = 0;
  EXPECT_THROW(o.Check(), Error);
  o = ShoulderWidthOptions();
  o.flesh_fraction = -0.1;
  EXPECT_THROW(o.Check(), Error);
}

struct Measured {
  ShoulderWidthResult result;
  double truth_bar_m = 0.0;  // mean over the frames of the truth's l_shoulder - r_shoulder
  double height_m = 0.0;     // the actor's height
};

// The walk (CMU 104_22, frames `first`.. every 8th) of the MakeHuman body
// with its shoulders scaled by `shoulder_scale`, seen by the default ring of
// 6 cameras, exact masks: the hulls measured at the actor's height.
Measured MeasureWalk(const char* name, double shoulder_scale, int first) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "shoulder_width_test" / name;
  fs::remove_all(dir);
  SynthOptions so = synth_test::MotionMasks("104_22.bvh", 25, first, 2);
  so.actor.segment_scale[kShoulders] = shoulder_scale;
  WriteSyntheticCapture(so, SKELCAP_TEST_DATA_DIR, dir);
  Capture capture = Capture::Open(dir);
  CaptureSilhouettes source(&capture, CaptureSilhouetteOptions{});
  const std::vector<Camera>& cameras = capture.cameras();
  const JointTable truth = capture.GroundTruth();
  std::vector<HullMesh> hulls;
  Measured m;
  int n = 0;
  for (int f = 0; f < 25; f += 8) {
    std::vector<Silhouette> silhouettes(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c)
      silhouettes[c] = UndistortSilhouette(source.Get(f, static_cast<int>(c)).silhouette, cameras[c]);
    hulls.push_back(ComputeVisualHull(cameras, silhouettes).mesh);
    const JointPositions& j = *truth.rows.at(f).joints;
    m.truth_bar_m += (j[kLShoulder] - j[kRShoulder]).norm();
    ++n;
  }
  m.truth_bar_m /= n;
  m.height_m = so.actor.height_m;
  m.result = MeasureShoulderWidth(hulls, m.height_m, ShoulderWidthOptions());
  std::printf("%s: shoulders x%.2f, truth bar %.3f m, breadth %.3f m, measured bar %.3f m (%.3f of the truth)\n",
              name, shoulder_scale, m.truth_bar_m, m.result.breadth, m.result.bar_m,
              m.result.bar_m / m.truth_bar_m);
  return m;
}

// The MakeHuman body, its shoulders as built and 25 % wider and narrower: the
// bar measured from the hulls within a few per cent of the truth's, so a
// model 30 % wide or narrow (the size bench) is told apart from the right one.
// Measured (session 17): breadth 0.461 / 0.550 / 0.389 m for the truth's bar
// 0.352 / 0.440 / 0.282 m: the breadth is the bar + 0.109 m whatever the
// width (flesh_fraction 0.062 of 1.75 m, set from the first): bar 1.000 /
// 1.001 / 0.995 of the truth's.
TEST(ShoulderWidthTest, TheMakeHumanBodysBarIsReadFromItsHulls) {
  const Measured right = MeasureWalk("right", 1.0, 0);
  const Measured wide = MeasureWalk("wide", 1.25, 0);
  const Measured narrow = MeasureWalk("narrow", 0.8, 0);
  for (const Measured* m : {&right, &wide, &narrow}) {
    ASSERT_TRUE(m->result.ok) << m->result.message;
    EXPECT_NEAR(m->result.bar_m / m->truth_bar_m, 1.0, 0.03);
  }
  EXPECT_GT(wide.truth_bar_m / right.truth_bar_m, 1.15);  // the body did change
  EXPECT_LT(narrow.truth_bar_m / right.truth_bar_m, 0.87);
}

// The size bench's model in small: 10 frames of the walk (the default ring),
// the model 30 % off (signs of seed 2: the shoulders 30 % wide). With
// TrackOptions::shoulders_from_hull the track measures the bar from the
// height estimate's hulls and starts the model with it; the right-size model
// keeps its bar and its track.
TEST(ShoulderWidthTest, TheTrackStartsWithTheMeasuredBar) {
  const fs::path dir = fs::path(SKELCAP_TEST_TMP_DIR) / "shoulder_width_test" / "track";
  fs::remove_all(dir);
  WriteSyntheticCapture(synth_test::MotionMasks("104_22.bvh", 10, 0, 2), SKELCAP_TEST_DATA_DIR,
                        dir / "capture");
  std::array<double, kNumSegments> signs{};
  PerturbSegmentLengths(ModelSpec::Default(), 0.3, 2, &signs);
  ASSERT_NEAR(signs[kShoulders], 1.3, 1e-12);
  TrackOptions wrong;
  wrong.num_frames = 3;
  wrong.segment_length_error = 0.3;
  wrong.segment_length_seed = 2;
  wrong.shoulders_from_hull = true;
  const TrackSummary a = TrackCapture(dir / "capture", dir / "wrong", wrong);
  std::printf("30 %% seed 2: breadth %.3f m, bar %.3f m, factor %.3f (wanted %.3f)\n", a.shoulder_breadth_m,
              a.shoulder_bar_m, a.shoulders_factor, 1.0 / 1.3);
  EXPECT_NEAR(a.shoulders_factor * 1.3, 1.0, 0.03);
  EXPECT_NEAR(a.shoulder_bar_m, 0.352, 0.01);  // the actor's bar (1.75 m)
  // The right model: measured, kept, the same track as without the option.
  TrackOptions right;
  right.num_frames = 3;
  right.shoulders_from_hull = true;
  const TrackSummary b = TrackCapture(dir / "capture", dir / "right", right);
  right.shoulders_from_hull = false;
  const TrackSummary c = TrackCapture(dir / "capture", dir / "off", right);
  EXPECT_GT(b.shoulder_breadth_m, 0.0);
  EXPECT_EQ(b.shoulders_factor, 1.0);
  EXPECT_EQ(c.shoulder_breadth_m, 0.0);  // not measured
  std::ifstream jb(dir / "right" / "joints3d.csv"), jc(dir / "off" / "joints3d.csv");
  const std::string tb((std::istreambuf_iterator<char>(jb)), std::istreambuf_iterator<char>());
  const std::string tc((std::istreambuf_iterator<char>(jc)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(tb.empty());
  EXPECT_EQ(tb, tc);
  // Options are checked.
  right.shoulders_from_hull_min_change = -1.0;
  EXPECT_THROW(TrackCapture(dir / "capture", dir / "bad", right), Error);
}

}  // namespace
}  // namespace skelcap
