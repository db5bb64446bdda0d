// A small dense Levenberg-Marquardt solver for problems with a few dozen
// parameters, in the spirit of Ceres' TinySolver: no allocation after the
// first solve of a given size, no knowledge of the problem. The problem
// supplies the cost 0.5 |r(x)|^2 and its Gauss-Newton normal equations
// (J^T J, J^T r), which lets it accumulate them from sparse rows without ever
// forming J.
//
// Step: (J^T J + lambda diag(J^T J)) dx = -J^T r, accepted when the actual
// cost decrease is positive; lambda follows Nielsen's rule (Madsen, Nielsen,
// Tingleff, "Methods for non-linear least squares problems", 2004, §3.2).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>

namespace skelcap {

class DenseLmProblem {
 public:
  virtual ~DenseLmProblem() = default;
  virtual int NumParameters() const = 0;
  // cost = 0.5 |r(x)|^2. Returns false if x cannot be evaluated.
  virtual bool Cost(const Eigen::VectorXd& x, double* cost) = 0;
  // The cost and the normal equations at x: jtj = J^T J (n x n, symmetric,
  // both triangles filled), jtr = J^T r (n).
  virtual bool Linearize(const Eigen::VectorXd& x, double* cost, Eigen::MatrixXd* jtj,
                         Eigen::VectorXd* jtr) = 0;
};

struct DenseLmOptions {
  int max_iterations = 10;            // LM iterations (linearizations); >= 1
  double gradient_tolerance = 1e-10;  // stop when max|J^T r| <= this; >= 0
  double parameter_tolerance = 1e-8;  // stop when |dx| <= tol (|x| + tol); >= 0
  double function_tolerance = 1e-6;   // stop when the relative cost decrease <= this; >= 0
  double initial_lambda = 1e-4;       // initial damping (relative to diag J^T J); > 0
  double min_diagonal = 1e-6;         // floor of diag(J^T J) in the damping; > 0
  // Throws skelcap::Error naming the field out of range.
  void Check() const;
};

struct DenseLmSummary {
  enum class Termination {
    kNotRun,
    kGradientTolerance,
    kParameterTolerance,
    kFunctionTolerance,
    kMaxIterations,
    kFailed,  // the problem could not be evaluated at the start
  };
  Termination termination = Termination::kNotRun;
  int iterations = 0;  // linearizations
  int accepted_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double final_lambda = 0.0;
  std::string BriefReport() const;
};

const char* TerminationName(DenseLmSummary::Termination t);

class DenseLmSolver {
 public:
  // Minimises problem's cost from *x (in/out). Reuses buffers between calls.
  DenseLmSummary Solve(const DenseLmOptions& options, DenseLmProblem* problem, Eigen::VectorXd* x);

 private:
  Eigen::MatrixXd jtj_, jtj_new_, lhs_;
  Eigen::VectorXd jtr_, jtr_new_, dx_, x_new_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

}  // namespace skelcap
