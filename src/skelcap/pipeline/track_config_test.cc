#include "skelcap/pipeline/track_config.h"

#include <gtest/gtest.h>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

TEST(TrackConfigTest, PrintedConfigReadsBackToTheSameOptions) {
  TrackOptions a;
  a.height_m = 1.82;
  a.medial.min_bisector_angle_rad = 170.0 * M_PI / 180.0;
  a.tracker.prediction = Prediction::kConstantVelocity;
  a.tracker.fit.backend = LmBackend::kCeres;
  a.hull.method = HullMethod::kFaceByFace;  // tracking's default is EPVH
  a.medial.drop_small_parts = false;
  a.model_file = "my model.toml";
  const std::string text = TrackConfigToml(a);
  TrackOptions b;
  LoadTrackConfigString(text, "printed", &b);
  EXPECT_EQ(b.height_m, 1.82);
  EXPECT_NEAR(b.medial.min_bisector_angle_rad, a.medial.min_bisector_angle_rad, 1e-15);
  EXPECT_EQ(b.tracker.prediction, Prediction::kConstantVelocity);
  EXPECT_EQ(b.tracker.fit.backend, LmBackend::kCeres);
  EXPECT_EQ(b.hull.method, HullMethod::kFaceByFace);
  EXPECT_FALSE(b.medial.drop_small_parts);
  EXPECT_EQ(b.model_file, "my model.toml");
  EXPECT_EQ(TrackConfigToml(b), text);
}

TEST(TrackConfigTest, NumbersArePrintedAsShortAsTheyReadBack) {
  TrackOptions a;
  a.medial.min_radius_m = 0.1 + 0.2;  // 0.30000000000000004: needs all its digits
  a.tracker.fit.floor_contact_sigma_m = 1e-7;
  const std::string text = TrackConfigToml(a);
  EXPECT_NE(text.find("\nsimplify_tolerance_px = 0.7\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nmin_radius_m = 0.30000000000000004\n"), std::string::npos);
  EXPECT_NE(text.find("\nfloor_contact_sigma_m = 1e-07\n"), std::string::npos);
  EXPECT_EQ(text.find("99999999"), std::string::npos);
  TrackOptions b;
  LoadTrackConfigString(text, "printed", &b);
  EXPECT_EQ(b.medial.min_radius_m, a.medial.min_radius_m);
  EXPECT_EQ(b.tracker.fit.floor_contact_sigma_m, 1e-7);
  EXPECT_EQ(b.silhouettes.silhouette.simplify_tolerance_px, a.silhouettes.silhouette.simplify_tolerance_px);
}

TEST(TrackConfigTest, EveryEntryIsInThePrintedConfig) {
  TrackOptions o;
  const std::string text = TrackConfigToml(o);
  for (const ConfigEntry& e : TrackConfigEntries(&o))
    EXPECT_NE(text.find("\n" + e.name + " = "), std::string::npos) << e.Key();
}

TEST(TrackConfigTest, PartialConfigChangesOnlyItsKeys) {
  TrackOptions o;
  LoadTrackConfigString("[hull]\npolar_bins = 64\nmethod = \"face_by_face\"\n[medial]\nmin_radius_m = 0.05\n", "cfg", &o);
  EXPECT_EQ(o.hull.polar_bins, 64);
  EXPECT_EQ(o.hull.method, HullMethod::kFaceByFace);
  EXPECT_EQ(o.medial.min_radius_m, 0.05);
  EXPECT_EQ(o.threads, TrackOptions{}.threads);
}

TEST(TrackConfigTest, TheBundledRealCapturePresetSetsOnlyItsKeys) {
  // data/configs/real_one_sided.toml (README): the limb patience, the
  // head-top term and the height from the first pose; everything else at its
  // default.
  TrackOptions o;
  LoadTrackConfig(std::string(SKELCAP_TEST_DATA_DIR) + "/configs/real_one_sided.toml", &o);
  EXPECT_NO_THROW(o.Check());
  EXPECT_EQ(o.tracker.limb_patience_frames, 8);
  EXPECT_EQ(o.tracker.fit.head_top_sigma_m, 0.02);
  EXPECT_TRUE(o.height_from_pose);
  TrackOptions d;
  d.tracker.limb_patience_frames = o.tracker.limb_patience_frames;
  d.tracker.fit.head_top_sigma_m = o.tracker.fit.head_top_sigma_m;
  d.height_from_pose = o.height_from_pose;
  EXPECT_EQ(TrackConfigToml(o), TrackConfigToml(d));
  EXPECT_NE(TrackConfigToml(o), TrackConfigToml(TrackOptions{}));
}

