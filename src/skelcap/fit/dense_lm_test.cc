#include "skelcap/fit/dense_lm.h"

#include <gtest/gtest.h>

#include <cmath>

#include "skelcap/core/error.h"

namespace skelcap {
namespace {

// Generalised Rosenbrock: r_{2i} = 10 (x_{2i+1} - x_{2i}^2), r_{2i+1} = 1 - x_{2i};
// minimum 0 at x = 1.
class Rosenbrock : public DenseLmProblem {
 public:
  explicit Rosenbrock(int n) : n_(n) {}
  int NumParameters() const override { return n_; }
  bool Cost(const Eigen::VectorXd& x, double* cost) override {
    return Eval(x, cost, nullptr, nullptr);
  }
  bool Linearize(const Eigen::VectorXd& x, double* cost, Eigen::MatrixXd* jtj,
                 Eigen::VectorXd* jtr) override {
    return Eval(x, cost, jtj, jtr);
  }
  int evaluations = 0;

 private:
  bool Eval(const Eigen::VectorXd& x, double* cost, Eigen::MatrixXd* jtj, Eigen::VectorXd* jtr) {
    ++evaluations;
    Eigen::VectorXd r(n_);
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n_, n_);
    for (int i = 0; i + 1 < n_; i += 2) {
      r[i] = 10 * (x[i + 1] - x[i] * x[i]);
      j(i, i) = -20 * x[i];
      j(i, i + 1) = 10;
      r[i + 1] = 1 - x[i];
      j(i + 1, i) = -1;
    }
    *cost = 0.5 * r.squaredNorm();
    if (jtj != nullptr) {
      *jtj = j.transpose() * j;
      *jtr = j.transpose() * r;
    }
    return true;
  }
  int n_;
};

TEST(DenseLmTest, SolvesRosenbrockFromTheClassicStart) {
  Rosenbrock problem(24);
  Eigen::VectorXd x(24);
  for (int i = 0; i < 24; i += 2) {
    x[i] = -1.2;
    x[i + 1] = 1.0;
  }
  DenseLmOptions options;
  options.max_iterations = 100;
  options.function_tolerance = 0;
  options.parameter_tolerance = 1e-12;
  DenseLmSolver solver;
  const DenseLmSummary s = solver.Solve(options, &problem, &x);
  EXPECT_LT(s.final_cost, 1e-16) << s.BriefReport();
  EXPECT_LT((x - Eigen::VectorXd::Ones(24)).norm(), 1e-6);
  EXPECT_GT(s.initial_cost, s.final_cost);
  EXPECT_NE(s.termination, DenseLmSummary::Termination::kMaxIterations);
}

TEST(DenseLmTest, StopsAtMaxIterations) {
  Rosenbrock problem(2);
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  DenseLmOptions options;
  options.max_iterations = 2;
  DenseLmSolver solver;
  const DenseLmSummary s = solver.Solve(options, &problem, &x);
  EXPECT_EQ(s.termination, DenseLmSummary::Termination::kMaxIterations);
  EXPECT_EQ(s.iterations, 2);
  EXPECT_LT(s.final_cost, s.initial_cost);  // steps are only taken downhill
}

TEST(DenseLmTest, AtTheMinimumTerminatesOnGradient) {
  Rosenbrock problem(4);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(4);
  DenseLmSolver solver;
  const DenseLmSummary s = solver.Solve(DenseLmOptions(), &problem, &x);
  EXPECT_EQ(s.termination, DenseLmSummary::Termination::kGradientTolerance);
  EXPECT_EQ(s.final_cost, 0.0);
}

TEST(DenseLmTest, OptionsCheckNamesTheField) {
  DenseLmOptions options;
  options.max_iterations = 0;
  try {
    options.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos);
  }
}

}  // namespace
}  // namespace skelcap
