#include "skelcap/body/skeleton_model.h"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
Mat3 Skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Mat3 RotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}

Mat3 RotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}

// Lengths as fractions of the height H between joint CENTRES (the joints of
// core/joints.h), measured on the MakeHuman default rig (default.mhskel, the
// body of synth/; gt/body.json of a 1.75 m synthetic capture): spine
// (pelvis -> neck01) 0.324 H, shoulder joint centres 0.201 H apart and
// 0.039 H below the neck base, hip joint centres 0.133 H apart, head centre
// 0.071 H from the neck base leaning 34 degrees forward (the face), upper arm
// 0.137 H, forearm 0.136 H, thigh 0.253 H, shin 0.229 H, ankle 0.044 H above
// the floor. Two offsets between the joints and the medial points, measured
// on the synthetic walk (docs/results/fit.md): the torso's medial sheet lies
// 2.8 cm in front of the spine joints (the vertebrae are at the back), so the
// spine primitive starts 0.016 H in front of the pelvis; the shin primitive
// runs 0.25 of its length past the ankle (heel and foot). The model file
// can also say where the flesh lies around each bone
// (flesh_offset_*_fraction); body/skeleton_model_test
// FleshOffsetsMeasuredOnTheMakeHumanBody measures them on the MakeHuman
// rest body and prints the lines. The built-in model has the thighs' (the
// thigh's flesh lies in front of and medial of the femur; session 8, walk
// 29.1 -> 23.3 mm with the start's candidates fitted on the bones,
// InitOptions::candidates_on_bones); the other segments' did not help
// (docs/MODEL.md, docs/results/fit.md). Drillis-Contini / Winter (fig. 4.1), the first version of this
// model, give LANDMARK heights (acromion 0.818 H, eye 0.936 H, acromion ->
// elbow 0.186 H) that put the shoulders 7 cm too high and the upper arms
// 9 cm too long against joint centres; docs/MODEL.md and
// docs/results/fit.md have the comparison.
constexpr const char* kDefaultToml = R"toml(
format = "skelcap-body-model"
version = 1
name = "menier2006"
default_height_m = 1.75
ankle_height_fraction = 0.044
head_joint_fraction = [0.913, 0.362]

[[segment]]
name = "spine"
parent = ""
attach_offset_fraction = [0.016, 0.0, 0.0]
rest_direction = [0.0, 0.0, 1.0]
length_fraction = 0.324
sigma_m = 0.03

[[segment]]
name = "shoulders"
parent = "spine"
attach = "end"
centred = true
attach_offset_fraction = [0.0, 0.0, -0.039]
rest_direction = [0.0, -1.0, 0.0]
length_fraction = 0.201
sigma_m = 0.03

[[segment]]
name = "hips"
parent = ""
centred = true
rest_direction = [0.0, -1.0, 0.0]
length_fraction = 0.133
sigma_m = 0.03

[[segment]]
name = "head"
parent = "spine"
attach = "end"
rest_direction = [0.5547001962252291, 0.0, 0.8320502943378437]
length_fraction = 0.071
extension_fraction = 0.4
sigma_m = 0.02
joint = true
singular_axis = [0.8320502943378437, 0.0, -0.5547001962252291]
alpha_limits_deg = [-45.0, 45.0]
beta_limits_deg = [-45.0, 60.0]

[[segment]]
name = "l_upper_arm"
parent = "shoulders"
attach = "start"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.137
sigma_m = 0.01
joint = true
singular_axis = [-0.70710678118654752, -0.70710678118654752, 0.0]
alpha_limits_deg = [-240.0, 240.0]
beta_limits_deg = [-88.0, 88.0]

[[segment]]
name = "l_forearm"
parent = "l_upper_arm"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.136
extension_fraction = 0.35
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-155.0, 10.0]
beta_limits_deg = [-85.0, 85.0]

