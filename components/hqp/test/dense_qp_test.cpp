#include "foothold/hqp/dense_qp.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "test_support.hpp"

namespace foothold::hqp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Qp {
  Eigen::MatrixXd H, C_eq, C_in;
  Eigen::VectorXd g, d_eq, lower, upper;

  double objective(const Eigen::VectorXd& x) const {
    return 0.5 * x.dot(H * x) + g.dot(x);
  }
};

// Strictly convex, feasible by construction (x0 satisfies every row), with
// duplicated (in)equality rows, degenerate bounds through x0 and one-sided
// rows.
Qp random_qp(std::mt19937& rng, int n, int n_eq, int n_in,
             bool redundant_equalities = true) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto gaussian = [&](int rows, int cols) { return test::gaussian(rng, normal, rows, cols); };
  Qp qp;
  const Eigen::MatrixXd M = gaussian(n, n);
  qp.H = M.transpose() * M + 0.1 * Eigen::MatrixXd::Identity(n, n);
  qp.g = 3.0 * gaussian(n, 1);
  const Eigen::VectorXd x0 = gaussian(n, 1);
  qp.C_eq = gaussian(n_eq, n);
  if (redundant_equalities && n_eq >= 2 && uniform(rng) < 0.3) {
    qp.C_eq.row(n_eq - 1) = 2.0 * qp.C_eq.row(0);  // redundant, consistent
  }
  qp.d_eq = qp.C_eq * x0;
  qp.C_in = gaussian(n_in, n);
  for (int i = 1; i < n_in; ++i) {
    if (uniform(rng) < 0.15) qp.C_in.row(i) = qp.C_in.row(i - 1);
  }
  qp.lower.resize(n_in);
  qp.upper.resize(n_in);
  for (int i = 0; i < n_in; ++i) {
    const double value = qp.C_in.row(i).dot(x0);
    const double shape = uniform(rng);
    qp.lower(i) = shape < 0.2 ? value : value - uniform(rng);
    qp.upper(i) = shape > 0.8 ? value : value + uniform(rng);
    if (shape > 0.45 && shape < 0.55) qp.lower(i) = qp.upper(i) = value;
    const double sides = uniform(rng);
    if (sides < 0.2)
      qp.lower(i) = -kInfinity;
    else if (sides < 0.4)
      qp.upper(i) = kInfinity;
  }
  return qp;
}

QpStatus solve(DenseQpSolver& solver, const Qp& qp) {
  return solver.solve(qp.H, qp.g, qp.C_eq, qp.d_eq, qp.C_in, qp.lower,
                      qp.upper);
}

// KKT of the QP at the solver's answer, including multiplier signs.
void expect_kkt(const DenseQpSolver& solver, const Qp& qp, double tol) {
  const Eigen::VectorXd x = solver.x();
  const Eigen::VectorXd y_eq = solver.equality_multipliers();
  const Eigen::VectorXd y_in = solver.inequality_multipliers();
  const double scale = 1.0 + qp.H.norm() * x.norm() + qp.g.norm();
  const Eigen::VectorXd stationarity =
      qp.H * x + qp.g - qp.C_eq.transpose() * y_eq - qp.C_in.transpose() * y_in;
  EXPECT_LT(stationarity.norm(), tol * scale);
  if (qp.C_eq.rows() > 0) {
    EXPECT_LT((qp.C_eq * x - qp.d_eq).lpNorm<Eigen::Infinity>(), tol * scale);
  }
  for (int i = 0; i < qp.C_in.rows(); ++i) {
    const double value = qp.C_in.row(i).dot(x);
    EXPECT_GE(value, qp.lower(i) - tol * scale) << "row " << i;
    EXPECT_LE(value, qp.upper(i) + tol * scale) << "row " << i;
    if (y_in(i) > tol * scale) {
      EXPECT_NEAR(value, qp.lower(i), tol * scale) << "row " << i;
    }
    if (y_in(i) < -tol * scale) {
      EXPECT_NEAR(value, qp.upper(i), tol * scale) << "row " << i;
    }
  }
}

