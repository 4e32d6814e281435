#include "foothold/hqp/cascade.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>

#include "test_support.hpp"

namespace foothold::hqp {
namespace {

using test::kInfinity;
using test::make_level;
using test::values;

TEST(Cascade, FinalLevelIsMinimumNorm) {
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 1}, values({2}), values({2})));
  CascadeHqpSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  EXPECT_LT((solution.x - Eigen::Vector2d{1, 1}).norm(), 1e-9);
  // An inequality of the top level limits the minimum-norm level too.
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, -1}, values({1}), values({kInfinity})));
  problem.levels.front().A = Eigen::RowVector2d{1, 1};
  std::swap(problem.levels[0], problem.levels[1]);
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  EXPECT_LT((solution.x - Eigen::Vector2d{1.5, 0.5}).norm(), 1e-7);
}

TEST(Cascade, DampingShortensTheStepButKeepsHigherLevels) {
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 0}, values({1}), values({1})));
  problem.levels.push_back(
      make_level(Eigen::RowVector2d{1, 1}, values({3}), values({3})));
  CascadeHqpSolver solver;
  HqpSolution exact;
  solver.solve(problem, exact);
  EXPECT_NEAR(exact.x(1), 2.0, 1e-7);
  problem.levels[1].damping = 1.0;  // min (x1 - 2)^2 + x1^2 -> x1 = 1
  HqpSolution damped;
  solver.solve(problem, damped);
  ASSERT_EQ(damped.status, HqpStatus::optimal);
  EXPECT_NEAR(damped.x(0), 1.0, 1e-9);
  EXPECT_NEAR(damped.x(1), 1.0, 1e-7);
}

TEST(Cascade, IterationLimitIsReportedWithTheLevel) {
  std::mt19937 rng(4);
  HqpProblem problem;
  problem.num_variables = 20;
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(30, 20);
  problem.levels.push_back(make_level(A, Eigen::VectorXd::Constant(30, 1.0),
                                      Eigen::VectorXd::Constant(30, 2.0),
                                      "box"));
  CascadeHqpSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  ASSERT_GT(solution.iterations, 2);
  solver.reset();
  solver.settings().max_iterations_per_level = 1;
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::iteration_limit);
  EXPECT_NE(solution.message.find("level 0 ('box')"), std::string::npos)
      << solution.message;
}

TEST(Cascade, RandomHierarchiesAreLexicographicallyOptimal) {
  std::mt19937 rng(2024);
  CascadeHqpSolver solver;
  HqpSolution solution;
  test::RandomHierarchyOptions options;
  int infeasible_levels = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, options);
    solver.reset();
    solver.solve(problem, solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal)
        << "trial " << trial << ": " << solution.message;
    const std::string error =
        test::check_lexicographic(problem, solution, 1e-6);
    ASSERT_EQ(error, "") << "trial " << trial
                         << " (n = " << problem.num_variables
                         << ", levels = " << problem.levels.size() << ")";
    for (const auto& level : solution.levels) {
      if (level.violation_norm > 1e-6) ++infeasible_levels;
    }
  }
  // The generator must exercise infeasible levels.
  EXPECT_GT(infeasible_levels, 500);
}

// Few variables, many rows: most levels conflict with higher ones, and
// vertices are degenerate (more active rows than variables).
TEST(Cascade, RandomOverdeterminedHierarchiesAreLexicographicallyOptimal) {
  std::mt19937 rng(31);
  CascadeHqpSolver solver;
  HqpSolution solution;
  test::RandomHierarchyOptions options;
  options.max_variables = 6;
  for (int trial = 0; trial < 1000; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, options);
    solver.solve(problem, solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal)
        << "trial " << trial << ": " << solution.message;
    ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "")
        << "trial " << trial;
  }
}

// Rows scaled over four decades: tolerances and regularisation must not
// depend on the rows having unit size.
TEST(Cascade, RandomBadlyScaledHierarchiesAreLexicographicallyOptimal) {
  std::mt19937 rng(47);
  CascadeHqpSolver solver;
  HqpSolution solution;
  test::RandomHierarchyOptions options;
  options.row_scale_decades = 2.0;
  for (int trial = 0; trial < 500; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, options);
    solver.solve(problem, solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal)
        << "trial " << trial << ": " << solution.message;
    ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "")
        << "trial " << trial;
  }
}