[[segment]]
name = "r_upper_arm"
parent = "shoulders"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.137
sigma_m = 0.01
joint = true
singular_axis = [-0.70710678118654752, 0.70710678118654752, 0.0]
alpha_limits_deg = [-240.0, 240.0]
beta_limits_deg = [-88.0, 88.0]

[[segment]]
name = "r_forearm"
parent = "r_upper_arm"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.136
extension_fraction = 0.35
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-155.0, 10.0]
beta_limits_deg = [-85.0, 85.0]

[[segment]]
name = "l_thigh"
parent = "hips"
attach = "start"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.253
flesh_offset_start_fraction = [0.0059, -0.0107, 0.0]
flesh_offset_end_fraction = [0.0041, -0.0078, 0.0]
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-125.0, 35.0]
beta_limits_deg = [-30.0, 55.0]

[[segment]]
name = "l_shin"
parent = "l_thigh"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.229
extension_fraction = 0.25
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-5.0, 150.0]
beta_limits_deg = [-20.0, 20.0]

[[segment]]
name = "r_thigh"
parent = "hips"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.253
flesh_offset_start_fraction = [0.0059, 0.0107, 0.0]
flesh_offset_end_fraction = [0.0041, 0.0078, 0.0]
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-125.0, 35.0]
beta_limits_deg = [-55.0, 30.0]

[[segment]]
name = "r_shin"
parent = "r_thigh"
attach = "end"
rest_direction = [0.0, 0.0, -1.0]
length_fraction = 0.229
extension_fraction = 0.25
sigma_m = 0.01
joint = true
singular_axis = [0.0, 1.0, 0.0]
alpha_limits_deg = [-5.0, 150.0]
beta_limits_deg = [-20.0, 20.0]
)toml";

Vec3 ReadVec3(const toml::node_view<const toml::node>& node, const std::string& where) {
  const toml::array* arr = node.as_array();
  SKELCAP_REQUIRE(arr != nullptr && arr->size() == 3, where << " must be an array of 3 numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const auto x = (*arr)[i].value<double>();
    SKELCAP_REQUIRE(x.has_value(), where << "[" << i << "] is not a number");
    v[i] = *x;
  }
  return v;
}

std::array<double, 2> ReadLimitsDeg(const toml::node_view<const toml::node>& node,
                                    const std::string& where, std::array<double, 2> fallback) {
  if (!node) return fallback;
  const toml::array* arr = node.as_array();
  SKELCAP_REQUIRE(arr != nullptr && arr->size() == 2, where << " must be [lo, hi] in degrees");
  std::array<double, 2> out{};
  for (int i = 0; i < 2; ++i) {
    const auto x = (*arr)[i].value<double>();
    SKELCAP_REQUIRE(x.has_value(), where << "[" << i << "] is not a number");
    out[i] = *x * kDeg;
  }
  return out;
}

}  // namespace

Mat3 ExpSO3(const Vec3& phi) { return RotationFromRodrigues(phi); }

Vec3 LogSO3(const Mat3& rotation) { return RodriguesFromRotation(rotation); }

Mat3 RightJacobianSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const Mat3 k = Skew(phi);
  if (theta2 < 1e-10) return Mat3::Identity() - 0.5 * k + (1.0 / 6.0) * k * k;
  const double theta = std::sqrt(theta2);
  return Mat3::Identity() - (1.0 - std::cos(theta)) / theta2 * k +
         (theta - std::sin(theta)) / (theta2 * theta) * k * k;
}

Pose Pose::FromParams(const PoseParams& params) {
  Pose pose;
  pose.world_from_body.translation = params.segment<3>(0);
  pose.world_from_body.rotation = ExpSO3(params.segment<3>(3));
  pose.angles = params.segment<kNumJointAngles>(6);
  return pose;
}

PoseParams Pose::ToParams() const {
  PoseParams p;
  p.segment<3>(0) = world_from_body.translation;
  p.segment<3>(3) = LogSO3(world_from_body.rotation);
  p.segment<kNumJointAngles>(6) = angles;
  return p;
}