TEST(TrackConfigTest, SegmentLengthErrorKnobIsReadAndChecked) {
  TrackOptions o;
  LoadTrackConfigString("[track]\nsegment_length_error = 0.3\nsegment_length_seed = 4\n", "cfg", &o);
  EXPECT_EQ(o.segment_length_error, 0.3);
  EXPECT_EQ(o.segment_length_seed, 4);
  EXPECT_NO_THROW(o.Check());
  o.segment_length_error = 0.95;
  EXPECT_THROW(o.Check(), Error);
  o.segment_length_error = 0.1;
  o.segment_length_seed = -1;
  EXPECT_THROW(o.Check(), Error);
}

TEST(TrackConfigTest, ArmTorsoClearanceKeyIsReadAndChecked) {
  TrackOptions o;
  EXPECT_EQ(o.tracker.arm_torso_clearance_fraction, 0.04);  // on by default
  LoadTrackConfigString("[tracker]\narm_torso_clearance_fraction = 0\n", "cfg", &o);
  EXPECT_EQ(o.tracker.arm_torso_clearance_fraction, 0.0);
  EXPECT_NO_THROW(o.Check());
  o.tracker.arm_torso_clearance_fraction = 0.25;
  EXPECT_THROW(o.Check(), Error);
}

std::string ErrorOf(const std::string& text) {
  TrackOptions o;
  try {
    LoadTrackConfigString(text, "cfg.toml", &o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TrackConfigTest, BadConfigsNameTheFileAndKey) {
  EXPECT_NE(ErrorOf("[hull]\nbins = 3\n").find("cfg.toml: unknown key 'bins' in [hull]"), std::string::npos);
  EXPECT_NE(ErrorOf("[nope]\nx = 1\n").find("unknown section [nope]"), std::string::npos);
  EXPECT_NE(ErrorOf("[hull]\npolar_bins = \"many\"\n").find("hull.polar_bins must be an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[tracker]\nprediction = \"psychic\"\n").find("is not one of previous"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[hull\n").find("cfg.toml: line 1"), std::string::npos);
  // A float key accepts integers.
  EXPECT_EQ(ErrorOf("[medial]\nmin_radius_m = 0\n"), "");
}

TEST(TrackConfigTest, OutOfRangeTrackValuesNameTheFileAndOption) {
  // Each of these was accepted before and went wrong only while tracking
  // (a zero cell divides by zero in the several-bodies check; checkpoint_every
  // <= 0 never wrote a checkpoint).
  EXPECT_NE(ErrorOf("[track]\ngroup_cell_m = 0\n").find("cfg.toml: track: group_cell_m must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[track]\ngroup_cell_m = -0.1\n").find("group_cell_m"), std::string::npos);
  EXPECT_NE(ErrorOf("[track]\ngroup_min_fraction = 0\n").find("cfg.toml: track: group_min_fraction"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[track]\ngroup_min_fraction = 0.7\n").find("group_min_fraction"), std::string::npos);
  EXPECT_NE(ErrorOf("[track]\ncheckpoint_every = 0\n").find("cfg.toml: track: checkpoint_every must be >= 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[track]\nthreads = 0\n").find("cfg.toml: track: threads must be >= 1, got 0"),
            std::string::npos);
  // The bounds themselves are accepted.
  EXPECT_EQ(ErrorOf("[track]\ngroup_cell_m = 1.0\ngroup_min_fraction = 0.5\ncheckpoint_every = 1\n"), "");
}

TEST(TrackConfigTest, TextSettersRejectGarbage) {
  TrackOptions o;
  for (ConfigEntry& e : TrackConfigEntries(&o)) {
    if (e.type == ConfigEntry::Type::kDouble || e.type == ConfigEntry::Type::kInt ||
        e.type == ConfigEntry::Type::kBool) {
      EXPECT_THROW(e.set("x1"), Error) << e.Key();
    }
  }
}

}  // namespace
}  // namespace skelcap
