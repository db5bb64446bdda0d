#include "skelcap/fit/skeleton_problem.h"

#include <algorithm>
#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// Row of one data residual: value and derivative w.r.t. the local tangent
// (t, local rotation, angles). Only the root block and the segment's ancestor
// joints are non-zero: at most 6 + 2 * depth entries.
struct SparseRow {
  double r = 0.0;
  int n = 0;
  int index[kNumPoseParams];
  double value[kNumPoseParams];
};

// The row of a height residual z / sigma (the floor contact, the head top)
// from the Jacobian of the point it measures: its z row over sigma, the
// tangent rotation mapped to the anchored delta (d e = Jr(delta) d delta).
void HeightRow(const PointJacobian& j, double sigma, const Eigen::Ref<const Eigen::VectorXd>& y,
               Eigen::Matrix<double, 1, kNumPoseParams>* row) {
  *row = j.row(2) / sigma;
  row->segment<3>(3) = row->segment<3>(3) * RightJacobianSO3(y.segment<3>(3));
}

// Computes residual and sparse Jacobian row of pair (X, s) at kin. jr maps
// the anchored delta to the local rotation increment.
inline void DataRow(const BodyModel& model, const Kinematics& kin, const Mat3& jr_t_rt,
                    const Vec3& x, int s, double scale, bool with_jacobian, SparseRow* row) {
  const Vec3& a = kin.base[s];
  const Vec3 e = kin.tip[s] - a;
  const double ee = e.squaredNorm();
  double u = ee > 0 ? (x - a).dot(e) / ee : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  const Vec3 foot = a + u * e;
  const Vec3 diff = x - foot;
  const double d = diff.norm();
  row->r = scale * d;
  row->n = 0;
  if (!with_jacobian || d < 1e-12) return;  // |.| has a zero gradient at its minimum
  const Vec3 n = diff / d;
  // Translation: -scale n.
  for (int i = 0; i < 3; ++i) {
    row->index[row->n] = i;
    row->value[row->n++] = -scale * n[i];
  }
  // Rotation: scale (R^T (n x (foot - t)))^T Jr, with jr_t_rt = Jr^T R^T.
  const Vec3 m = n.cross(foot - kin.root_translation);
  const Vec3 g = scale * (jr_t_rt * m);
  for (int i = 0; i < 3; ++i) {
    row->index[row->n] = 3 + i;
    row->value[row->n++] = g[i];
  }
  for (int k : model.ancestor_joints(s)) {
    const Vec3 v = (foot - kin.joint_origin[k]).cross(n);
    row->index[row->n] = 6 + 2 * k;
    row->value[row->n++] = -scale * kin.axis_alpha[k].dot(v);
    row->index[row->n] = 7 + 2 * k;
    row->value[row->n++] = -scale * kin.axis_beta[k].dot(v);
  }
}

// Excess of an angle over [lo, hi] (0 inside).
inline double Excess(double angle, double lo, double hi) {
  if (angle > hi) return angle - hi;
  if (angle < lo) return angle - lo;
  return 0.0;
}

}  // namespace

SkeletonProblem::SkeletonProblem(const BodyModel* model, const std::vector<Vec3>* points,
                                 const std::vector<PointSegmentPair>* pairs, double limit_sigma_rad)
    : model_(model), points_(points), pairs_(pairs), limit_sigma_(limit_sigma_rad) {
  for (int k = 0; k < kNumModelJoints; ++k) {
    const SegmentSpec& seg = model_->spec().segments[kJointSegment[k]];
    lo_[2 * k] = seg.alpha_limits[0];
    hi_[2 * k] = seg.alpha_limits[1];
    lo_[2 * k + 1] = seg.beta_limits[0];
    hi_[2 * k + 1] = seg.beta_limits[1];
  }
}

void SkeletonProblem::SetAnchor(const Pose& pose) {
  anchor_rotation_ = pose.world_from_body.rotation;
  anchor_translation_ = pose.world_from_body.translation;
  anchor_angles_ = pose.angles;
}

void SkeletonProblem::SetAnglePrior(const JointAngles& mean, double sigma_rad) {
  SetAnglePrior(mean, JointAngles::Constant(sigma_rad));
}

void SkeletonProblem::SetAnglePrior(const JointAngles& mean, const JointAngles& sigma_rad) {
  prior_mean_ = mean;
  for (int i = 0; i < kNumJointAngles; ++i)
    prior_inv_sigma_[i] = sigma_rad[i] > 0 ? 1.0 / sigma_rad[i] : 0.0;
}

void SkeletonProblem::SetFloorContact(double ankle_height_m, double sigma_m) {
  floor_height_m_ = ankle_height_m;
  floor_sigma_ = sigma_m;
}