double Pose::Heading() const {
  const Vec3 x = world_from_body.rotation.col(0);
  return std::atan2(x.y(), x.x());
}

const char* ModelSpec::DefaultToml() { return kDefaultToml; }

ModelSpec ModelSpec::Default() {
  static const ModelSpec spec = FromTomlString(kDefaultToml, "<built-in model>");
  return spec;
}

ModelSpec ModelSpec::FromTomlFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  SKELCAP_REQUIRE(in.good(), path.string() << ": cannot open the body model file");
  std::stringstream ss;
  ss << in.rdbuf();
  return FromTomlString(ss.str(), path.string());
}

ModelSpec ModelSpec::FromTomlString(const std::string& text, const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    SKELCAP_THROW(source_name << ": invalid TOML: " << e.description() << " (line "
                              << e.source().begin.line << ")");
  }
  const auto format = root["format"].value<std::string>();
  SKELCAP_REQUIRE(format && *format == "skelcap-body-model",
                  source_name << ": key 'format' must be \"skelcap-body-model\"");
  const auto version = root["version"].value<int64_t>();
  SKELCAP_REQUIRE(version && *version == 1, source_name << ": key 'version' must be 1");
  ModelSpec spec;
  spec.name = root["name"].value_or(std::string("unnamed"));
  spec.default_height_m = root["default_height_m"].value_or(1.75);
  spec.ankle_height_fraction = root["ankle_height_fraction"].value_or(0.044);
  if (const toml::array* hj = root["head_joint_fraction"].as_array()) {
    SKELCAP_REQUIRE(hj->size() == 2 && (*hj)[0].is_number() && (*hj)[1].is_number(),
                    source_name << ": key 'head_joint_fraction' must be [along, forward]");
    spec.head_joint_fraction = {(*hj)[0].value_or(1.0), (*hj)[1].value_or(0.0)};
  } else {
    SKELCAP_REQUIRE(!root.contains("head_joint_fraction"),
                    source_name << ": key 'head_joint_fraction' must be an array [along, forward]");
    spec.head_joint_fraction = {1.0, 0.0};
  }
  const toml::array* segs = root["segment"].as_array();
  SKELCAP_REQUIRE(segs != nullptr && segs->size() == kNumSegments,
                  source_name << ": expected " << kNumSegments << " [[segment]] tables");
  for (int s = 0; s < kNumSegments; ++s) {
    const toml::table* t = (*segs)[s].as_table();
    SKELCAP_REQUIRE(t != nullptr, source_name << ": segment " << s << " is not a table");
    const toml::node_view<const toml::node> node{t};
    SegmentSpec& seg = spec.segments[s];
    seg.name = node["name"].value_or(std::string());
    const std::string where = source_name + ": segment '" + seg.name + "'";
    SKELCAP_REQUIRE(seg.name == kSegmentNames[s],
                    source_name << ": segment " << s << " must be named '" << kSegmentNames[s]
                                << "', got '" << seg.name << "'");
    const std::string parent = node["parent"].value_or(std::string());
    seg.parent = -1;
    if (!parent.empty()) {
      for (int p = 0; p < s; ++p) {
        if (parent == kSegmentNames[p]) seg.parent = p;
      }
      SKELCAP_REQUIRE(seg.parent >= 0,
                      where << ": parent '" << parent << "' is not an earlier segment");
    }
    const std::string attach = node["attach"].value_or(std::string("end"));
    SKELCAP_REQUIRE(attach == "end" || attach == "start",
                    where << ": attach must be \"start\" or \"end\"");
    seg.attach_at_end = attach == "end";
    seg.centred = node["centred"].value_or(false);
    if (node["attach_offset_fraction"]) {
      seg.attach_offset_fraction =
          ReadVec3(node["attach_offset_fraction"], where + ": attach_offset_fraction");
    }
    seg.rest_direction = ReadVec3(node["rest_direction"], where + ": rest_direction");
    seg.length_fraction = node["length_fraction"].value_or(-1.0);
    seg.extension_fraction = node["extension_fraction"].value_or(0.0);
    if (node["flesh_offset_start_fraction"]) {
      seg.flesh_offset_fraction[0] =
          ReadVec3(node["flesh_offset_start_fraction"], where + ": flesh_offset_start_fraction");
    }
    if (node["flesh_offset_end_fraction"]) {
      seg.flesh_offset_fraction[1] =
          ReadVec3(node["flesh_offset_end_fraction"], where + ": flesh_offset_end_fraction");
    }
    seg.sigma_m = node["sigma_m"].value_or(-1.0);
    seg.has_joint = node["joint"].value_or(false);
    if (seg.has_joint) {
      seg.singular_axis = ReadVec3(node["singular_axis"], where + ": singular_axis");
      seg.alpha_limits =
          ReadLimitsDeg(node["alpha_limits_deg"], where + ": alpha_limits_deg", seg.alpha_limits);
      seg.beta_limits =
          ReadLimitsDeg(node["beta_limits_deg"], where + ": beta_limits_deg", seg.beta_limits);
    }
  }
  spec.Check();
  return spec;
}