// Minimum over every assignment of the inequality rows to {inactive, lower,
// upper} of the feasible equality-constrained stationary points: the global
// optimum of a strictly convex QP is one of them.
double brute_force_optimum(const Qp& qp) {
  const int n = static_cast<int>(qp.H.rows());
  const int n_eq = static_cast<int>(qp.C_eq.rows());
  const int n_in = static_cast<int>(qp.C_in.rows());
  int combinations = 1;
  for (int i = 0; i < n_in; ++i) combinations *= 3;
  double best = kInfinity;
  for (int code = 0; code < combinations; ++code) {
    std::vector<int> side(n_in);
    int rest = code, active = 0;
    for (int i = 0; i < n_in; ++i) {
      side[i] = rest % 3;
      rest /= 3;
      if (side[i] != 0) ++active;
    }
    const int m = n_eq + active;
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
    kkt.topLeftCorner(n, n) = qp.H;
    rhs.head(n) = -qp.g;
    int row = n;
    auto add = [&](const Eigen::RowVectorXd& a, double b) {
      kkt.block(row, 0, 1, n) = a;
      kkt.block(0, row, n, 1) = a.transpose();
      rhs(row) = b;
      ++row;
    };
    bool skip = false;
    for (int i = 0; i < n_eq; ++i) add(qp.C_eq.row(i), qp.d_eq(i));
    for (int i = 0; i < n_in; ++i) {
      if (side[i] == 0) continue;
      const double bound = side[i] == 1 ? qp.lower(i) : qp.upper(i);
      if (!std::isfinite(bound)) skip = true;
      add(qp.C_in.row(i), bound);
    }
    if (skip) continue;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(kkt);
    lu.setThreshold(1e-10);
    Eigen::VectorXd solution = lu.solve(rhs);
    if ((kkt * solution - rhs).norm() > 1e-8 * (1.0 + rhs.norm())) continue;
    const Eigen::VectorXd x = solution.head(n);
    if (n_eq > 0 && (qp.C_eq * x - qp.d_eq).norm() > 1e-8) continue;
    bool feasible = true;
    for (int i = 0; i < n_in && feasible; ++i) {
      const double value = qp.C_in.row(i).dot(x);
      feasible = value >= qp.lower(i) - 1e-9 && value <= qp.upper(i) + 1e-9;
    }
    if (feasible) best = std::min(best, qp.objective(x));
  }
  return best;
}

TEST(DenseQp, UnconstrainedMinimum) {
  Qp qp;
  qp.H = Eigen::Matrix2d{{2.0, 0.0}, {0.0, 4.0}};
  qp.g = Eigen::Vector2d{-2.0, -4.0};
  qp.C_eq.resize(0, 2);
  qp.C_in.resize(0, 2);
  DenseQpSolver solver;
  ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
  EXPECT_NEAR(solver.x()(0), 1.0, 1e-12);
  EXPECT_NEAR(solver.x()(1), 1.0, 1e-12);
}

TEST(DenseQp, TwoSidedRowActiveAtEitherSide) {
  Qp qp;
  qp.H = Eigen::Matrix2d::Identity();
  qp.C_eq.resize(0, 2);
  qp.C_in = Eigen::RowVector2d{1.0, 1.0};
  qp.lower = Eigen::VectorXd::Constant(1, -1.0);
  qp.upper = Eigen::VectorXd::Constant(1, 1.0);
  DenseQpSolver solver;
  qp.g = Eigen::Vector2d{-3.0, -3.0};  // pulls x0 + x1 up to 6
  ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
  EXPECT_EQ(solver.inequality_status(0), RowStatus::active_upper);
  EXPECT_NEAR(solver.x().sum(), 1.0, 1e-12);
  EXPECT_LT(solver.inequality_multipliers()(0), 0.0);
  qp.g = Eigen::Vector2d{3.0, 3.0};
  ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
  EXPECT_EQ(solver.inequality_status(0), RowStatus::active_lower);
  EXPECT_NEAR(solver.x().sum(), -1.0, 1e-12);
  EXPECT_GT(solver.inequality_multipliers()(0), 0.0);
}

TEST(DenseQp, DetectsInfeasibility) {
  Qp qp;
  qp.H = Eigen::Matrix2d::Identity();
  qp.g = Eigen::Vector2d::Zero();
  qp.C_eq = Eigen::RowVector2d{1.0, 0.0};
  qp.d_eq = Eigen::VectorXd::Constant(1, 2.0);
  qp.C_in = Eigen::Matrix2d{{1.0, 1.0}, {0.0, 1.0}};
  qp.lower = Eigen::Vector2d{-kInfinity, 0.0};
  qp.upper = Eigen::Vector2d{1.0, kInfinity};  // x0 + x1 <= 1, x1 >= 0
  DenseQpSolver solver;
  EXPECT_EQ(solve(solver, qp), QpStatus::infeasible);
  // Redundant but consistent equalities are fine; inconsistent are not.
  qp.C_eq = Eigen::Matrix2d{{1.0, 0.0}, {2.0, 0.0}};
  qp.d_eq = Eigen::Vector2d{0.5, 1.0};
  EXPECT_EQ(solve(solver, qp), QpStatus::optimal);
  qp.d_eq = Eigen::Vector2d{0.5, 2.0};
  EXPECT_EQ(solve(solver, qp), QpStatus::infeasible);
}