double SkeletonProblem::FloorResidual(const Kinematics& kin,
                                      const Eigen::Ref<const Eigen::VectorXd>& y,
                                      Eigen::Matrix<double, 1, kNumPoseParams>* row) const {
  if (floor_sigma_ <= 0) {
    if (row != nullptr) row->setZero();
    return 0.0;
  }
  const int shin = kin.end[kLShin].z() <= kin.end[kRShin].z() ? kLShin : kRShin;
  const double r = (kin.end[shin].z() - floor_height_m_) / floor_sigma_;
  if (row != nullptr) {
    PointJacobian j_start, j_end;
    model_->SegmentEndJacobians(kin, shin, &j_start, &j_end);
    HeightRow(j_end, floor_sigma_, y, row);
  }
  return r;
}

void SkeletonProblem::SetHeadTop(double target_z_m, double sigma_m) {
  head_top_target_z_m_ = target_z_m;
  head_top_sigma_ = sigma_m;
}

double SkeletonProblem::HeadTopResidual(const Kinematics& kin,
                                        const Eigen::Ref<const Eigen::VectorXd>& y,
                                        Eigen::Matrix<double, 1, kNumPoseParams>* row) const {
  const double below = kin.tip[kHeadSegment].z() - head_top_target_z_m_;
  if (head_top_sigma_ <= 0 || below >= 0) {  // off, or the head reaches the target: no pull
    if (row != nullptr) row->setZero();
    return 0.0;
  }
  if (row != nullptr) {
    PointJacobian j_tip;
    model_->PointJacobianTangent(kin, kHeadSegment, kin.tip[kHeadSegment], &j_tip);
    HeightRow(j_tip, head_top_sigma_, y, row);
  }
  return below / head_top_sigma_;
}

Eigen::VectorXd SkeletonProblem::AnchorVector() const {
  Eigen::VectorXd y(kNumPoseParams);
  y.segment<3>(0) = anchor_translation_;
  y.segment<3>(3).setZero();
  y.segment<kNumJointAngles>(6) = anchor_angles_;
  return y;
}

Pose SkeletonProblem::PoseAt(const Eigen::VectorXd& y) const {
  Pose pose;
  pose.world_from_body.translation = y.segment<3>(0);
  pose.world_from_body.rotation = anchor_rotation_ * ExpSO3(y.segment<3>(3));
  pose.angles = y.segment<kNumJointAngles>(6);
  return pose;
}

int SkeletonProblem::NumResiduals() const {
  return static_cast<int>(pairs_->size()) + 2 * kNumJointAngles + 2;
}

bool SkeletonProblem::Cost(const Eigen::VectorXd& y, double* cost) {
  Kinematics kin;
  model_->Forward(PoseAt(y), &kin);
  const std::vector<Vec3>& pts = *points_;
  double sum = 0.0;
  SparseRow row;
  const Mat3 unused = Mat3::Identity();
  for (const PointSegmentPair& p : *pairs_) {
    DataRow(*model_, kin, unused, pts[p.point], p.segment, p.scale, false, &row);
    sum += row.r * row.r;
  }
  for (int i = 0; i < kNumJointAngles; ++i) {
    const double angle = y[6 + i];
    if (limit_sigma_ > 0) {
      const double r = Excess(angle, lo_[i], hi_[i]) / limit_sigma_;
      sum += r * r;
    }
    if (prior_inv_sigma_[i] > 0) {
      const double r = (angle - prior_mean_[i]) * prior_inv_sigma_[i];
      sum += r * r;
    }
  }
  const double rf = FloorResidual(kin, y, nullptr);
  const double rh = HeadTopResidual(kin, y, nullptr);
  sum += rf * rf + rh * rh;
  *cost = 0.5 * sum;
  return std::isfinite(*cost);
}