void ModelSpec::Check() const {
  SKELCAP_REQUIRE(IsPlausibleBodyHeight(default_height_m),
                  "body model '" << name << "': default_height_m must be in (" << kMinBodyHeightM << ", "
                                 << kMaxBodyHeightM << ") m");
  SKELCAP_REQUIRE(ankle_height_fraction > 0.0 && ankle_height_fraction < 0.2,
                  "body model '" << name << "': ankle_height_fraction must be in (0, 0.2)");
  for (double f : head_joint_fraction) {
    SKELCAP_REQUIRE(std::isfinite(f) && f > -2.0 && f < 2.0,
                    "body model '" << name << "': head_joint_fraction values must be in (-2, 2)");
  }
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentSpec& seg = segments[s];
    const std::string where = "body model '" + name + "': segment '" + seg.name + "'";
    SKELCAP_REQUIRE(seg.name == kSegmentNames[s],
                    where << ": segment " << s << " must be '" << kSegmentNames[s] << "'");
    SKELCAP_REQUIRE(seg.parent < s && seg.parent >= -1, where << ": parent must come earlier");
    SKELCAP_REQUIRE(std::abs(seg.rest_direction.norm() - 1.0) < 1e-6,
                    where << ": rest_direction must be a unit vector");
    SKELCAP_REQUIRE(seg.length_fraction > 0.0 && seg.length_fraction < 1.0,
                    where << ": length_fraction must be in (0, 1)");
    SKELCAP_REQUIRE(seg.attach_offset_fraction.cwiseAbs().maxCoeff() < 1.0,
                    where << ": attach_offset_fraction components must be in (-1, 1)");
    SKELCAP_REQUIRE(seg.extension_fraction >= 0.0 && seg.extension_fraction < 1.0,
                    where << ": extension_fraction must be in [0, 1)");
    for (int e = 0; e < 2; ++e) {
      SKELCAP_REQUIRE(seg.flesh_offset_fraction[e].allFinite() &&
                          seg.flesh_offset_fraction[e].cwiseAbs().maxCoeff() < 0.2,
                      where << ": flesh_offset_" << (e == 0 ? "start" : "end")
                            << "_fraction components must be in (-0.2, 0.2)");
    }
    SKELCAP_REQUIRE(seg.sigma_m > 0.0 && seg.sigma_m < 1.0,
                    where << ": sigma_m must be in (0, 1) m");
    const bool must_have_joint = s >= kHeadSegment;
    SKELCAP_REQUIRE(seg.has_joint == must_have_joint,
                    where << (must_have_joint ? ": needs a two-DOF joint (joint = true)"
                                              : ": is rigid to the root (no joint)"));
    if (seg.has_joint) {
      SKELCAP_REQUIRE(std::abs(seg.singular_axis.norm() - 1.0) < 1e-6,
                      where << ": singular_axis must be a unit vector");
      SKELCAP_REQUIRE(std::abs(seg.singular_axis.dot(seg.rest_direction)) < 1e-6,
                      where << ": singular_axis must be perpendicular to rest_direction");
      SKELCAP_REQUIRE(seg.alpha_limits[0] < seg.alpha_limits[1],
                      where << ": alpha limits must satisfy lo < hi");
      SKELCAP_REQUIRE(seg.beta_limits[0] < seg.beta_limits[1],
                      where << ": beta limits must satisfy lo < hi");
    }
  }
}

