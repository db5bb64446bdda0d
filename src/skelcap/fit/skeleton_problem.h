// The M-step objective of the EM fit (paper §4.2) for fixed E-step weights,
// as a least-squares problem with analytic Jacobians:
//
//   F(y) = sum_pairs w_ij d(X_i, s_j(y))^2 / (2 sigma_j^2)       (data)
//        + sum_angles 0.5 (excess over the joint limits / limit_sigma)^2
//        + sum_angles 0.5 ((angle - prior) / prior_sigma)^2       (optional)
//        + 0.5 ((z of the lower ankle - ankle height) / floor_sigma)^2  (optional)
//        + 0.5 (min(0, z of the head tip - head target) / head_sigma)^2  (optional)
//
// The last term is the floor contact (FitOptions::floor_contact_sigma_m):
// one foot on the floor (z = 0), i.e. the lower of the two ankle joints at
// the model's ankle height. The medial points hardly fix the body's height:
// its long segments are nearly vertical, and a distance primitive costs
// nothing where it reaches past its points (a shin through the floor), so
// without it the whole body floated 30-60 mm up or down on the walk.
//
// The head-top term (FitOptions::head_top_sigma_m) pulls the head
// primitive's far end (Kinematics::tip of the head segment) up to a target
// height, never down: on a rig whose hull gives the head and upper chest few
// medial points the data alone let the torso sink onto the dense points
// below (docs/results/tracking.md, session 13).
//
// d(X, s) is the distance from the point to the segment's distance primitive
// base -> tip (Kinematics: the flesh's medial line, offset from the bone
// start -> end; both ends are rigid points of segment s, so the foot point is
// too and its Jacobian is the segment's point Jacobian). Each data residual is the scalar
// r = sqrt(w)/sigma * d. Its derivative needs no derivative of the clamped
// foot-point parameter u: inside the segment the foot-point moves along the
// segment, which is orthogonal to X - foot; at a clamped end u is constant.
// So dr/dy = -sqrt(w)/sigma * n^T dfoot/dy|_u fixed, n = (X - foot) / d.
//
// Parameters y (24, Euclidean for the solver): (t, delta, angles) with
// world_from_body = (R_anchor Exp(delta), t); the anchor is the pose at the
// start of the M-step, so delta stays small and the rotation has no
// singularity.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "skelcap/body/skeleton_model.h"
#include "skelcap/fit/dense_lm.h"

namespace skelcap {

// One E-step attachment kept for the M-step: point index, segment, and
// sqrt(w_ij) / sigma_j (1/m).
struct PointSegmentPair {
  int point = 0;
  int segment = 0;
  double scale = 0.0;
};

class SkeletonProblem : public DenseLmProblem {
 public:
  // Non-owning: model, points and pairs must outlive the problem and not
  // change while it is solved. limit_sigma_rad <= 0 disables the limits.
  SkeletonProblem(const BodyModel* model, const std::vector<Vec3>* points,
                  const std::vector<PointSegmentPair>* pairs, double limit_sigma_rad);

  void SetAnchor(const Pose& pose);
  // An angle prior (e.g. the previous frame's angles); sigma <= 0 disables.
  void SetAnglePrior(const JointAngles& mean, double sigma_rad);
  // The same with one sigma per angle; an angle with sigma <= 0 is free.
  void SetAnglePrior(const JointAngles& mean, const JointAngles& sigma_rad);
  // Floor contact: the lower ankle (end of l_shin / r_shin) pulled to z =
  // ankle_height_m with sigma_m; sigma <= 0 disables.
  void SetFloorContact(double ankle_height_m, double sigma_m);
  // Head top: the head segment's tip pulled up to z = target_z_m with
  // sigma_m when it is below (one-sided); sigma <= 0 disables.
  void SetHeadTop(double target_z_m, double sigma_m);
  // y at the anchor: (t, 0, angles).
  Eigen::VectorXd AnchorVector() const;
  Pose PoseAt(const Eigen::VectorXd& y) const;

  int NumParameters() const override { return kNumPoseParams; }
  // Data pairs + 18 limit residuals + 18 prior residuals + 1 floor residual
  // + 1 head-top residual (each zero when off).
  int NumResiduals() const;
  bool Cost(const Eigen::VectorXd& y, double* cost) override;
  bool Linearize(const Eigen::VectorXd& y, double* cost, Eigen::MatrixXd* jtj,
                 Eigen::VectorXd* jtr) override;
  // All residuals and, if jacobian != nullptr, the NumResiduals() x 24
  // Jacobian in row-major order (the layout of ceres::CostFunction). Used by
  // the Ceres backend and the tests.
  void Evaluate(const double* y, double* residuals, double* jacobian) const;

 private:
  // The floor residual at kin and, if row != nullptr, its Jacobian w.r.t. y.
  double FloorResidual(const Kinematics& kin, const Eigen::Ref<const Eigen::VectorXd>& y,
                       Eigen::Matrix<double, 1, kNumPoseParams>* row) const;

  // The head-top residual (0 when off or when the tip reaches the target).
  double HeadTopResidual(const Kinematics& kin, const Eigen::Ref<const Eigen::VectorXd>& y,
                         Eigen::Matrix<double, 1, kNumPoseParams>* row) const;

  const BodyModel* model_;
  const std::vector<Vec3>* points_;
  const std::vector<PointSegmentPair>* pairs_;
  double limit_sigma_;
  Mat3 anchor_rotation_ = Mat3::Identity();
  Vec3 anchor_translation_ = Vec3::Zero();
  JointAngles anchor_angles_ = JointAngles::Zero();
  JointAngles prior_mean_ = JointAngles::Zero();
  JointAngles prior_inv_sigma_ = JointAngles::Zero();  // 0 = no prior on that angle
  double floor_height_m_ = 0.0;
  double floor_sigma_ = 0.0;
  double head_top_target_z_m_ = 0.0;
  double head_top_sigma_ = 0.0;
  std::array<double, kNumJointAngles> lo_{}, hi_{};
};

}  // namespace skelcap
