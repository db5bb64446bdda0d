#include "skelcap/synth/actor.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "skelcap/core/error.h"
#include "skelcap/io/bvh.h"
#include "skelcap/synth/makehuman.h"
#include "skelcap/synth/retarget.h"
#include "skelcap/synth/skinning.h"

namespace skelcap {
namespace {

// Truth joints (core/joints.h) as rig points: the mean of the heads of these
// bones, carried by the bones' motions. kHead is special (head_centre_rest).
const std::array<std::vector<const char*>, kNumJoints>& TruthBones() {
  static const std::array<std::vector<const char*>, kNumJoints> t = {{
      {"upperleg01.L", "upperleg01.R"},  // pelvis = hip midpoint
      {"neck01"},                        // neck = base of the neck
      {},                                // head: centre of the head vertices
      {"upperarm01.L"},
      {"lowerarm01.L"},
      {"wrist.L"},
      {"upperarm01.R"},
      {"lowerarm01.R"},
      {"wrist.R"},
      {"upperleg01.L"},
      {"lowerleg01.L"},
      {"foot.L"},
      {"upperleg01.R"},
      {"lowerleg01.R"},
      {"foot.R"},
  }};
  return t;
}

// The closest ancestor of a bone listed here sets the clothing of the skin it
// dominates; kTorso is split at the waist into shirt and trousers.
enum class Region { kSkin, kHead, kTorso, kShirt, kTrousers, kShoes };
const std::map<std::string, Region>& RegionOfBone() {
  static const std::map<std::string, Region> m = {
      {"root", Region::kTorso},        {"spine05", Region::kTorso},
      {"spine04", Region::kTorso},     {"spine03", Region::kShirt},
      {"neck01", Region::kSkin},       {"head", Region::kHead},
      {"pelvis.L", Region::kTrousers}, {"pelvis.R", Region::kTrousers},
      {"foot.L", Region::kShoes},      {"foot.R", Region::kShoes},
      {"clavicle.L", Region::kShirt},  {"clavicle.R", Region::kShirt},
      {"lowerarm01.L", Region::kSkin}, {"lowerarm01.R", Region::kSkin},
  };
  return m;
}

// How each model segment (kModelSegmentNames order) is lengthened on the
// rig: one or two parts (left/right halves for the widths), each stretching
// `stretch` bones from the mean head of `start` bones to the mean head of
// `end` bones (empty: the centre of the head) and translating the subtrees
// of `moved`.
struct SegmentPart {
  std::vector<const char*> start, end, stretch, moved;
};
const std::array<std::vector<SegmentPart>, 12>& SegmentParts() {
  static const std::array<std::vector<SegmentPart>, 12> t = [] {
    std::array<std::vector<SegmentPart>, 12> p;
    p[0] = {{{"upperleg01.L", "upperleg01.R"},
             {"neck01"},
             {"spine05", "spine04", "spine03", "spine02", "spine01", "breast.L", "breast.R"},
             {"neck01", "clavicle.L", "clavicle.R"}}};
    p[1] = {{{"upperarm01.L", "upperarm01.R"},
             {"upperarm01.L"},
             {"clavicle.L", "shoulder01.L"},
             {"upperarm01.L"}},
            {{"upperarm01.L", "upperarm01.R"},
             {"upperarm01.R"},
             {"clavicle.R", "shoulder01.R"},
             {"upperarm01.R"}}};
    p[2] = {{{"upperleg01.L", "upperleg01.R"}, {"upperleg01.L"}, {"pelvis.L"}, {"upperleg01.L"}},
            {{"upperleg01.L", "upperleg01.R"}, {"upperleg01.R"}, {"pelvis.R"}, {"upperleg01.R"}}};
    p[3] = {{{"neck01"}, {}, {"neck01", "neck02", "neck03"}, {"head"}}};
    p[4] = {
        {{"upperarm01.L"}, {"lowerarm01.L"}, {"upperarm01.L", "upperarm02.L"}, {"lowerarm01.L"}}};
    p[5] = {{{"lowerarm01.L"}, {"wrist.L"}, {"lowerarm01.L", "lowerarm02.L"}, {"wrist.L"}}};
    p[6] = {
        {{"upperarm01.R"}, {"lowerarm01.R"}, {"upperarm01.R", "upperarm02.R"}, {"lowerarm01.R"}}};
    p[7] = {{{"lowerarm01.R"}, {"wrist.R"}, {"lowerarm01.R", "lowerarm02.R"}, {"wrist.R"}}};
    p[8] = {
        {{"upperleg01.L"}, {"lowerleg01.L"}, {"upperleg01.L", "upperleg02.L"}, {"lowerleg01.L"}}};
    p[9] = {{{"lowerleg01.L"}, {"foot.L"}, {"lowerleg01.L", "lowerleg02.L"}, {"foot.L"}}};
    p[10] = {
        {{"upperleg01.R"}, {"lowerleg01.R"}, {"upperleg01.R", "upperleg02.R"}, {"lowerleg01.R"}}};
    p[11] = {{{"lowerleg01.R"}, {"foot.R"}, {"lowerleg01.R", "lowerleg02.R"}, {"foot.R"}}};
    return p;
  }();
  return t;
}

void ApplySegmentScales(const std::array<double, 12>& scale, MakeHumanBody* body) {
  auto mean_head = [&](const std::vector<const char*>& names) {
    if (names.empty()) return SubtreeVertexCentroid(*body, body->Bone("head"));
    Vec3 sum = Vec3::Zero();
    for (const char* n : names) sum += body->bones[body->Bone(n)].head;
    return Vec3(sum / static_cast<double>(names.size()));
  };
  auto indices = [&](const std::vector<const char*>& names) {
    std::vector<int> out;
    for (const char* n : names) out.push_back(body->Bone(n));
    return out;
  };
  for (int s = 0; s < 12; ++s) {
    if (scale[s] == 1.0) continue;
    // Both halves of a width are measured before either moves.
    std::vector<std::pair<Vec3, Vec3>> ends;
    for (const SegmentPart& part : SegmentParts()[s])
      ends.push_back({mean_head(part.start), mean_head(part.end)});
    for (size_t k = 0; k < ends.size(); ++k) {
      const SegmentPart& part = SegmentParts()[s][k];
      StretchSegment(ends[k].first, ends[k].second, scale[s], indices(part.stretch),
                     indices(part.moved), body);
    }
  }
}

}  // namespace

void ActorOptions::Check() const {
  SKELCAP_REQUIRE(std::isfinite(height_m) && height_m > 0.5 && height_m < 2.5,
                  "ActorOptions.height_m must be in (0.5, 2.5) m, is " << height_m);
  for (size_t i = 0; i < segment_scale.size(); ++i)
    SKELCAP_REQUIRE(
        std::isfinite(segment_scale[i]) && segment_scale[i] > 0.3 && segment_scale[i] < 3.0,
        "ActorOptions.segment_scale[" << i << "] (" << kModelSegmentNames[i]
                                      << ") must be in (0.3, 3), is " << segment_scale[i]);
  SKELCAP_REQUIRE(std::isfinite(fps) && fps > 0 && fps <= 1000,
                  "ActorOptions.fps must be in (0, 1000], is " << fps);
  SKELCAP_REQUIRE(first_frame >= 0, "ActorOptions.first_frame must be >= 0, is " << first_frame);
  SKELCAP_REQUIRE(num_frames == -1 || num_frames >= 1,
                  "ActorOptions.num_frames must be -1 (to the end) or >= 1, is " << num_frames);
}

struct SyntheticActor::Impl {
  ActorOptions options;
  MakeHumanBody body;
  std::unique_ptr<Retargeter> retarget;
  std::vector<BodyMaterial> materials;
  std::array<std::vector<int>, kNumJoints> truth_bones;
  int head_bone = -1;
  Vec3 head_centre_rest = Vec3::Zero();
  Vec3 world_offset = Vec3::Zero();  // floor and centring, added to every pose
  int num_frames = 0;
  double source_base = 0;  // first usable BVH frame

