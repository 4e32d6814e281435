// Counts heap allocations: the global operator new is replaced, and so is
// malloc (Eigen allocates with std::malloc, not operator new), forwarding to
// glibc's __libc_malloc.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/dense_qp.hpp"
#include "foothold/hqp/hcod.hpp"
#include "test_support.hpp"

extern "C" void* __libc_malloc(std::size_t size);

namespace {
std::atomic<long> allocation_count{0};
}  // namespace

extern "C" void* malloc(std::size_t size) {
  allocation_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

void* operator new(std::size_t size) {
  allocation_count.fetch_add(1, std::memory_order_relaxed);
  if (void* memory = __libc_malloc(size == 0 ? 1 : size)) return memory;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete[](void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t) noexcept {
  std::free(memory);
}

namespace foothold::hqp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Keeps the optimiser from eliding the allocations below.
void* volatile escape = nullptr;

TEST(Allocation, CounterSeesEigenAndNew) {
  long before = allocation_count.load();
  Eigen::VectorXd v = Eigen::VectorXd::Random(100);
  escape = v.data();
  EXPECT_GE(allocation_count.load() - before, 1);
  before = allocation_count.load();
  auto* p = new int(3);
  escape = p;
  delete p;
  EXPECT_GE(allocation_count.load() - before, 1);
}

TEST(Allocation, DenseQpSolveDoesNotAllocateOnceSized) {
  std::mt19937 rng(1);
  std::normal_distribution<double> normal;
  auto gaussian = [&](int rows, int cols) { return test::gaussian(rng, normal, rows, cols); };
  const int n = 60, n_eq = 36, n_in = 40;
  DenseQpSolver solver(n, n_eq, n_in);
  for (int trial = 0; trial < 5; ++trial) {
    // Problems of the sized dimensions and smaller ones.
    const int nv = trial % 2 ? n : 30;
    const int ne = trial % 2 ? n_eq : 10;
    const int ni = trial % 2 ? n_in : 25;
    const Eigen::MatrixXd M = gaussian(nv, nv);
    const Eigen::MatrixXd H =
        M.transpose() * M + Eigen::MatrixXd::Identity(nv, nv);
    const Eigen::VectorXd g = 10.0 * gaussian(nv, 1);
    const Eigen::VectorXd x0 = gaussian(nv, 1);
    const Eigen::MatrixXd C_eq = gaussian(ne, nv);
    const Eigen::VectorXd d_eq = C_eq * x0;
    const Eigen::MatrixXd C_in = gaussian(ni, nv);
    Eigen::VectorXd lower = C_in * x0 - Eigen::VectorXd::Constant(ni, 0.1);
    Eigen::VectorXd upper = C_in * x0 + Eigen::VectorXd::Constant(ni, 0.1);
    upper(0) = kInfinity;
    const long before = allocation_count.load();
    const QpStatus status = solver.solve(H, g, C_eq, d_eq, C_in, lower, upper);
    solver.warm_start_from_last_solution();
    const QpStatus warm = solver.solve(H, g, C_eq, d_eq, C_in, lower, upper);
    const long allocations = allocation_count.load() - before;
    ASSERT_EQ(status, QpStatus::optimal);
    ASSERT_EQ(warm, QpStatus::optimal);
    ASSERT_GT(solver.iterations() + 1, 0);
    EXPECT_EQ(allocations, 0) << "trial " << trial;
  }
}

// Once a problem layout has been seen, re-solving it (cold or warm, with
// other values) does not allocate; a third of the trials damp a level (the
// damped searches and steps).
TEST(Allocation, CascadeSolveDoesNotAllocateOnceSized) {
  std::mt19937 rng(12);
  test::RandomHierarchyOptions options;
  options.max_variables = 60;
  for (int trial = 0; trial < 20; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    if (trial % 4 >= 2) {
      // A posture-like last level (one nonzero per row, full rank): the
      // row gather, the rank certificate and the least-squares shortcut.
      const int n = problem.num_variables;
      const Eigen::VectorXd target = Eigen::VectorXd::LinSpaced(n, -1.0, 1.0);
      problem.levels.push_back(test::make_level(
          2.0 * Eigen::MatrixXd::Identity(n, n), target, target, "posture"));
    }
    if (trial % 3 == 1) problem.levels[trial % problem.levels.size()].damping = 0.5;
    CascadeHqpSolver solver;
    solver.settings().auto_warm_start = trial % 2 == 0;
    HqpSolution solution;
    solver.solve(problem, solution);
    for (auto& level : problem.levels) {  // same layout, other values
      level.lower.array() -= 0.1;
      level.upper.array() -= 0.1;
    }
    const long before = allocation_count.load();
    solver.solve(problem, solution);
    const long allocations = allocation_count.load() - before;
    ASSERT_EQ(solution.status, HqpStatus::optimal);
    EXPECT_EQ(allocations, 0) << "trial " << trial;
  }
}

// Same for the HCOD solver, cold and warm; here too a third of the trials damp a level.
TEST(Allocation, HcodSolveDoesNotAllocateOnceSized) {
  std::mt19937 rng(12);
  test::RandomHierarchyOptions options;
  options.max_variables = 60;
  for (int trial = 0; trial < 20; ++trial) {
    HqpProblem problem = test::random_hierarchy(rng, options);
    if (trial % 3 == 1) problem.levels[trial % problem.levels.size()].damping = 0.5;
    HcodSolver solver;
    solver.settings().auto_warm_start = trial % 2 == 0;
    HqpSolution solution;
    solver.solve(problem, solution);
    for (auto& level : problem.levels) {  // same layout, other values
      level.lower.array() -= 0.1;
      level.upper.array() -= 0.1;
    }
    const long before = allocation_count.load();
    solver.solve(problem, solution);
    const long allocations = allocation_count.load() - before;
    ASSERT_EQ(solution.status, HqpStatus::optimal);
    EXPECT_EQ(allocations, 0) << "trial " << trial;
  }
}

// A feasible QP level (equalities and two-sided inequalities around x0), solved cold: the
// dual start runs its steps, and allocates nothing either.
TEST(Allocation, HcodDualStartDoesNotAllocateOnceSized) {
  std::mt19937 rng(13);
  std::normal_distribution<double> normal;
  const int n = 40;
  const Eigen::MatrixXd A = test::gaussian(rng, normal, 50, n);
  const Eigen::VectorXd x0 = 3.0 * test::gaussian(rng, normal, n, 1);
  Eigen::VectorXd lower = A * x0, upper = A * x0;
  lower.tail(30).array() -= 0.5;
  upper.tail(30).array() += 0.5;
  HqpProblem problem;
  problem.num_variables = n;
  problem.levels.push_back(test::make_level(A, lower, upper, "qp"));
  HcodSolver solver;
  solver.settings().auto_warm_start = false;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  ASSERT_GT(solver.dual_start_iterations(), 5);  // the dual start's steps ran
  problem.levels[0].lower.array() -= 0.1;
  problem.levels[0].upper.array() -= 0.1;
  const long before = allocation_count.load();
  solver.solve(problem, solution);
  const long allocations = allocation_count.load() - before;
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  EXPECT_GT(solver.dual_start_iterations(), 5);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace foothold::hqp
