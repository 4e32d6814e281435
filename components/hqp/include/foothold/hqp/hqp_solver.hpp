#pragma once

#include "foothold/hqp/problem.hpp"
#include "foothold/hqp/solution.hpp"

namespace foothold::hqp {

/// Interface shared by hierarchical solvers (cascade of QPs, HCOD, ...).
class HqpSolver {
 public:
  virtual ~HqpSolver() = default;

  /// Solves `problem` into `solution` (whose storage is reused when its
  /// sizes already match). Never throws on bad data: status invalid_input.
  virtual void solve(const HqpProblem& problem, HqpSolution& solution) = 0;

  /// Uses the active sets of `previous` (same level/row layout) as the
  /// initial guess of the next solve. Mismatched layouts are ignored.
  virtual void set_warm_start(const HqpSolution& previous) = 0;

  /// Forgets any warm start; the next solve is cold.
  virtual void reset() = 0;
};

}  // namespace foothold::hqp
