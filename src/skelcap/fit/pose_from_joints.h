// The model pose nearest to a table of 15 joint positions (inverse
// kinematics), e.g. to map a capture's truth joints (gt/joints3d.csv) into
// the model: the "initialize from the truth" experiment compares the
// likelihood of the medial points at that pose with the poses the automatic
// initialization finds (docs/results/fit.md).
//
// Start: root at the truth pelvis, body axes from the hips (left) and the
// pelvis -> neck direction (up), each limb segment pointed at its truth
// child joint. Then Gauss-Newton (damped) on the 45 joint residuals over the
// 24 tangent parameters, analytic Jacobians (BodyModel::SegmentEndJacobians).
// No joint limits: the result may lie outside them if the truth does.
#pragma once

#include "skelcap/body/skeleton_model.h"

namespace skelcap {

struct PoseFromJointsOptions {
  int max_iterations = 30;    // Gauss-Newton steps; >= 0 (0 = the analytic start only)
  double damping = 1e-6;      // added to the normal equations' diagonal (m^2); >= 0
  double tolerance_m = 1e-7;  // stop when the RMS joint error changes less; >= 0
  void Check() const;         // throws skelcap::Error
};

struct PoseFromJointsResult {
  Pose pose;
  double rms_error_m = 0.0;    // over the 15 joints, at the result
  double worst_error_m = 0.0;  // largest joint error at the result
  int worst_joint = 0;         // kJointNames index
  int iterations = 0;
};

PoseFromJointsResult PoseFromJoints(const BodyModel& model, const JointPositions& joints,
                                    const PoseFromJointsOptions& options = {});

}  // namespace skelcap
