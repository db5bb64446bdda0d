#include "skelcap/synth/retarget.h"

#include <cmath>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// world_from_bvh: BVH y up -> skelcap z up (the same turn as the MakeHuman
// files, so both rest poses face the same way).
const Mat3& WorldFromBvh() {
  static const Mat3 w = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
  return w;
}

std::vector<std::string> Alternatives(const std::string& names) {
  std::vector<std::string> out;
  std::stringstream ss(names);
  std::string s;
  while (std::getline(ss, s, '|')) out.push_back(s);
  return out;
}

int FindBvhJoint(const BvhMotion& m, const std::string& names) {
  for (const auto& n : Alternatives(names)) {
    const int j = m.FindJoint(n);
    if (j >= 0) return j;
  }
  SKELCAP_THROW("retargeting: the BVH motion has no joint '" << names
                                                             << "' ('|' separates alternatives)");
}

int FindRigBone(const std::vector<MakeHumanBone>& rig, const std::string& name) {
  for (size_t i = 0; i < rig.size(); ++i)
    if (rig[i].name == name) return static_cast<int>(i);
  SKELCAP_THROW("retargeting: the MakeHuman rig has no bone '" << name << "'");
}

RetargetRow Dir(std::string bvh_joint, std::string bvh_end, RigPoint start, RigPoint end,
                std::vector<std::string> bones) {
  return {RetargetMode::kDirection, std::move(bvh_joint), std::move(bvh_end),
          std::move(start),         std::move(end),       std::move(bones)};
}
RetargetRow Follow(std::string bvh_joint, std::vector<std::string> bones) {
  return {RetargetMode::kFollowParent, std::move(bvh_joint), "", {}, {}, std::move(bones)};
}
RigPoint Head(std::string b) { return {std::move(b), false}; }
RigPoint Tail(std::string b) { return {std::move(b), true}; }

RetargetTable MakeCmuTable() {
  RetargetTable t;
  auto& r = t.rows;
  r.push_back(Follow("Hips", {"root"}));
  r.push_back(Dir("LowerBack|lowerback", "Spine|Chest", Head("spine05"), Tail("spine04"),
                  {"spine05", "spine04"}));
  r.push_back(Dir("Spine|Chest", "Spine1|Chest2", Head("spine03"), Tail("spine02"),
                  {"spine03", "spine02"}));
  // The thorax's BVH bone has length zero (Neck sits on Spine1): its direction
  // is taken towards the upper neck.
  r.push_back(Dir("Spine1|Chest2", "Neck1|Neck", Head("spine01"), Tail("spine01"), {"spine01"}));
  r.push_back(Dir("lowerneck|Neck", "Neck1|Neck|Head", Head("neck01"), Tail("neck02"),
                  {"neck01", "neck02"}));
  r.push_back(Dir("Neck1|Neck", "Head", Head("neck03"), Tail("neck03"), {"neck03"}));
  r.push_back(Dir("Head", "Head_End", Head("head"), Tail("head"), {"head"}));
  for (const char* side : {"L", "R"}) {
    const std::string s = side;
    const std::string bvh = s == "L" ? "Left" : "Right";
    const std::string toes_end = bvh + "ToeBase_End|" + bvh + "Toe_End";
    std::vector<std::string> toes;
    for (int toe = 1; toe <= 5; ++toe)
      for (int k = 1; k <= (toe == 1 ? 2 : 3); ++k)
        toes.push_back("toe" + std::to_string(toe) + "-" + std::to_string(k) + "." + s);
    r.push_back(Follow(s + "HipJoint", {"pelvis." + s}));
    r.push_back(Dir(bvh + "UpLeg|" + bvh + "Hip", bvh + "Leg|" + bvh + "Knee",
                    Head("upperleg01." + s), Tail("upperleg02." + s),
                    {"upperleg01." + s, "upperleg02." + s}));
    r.push_back(Dir(bvh + "Leg|" + bvh + "Knee", bvh + "Foot|" + bvh + "Ankle",
                    Head("lowerleg01." + s), Tail("lowerleg02." + s),
                    {"lowerleg01." + s, "lowerleg02." + s}));
    // MakeHuman's foot bone points down to the heel; the BVH foot goes from
    // the ankle to the ball of the foot, which is the head of the middle toe.
    r.push_back(Dir(bvh + "Foot|" + bvh + "Ankle", bvh + "ToeBase|" + bvh + "Toe",
                    Head("foot." + s), Head("toe3-1." + s), {"foot." + s}));
    r.push_back(Dir(bvh + "ToeBase|" + bvh + "Toe", toes_end, Head("toe3-1." + s),
                    Tail("toe3-3." + s), toes));
    r.push_back(Follow(bvh + "Collar|" + bvh + "Shoulder", {"clavicle." + s, "shoulder01." + s}));
    r.push_back(Dir(bvh + "Arm|" + bvh + "Shoulder", bvh + "ForeArm|" + bvh + "Elbow",
                    Head("upperarm01." + s), Tail("upperarm02." + s),
                    {"upperarm01." + s, "upperarm02." + s}));
    r.push_back(Dir(bvh + "ForeArm|" + bvh + "Elbow", bvh + "Hand|" + bvh + "Wrist",
                    Head("lowerarm01." + s), Tail("lowerarm02." + s),
                    {"lowerarm01." + s, "lowerarm02." + s}));
    r.push_back(Dir(bvh + "Hand|" + bvh + "Wrist",
                    bvh + "HandIndex1|" + s + "Fingers|" + bvh + "FingerBase", Head("wrist." + s),
                    Head("finger3-1." + s), {"wrist." + s}));
  }
  t.bvh_hips = {"LeftUpLeg|LeftHip", "RightUpLeg|RightHip"};
  t.mh_hips = {"upperleg01.L", "upperleg01.R"};
  t.bvh_leg = {"LeftUpLeg|LeftHip", "LeftLeg|LeftKnee", "LeftFoot|LeftAnkle"};
  t.mh_leg = {"upperleg01.L", "lowerleg01.L", "foot.L"};
  return t;
}

}  // namespace