// The checker must be able to fail: moving the solution, or exchanging two
// levels' priorities, is detected.
TEST(Cascade, CheckerRejectsNonLexicographicPoints) {
  std::mt19937 rng(8);
  std::normal_distribution<double> normal;
  CascadeHqpSolver solver;
  HqpSolution solution;
  test::RandomHierarchyOptions options;
  options.max_variables = 20;
  int tested = 0, rejected = 0, swapped_tested = 0, swapped_rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    solver.solve(problem, solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal);
    ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "");
    bool constrained = false;
    for (const auto& level : solution.levels) {
      constrained = constrained || level.violation_norm > 1e-3;
    }
    if (!constrained) continue;  // nothing for a perturbation to spoil
    HqpSolution moved = solution;
    for (int j = 0; j < problem.num_variables; ++j)
      moved.x(j) += 1e-2 * normal(rng);
    ++tested;
    if (!test::check_lexicographic(problem, moved, 1e-6).empty()) ++rejected;
    if (problem.levels.size() >= 2 &&
        solution.levels[1].violation_norm > 1e-3) {
      // The solution of the hierarchy with levels 0 and 1 swapped, checked
      // against the original order.
      HqpProblem swapped = problem;
      std::swap(swapped.levels[0], swapped.levels[1]);
      HqpSolution other;
      solver.solve(swapped, other);
      HqpSolution relabelled = solution;
      relabelled.x = other.x;
      const double gap = std::abs(other.levels[1].violation_norm -
                                  solution.levels[0].violation_norm);
      if (gap > 1e-4) {
        ++swapped_tested;
        if (!test::check_lexicographic(problem, relabelled, 1e-6).empty()) {
          ++swapped_rejected;
        }
      }
    }
  }
  ASSERT_GT(tested, 100);
  EXPECT_EQ(rejected, tested);
  ASSERT_GT(swapped_tested, 20);
  EXPECT_EQ(swapped_rejected, swapped_tested);
}

TEST(Cascade, WarmStartGivesSameAnswerInNoMoreIterations) {
  std::mt19937 rng(99);
  test::RandomHierarchyOptions options;
  options.max_variables = 40;
  for (int trial = 0; trial < 200; ++trial) {
    const HqpProblem problem = test::random_hierarchy(rng, options);
    CascadeHqpSolver solver;
    HqpSolution cold, warm, seeded;
    solver.solve(problem, cold);
    ASSERT_EQ(cold.status, HqpStatus::optimal);
    solver.solve(problem, warm);  // reuses the kept active sets
    ASSERT_EQ(warm.status, HqpStatus::optimal);
    const double scale = 1.0 + cold.x.norm();
    EXPECT_LT((warm.x - cold.x).norm(), 1e-7 * scale) << "trial " << trial;
    EXPECT_LE(warm.iterations, cold.iterations) << "trial " << trial;
    CascadeHqpSolver fresh;
    fresh.set_warm_start(cold);  // seeded from a solution's active sets
    fresh.solve(problem, seeded);
    ASSERT_EQ(seeded.status, HqpStatus::optimal);
    EXPECT_LT((seeded.x - cold.x).norm(), 1e-7 * scale) << "trial " << trial;
    EXPECT_EQ(test::check_lexicographic(problem, seeded, 1e-6), "");
  }
}

// A control loop re-solves the same layout with drifting values: the kept
// active sets are then stale guesses, and the result must stay optimal.
TEST(Cascade, StaleWarmStartOnDriftingProblemsStaysOptimal) {
  std::mt19937 rng(123);
  std::normal_distribution<double> normal;
  test::RandomHierarchyOptions options;
  options.max_variables = 40;
  for (int trial = 0; trial < 60; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    CascadeHqpSolver solver;
    HqpSolution solution;
    for (int tick = 0; tick < 10; ++tick) {
      for (auto& level : problem.levels) {
        for (int i = 0; i < level.num_rows(); ++i) {
          const double shift = 0.05 * normal(rng);
          level.lower(i) += shift;  // same shift keeps equalities equalities
          level.upper(i) += shift;
          level.A.row(i) *= 1.0 + 0.01 * normal(rng);
        }
      }
      solver.solve(problem, solution);
      ASSERT_EQ(solution.status, HqpStatus::optimal);
      ASSERT_EQ(test::check_lexicographic(problem, solution, 1e-6), "")
          << "trial " << trial << " tick " << tick;
    }
  }
}

