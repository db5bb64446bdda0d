#include "skelcap/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {

void EvalOptions::Check() const {
  SKELCAP_REQUIRE(mistrack_threshold_m > 0.0 && std::isfinite(mistrack_threshold_m),
                  "eval: mistrack threshold must be > 0 m, got " << mistrack_threshold_m);
  for (double t : pck_thresholds_m)
    SKELCAP_REQUIRE(t > 0.0 && std::isfinite(t), "eval: PCK threshold must be > 0 m, got " << t);
  SKELCAP_REQUIRE(bone_threshold_rad > 0.0 && bone_threshold_rad <= M_PI,
                  "eval: bone direction threshold must be in (0, pi] rad, got " << bone_threshold_rad);
  SKELCAP_REQUIRE(num_worst_frames >= 0, "eval: number of worst frames must be >= 0");
}

double BoneAngle(const Vec3& a, const Vec3& b) {
  if (a.squaredNorm() == 0.0 || b.squaredNorm() == 0.0) return 0.0;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

namespace {

// world_from_body rotation of a truth frame (columns forward, left, up), or
// false when its hips are not apart horizontally.
bool TruthBodyFrame(const JointPositions& t, Mat3* world_from_body) {
  Vec3 left = t[kLHip] - t[kRHip];
  left.z() = 0.0;
  if (left.norm() < 1e-6) return false;
  left.normalize();
  const Vec3 up(0.0, 0.0, 1.0);
  world_from_body->col(0) = left.cross(up);
  world_from_body->col(1) = left;
  world_from_body->col(2) = up;
  return true;
}

// Fills offset_frames, per_joint_offset_m and debiased_mpjpe_m.
void SystematicOffsets(const std::map<int, const JointPositions*>& pred_by_frame,
                       const JointTable& truth, EvalResult* r) {
  struct Frame {
    Mat3 world_from_body;
    const JointPositions* p;
    const JointPositions* t;
  };
  std::vector<Frame> frames;
  for (const auto& row : truth.rows) {
    if (!row.joints) continue;
    auto it = pred_by_frame.find(row.frame);
    Frame f;
    if (it == pred_by_frame.end() || !TruthBodyFrame(*row.joints, &f.world_from_body)) continue;
    f.p = it->second;
    f.t = &*row.joints;
    frames.push_back(f);
  }
  r->offset_frames = static_cast<int>(frames.size());
  for (Vec3& o : r->per_joint_offset_m) o.setZero();
  if (frames.empty()) return;
  for (const Frame& f : frames)
    for (int j = 0; j < kNumJoints; ++j)
      r->per_joint_offset_m[j] += f.world_from_body.transpose() * ((*f.p)[j] - (*f.t)[j]);
  for (Vec3& o : r->per_joint_offset_m) o /= static_cast<double>(frames.size());
  double sum = 0.0;
  for (const Frame& f : frames)
    for (int j = 0; j < kNumJoints; ++j)
      sum += ((*f.p)[j] - (*f.t)[j] - f.world_from_body * r->per_joint_offset_m[j]).norm();
  r->debiased_mpjpe_m = sum / (static_cast<double>(frames.size()) * static_cast<double>(kNumJoints));
}

}  // namespace

EvalResult EvaluateJoints(const JointTable& predicted, const JointTable& truth,
                          const EvalOptions& options) {
  options.Check();
  std::map<int, const JointPositions*> pred_by_frame;
  for (const auto& row : predicted.rows)
    if (row.joints) pred_by_frame[row.frame] = &*row.joints;

  EvalResult r;
  r.pck_thresholds_m = options.pck_thresholds_m;
  r.mistrack_threshold_m = options.mistrack_threshold_m;
  r.bone_threshold_rad = options.bone_threshold_rad;
  std::array<double, kNumEvalBones> bone_sum{};
  r.pck.assign(options.pck_thresholds_m.size(), 0.0);
  std::array<double, kNumJoints> joint_sum{};
  std::vector<double> all_errors;
  for (const auto& row : truth.rows) {
    if (!row.joints) continue;
    ++r.truth_frames;
    auto it = pred_by_frame.find(row.frame);
    if (it == pred_by_frame.end()) {
      ++r.missing_frames;
      r.mistracked_frame_ids.push_back(row.frame);
      r.bone_off_frame_ids.push_back(row.frame);
      continue;
    }
    ++r.compared_frames;
    FrameError fe;
    fe.frame = row.frame;
    for (int j = 0; j < kNumJoints; ++j) {
      const double e = ((*it->second)[j] - (*row.joints)[j]).norm();
      joint_sum[j] += e;
      all_errors.push_back(e);
      fe.mean_m += e / static_cast<double>(kNumJoints);
      if (e > fe.max_m) {
        fe.max_m = e;
        fe.worst_joint = j;
      }
      for (size_t k = 0; k < r.pck.size(); ++k)
        if (e <= options.pck_thresholds_m[k]) r.pck[k] += 1.0;
    }
    const JointPositions& p = *it->second;
    const JointPositions& t = *row.joints;
    for (int b = 0; b < kNumEvalBones; ++b) {
      const auto [j0, j1] = kModelSegmentJoints[kEvalBoneSegments[b]];
      const double a = BoneAngle(p[j1] - p[j0], t[j1] - t[j0]);
      bone_sum[b] += a;
      if (a > fe.max_bone_rad) {
        fe.max_bone_rad = a;
        fe.worst_bone = b;
      }
    }
    if (fe.max_m > options.mistrack_threshold_m) r.mistracked_frame_ids.push_back(row.frame);
    if (fe.max_bone_rad > options.bone_threshold_rad) r.bone_off_frame_ids.push_back(row.frame);
    r.per_frame.push_back(fe);
  }
  SKELCAP_REQUIRE(r.truth_frames > 0, "eval: the truth table has no frame with joints");
  std::sort(r.mistracked_frame_ids.begin(), r.mistracked_frame_ids.end());
  r.mistracked_frames = static_cast<int>(r.mistracked_frame_ids.size());
  std::sort(r.bone_off_frame_ids.begin(), r.bone_off_frame_ids.end());
  r.bone_off_frames = static_cast<int>(r.bone_off_frame_ids.size());
  if (r.compared_frames > 0) {
    const double n = static_cast<double>(all_errors.size());
    double sum = 0.0;
    for (double e : all_errors) sum += e;
    r.mpjpe_m = sum / n;
    for (int j = 0; j < kNumJoints; ++j) r.per_joint_mpjpe_m[j] = joint_sum[j] / r.compared_frames;
    double all_bones = 0.0;
    for (int b = 0; b < kNumEvalBones; ++b) {
      r.per_bone_mean_rad[b] = bone_sum[b] / r.compared_frames;
      all_bones += bone_sum[b];
    }
    r.mean_bone_rad = all_bones / (static_cast<double>(r.compared_frames) * kNumEvalBones);
    for (double& p : r.pck) p /= n;
    std::vector<double> sorted = all_errors;
    std::sort(sorted.begin(), sorted.end());
    const size_t m = sorted.size();
    r.median_m = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
    r.max_m = sorted.back();
  }
  SystematicOffsets(pred_by_frame, truth, &r);
  r.worst_frames = r.per_frame;
  std::stable_sort(r.worst_frames.begin(), r.worst_frames.end(),
                   [](const FrameError& a, const FrameError& b) { return a.mean_m > b.mean_m; });
  if (static_cast<int>(r.worst_frames.size()) > options.num_worst_frames)
    r.worst_frames.resize(options.num_worst_frames);
  return r;
}

std::string EvalResult::Report() const {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf, "frames: %d with truth, %d compared, %d without a prediction\n",
                truth_frames, compared_frames, missing_frames);
  os << buf;
  std::snprintf(buf, sizeof buf, "MPJPE %.1f mm, median %.1f mm, max %.1f mm\n", mpjpe_m * 1e3,
                median_m * 1e3, max_m * 1e3);
  os << buf;
  for (size_t k = 0; k < pck.size(); ++k) {
    std::snprintf(buf, sizeof buf, "PCK@%.0fmm %.1f %%\n", pck_thresholds_m[k] * 1e3, pck[k] * 100);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "mistracked frames (a joint > %.0f mm): %d of %d\n",
                mistrack_threshold_m * 1e3, mistracked_frames, truth_frames);
  os << buf;
  std::snprintf(buf, sizeof buf, "frames with a bone > %.0f deg off: %d of %d (mean bone error %.1f deg)\n",
                bone_threshold_rad * 180.0 / M_PI, bone_off_frames, truth_frames,
                mean_bone_rad * 180.0 / M_PI);
  os << buf;
  os << "per joint (mm):\n";
  for (int j = 0; j < kNumJoints; ++j) {
    std::snprintf(buf, sizeof buf, "  %-11s %7.1f\n", kJointNames[j], per_joint_mpjpe_m[j] * 1e3);
    os << buf;
  }
  os << "per bone (mean direction error, deg):\n";
  for (int b = 0; b < kNumEvalBones; ++b) {
    std::snprintf(buf, sizeof buf, "  %-11s %7.1f\n", EvalBoneName(b), per_bone_mean_rad[b] * 180.0 / M_PI);
    os << buf;
  }
  if (offset_frames > 0) {
    std::snprintf(buf, sizeof buf,
                  "systematic offset per joint (mean predicted - truth in the truth's body frame, mm; %d frames):\n"
                  "  %-11s %7s %7s %7s\n",
                  offset_frames, "joint", "forward", "left", "up");
    os << buf;
    for (int j = 0; j < kNumJoints; ++j) {
      const Vec3& o = per_joint_offset_m[j];
      std::snprintf(buf, sizeof buf, "  %-11s %7.1f %7.1f %7.1f\n", kJointNames[j], o.x() * 1e3,
                    o.y() * 1e3, o.z() * 1e3);
      os << buf;
    }
    std::snprintf(buf, sizeof buf, "MPJPE without each joint's constant offset: %.1f mm\n",
                  debiased_mpjpe_m * 1e3);
    os << buf;
  }
  if (!worst_frames.empty()) {
    os << "worst frames (mean / max mm, worst joint; worst bone deg):\n";
    for (const FrameError& f : worst_frames) {
      std::snprintf(buf, sizeof buf, "  %6d %7.1f %7.1f %-11s %6.1f %s\n", f.frame, f.mean_m * 1e3,
                    f.max_m * 1e3, f.worst_joint >= 0 ? kJointNames[f.worst_joint] : "-",
                    f.max_bone_rad * 180.0 / M_PI, f.worst_bone >= 0 ? EvalBoneName(f.worst_bone) : "-");
      os << buf;
    }
  }
  return os.str();
}