const RetargetTable& CmuToMakeHumanTable() {
  static const RetargetTable table = MakeCmuTable();
  return table;
}

Retargeter::Retargeter(const BvhMotion& motion, const std::vector<MakeHumanBone>& rig,
                       const RetargetTable& table)
    : motion_(motion), rig_(rig) {
  SKELCAP_REQUIRE(motion.NumFrames() >= 1, "retargeting: the BVH motion has no frames");
  SKELCAP_REQUIRE(!rig.empty() && rig[0].parent < 0, "retargeting: the rig has no root bone");
  num_frames_ = motion.NumFrames();
  frame_time_s_ = motion.frame_time_s;
  const Mat3& w = WorldFromBvh();
  const std::vector<Vec3> zero = motion.ZeroPosePositions();
  auto rest_point = [&](int bone, bool tail) { return tail ? rig_[bone].tail : rig_[bone].head; };

  row_of_bone_.assign(rig_.size(), -1);
  for (const RetargetRow& row : table.rows) {
    ResolvedRow rr;
    rr.mode = row.mode;
    rr.bvh_joint = FindBvhJoint(motion, row.bvh_joint);
    SKELCAP_REQUIRE(!row.mh_bones.empty(),
                    "retargeting: a row of '" << row.bvh_joint << "' drives no bone");
    for (const auto& b : row.mh_bones) {
      const int bi = FindRigBone(rig_, b);
      SKELCAP_REQUIRE(row_of_bone_[bi] < 0, "retargeting: bone '" << b << "' is in two rows");
      row_of_bone_[bi] = static_cast<int>(rows_.size());
      rr.mh_bones.push_back(bi);
    }
    if (row.mode == RetargetMode::kDirection) {
      rr.bvh_end = FindBvhJoint(motion, row.bvh_end);
      rr.mh_start_bone = FindRigBone(rig_, row.mh_start.bone);
      rr.mh_end_bone = FindRigBone(rig_, row.mh_end.bone);
      rr.mh_start_tail = row.mh_start.tail;
      rr.mh_end_tail = row.mh_end.tail;
      const Vec3 d_bvh = w * (zero[rr.bvh_end] - zero[rr.bvh_joint]);
      const Vec3 d_mh = rest_point(rr.mh_end_bone, rr.mh_end_tail) -
                        rest_point(rr.mh_start_bone, rr.mh_start_tail);
      SKELCAP_REQUIRE(d_bvh.norm() > 1e-9, "retargeting: BVH bone '" << row.bvh_joint << "' -> '"
                                                                     << row.bvh_end
                                                                     << "' has zero length");
      SKELCAP_REQUIRE(d_mh.norm() > 1e-9, "retargeting: MakeHuman segment of '"
                                              << row.bvh_joint << "' has zero length");
      rr.q = Eigen::Quaterniond::FromTwoVectors(d_mh, d_bvh).toRotationMatrix();
    } else {
      // Q of the row driving the MakeHuman parent of the first bone.
      int p = rig_[rr.mh_bones[0]].parent;
      while (p >= 0 && row_of_bone_[p] < 0) p = rig_[p].parent;
      rr.q = p >= 0 ? rows_[row_of_bone_[p]].q : Mat3::Identity();
    }
    rows_.push_back(std::move(rr));
  }
  SKELCAP_REQUIRE(row_of_bone_[0] >= 0, "retargeting: the table does not drive the root bone");

  for (int k = 0; k < 2; ++k) {
    bvh_hips_[k] = FindBvhJoint(motion, table.bvh_hips[k]);
    mh_hips_[k] = FindRigBone(rig_, table.mh_hips[k]);
  }
  double bvh_leg = 0, mh_leg = 0;
  for (int k = 0; k < 2; ++k) {
    bvh_leg += (zero[FindBvhJoint(motion, table.bvh_leg[k + 1])] -
                zero[FindBvhJoint(motion, table.bvh_leg[k])])
                   .norm();
    mh_leg += (rig_[FindRigBone(rig_, table.mh_leg[k + 1])].head -
               rig_[FindRigBone(rig_, table.mh_leg[k])].head)
                  .norm();
  }
  SKELCAP_REQUIRE(bvh_leg > 0, "retargeting: the BVH leg has zero length");
  trajectory_scale_ = mh_leg / bvh_leg;
}