// Oracle: a single level min 1/2 ||v||^2 equals the QP in (x, w)
// min 1/2 ||A_e x - b||^2 + 1/2 ||w||^2, lower <= A_i x - w <= upper,
// solved by scipy.optimize SLSQP.
TEST(Cascade, SingleLevelAgreesWithScipy) {
  if (!test::scipy_available()) GTEST_SKIP() << "/usr/bin/python3 lacks scipy";
  std::mt19937 rng(77);
  test::RandomHierarchyOptions options;
  options.max_variables = 12;
  options.max_levels = 1;
  std::vector<HqpProblem> problems;
  for (int trial = 0; trial < 60; ++trial) {
    problems.push_back(test::random_hierarchy(rng, options));
  }
  const std::string data_path = testing::TempDir() + "hqp_scipy_level.txt";
  const std::string script_path = testing::TempDir() + "hqp_scipy_level.py";
  const std::string result_path = testing::TempDir() + "hqp_scipy_level.out";
  {
    std::ofstream data(data_path);
    data.precision(17);
    for (const HqpProblem& problem : problems) {
      const HqpLevel& level = problem.levels[0];
      data << problem.num_variables << ' ' << level.num_rows();
      for (int i = 0; i < level.num_rows(); ++i) {
        for (int j = 0; j < problem.num_variables; ++j)
          data << ' ' << level.A(i, j);
      }
      for (int i = 0; i < level.num_rows(); ++i) data << ' ' << level.lower(i);
      for (int i = 0; i < level.num_rows(); ++i) data << ' ' << level.upper(i);
      data << '\n';
    }
    std::ofstream script(script_path);
    script << R"PY(
import sys, numpy as np
from scipy.optimize import minimize
out = open(sys.argv[2], 'w')
for line in open(sys.argv[1]):
    v = [float(t) for t in line.split()]
    n, m = int(v[0]), int(v[1])
    A = np.array(v[2:2 + m * n]).reshape(m, n)
    lo = np.array(v[2 + m * n:2 + m * n + m]); up = np.array(v[2 + m * n + m:])
    eq = lo == up; ineq = ~eq & (np.isfinite(lo) | np.isfinite(up))
    Ae, b, Ai = A[eq], lo[eq], A[ineq]; li, ui = lo[ineq], up[ineq]; mi = Ai.shape[0]
    def f(y):
        x, w = y[:n], y[n:]; r = Ae @ x - b
        return 0.5 * r @ r + 0.5 * w @ w
    def grad(y):
        x, w = y[:n], y[n:]
        return np.concatenate([Ae.T @ (Ae @ x - b), w])
    C = np.hstack([Ai, -np.eye(mi)])
    cons = []
    fl = np.isfinite(li); fu = np.isfinite(ui)
    if fl.any(): cons.append({'type': 'ineq', 'fun': lambda y: C[fl] @ y - li[fl], 'jac': lambda y: C[fl]})
    if fu.any(): cons.append({'type': 'ineq', 'fun': lambda y: ui[fu] - C[fu] @ y, 'jac': lambda y: -C[fu]})
    r = minimize(f, np.zeros(n + mi), jac=grad, constraints=cons, method='SLSQP',
                 options={'ftol': 1e-12, 'maxiter': 2000})
    out.write(repr(float(r.fun)) + ' ' + str(int(r.success)) + '\n')
)PY";
  }
  const std::string command =
      "/usr/bin/python3 " + script_path + " " + data_path + " " + result_path;
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream results(result_path);
  CascadeHqpSolver solver;
  HqpSolution solution;
  for (std::size_t i = 0; i < problems.size(); ++i) {
    double scipy_objective = 0.0;
    int success = 0;
    ASSERT_TRUE(results >> scipy_objective >> success);
    ASSERT_EQ(success, 1) << "scipy failed on problem " << i;
    solver.solve(problems[i], solution);
    ASSERT_EQ(solution.status, HqpStatus::optimal);
    const double objective =
        0.5 * std::pow(solution.levels[0].violation_norm, 2);
    EXPECT_NEAR(objective, scipy_objective, 1e-6 * (1.0 + scipy_objective))
        << "problem " << i;
  }
}

}  // namespace
}  // namespace foothold::hqp