nlohmann::json EvalResult::ToJson() const {
  nlohmann::json j;
  j["format"] = "skelcap-eval";
  j["version"] = 1;
  j["truth_frames"] = truth_frames;
  j["compared_frames"] = compared_frames;
  j["missing_frames"] = missing_frames;
  j["mpjpe_mm"] = mpjpe_m * 1e3;
  j["median_mm"] = median_m * 1e3;
  j["max_mm"] = max_m * 1e3;
  nlohmann::json per_joint = nlohmann::json::object();
  for (int k = 0; k < kNumJoints; ++k) per_joint[kJointNames[k]] = per_joint_mpjpe_m[k] * 1e3;
  j["per_joint_mm"] = per_joint;
  nlohmann::json pck_j = nlohmann::json::object();
  for (size_t k = 0; k < pck.size(); ++k) {
    char key[32];
    std::snprintf(key, sizeof key, "%.0f", pck_thresholds_m[k] * 1e3);
    pck_j[key] = pck[k];
  }
  j["pck"] = pck_j;
  j["mistracked_frames"] = mistracked_frames;
  j["mistracked_frame_ids"] = mistracked_frame_ids;
  j["bone_threshold_deg"] = bone_threshold_rad * 180.0 / M_PI;
  j["bone_off_frames"] = bone_off_frames;
  j["bone_off_frame_ids"] = bone_off_frame_ids;
  j["mean_bone_deg"] = mean_bone_rad * 180.0 / M_PI;
  nlohmann::json per_bone = nlohmann::json::object();
  for (int b = 0; b < kNumEvalBones; ++b) per_bone[EvalBoneName(b)] = per_bone_mean_rad[b] * 180.0 / M_PI;
  j["per_bone_deg"] = per_bone;
  j["offset_frames"] = offset_frames;
  nlohmann::json offsets = nlohmann::json::object();
  for (int k = 0; k < kNumJoints; ++k) {
    const Vec3& o = per_joint_offset_m[k];
    offsets[kJointNames[k]] = {{"forward", o.x() * 1e3}, {"left", o.y() * 1e3}, {"up", o.z() * 1e3}};
  }
  j["per_joint_offset_mm"] = offsets;
  j["debiased_mpjpe_mm"] = debiased_mpjpe_m * 1e3;
  nlohmann::json worst = nlohmann::json::array();
  for (const FrameError& f : worst_frames)
    worst.push_back({{"frame", f.frame},
                     {"mean_mm", f.mean_m * 1e3},
                     {"max_mm", f.max_m * 1e3},
                     {"worst_joint", f.worst_joint >= 0 ? kJointNames[f.worst_joint] : ""},
                     {"max_bone_deg", f.max_bone_rad * 180.0 / M_PI},
                     {"worst_bone", f.worst_bone >= 0 ? EvalBoneName(f.worst_bone) : ""}});
  j["worst_frames"] = worst;
  return j;
}

}  // namespace skelcap
