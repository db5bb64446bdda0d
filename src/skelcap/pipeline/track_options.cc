// TrackOptions::Check, apart from track.cc so that the config parser
// (track_config.cc) links without the tracking loop: the libFuzzer target
// fuzz/track_config_fuzz.cc is built from these two files and the stage
// libraries that hold the sub-options' Check().
#include <cmath>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/core/error.h"
#include "skelcap/pipeline/track.h"

namespace skelcap {

void TrackOptions::Check() const {
  silhouettes.Check();
  hull.Check();
  medial.Check();
  tracker.Check();
  SKELCAP_REQUIRE(height_m == 0.0 || IsPlausibleBodyHeight(height_m),
                  "track: height must be 0 (estimate) or in (" << kMinBodyHeightM << ", " << kMaxBodyHeightM
                                                                << ") m, got " << height_m);
  SKELCAP_REQUIRE(fallback_voxel_m == 0.0 || (fallback_voxel_m >= 0.005 && fallback_voxel_m <= 0.1),
                  "track: fallback_voxel_m must be 0 (off) or in [0.005, 0.1] m, got "
                      << fallback_voxel_m);
  SKELCAP_REQUIRE(height_frames >= 1, "track: height_frames must be >= 1, got " << height_frames);
  SKELCAP_REQUIRE(height_window_s >= 0.0 && std::isfinite(height_window_s),
                  "track: height_window_s must be >= 0 s, got " << height_window_s);
  SKELCAP_REQUIRE(height_percentile >= 0.0 && height_percentile <= 1.0,
                  "track: height_percentile must be in [0, 1], got " << height_percentile);
  SKELCAP_REQUIRE(height_from_pose_min_change > 0.0 && std::isfinite(height_from_pose_min_change),
                  "track: height_from_pose_min_change must be > 0, got " << height_from_pose_min_change);
  SKELCAP_REQUIRE(shoulders_from_hull_min_change >= 0.0 && std::isfinite(shoulders_from_hull_min_change),
                  "track: shoulders_from_hull_min_change must be >= 0, got " << shoulders_from_hull_min_change);
  shoulder_width.Check();
  SKELCAP_REQUIRE(first_frame >= 0, "track: first frame must be >= 0, got " << first_frame);
  SKELCAP_REQUIRE(num_frames == -1 || num_frames >= 1,
                  "track: number of frames must be -1 (all) or >= 1, got " << num_frames);
  SKELCAP_REQUIRE(threads >= 1, "track: threads must be >= 1, got " << threads);
  SKELCAP_REQUIRE(segment_length_error >= 0.0 && segment_length_error <= 0.9,
                  "track: segment_length_error must be in [0, 0.9], got " << segment_length_error);
  SKELCAP_REQUIRE(segment_length_seed >= 0, "track: segment_length_seed must be >= 0, got " << segment_length_seed);
  // The several-bodies check divides by the cell size; a zero cell would
  // turn every frame's floor grid into an infinite cast.
  SKELCAP_REQUIRE(group_cell_m > 0.0 && group_cell_m <= 1.0,
                  "track: group_cell_m must be in (0, 1] m, got " << group_cell_m);
  SKELCAP_REQUIRE(group_min_fraction > 0.0 && group_min_fraction <= 0.5,
                  "track: group_min_fraction must be in (0, 0.5], got " << group_min_fraction);
  // 0 or less would never write a checkpoint before the last frame, silently
  // leaving nothing to --resume from.
  SKELCAP_REQUIRE(checkpoint_every >= 1, "track: checkpoint_every must be >= 1, got " << checkpoint_every);
}

}  // namespace skelcap