BodyModel::BodyModel(const ModelSpec& spec, double height_m) : spec_(spec), height_m_(height_m) {
  spec_.Check();
  SKELCAP_REQUIRE(IsPlausibleBodyHeight(height_m), "body height " << height_m << " m is outside ("
                                                                  << kMinBodyHeightM << ", " << kMaxBodyHeightM
                                                                  << ") m");
  int joint = 0;
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentSpec& seg = spec_.segments[s];
    length_m_[s] = seg.length_fraction * height_m;
    attach_offset_m_[s] = seg.attach_offset_fraction * height_m;
    flesh_offset_m_[s] = {seg.flesh_offset_fraction[0] * height_m,
                          seg.flesh_offset_fraction[1] * height_m};
    if (s == kHeadSegment) {
      // Along the rest direction d0 and towards the front perpendicular to it
      // (body x without its d0 component; none if the head points along x).
      const Vec3 d0 = seg.rest_direction;
      Vec3 front = Vec3::UnitX() - d0.x() * d0;
      front = front.norm() > 1e-9 ? Vec3(front.normalized()) : Vec3::Zero();
      head_joint_offset_m_ = length_m_[s] * (spec_.head_joint_fraction[0] * d0 +
                                             spec_.head_joint_fraction[1] * front);
    }
    segment_joint_[s] = seg.has_joint ? joint++ : -1;
    if (seg.has_joint) {
      SKELCAP_CHECK(kJointSegment[segment_joint_[s]] == s);
      const Vec3 a = seg.singular_axis;
      const Vec3 d0 = seg.rest_direction;
      joint_frame_[s].col(0) = a;
      joint_frame_[s].col(1) = d0.cross(a);
      joint_frame_[s].col(2) = d0;
    } else {
      joint_frame_[s].setIdentity();
    }
    if (seg.parent >= 0) ancestor_joints_[s] = ancestor_joints_[seg.parent];
    if (seg.has_joint) ancestor_joints_[s].push_back(segment_joint_[s]);
  }
  SKELCAP_CHECK(joint == kNumModelJoints);
}

double BodyModel::rest_pelvis_height_m() const {
  return std::min(length_m_[kLThigh] + length_m_[kLShin], length_m_[kRThigh] + length_m_[kRShin]) +
         spec_.ankle_height_fraction * height_m_;
}

