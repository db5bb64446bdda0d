// The M-step through the general Ceres solver (LM, dense normal Cholesky,
// one thread), with the same residuals and analytic Jacobians as the dense
// LM (SkeletonProblem::Evaluate). Kept for comparison (fit_benchmark); the
// summary is translated into DenseLmSummary so both backends look alike.
#pragma once

#include <Eigen/Core>

#include "skelcap/fit/dense_lm.h"
#include "skelcap/fit/skeleton_problem.h"

namespace skelcap {

DenseLmSummary SolveWithCeres(const DenseLmOptions& options, SkeletonProblem* problem,
                              Eigen::VectorXd* y);

}  // namespace skelcap