  double SourceFrame(int frame) const {
    const double t = (options.first_frame + frame) / options.fps;
    return std::min(source_base + t / retarget->SourceFrameTime(),
                    static_cast<double>(retarget->NumSourceFrames() - 1));
  }
  void BoneMotions(int frame, std::vector<Rigid3>* m) const {
    retarget->Pose(SourceFrame(frame), m);
    for (auto& t : *m) t.translation += world_offset;
  }
  JointPositions Joints(const std::vector<Rigid3>& m) const {
    JointPositions j;
    for (int k = 0; k < kNumJoints; ++k) {
      if (k == kHead) {
        j[k] = m[head_bone] * head_centre_rest;
        continue;
      }
      Vec3 sum = Vec3::Zero();
      for (int b : truth_bones[k]) sum += m[b] * body.bones[b].head;
      j[k] = sum / static_cast<double>(truth_bones[k].size());
    }
    return j;
  }
  void AssignMaterials();
};

void SyntheticActor::Impl::AssignMaterials() {
  // Region of every bone: its closest listed ancestor.
  std::vector<Region> region(body.bones.size(), Region::kSkin);
  for (size_t b = 0; b < body.bones.size(); ++b) {
    for (int a = static_cast<int>(b); a >= 0; a = body.bones[a].parent) {
      const auto it = RegionOfBone().find(body.bones[a].name);
      if (it != RegionOfBone().end()) {
        region[b] = it->second;
        break;
      }
    }
  }
  const double hip_z = 0.5 * (body.bones[truth_bones[kLHip][0]].head.z() +
                              body.bones[truth_bones[kRHip][0]].head.z());
  const double height = options.height_m;
  const double waist_z = hip_z + 0.06 * height;
  const Vec3& c = head_centre_rest;
  materials.resize(body.triangles.size());
  std::vector<double> bone_weight(body.bones.size(), 0.0);
  for (size_t t = 0; t < body.triangles.size(); ++t) {
    // The bone with the largest summed weight over the triangle's corners.
    int best = 0;
    Vec3 centroid = Vec3::Zero();
    for (int v : body.triangles[t]) {
      centroid += body.rest_vertices[v] / 3.0;
      for (int k = body.weights.begin[v]; k < body.weights.begin[v + 1]; ++k)
        bone_weight[body.weights.bone[k]] += body.weights.weight[k];
    }
    for (int v : body.triangles[t])
      for (int k = body.weights.begin[v]; k < body.weights.begin[v + 1]; ++k) {
        const int b = body.weights.bone[k];
        if (bone_weight[b] > bone_weight[best]) best = b;
      }
    for (int v : body.triangles[t])
      for (int k = body.weights.begin[v]; k < body.weights.begin[v + 1]; ++k)
        bone_weight[body.weights.bone[k]] = 0.0;
    BodyMaterial mat = BodyMaterial::kSkin;
    switch (region[best]) {
      case Region::kSkin:
        mat = BodyMaterial::kSkin;
        break;
      case Region::kShirt:
        mat = BodyMaterial::kShirt;
        break;
      case Region::kTrousers:
        mat = BodyMaterial::kTrousers;
        break;
      case Region::kShoes:
        mat = BodyMaterial::kShoes;
        break;
      case Region::kTorso:
        mat = centroid.z() < waist_z ? BodyMaterial::kTrousers : BodyMaterial::kShirt;
        break;
      case Region::kHead: {
        // The body faces -y: hair covers the crown and the back of the head.
        const double r = 0.05 * height / 1.75;
        const bool crown = centroid.z() > c.z() + 0.9 * r;
        const bool back = centroid.y() > c.y() + 0.1 * r && centroid.z() > c.z() - 0.6 * r;
        mat = crown || back ? BodyMaterial::kHair : BodyMaterial::kSkin;
        break;
      }
    }
    materials[t] = mat;
  }
}

SyntheticActor::SyntheticActor(const ActorOptions& options, const std::filesystem::path& data_dir)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  Impl& s = *impl_;
  s.options = options;
  s.body = LoadMakeHuman(data_dir / "makehuman");
  MakeHumanBody& body = s.body;
  ApplySegmentScales(options.segment_scale, &body);