TEST(DenseQp, RejectsBadSizesAndIndefiniteHessian) {
  Qp qp;
  qp.H = Eigen::Matrix2d::Identity();
  qp.g = Eigen::Vector3d::Zero();
  qp.C_eq.resize(0, 2);
  qp.C_in.resize(0, 2);
  DenseQpSolver solver;
  EXPECT_EQ(solve(solver, qp), QpStatus::invalid_input);
  qp.g = Eigen::Vector2d::Zero();
  qp.H(1, 1) = -1.0;
  EXPECT_EQ(solve(solver, qp), QpStatus::invalid_input);
  solver.settings().hessian_regularization = 2.0;
  EXPECT_EQ(solve(solver, qp), QpStatus::optimal);
}

TEST(DenseQp, AgreesWithBruteForceEnumeration) {
  std::mt19937 rng(7);
  DenseQpSolver solver;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 5;
    const int n_eq = trial % 3 == 0 ? std::min(n - 1, 1 + trial % 2) : 0;
    const int n_in = 1 + trial % 7;
    const Qp qp = random_qp(rng, n, n_eq, n_in);
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal) << "trial " << trial;
    const double expected = brute_force_optimum(qp);
    EXPECT_NEAR(solver.objective(), expected, 1e-8 * (1.0 + std::abs(expected)))
        << "trial " << trial;
    expect_kkt(solver, qp, 1e-8);
  }
}

TEST(DenseQp, KktOnRandomProblemsUpTo64Variables) {
  std::mt19937 rng(11);
  DenseQpSolver solver;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 63);
    const int n_eq = static_cast<int>(rng() % (n / 2 + 1));
    const int n_in = static_cast<int>(rng() % (2 * n));
    const Qp qp = random_qp(rng, n, n_eq, n_in);
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal) << "trial " << trial;
    expect_kkt(solver, qp, 1e-8);
  }
}

TEST(DenseQp, WarmStartGivesSameAnswerInNoMoreIterations) {
  std::mt19937 rng(5);
  DenseQpSolver solver;
  for (int trial = 0; trial < 100; ++trial) {
    const Qp qp = random_qp(rng, 40, 10, 60);
    solver.clear_warm_start();
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
    const Eigen::VectorXd cold = solver.x();
    const int cold_iterations = solver.iterations();
    solver.warm_start_from_last_solution();
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
    EXPECT_LT((solver.x() - cold).norm(), 1e-8 * (1.0 + cold.norm()));
    EXPECT_LE(solver.iterations(), cold_iterations);
    EXPECT_EQ(solver.iterations(), 0);
    // A perturbed problem from a nearby active set stays correct.
    Qp perturbed = qp;
    perturbed.g += 0.01 * Eigen::VectorXd::Ones(40);
    solver.warm_start_from_last_solution();
    ASSERT_EQ(solve(solver, perturbed), QpStatus::optimal);
    expect_kkt(solver, perturbed, 1e-8);
  }
}

// resolve() with a new g equals a fresh solve, and costs no iterations
// when the active set does not change.
TEST(DenseQp, ResolveWithNewGradientMatchesFreshSolve) {
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  DenseQpSolver solver, fresh;
  int unchanged = 0;
  for (int trial = 0; trial < 100; ++trial) {
    Qp qp = random_qp(rng, 30, trial % 10, 40);
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
    const double size = trial % 2 ? 1e-6 : 0.5;
    for (int j = 0; j < 30; ++j) qp.g(j) += size * normal(rng);
    ASSERT_EQ(solver.resolve(qp.g), QpStatus::optimal);
    if (solver.iterations() == 0) ++unchanged;
    fresh.clear_warm_start();
    ASSERT_EQ(solve(fresh, qp), QpStatus::optimal);
    EXPECT_NEAR(solver.objective(), fresh.objective(),
                1e-8 * (1.0 + std::abs(fresh.objective())));
    expect_kkt(solver, qp, 1e-8);
  }
  EXPECT_GT(unchanged, 40);  // the tiny perturbations keep the active set
}