void Retargeter::BvhGlobal(double source_frame, std::vector<Rigid3>* g) const {
  SKELCAP_CHECK(source_frame >= -1e-9 && source_frame <= num_frames_ - 1 + 1e-9);
  const int f0 = std::clamp(static_cast<int>(std::floor(source_frame)), 0, num_frames_ - 1);
  const int f1 = std::min(f0 + 1, num_frames_ - 1);
  const double a = std::clamp(source_frame - f0, 0.0, 1.0);
  const double* r0 = motion_.Frame(f0);
  const double* r1 = motion_.Frame(f1);
  g->resize(motion_.joints.size());
  for (size_t j = 0; j < motion_.joints.size(); ++j) {
    Rigid3 local = motion_.LocalTransform(r0, static_cast<int>(j));
    if (a > 0 && f1 != f0) {
      const Rigid3 l1 = motion_.LocalTransform(r1, static_cast<int>(j));
      const Eigen::Quaterniond q0(local.rotation), q1(l1.rotation);
      local.rotation = q0.slerp(a, q1).toRotationMatrix();
      local.translation = (1 - a) * local.translation + a * l1.translation;
    }
    const int p = motion_.joints[j].parent;
    (*g)[j] = p < 0 ? local : (*g)[p] * local;
  }
}

void Retargeter::BvhPositions(double source_frame, std::vector<Vec3>* positions) const {
  std::vector<Rigid3> g;
  BvhGlobal(source_frame, &g);
  positions->resize(g.size());
  for (size_t j = 0; j < g.size(); ++j)
    (*positions)[j] = trajectory_scale_ * (WorldFromBvh() * g[j].translation);
}

void Retargeter::Pose(double source_frame, std::vector<Rigid3>* posed_from_rest) const {
  // Per-thread buffers: no allocation per frame, safe for concurrent callers.
  thread_local std::vector<Rigid3> g;
  thread_local std::vector<Mat3> row_rotation;
  BvhGlobal(source_frame, &g);
  const Mat3& w = WorldFromBvh();
  row_rotation.resize(rows_.size());
  for (size_t r = 0; r < rows_.size(); ++r)
    row_rotation[r] = w * g[rows_[r].bvh_joint].rotation * w.transpose() * rows_[r].q;

  auto& m = *posed_from_rest;
  m.resize(rig_.size());
  for (size_t b = 0; b < rig_.size(); ++b) {
    const int p = rig_[b].parent;
    const Mat3 rot = row_of_bone_[b] >= 0 ? row_rotation[row_of_bone_[b]] : m[p].rotation;
    if (p < 0) {
      m[b] = Rigid3(rot, Vec3::Zero());
    } else {
      // The head rides on the parent: bone lengths stay MakeHuman's.
      const Vec3 head = m[p] * rig_[b].head;
      m[b] = Rigid3(rot, head - rot * rig_[b].head);
    }
  }
  // Root trajectory: move the whole rig so that the hip midpoint follows the
  // scaled BVH hip midpoint.
  const Vec3 bvh_mid =
      trajectory_scale_ * (w * (0.5 * (g[bvh_hips_[0]].translation + g[bvh_hips_[1]].translation)));
  const Vec3 mh_mid =
      0.5 * (m[mh_hips_[0]] * rig_[mh_hips_[0]].head + m[mh_hips_[1]] * rig_[mh_hips_[1]].head);
  const Vec3 shift = bvh_mid - mh_mid;
  for (auto& t : m) t.translation += shift;
}

}  // namespace skelcap
