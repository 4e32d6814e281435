// Small hand-checked hierarchies, run on both implementations (cascade and HCOD).
#include <gtest/gtest.h>

#include <cmath>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/hcod.hpp"
#include "test_support.hpp"

namespace foothold::hqp {
namespace {

using test::kInfinity;
using test::make_level;
using test::values;

/// Accuracy each implementation is held to on these examples: the cascade's regularised
/// level QPs are exact to about 1e-8, the HCOD's orthogonal decompositions to round-off.
template <class Solver>
constexpr double kAccuracy = 1e-9;
template <>
constexpr double kAccuracy<CascadeHqpSolver> = 1e-7;

template <class Solver>
class SolverExamples : public ::testing::Test {};
using Solvers = ::testing::Types<CascadeHqpSolver, HcodSolver>;
TYPED_TEST_SUITE(SolverExamples, Solvers);

TYPED_TEST(SolverExamples, StrictPriorityOnSmallExample) {
  // x0 + x1 = 1, then x0 >= 2, then x1 = 0 (conflicts with both).
  const double tol = kAccuracy<TypeParam>;
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(make_level(Eigen::RowVector2d{1, 1}, values({1}), values({1})));
  problem.levels.push_back(make_level(Eigen::RowVector2d{1, 0}, values({2}), values({kInfinity})));
  problem.levels.push_back(make_level(Eigen::RowVector2d{0, 1}, values({0}), values({0})));
  TypeParam solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal) << solution.message;
  EXPECT_NEAR(solution.x(0), 2.0, tol);
  EXPECT_NEAR(solution.x(1), -1.0, tol);
  EXPECT_NEAR(solution.levels[0].violation_norm, 0.0, 1e-9);
  EXPECT_NEAR(solution.levels[1].violation_norm, 0.0, 1e-9);
  EXPECT_NEAR(solution.levels[2].violation_norm, 1.0, tol);
  EXPECT_EQ(solution.levels[0].active_set[0], RowStatus::equality);
  EXPECT_EQ(solution.levels[1].active_set[0], RowStatus::active_lower);
  // Level 2 is blocked by the lower bound of level 1: positive multiplier.
  EXPECT_GT(solution.levels[2].multipliers(1), 0.1);
  EXPECT_TRUE(std::isnan(solution.levels[2].multipliers(0)));
  EXPECT_EQ(test::check_lexicographic(problem, solution, 1e-7), "");
}

TYPED_TEST(SolverExamples, InfeasibleLevelKeepsItsLeastSquaresCompromise) {
  // x0 <= -1 and x0 >= 1 conflict: best is x0 = 0 with violations 1 and 1, which the lower
  // level x0 = 5 must not disturb.
  const double tol = kAccuracy<TypeParam>;
  HqpProblem problem;
  problem.num_variables = 2;
  problem.levels.push_back(make_level(Eigen::Matrix<double, 2, 2>{{1, 0}, {1, 0}},
                                      values({-kInfinity, 1}), values({-1, kInfinity})));
  problem.levels.push_back(make_level(Eigen::RowVector2d{1, 0}, values({5}), values({5})));
  TypeParam solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  EXPECT_NEAR(solution.x(0), 0.0, tol);
  EXPECT_NEAR(solution.x(1), 0.0, tol);   // final minimum-norm level
  EXPECT_NEAR(solution.levels[0].violation_norm, std::sqrt(2.0), tol);
  EXPECT_NEAR(solution.levels[1].violation_norm, 5.0, tol);
  EXPECT_EQ(solution.levels[0].active_set[0], RowStatus::active_upper);
  EXPECT_EQ(solution.levels[0].active_set[1], RowStatus::active_lower);
  EXPECT_EQ(test::check_lexicographic(problem, solution, 1e-7), "");
}

TYPED_TEST(SolverExamples, RedundantAndDependentEqualitiesAcrossLevels) {
  // Level 1 repeats level 0's rows (scaled, combined) with other targets: it cannot move
  // them. Level 2 then uses the remaining direction.
  HqpProblem problem;
  problem.num_variables = 3;
  const Eigen::Matrix<double, 2, 3> A0{{1, 0, 0}, {0, 1, 0}};
  problem.levels.push_back(make_level(A0, values({1, 2}), values({1, 2})));
  const Eigen::Matrix<double, 3, 3> A1{{2, 0, 0}, {1, 1, 0}, {1, 0, 0}};
  problem.levels.push_back(make_level(A1, values({0, 0, 1}), values({0, 0, 1})));
  problem.levels.push_back(make_level(Eigen::RowVector3d{1, 1, 1}, values({10}), values({10})));
  TypeParam solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  ASSERT_EQ(solution.status, HqpStatus::optimal);
  EXPECT_LT((solution.x - Eigen::Vector3d{1, 2, 7}).norm(), kAccuracy<TypeParam>);
  EXPECT_EQ(test::check_lexicographic(problem, solution, 1e-7), "");
}

}  // namespace
}  // namespace foothold::hqp
