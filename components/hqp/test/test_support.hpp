#pragma once

#include <Eigen/Core>
#include <initializer_list>
#include <limits>
#include <random>
#include <string>

#include "foothold/hqp/problem.hpp"
#include "foothold/hqp/solution.hpp"

namespace foothold::hqp::test {

struct RandomHierarchyOptions {
  int max_variables = 80;
  int max_levels = 6;
  int max_equalities = 10;    ///< per level
  int max_inequalities = 14;  ///< per level
  /// Each row (and its bounds) is scaled by 10^u, u uniform in +-this.
  double row_scale_decades = 0.0;
};

/// Random hierarchy mixing: feasible and infeasible levels, equality and
/// one-/two-sided inequality rows, duplicated rows, rows that are linear
/// combinations of other rows (same or higher level), inequality rows
/// passing exactly through a common point (degenerate vertices).
HqpProblem random_hierarchy(std::mt19937& rng,
                            const RandomHierarchyOptions& options);

/// Independent certificate check of lexicographic optimality at
/// solution.x (levels with damping 0). For each level k, with the higher
/// levels held at their violations (violated rows fixed as equalities,
/// others as inequalities), checks that the reported multipliers of the
/// higher inequality rows have the right sign and complementarity, and that
/// grad f_k - sum lambda_i a_i lies in the row space of the fixed rows (via
/// an SVD computed here). Returns an empty string on success.
std::string check_lexicographic(const HqpProblem& problem,
                                const HqpSolution& solution, double tolerance);

/// True when /usr/bin/python3 can import scipy.
bool scipy_available();

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// A level of rows lower <= A x <= upper.
inline HqpLevel make_level(const Eigen::MatrixXd& A, const Eigen::VectorXd& lower,
                           const Eigen::VectorXd& upper, const std::string& name = "") {
  HqpLevel level;
  level.A = A;
  level.lower = lower;
  level.upper = upper;
  level.name = name;
  return level;
}

/// A rows x cols matrix of draws from `normal`, row by row (the order the tests' seeds
/// were chosen with).
inline Eigen::MatrixXd gaussian(std::mt19937& rng, std::normal_distribution<double>& normal,
                                int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = normal(rng);
  return m;
}

/// A vector from a list of numbers.
inline Eigen::VectorXd values(std::initializer_list<double> list) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(list.size()));
  int i = 0;
  for (double value : list) v(i++) = value;
  return v;
}

}  // namespace foothold::hqp::test
