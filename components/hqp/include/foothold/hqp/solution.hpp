#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace foothold::hqp {

/// Role of a row at the solution.
enum class RowStatus : std::uint8_t {
  inactive,      ///< Strictly inside its bounds (or both bounds infinite).
  active_lower,  ///< Held at (or, if violated, below) its lower bound.
  active_upper,  ///< Held at (or, if violated, above) its upper bound.
  equality,      ///< Equality row (lower == upper).
};

enum class HqpStatus {
  optimal,            ///< Every level solved to optimality.
  iteration_limit,    ///< A level sub-problem hit the iteration cap; x is the
                      ///< best point of the levels solved so far.
  invalid_input,      ///< validate() failed; see message.
  numerical_failure,  ///< A sub-problem was declared infeasible although it
                      ///< is feasible in exact arithmetic (ill-conditioning).
};

/// Result for one level, rows indexed as in HqpLevel::A.
struct HqpLevelSolution {
  /// ||v||, the Euclidean norm of the row violations v (equality residual or
  /// distance of A_i x to [lower_i, upper_i]).
  double violation_norm = 0.0;
  /// m; signed violation: A_i x - clamp(A_i x, lower_i, upper_i).
  Eigen::VectorXd violation;
  /// Status of each row at the returned x (not at the level's own
  /// sub-problem): at a bound within the solver's active tolerance, or
  /// violated beyond it, counts as active at that bound.
  std::vector<RowStatus> active_set;  ///< m.
  /// Multipliers of the level-k sub-problem min 1/2 ||v_k||^2 (+ damping)
  /// for the rows of levels 0..k stacked in order (size = total rows of
  /// levels 0..k). For a higher-level row kept as an inequality,
  ///   grad f_k(x) = sum_i lambda_i a_i^T + (eliminated rows' terms),
  /// lambda_i >= 0 at a lower bound, <= 0 at an upper bound, 0 if inactive.
  /// Rows the cascade fixed as equalities (higher equality rows, violated
  /// higher inequalities) are eliminated through a null-space basis and
  /// carry NaN. Rows of level k itself carry -violation_i, the multiplier of
  /// the slack-augmented row a_i x - v_i in [lower_i, upper_i].
  Eigen::VectorXd multipliers;
};

struct HqpSolution {
  Eigen::VectorXd x;  ///< n.
  std::vector<HqpLevelSolution> levels;
  HqpStatus status = HqpStatus::invalid_input;
  int iterations = 0;  ///< Active-set changes summed over all sub-problems.
  std::string message;
};

}  // namespace foothold::hqp