bool SkeletonProblem::Linearize(const Eigen::VectorXd& y, double* cost, Eigen::MatrixXd* jtj,
                                Eigen::VectorXd* jtr) {
  Kinematics kin;
  model_->Forward(PoseAt(y), &kin);
  const Mat3 jr_t_rt =
      RightJacobianSO3(y.segment<3>(3)).transpose() * kin.root_rotation.transpose();
  // Accumulate in a fixed-size matrix (upper triangle), then copy out.
  Eigen::Matrix<double, kNumPoseParams, kNumPoseParams> h;
  Eigen::Matrix<double, kNumPoseParams, 1> g;
  h.setZero();
  g.setZero();
  double sum = 0.0;
  const std::vector<Vec3>& pts = *points_;
  SparseRow row;
  for (const PointSegmentPair& p : *pairs_) {
    DataRow(*model_, kin, jr_t_rt, pts[p.point], p.segment, p.scale, true, &row);
    sum += row.r * row.r;
    for (int a = 0; a < row.n; ++a) {
      const int ia = row.index[a];
      const double va = row.value[a];
      g[ia] += va * row.r;
      for (int b = a; b < row.n; ++b) h(ia, row.index[b]) += va * row.value[b];
    }
  }
  for (int i = 0; i < kNumJointAngles; ++i) {
    const double angle = y[6 + i];
    if (limit_sigma_ > 0) {
      const double excess = Excess(angle, lo_[i], hi_[i]);
      const double r = excess / limit_sigma_;
      sum += r * r;
      if (excess != 0.0) {
        h(6 + i, 6 + i) += 1.0 / (limit_sigma_ * limit_sigma_);
        g[6 + i] += r / limit_sigma_;
      }
    }
    if (prior_inv_sigma_[i] > 0) {
      const double w = prior_inv_sigma_[i];
      const double r = (angle - prior_mean_[i]) * w;
      sum += r * r;
      h(6 + i, 6 + i) += w * w;
      g[6 + i] += r * w;
    }
  }
  // Rows list their indices in increasing order, so h is upper triangular.
  h.triangularView<Eigen::StrictlyLower>() = h.transpose();
  if (floor_sigma_ > 0) {
    Eigen::Matrix<double, 1, kNumPoseParams> frow;
    const double rf = FloorResidual(kin, y, &frow);
    sum += rf * rf;
    h.noalias() += frow.transpose() * frow;
    g.noalias() += frow.transpose() * rf;
  }
  if (head_top_sigma_ > 0) {
    Eigen::Matrix<double, 1, kNumPoseParams> hrow;
    const double rh = HeadTopResidual(kin, y, &hrow);
    sum += rh * rh;
    h.noalias() += hrow.transpose() * hrow;
    g.noalias() += hrow.transpose() * rh;
  }
  *jtj = h;
  *jtr = g;
  *cost = 0.5 * sum;
  return std::isfinite(*cost);
}

void SkeletonProblem::Evaluate(const double* y_ptr, double* residuals, double* jacobian) const {
  const Eigen::Map<const Eigen::VectorXd> y(y_ptr, kNumPoseParams);
  Kinematics kin;
  model_->Forward(PoseAt(y), &kin);
  const Mat3 jr_t_rt =
      RightJacobianSO3(y.segment<3>(3)).transpose() * kin.root_rotation.transpose();
  const int num_pairs = static_cast<int>(pairs_->size());
  const int total = NumResiduals();
  if (jacobian != nullptr) std::fill(jacobian, jacobian + total * kNumPoseParams, 0.0);
  SparseRow row;
  for (int i = 0; i < num_pairs; ++i) {
    const PointSegmentPair& p = (*pairs_)[i];
    DataRow(*model_, kin, jr_t_rt, (*points_)[p.point], p.segment, p.scale, jacobian != nullptr,
            &row);
    residuals[i] = row.r;
    if (jacobian != nullptr) {
      for (int a = 0; a < row.n; ++a) jacobian[i * kNumPoseParams + row.index[a]] = row.value[a];
    }
  }
  for (int i = 0; i < kNumJointAngles; ++i) {
    const double angle = y[6 + i];
    const int rl = num_pairs + i;
    const int rp = num_pairs + kNumJointAngles + i;
    residuals[rl] = 0.0;
    residuals[rp] = 0.0;
    if (limit_sigma_ > 0) {
      const double excess = Excess(angle, lo_[i], hi_[i]);
      residuals[rl] = excess / limit_sigma_;
      if (jacobian != nullptr && excess != 0.0) {
        jacobian[rl * kNumPoseParams + 6 + i] = 1.0 / limit_sigma_;
      }
    }
    if (prior_inv_sigma_[i] > 0) {
      residuals[rp] = (angle - prior_mean_[i]) * prior_inv_sigma_[i];
      if (jacobian != nullptr) jacobian[rp * kNumPoseParams + 6 + i] = prior_inv_sigma_[i];
    }
  }
  const int rf = num_pairs + 2 * kNumJointAngles;
  Eigen::Matrix<double, 1, kNumPoseParams> frow;
  residuals[rf] = FloorResidual(kin, y, jacobian != nullptr ? &frow : nullptr);
  if (jacobian != nullptr) {
    for (int c = 0; c < kNumPoseParams; ++c) jacobian[rf * kNumPoseParams + c] = frow[c];
  }
  const int rh = rf + 1;
  residuals[rh] = HeadTopResidual(kin, y, jacobian != nullptr ? &frow : nullptr);
  if (jacobian != nullptr) {
    for (int c = 0; c < kNumPoseParams; ++c) jacobian[rh * kNumPoseParams + c] = frow[c];
  }
}

}  // namespace skelcap