void BodyModel::Forward(const Pose& pose, Kinematics* kin) const {
  kin->root_rotation = pose.world_from_body.rotation;
  kin->root_translation = pose.world_from_body.translation;
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentSpec& seg = spec_.segments[s];
    const Mat3& parent_rotation = seg.parent >= 0 ? kin->rotation[seg.parent] : kin->root_rotation;
    Vec3 attach;
    if (seg.parent < 0) {
      attach = kin->root_translation;
    } else {
      attach = seg.attach_at_end ? kin->end[seg.parent] : kin->start[seg.parent];
    }
    if (!attach_offset_m_[s].isZero()) attach += parent_rotation * attach_offset_m_[s];
    const int k = segment_joint_[s];
    if (k >= 0) {
      const Mat3& c = joint_frame_[s];
      const double alpha = pose.angles[2 * k];
      const double beta = pose.angles[2 * k + 1];
      const Mat3 pc = parent_rotation * c;
      const Mat3 rx = RotX(alpha);
      kin->rotation[s] = pc * rx * RotY(beta) * c.transpose();
      kin->axis_alpha[k] = pc.col(0);
      kin->axis_beta[k] = pc * rx.col(1);
      kin->joint_origin[k] = attach;
    } else {
      kin->rotation[s] = parent_rotation;
    }
    const Vec3 dir = kin->rotation[s] * seg.rest_direction;
    const double len = length_m_[s];
    kin->start[s] = seg.centred ? Vec3(attach - 0.5 * len * dir) : attach;
    kin->end[s] = kin->start[s] + len * dir;
    // The primitive: start + u (end - start) + R ((1 - u) o0 + u o1) for u
    // in [0, 1 + extension].
    const double u_tip = 1.0 + seg.extension_fraction;
    kin->base[s] = kin->start[s];
    kin->tip[s] = kin->end[s] + seg.extension_fraction * len * dir;
    const auto& off = flesh_offset_m_[s];
    if (!off[0].isZero() || !off[1].isZero()) {
      const Vec3 o0 = kin->rotation[s] * off[0];
      const Vec3 o1 = kin->rotation[s] * off[1];
      kin->base[s] += o0;
      kin->tip[s] += (1.0 - u_tip) * o0 + u_tip * o1;
    }
  }
}

void BodyModel::PointJacobianTangent(const Kinematics& kin, int segment, const Vec3& p,
                                     PointJacobian* J) const {
  J->setZero();
  J->block<3, 3>(0, 0).setIdentity();
  // p = R q + t, R -> R Exp(delta): dp = -R [q]x delta.
  const Vec3 q = kin.root_rotation.transpose() * (p - kin.root_translation);
  J->block<3, 3>(0, 3) = -kin.root_rotation * Skew(q);
  for (int k : ancestor_joints_[segment]) {
    const Vec3 r = p - kin.joint_origin[k];
    J->col(6 + 2 * k) = kin.axis_alpha[k].cross(r);
    J->col(7 + 2 * k) = kin.axis_beta[k].cross(r);
  }
}

void BodyModel::SegmentEndJacobians(const Kinematics& kin, int segment, PointJacobian* J_start,
                                    PointJacobian* J_end) const {
  PointJacobianTangent(kin, segment, kin.start[segment], J_start);
  PointJacobianTangent(kin, segment, kin.end[segment], J_end);
}

std::array<double, 2> BodyModel::AnglesForDirection(int segment,
                                                    const Vec3& direction_in_parent) const {
  SKELCAP_CHECK(segment_joint_[segment] >= 0);
  const Vec3 d = joint_frame_[segment].transpose() * direction_in_parent.normalized();
  return {std::atan2(-d.y(), d.z()), std::asin(std::clamp(d.x(), -1.0, 1.0))};
}

JointPositions BodyModel::Joints(const Kinematics& kin) const {
  JointPositions j;
  j[kPelvis] = 0.5 * (kin.start[kHips] + kin.end[kHips]);
  j[kNeck] = kin.end[kSpine];
  j[kHead] = kin.start[kHeadSegment] + kin.rotation[kHeadSegment] * head_joint_offset_m_;
  j[kLShoulder] = kin.start[kShoulders];
  j[kRShoulder] = kin.end[kShoulders];
  j[kLElbow] = kin.end[kLUpperArm];
  j[kLWrist] = kin.end[kLForearm];
  j[kRElbow] = kin.end[kRUpperArm];
  j[kRWrist] = kin.end[kRForearm];
  j[kLHip] = kin.start[kHips];
  j[kRHip] = kin.end[kHips];
  j[kLKnee] = kin.end[kLThigh];
  j[kLAnkle] = kin.end[kLShin];
  j[kRKnee] = kin.end[kRThigh];
  j[kRAnkle] = kin.end[kRShin];
  return j;
}

Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> TangentToParamsJacobian(
    const PoseParams& params) {
  Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> m;
  m.setIdentity();
  m.block<3, 3>(3, 3) = RightJacobianSO3(params.segment<3>(3));
  return m;
}

}  // namespace skelcap