  // Uniform scale to the wanted standing height, feet at z = 0 in the rest pose.
  double zmin = 1e30, zmax = -1e30;
  for (const Vec3& v : body.rest_vertices) {
    zmin = std::min(zmin, v.z());
    zmax = std::max(zmax, v.z());
  }
  const double k = options.height_m / (zmax - zmin);
  const Vec3 base(0, 0, zmin);
  for (Vec3& v : body.rest_vertices) v = k * (v - base);
  for (MakeHumanBone& b : body.bones) {
    b.head = k * (b.head - base);
    b.tail = k * (b.tail - base);
  }

  for (int j = 0; j < kNumJoints; ++j)
    for (const char* name : TruthBones()[j]) s.truth_bones[j].push_back(body.Bone(name));
  s.head_bone = body.Bone("head");
  s.head_centre_rest = SubtreeVertexCentroid(body, s.head_bone);
  s.AssignMaterials();

  // Motion.
  const std::filesystem::path bvh_path =
      options.motion_bvh.empty() ? data_dir / "motions/cmu/104_22.bvh" : options.motion_bvh;
  const BvhMotion motion = ReadBvh(bvh_path);
  s.source_base = options.skip_bvh_first_frame ? 1 : 0;
  SKELCAP_REQUIRE(motion.NumFrames() > s.source_base,
                  bvh_path.string() << ": no frames left after skipping the first (T-pose) frame");
  try {
    s.retarget = std::make_unique<Retargeter>(motion, body.bones, CmuToMakeHumanTable());
  } catch (const Error& e) {
    SKELCAP_THROW(bvh_path.string() << ": " << e.what());
  }
  const double duration = (motion.NumFrames() - 1 - s.source_base) * motion.frame_time_s;
  const int total = static_cast<int>(std::floor(duration * options.fps + 1e-6)) + 1;
  SKELCAP_REQUIRE(options.first_frame < total,
                  bvh_path.string()
                      << ": ActorOptions.first_frame " << options.first_frame
                      << " is past the end (" << total << " frames at " << options.fps << " fps)");
  s.num_frames = options.num_frames < 0 ? total - options.first_frame : options.num_frames;
  SKELCAP_REQUIRE(options.first_frame + s.num_frames <= total,
                  bvh_path.string()
                      << ": ActorOptions first_frame + num_frames = "
                      << options.first_frame + s.num_frames << " exceeds the " << total
                      << " frames of the motion at " << options.fps << " fps");

