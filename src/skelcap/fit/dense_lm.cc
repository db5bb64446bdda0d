#include "skelcap/fit/dense_lm.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "skelcap/core/error.h"

namespace skelcap {

void DenseLmOptions::Check() const {
  SKELCAP_REQUIRE(max_iterations >= 1, "DenseLmOptions.max_iterations must be >= 1");
  SKELCAP_REQUIRE(gradient_tolerance >= 0, "DenseLmOptions.gradient_tolerance must be >= 0");
  SKELCAP_REQUIRE(parameter_tolerance >= 0, "DenseLmOptions.parameter_tolerance must be >= 0");
  SKELCAP_REQUIRE(function_tolerance >= 0, "DenseLmOptions.function_tolerance must be >= 0");
  SKELCAP_REQUIRE(initial_lambda > 0, "DenseLmOptions.initial_lambda must be > 0");
  SKELCAP_REQUIRE(min_diagonal > 0, "DenseLmOptions.min_diagonal must be > 0");
}

const char* TerminationName(DenseLmSummary::Termination t) {
  switch (t) {
    case DenseLmSummary::Termination::kNotRun:
      return "not run";
    case DenseLmSummary::Termination::kGradientTolerance:
      return "gradient tolerance";
    case DenseLmSummary::Termination::kParameterTolerance:
      return "parameter tolerance";
    case DenseLmSummary::Termination::kFunctionTolerance:
      return "function tolerance";
    case DenseLmSummary::Termination::kMaxIterations:
      return "max iterations";
    case DenseLmSummary::Termination::kFailed:
      return "failed";
  }
  return "?";
}

std::string DenseLmSummary::BriefReport() const {
  std::ostringstream os;
  os << "LM: " << TerminationName(termination) << ", " << iterations << " iterations ("
     << accepted_steps << " accepted), cost " << initial_cost << " -> " << final_cost;
  return os.str();
}

DenseLmSummary DenseLmSolver::Solve(const DenseLmOptions& options, DenseLmProblem* problem,
                                    Eigen::VectorXd* x) {
  options.Check();
  const int n = problem->NumParameters();
  SKELCAP_CHECK(x->size() == n);
  DenseLmSummary summary;
  jtj_.resize(n, n);
  jtj_new_.resize(n, n);
  jtr_new_.resize(n);
  lhs_.resize(n, n);
  jtr_.resize(n);
  dx_.resize(n);
  x_new_.resize(n);

  double cost = 0.0;
  if (!problem->Linearize(*x, &cost, &jtj_, &jtr_)) {
    summary.termination = DenseLmSummary::Termination::kFailed;
    return summary;
  }
  summary.initial_cost = cost;
  double lambda = options.initial_lambda;
  double nu = 2.0;
  summary.termination = DenseLmSummary::Termination::kMaxIterations;
  for (int it = 0; it < options.max_iterations; ++it) {
    summary.iterations = it + 1;
    if (jtr_.lpNorm<Eigen::Infinity>() <= options.gradient_tolerance) {
      summary.termination = DenseLmSummary::Termination::kGradientTolerance;
      break;
    }
    // Try damped steps until one decreases the cost (bounded number of tries).
    bool accepted = false;
    bool stop = false;
    for (int attempt = 0; attempt < 10 && !accepted; ++attempt) {
      lhs_ = jtj_;
      for (int i = 0; i < n; ++i) {
        lhs_(i, i) += lambda * std::max(jtj_(i, i), options.min_diagonal);
      }
      ldlt_.compute(lhs_);
      dx_ = ldlt_.solve(-jtr_);
      if (dx_.norm() <= options.parameter_tolerance * (x->norm() + options.parameter_tolerance)) {
        summary.termination = DenseLmSummary::Termination::kParameterTolerance;
        stop = true;
        break;
      }
      x_new_ = *x + dx_;
      // The candidate is linearized right away (one pass gives cost and
      // normal equations) unless this is the last iteration, where only
      // its cost is needed.
      const bool last = it + 1 == options.max_iterations;
      double new_cost = 0.0;
      const bool ok = (last ? problem->Cost(x_new_, &new_cost)
                            : problem->Linearize(x_new_, &new_cost, &jtj_new_, &jtr_new_)) &&
                      std::isfinite(new_cost);
      // Predicted decrease of the quadratic model: -(g.dx + 0.5 dx.JtJ.dx).
      const double predicted = -(jtr_.dot(dx_) + 0.5 * dx_.dot(jtj_ * dx_));
      const double actual = cost - new_cost;
      if (ok && actual > 0 && predicted > 0) {
        const double rho = actual / predicted;
        lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
        nu = 2.0;
        x->swap(x_new_);
        ++summary.accepted_steps;
        accepted = true;
        const bool small = actual <= options.function_tolerance * cost;
        cost = new_cost;
        if (!last) {
          jtj_.swap(jtj_new_);
          jtr_.swap(jtr_new_);
        }
        if (small) {
          summary.termination = DenseLmSummary::Termination::kFunctionTolerance;
          stop = true;
        }
      } else {
        lambda *= nu;
        nu *= 2.0;
      }
    }
    if (stop) break;
    if (!accepted) {
      // No decrease even with heavy damping: at a minimum to working precision.
      summary.termination = DenseLmSummary::Termination::kFunctionTolerance;
      break;
    }
  }
  summary.final_cost = cost;
  summary.final_lambda = lambda;
  return summary;
}

}  // namespace skelcap