TEST(DenseQp, WrongWarmStartIsRepaired) {
  std::mt19937 rng(9);
  DenseQpSolver solver;
  for (int trial = 0; trial < 50; ++trial) {
    const Qp qp = random_qp(rng, 20, 3, 30);
    solver.clear_warm_start();
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
    const double optimum = solver.objective();
    for (int row = 0; row < 30; ++row) {
      solver.set_warm_start(
          row, row % 2 ? RowStatus::active_lower : RowStatus::active_upper);
    }
    ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
    EXPECT_NEAR(solver.objective(), optimum, 1e-8 * (1.0 + std::abs(optimum)));
  }
}

TEST(DenseQp, IterationLimitStopsTheSolve) {
  std::mt19937 rng(3);
  const Qp qp = random_qp(rng, 30, 0, 60);
  DenseQpSolver solver;
  ASSERT_EQ(solve(solver, qp), QpStatus::optimal);
  ASSERT_GT(solver.iterations(), 2);
  solver.clear_warm_start();
  solver.settings().max_iterations = 2;
  EXPECT_EQ(solve(solver, qp), QpStatus::iteration_limit);
  EXPECT_LE(solver.iterations(), 2);
}

// Oracle: scipy.optimize SLSQP on the same problems (skipped without scipy).
TEST(DenseQp, AgreesWithScipy) {
  if (!test::scipy_available()) GTEST_SKIP() << "/usr/bin/python3 lacks scipy";
  std::mt19937 rng(21);
  std::vector<Qp> problems;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 11;
    // SLSQP cannot handle redundant equality rows.
    problems.push_back(random_qp(rng, n, trial % 3, 2 + trial % 13, false));
  }
  const std::string data_path = testing::TempDir() + "hqp_scipy_qp.txt";
  const std::string script_path = testing::TempDir() + "hqp_scipy_qp.py";
  const std::string result_path = testing::TempDir() + "hqp_scipy_qp.out";
  {
    std::ofstream data(data_path);
    data.precision(17);
    for (const Qp& qp : problems) {
      data << qp.H.rows() << ' ' << qp.C_eq.rows() << ' ' << qp.C_in.rows();
      auto put = [&](const Eigen::MatrixXd& m) {
        for (int i = 0; i < m.rows(); ++i)
          for (int j = 0; j < m.cols(); ++j) data << ' ' << m(i, j);
      };
      put(qp.H);
      put(qp.g);
      put(qp.C_eq);
      put(qp.d_eq);
      put(qp.C_in);
      put(qp.lower);
      put(qp.upper);
      data << '\n';
    }
    std::ofstream script(script_path);
    script << R"PY(
import sys, numpy as np
from scipy.optimize import minimize
out = open(sys.argv[2], 'w')
for line in open(sys.argv[1]):
    v = [float(t) for t in line.split()]
    n, me, mi = int(v[0]), int(v[1]), int(v[2]); p = 3
    def take(k):
        global p
        a = np.array(v[p:p + k]); p += k; return a
    H = take(n * n).reshape(n, n); g = take(n)
    Ce = take(me * n).reshape(me, n); de = take(me)
    Ci = take(mi * n).reshape(mi, n); lo = take(mi); up = take(mi)
    cons = []
    if me: cons.append({'type': 'eq', 'fun': lambda x: Ce @ x - de, 'jac': lambda x: Ce})
    fl = np.isfinite(lo); fu = np.isfinite(up)
    if fl.any(): cons.append({'type': 'ineq', 'fun': lambda x: Ci[fl] @ x - lo[fl], 'jac': lambda x: Ci[fl]})
    if fu.any(): cons.append({'type': 'ineq', 'fun': lambda x: up[fu] - Ci[fu] @ x, 'jac': lambda x: -Ci[fu]})
    r = minimize(lambda x: 0.5 * x @ H @ x + g @ x, np.zeros(n), jac=lambda x: H @ x + g,
                 constraints=cons, method='SLSQP', options={'ftol': 1e-12, 'maxiter': 2000})
    out.write(repr(float(r.fun)) + ' ' + str(int(r.success)) + '\n')
)PY";
  }
  const std::string command =
      "/usr/bin/python3 " + script_path + " " + data_path + " " + result_path;
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ifstream results(result_path);
  DenseQpSolver solver;
  for (std::size_t i = 0; i < problems.size(); ++i) {
    double scipy_objective = 0.0;
    int success = 0;
    ASSERT_TRUE(results >> scipy_objective >> success);
    ASSERT_EQ(success, 1) << "scipy failed on problem " << i;
    ASSERT_EQ(solve(solver, problems[i]), QpStatus::optimal);
    EXPECT_NEAR(solver.objective(), scipy_objective,
                1e-6 * (1.0 + std::abs(scipy_objective)))
        << "problem " << i;
  }
}

}  // namespace
}  // namespace foothold::hqp
