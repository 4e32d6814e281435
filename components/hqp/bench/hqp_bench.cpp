// Timings of the dense QP, the cascade and HCOD on problems sized like the
// walking stack: a TSID-like single QP and a 5-level whole-body hierarchy,
// cold and warm-started. Each figure is reported as the mean, median, stddev
// and cv of 5 repetitions (the median is the one to quote: the machine is
// shared and noisy).
#include <benchmark/benchmark.h>

#include <limits>
#include <random>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/dense_qp.hpp"
#include "foothold/hqp/hcod.hpp"

namespace {

using foothold::hqp::CascadeHqpSolver;
using foothold::hqp::DenseQpSolver;
using foothold::hqp::HcodSolver;
using foothold::hqp::HqpLevel;
using foothold::hqp::HqpProblem;
using foothold::hqp::HqpSolution;
using foothold::hqp::HqpStatus;
using foothold::hqp::QpStatus;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

Eigen::MatrixXd gaussian(std::mt19937& rng, int rows, int cols) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = normal(rng);
  return m;
}

// n = 60, 36 equalities, 40 two-sided inequalities around a feasible point,
// with a cost pulling outside so that a good part of them are active.
struct TsidQp {
  Eigen::MatrixXd H, C_eq, C_in;
  Eigen::VectorXd g, d_eq, lower, upper;
  TsidQp() {
    std::mt19937 rng(42);
    const int n = 60;
    const Eigen::MatrixXd M = gaussian(rng, n, n);
    H = M.transpose() * M / n + Eigen::MatrixXd::Identity(n, n);
    g = 5.0 * gaussian(rng, n, 1);
    const Eigen::VectorXd x0 = gaussian(rng, n, 1);
    C_eq = gaussian(rng, 36, n);
    d_eq = C_eq * x0;
    C_in = gaussian(rng, 40, n);
    lower = C_in * x0 - Eigen::VectorXd::Constant(40, 0.5);
    upper = C_in * x0 + Eigen::VectorXd::Constant(40, 0.5);
  }
  QpStatus solve(DenseQpSolver& solver) const {
    return solver.solve(H, g, C_eq, d_eq, C_in, lower, upper);
  }
};

void BM_DenseQp_Tsid(benchmark::State& state, bool warm) {
  const TsidQp qp;
  DenseQpSolver solver(60, 36, 40);
  qp.solve(solver);
  for (auto _ : state) {
    if (warm) {
      solver.warm_start_from_last_solution();
    } else {
      solver.clear_warm_start();
    }
    if (qp.solve(solver) != QpStatus::optimal)
      state.SkipWithError("not optimal");
    benchmark::DoNotOptimize(solver.x().data());
  }
  state.counters["iterations"] = solver.iterations();
}
BENCHMARK_CAPTURE(BM_DenseQp_Tsid, cold, false)->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_DenseQp_Tsid, warm, true)->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);

HqpLevel level(const Eigen::MatrixXd& A, const Eigen::VectorXd& lower,
               const Eigen::VectorXd& upper, const char* name) {
  HqpLevel out;
  out.A = A;
  out.lower = lower;
  out.upper = upper;
  out.name = name;
  return out;
}

// The same TSID QP as one HQP level: 36 equalities, 40 inequalities, with
// the cost replaced by least squares on the equality rows.
HqpProblem tsid_level() {
  const TsidQp qp;
  HqpProblem problem;
  problem.num_variables = 60;
  Eigen::MatrixXd A(76, 60);
  A << qp.C_eq, qp.C_in;
  Eigen::VectorXd lower(76), upper(76);
  lower << qp.d_eq, qp.lower;
  upper << qp.d_eq, qp.upper;
  problem.levels.push_back(level(A, lower, upper, "tsid"));
  return problem;
}

// Whole-body walking stack, n = 60: dynamics, contacts + friction, CoM with
// a ZMP-like box, swing foot, posture; 12 inequalities in all.
HqpProblem walking_hierarchy() {
  std::mt19937 rng(7);
  const int n = 60;
  const Eigen::VectorXd x0 = gaussian(rng, n, 1);
  HqpProblem problem;
  problem.num_variables = n;
  {
    const Eigen::MatrixXd A = gaussian(rng, 18, n);
    const Eigen::VectorXd b = A * x0;
    problem.levels.push_back(level(A, b, b, "dynamics"));
  }
  {
    Eigen::MatrixXd A = gaussian(rng, 18, n);
    Eigen::VectorXd lower = A * x0, upper = A * x0;
    lower.tail(6).array() -= 0.3;  // friction pyramid faces, one-sided
    upper.tail(6).setConstant(kInfinity);
    problem.levels.push_back(level(A, lower, upper, "contacts"));
  }
  {
    const Eigen::MatrixXd A = gaussian(rng, 12, n);
    Eigen::VectorXd lower = A * x0 + gaussian(rng, 12, 1);
    Eigen::VectorXd upper = lower;
    lower.tail(6).array() -= 0.2;  // ZMP-like box
    upper.tail(6).array() += 0.2;
    problem.levels.push_back(level(A, lower, upper, "com"));
  }
  {
    const Eigen::MatrixXd A = gaussian(rng, 6, n);
    const Eigen::VectorXd b = gaussian(rng, 6, 1);
    problem.levels.push_back(level(A, b, b, "swing foot"));
  }
  {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd b = gaussian(rng, n, 1);
    problem.levels.push_back(level(A, b, b, "posture"));
  }
  return problem;
}

void BM_Cascade(benchmark::State& state, HqpProblem (*make)(), bool warm) {
  const HqpProblem problem = make();
  CascadeHqpSolver solver;
  solver.settings().auto_warm_start = warm;
  HqpSolution solution;
  solver.solve(problem, solution);
  for (auto _ : state) {
    solver.solve(problem, solution);
    if (solution.status != HqpStatus::optimal)
      state.SkipWithError("not optimal");
    benchmark::DoNotOptimize(solution.x.data());
  }
  state.counters["iterations"] = solution.iterations;
}
BENCHMARK_CAPTURE(BM_Cascade, tsid_level_cold, tsid_level, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Cascade, tsid_level_warm, tsid_level, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Cascade, walking_cold, walking_hierarchy, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Cascade, walking_warm, walking_hierarchy, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Hcod(benchmark::State& state, HqpProblem (*make)(), bool warm) {
  const HqpProblem problem = make();
  HcodSolver solver;
  solver.settings().auto_warm_start = warm;
  HqpSolution solution;
  solver.solve(problem, solution);
  for (auto _ : state) {
    solver.solve(problem, solution);
    if (solution.status != HqpStatus::optimal)
      state.SkipWithError("not optimal");
    benchmark::DoNotOptimize(solution.x.data());
  }
  state.counters["iterations"] = solution.iterations;
}
BENCHMARK_CAPTURE(BM_Hcod, tsid_level_cold, tsid_level, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Hcod, tsid_level_warm, tsid_level, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Hcod, walking_cold, walking_hierarchy, false)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Hcod, walking_warm, walking_hierarchy, true)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
