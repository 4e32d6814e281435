#include "foothold/hqp/problem.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "foothold/hqp/cascade.hpp"

namespace foothold::hqp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

HqpProblem two_level_problem() {
  HqpProblem problem;
  problem.num_variables = 3;
  HqpLevel first;
  first.name = "contacts";
  first.A = Eigen::MatrixXd::Identity(2, 3);
  first.lower = Eigen::Vector2d{0.0, -1.0};
  first.upper = Eigen::Vector2d{0.0, 1.0};
  HqpLevel second;
  second.name = "posture";
  second.A = Eigen::MatrixXd::Ones(3, 3);
  second.lower = Eigen::Vector3d{-kInfinity, 0.0, 1.0};
  second.upper = Eigen::Vector3d{1.0, kInfinity, 1.0};
  problem.levels = {first, second};
  return problem;
}

// The message names the level index, its name and the row.
void expect_rejected(const HqpProblem& problem, const std::string& fragment) {
  const std::string message = validate(problem);
  EXPECT_NE(message.find(fragment), std::string::npos) << message;
  CascadeHqpSolver solver;
  HqpSolution solution;
  solver.solve(problem, solution);
  EXPECT_EQ(solution.status, HqpStatus::invalid_input);
  EXPECT_EQ(solution.message, message);
}

TEST(Validate, AcceptsWellFormedProblem) {
  EXPECT_EQ(validate(two_level_problem()), "");
}

TEST(Validate, RejectsNaNAndInfInMatrix) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].A(2, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(problem, "level 1 ('posture'): row 2");
  problem = two_level_problem();
  problem.levels[0].A(1, 0) = kInfinity;
  expect_rejected(problem, "level 0 ('contacts'): row 1");
}

TEST(Validate, RejectsNaNBounds) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].upper(1) = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(problem, "level 1 ('posture'): row 1: bound is NaN");
}

TEST(Validate, RejectsLowerAboveUpper) {
  HqpProblem problem = two_level_problem();
  problem.levels[0].lower(1) = 2.0;
  expect_rejected(problem, "level 0 ('contacts'): row 1: lower 2 > upper 1");
}

TEST(Validate, RejectsBoundsWithNoFiniteValue) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].lower(0) = problem.levels[1].upper(0) = -kInfinity;
  expect_rejected(problem, "level 1 ('posture'): row 0");
}

TEST(Validate, RejectsMismatchedSizes) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].A.conservativeResize(3, 2);
  expect_rejected(problem, "level 1 ('posture'): A has 2 columns, expected 3");
  problem = two_level_problem();
  problem.levels[0].lower.resize(3);
  expect_rejected(problem,
                  "level 0 ('contacts'): A has 2 rows but lower has 3");
}

TEST(Validate, RejectsNegativeDamping) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].damping = -1.0;
  expect_rejected(problem, "level 1 ('posture'): damping");
}

TEST(Validate, UnnamedLevelIsNamedByIndex) {
  HqpProblem problem = two_level_problem();
  problem.levels[1].name.clear();
  problem.levels[1].lower(0) = 5.0;
  expect_rejected(problem, "level 1: row 0: lower 5 > upper 1");
}

}  // namespace
}  // namespace foothold::hqp
