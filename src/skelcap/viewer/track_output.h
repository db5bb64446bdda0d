#pragma once
// Reading what `skelcap track` wrote into its output folder, for the viewer
// page and the overlay video: the joint table and the per-frame statuses.
// Formats: docs/FORMATS.md (joints3d.csv, poses.jsonl).

#include <filesystem>
#include <map>
#include <string>

#include "skelcap/io/joint_table.h"

namespace skelcap {

// <track_dir>/joints3d.csv. Throws skelcap::Error naming the folder when it
// is not a track output folder (no joints3d.csv), or the file and line when
// the table is malformed (io/joint_table.h).
JointTable ReadTrackJoints(const std::filesystem::path& track_dir);

struct TrackFrameStatus {
  std::string status;   // "ok", "reinitialized", "lost", ... (poses.jsonl)
  std::string message;  // empty when the line has none
};

// poses.jsonl: frame number -> status and message. Every non-empty line must be
// a JSON object with an integer "frame" and a string "status"; otherwise
// throws skelcap::Error naming the file and the line number. A missing file
// gives an empty map (statuses are optional for both readers).
std::map<int, TrackFrameStatus> ReadTrackStatuses(const std::filesystem::path& poses_jsonl);

}  // namespace skelcap
