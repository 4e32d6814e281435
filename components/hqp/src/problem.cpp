#include "foothold/hqp/problem.hpp"

#include <algorithm>

#include "foothold/hqp/solution.hpp"

#include <cmath>
#include <sstream>

namespace foothold::hqp {

namespace {

std::string level_label(const HqpProblem& problem, std::size_t k) {
  std::ostringstream out;
  out << "level " << k;
  if (!problem.levels[k].name.empty()) {
    out << " ('" << problem.levels[k].name << "')";
  }
  return out.str();
}

// All entries finite: a NaN or an infinity makes x * 0 a NaN, so the sum
// of a * 0 over the matrix (one vectorised pass, no early exit branch per
// entry) is finite exactly when every entry is.
bool all_finite(const Eigen::MatrixXd& A) {
  return A.size() == 0 || std::isfinite((A.array() * 0.0).sum());
}

}  // namespace

std::string validate(const HqpProblem& problem) {
  // Messages are only built on failure: validation of a good problem does
  // not allocate.
  const auto fail = [&](std::size_t k, auto&&... parts) {
    std::ostringstream out;
    out << level_label(problem, k) << ": ";
    (out << ... << parts);
    return out.str();
  };
  if (problem.num_variables < 0) {
    return "num_variables is negative";
  }
  for (std::size_t k = 0; k < problem.levels.size(); ++k) {
    const HqpLevel& level = problem.levels[k];
    const auto m = level.A.rows();
    if (m > 0 && level.A.cols() != problem.num_variables) {
      return fail(k, "A has ", level.A.cols(), " columns, expected ",
                  problem.num_variables);
    }
    if (level.lower.size() != m || level.upper.size() != m) {
      return fail(k, "A has ", m, " rows but lower has ", level.lower.size(),
                  " and upper has ", level.upper.size());
    }
    if (!std::isfinite(level.damping) || level.damping < 0.0) {
      return fail(k, "damping ", level.damping, " is not finite and >= 0");
    }
    // The row-wise (strided) checks below only locate an error.
    if (all_finite(level.A)) {
      bool ok = true;
      for (Eigen::Index i = 0; i < m && ok; ++i) {
        const double lo = level.lower(i), up = level.upper(i);
        ok = lo <= up && lo != HUGE_VAL && up != -HUGE_VAL;  // false on NaN
      }
      if (ok) continue;
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      if (!level.A.row(i).allFinite()) {
        return fail(k, "row ", i, ": A contains NaN or Inf");
      }
      const double lo = level.lower(i);
      const double up = level.upper(i);
      if (std::isnan(lo) || std::isnan(up)) {
        return fail(k, "row ", i, ": bound is NaN");
      }
      if (lo > up) {
        return fail(k, "row ", i, ": lower ", lo, " > upper ", up);
      }
      if (lo == HUGE_VAL || up == -HUGE_VAL) {
        return fail(k, "row ", i, ": bounds [", lo, ", ", up,
                    "] admit no finite value");
      }
    }
  }
  return {};
}

bool reject_invalid(const HqpProblem& problem, HqpSolution& solution) {
  std::string error = validate(problem);
  if (error.empty()) return false;
  solution.status = HqpStatus::invalid_input;
  solution.message = std::move(error);
  solution.iterations = 0;
  solution.x.setZero(std::max(problem.num_variables, 0));
  solution.levels.clear();
  return true;
}

}  // namespace foothold::hqp
