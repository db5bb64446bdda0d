#include "skelcap/fit/ceres_lm.h"

#include <ceres/ceres.h>

#include <algorithm>

namespace skelcap {
namespace {

class SkeletonCost : public ceres::CostFunction {
 public:
  explicit SkeletonCost(const SkeletonProblem* problem) : problem_(problem) {
    set_num_residuals(problem->NumResiduals());
    mutable_parameter_block_sizes()->push_back(kNumPoseParams);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    problem_->Evaluate(parameters[0], residuals, jacobians != nullptr ? jacobians[0] : nullptr);
    return true;
  }

 private:
  const SkeletonProblem* problem_;
};

// Stops after `max_steps` accepted steps, the dense LM's iteration budget.
class StepBudget : public ceres::IterationCallback {
 public:
  explicit StepBudget(int max_steps) : max_steps_(max_steps) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration > 0 && s.step_is_successful) ++steps_;
    return steps_ >= max_steps_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  int max_steps_;
  int steps_ = 0;
};

}  // namespace

DenseLmSummary SolveWithCeres(const DenseLmOptions& options, SkeletonProblem* problem,
                              Eigen::VectorXd* y) {
  options.Check();
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  ceres_problem.AddResidualBlock(new SkeletonCost(problem), nullptr, y->data());
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  // Ceres counts rejected steps as iterations, the dense LM retries them
  // inside one iteration: allow the same number of accepted steps.
  solver_options.max_num_iterations = options.max_iterations + 8;
  solver_options.initial_trust_region_radius = 1.0 / options.initial_lambda;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = 1;
  StepBudget budget(options.max_iterations);
  solver_options.callbacks.push_back(&budget);
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &ceres_problem, &ceres_summary);

  DenseLmSummary summary;
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.iterations = std::max(0, static_cast<int>(ceres_summary.iterations.size()) - 1);
  summary.accepted_steps = ceres_summary.num_successful_steps;
  switch (ceres_summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      summary.termination = DenseLmSummary::Termination::kFunctionTolerance;
      break;
    case ceres::NO_CONVERGENCE:
      summary.termination = DenseLmSummary::Termination::kMaxIterations;
      break;
    default:
      summary.termination = DenseLmSummary::Termination::kFailed;
      break;
  }
  return summary;
}

}  // namespace skelcap