  // World offset: centre the pelvis trajectory's xy bounding box on the
  // origin, and put the lowest point of the first frame on the floor.
  std::vector<Rigid3> m;
  Vec3 lo(1e30, 1e30, 0), hi(-1e30, -1e30, 0);
  for (int f = 0; f < s.num_frames; ++f) {
    s.BoneMotions(f, &m);
    const Vec3 p = s.Joints(m)[kPelvis];
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  s.world_offset = Vec3(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), 0);
  std::vector<Vec3> verts;
  s.BoneMotions(0, &m);
  SkinLinearBlend(body.rest_vertices, body.weights, m, &verts);
  double lowest = 1e30;
  for (const Vec3& v : verts) lowest = std::min(lowest, v.z());
  s.world_offset.z() = -lowest;
}

SyntheticActor::~SyntheticActor() = default;

int SyntheticActor::NumFrames() const { return impl_->num_frames; }
double SyntheticActor::Fps() const { return impl_->options.fps; }
const std::vector<std::array<int, 3>>& SyntheticActor::Triangles() const {
  return impl_->body.triangles;
}
const std::vector<BodyMaterial>& SyntheticActor::TriangleMaterials() const {
  return impl_->materials;
}
int SyntheticActor::NumVertices() const {
  return static_cast<int>(impl_->body.rest_vertices.size());
}

void SyntheticActor::Pose(int frame, std::vector<Vec3>* vertices_in_world,
                          JointPositions* joints) const {
  SKELCAP_REQUIRE(frame >= 0 && frame < impl_->num_frames, "SyntheticActor::Pose: frame "
                                                               << frame << " is not in [0, "
                                                               << impl_->num_frames << ")");
  // Per-thread buffer: no allocation per frame, and Pose stays safe to call
  // from several threads.
  thread_local std::vector<Rigid3> m;
  impl_->BoneMotions(frame, &m);
  if (vertices_in_world != nullptr)
    SkinLinearBlend(impl_->body.rest_vertices, impl_->body.weights, m, vertices_in_world);
  if (joints != nullptr) *joints = impl_->Joints(m);
}

BodyDimensions SyntheticActor::Dimensions() const {
  const Impl& s = *impl_;
  std::vector<Rigid3> rest(s.body.bones.size());
  const JointPositions j = s.Joints(rest);
  double zmin = 1e30, zmax = -1e30;
  for (const Vec3& v : s.body.rest_vertices) {
    zmin = std::min(zmin, v.z());
    zmax = std::max(zmax, v.z());
  }
  BodyDimensions d;
  d.height_m = zmax - zmin;
  for (int i = 0; i < kNumModelSegments; ++i)
    d.segment_length_m[i] = (j[kModelSegmentJoints[i][0]] - j[kModelSegmentJoints[i][1]]).norm();
  return d;
}

}  // namespace skelcap
