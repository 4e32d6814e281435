#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace foothold::hqp {

/// One priority level: rows `lower <= A x <= upper`.
///
/// A row is an equality when lower == upper, one-sided when one bound is
/// +-infinity, and ignored when both are infinite. Units are those of the
/// user's task space; the solver is scale-aware only through the row norms.
struct HqpLevel {
  Eigen::MatrixXd A;      ///< m x n, n = HqpProblem::num_variables.
  Eigen::VectorXd lower;  ///< m; may contain -infinity.
  Eigen::VectorXd upper;  ///< m; may contain +infinity.
  /// Weight mu of the Tikhonov term mu * ||x - x_prev||^2 added to this
  /// level, where x_prev is the solution of the higher levels (0 = exact
  /// lexicographic optimum). Must be finite and >= 0.
  double damping = 0.0;
  std::string name;  ///< Used in diagnostics only.

  int num_rows() const { return static_cast<int>(A.rows()); }
};

/// Strict hierarchy: levels[0] has the highest priority.
struct HqpProblem {
  int num_variables = 0;  ///< n, dimension of x.
  std::vector<HqpLevel> levels;
};

/// Empty string when `problem` is well formed; otherwise a message naming
/// the first offending level (index and name) and row: non-finite entries of
/// A, NaN bounds, lower > upper, lower = +inf or upper = -inf, mismatched
/// sizes, negative or non-finite damping.
std::string validate(const HqpProblem& problem);

struct HqpSolution;
/// Shared first step of every solver: when validate() fails, fills `solution` with status
/// invalid_input, the message and x = 0, and returns true.
bool reject_invalid(const HqpProblem& problem, HqpSolution& solution);

}  // namespace foothold::hqp
