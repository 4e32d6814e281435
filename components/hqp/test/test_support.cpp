#include "test_support.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace foothold::hqp::test {

namespace {

Eigen::RowVectorXd random_row(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal;
  Eigen::RowVectorXd row(n);
  for (int j = 0; j < n; ++j) row(j) = normal(rng);
  return row;
}

// Lawson-Hanson: residual norm of min ||M mu - b|| subject to mu >= 0.
double nonnegative_least_squares_residual(const Eigen::MatrixXd& M,
                                          const Eigen::VectorXd& b) {
  const int p = static_cast<int>(M.cols());
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(p);
  std::vector<char> passive(p, 0);
  const int max_steps = 3 * p + 10;
  for (int outer = 0; outer < max_steps; ++outer) {
    const Eigen::VectorXd w = M.transpose() * (b - M * mu);
    int entering = -1;
    double best = 1e-12 * (1.0 + M.norm() * b.norm());
    for (int i = 0; i < p; ++i) {
      if (!passive[i] && w(i) > best) {
        best = w(i);
        entering = i;
      }
    }
    if (entering < 0) break;
    passive[entering] = 1;
    for (int inner = 0; inner < max_steps; ++inner) {
      std::vector<int> set;
      for (int i = 0; i < p; ++i) {
        if (passive[i]) set.push_back(i);
      }
      if (set.empty()) break;
      Eigen::MatrixXd M_set(M.rows(), static_cast<Eigen::Index>(set.size()));
      for (std::size_t t = 0; t < set.size(); ++t) M_set.col(t) = M.col(set[t]);
      const Eigen::VectorXd s_set =
          M_set.completeOrthogonalDecomposition().solve(b);
      Eigen::VectorXd s = Eigen::VectorXd::Zero(p);
      bool positive = true;
      for (std::size_t t = 0; t < set.size(); ++t) {
        s(set[t]) = s_set(t);
        positive = positive && s_set(t) > 0.0;
      }
      if (positive) {
        mu = s;
        break;
      }
      double alpha = 1.0;
      for (int i : set) {
        if (s(i) <= 0.0) alpha = std::min(alpha, mu(i) / (mu(i) - s(i)));
      }
      mu += alpha * (s - mu);
      for (int i : set) {
        if (mu(i) <= 1e-15) {
          mu(i) = 0.0;
          passive[i] = 0;
        }
      }
    }
  }
  return (M * mu - b).norm();
}

}  // namespace

HqpProblem random_hierarchy(std::mt19937& rng,
                            const RandomHierarchyOptions& options) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto pick = [&](int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
  };
  HqpProblem problem;
  problem.num_variables = pick(1, options.max_variables);
  const int n = problem.num_variables;
  const int num_levels = pick(1, options.max_levels);
  // Feasible rows are built around this point, so it is a common vertex.
  Eigen::VectorXd reference(n);
  for (int j = 0; j < n; ++j) reference(j) = 2.0 * uniform(rng) - 1.0;
  std::vector<Eigen::RowVectorXd> previous_rows;

  for (int k = 0; k < num_levels; ++k) {
    const bool feasible = uniform(rng) < 0.6;
    const int num_eq = pick(0, options.max_equalities);
    const int num_in = pick(0, options.max_inequalities);
    const int m = num_eq + num_in;
    HqpLevel level;
    level.name = "L" + std::to_string(k);
    level.A.resize(m, n);
    level.lower.resize(m);
    level.upper.resize(m);
    for (int i = 0; i < m; ++i) {
      const double kind = uniform(rng);
      Eigen::RowVectorXd row;
      if (kind < 0.1 && !previous_rows.empty()) {
        row =
            previous_rows[pick(0, static_cast<int>(previous_rows.size()) - 1)];
      } else if (kind < 0.2 && previous_rows.size() >= 2) {
        const auto& a =
            previous_rows[pick(0, static_cast<int>(previous_rows.size()) - 1)];
        const auto& b =
            previous_rows[pick(0, static_cast<int>(previous_rows.size()) - 1)];
        row = (2.0 * uniform(rng) - 1.0) * a + (2.0 * uniform(rng) - 1.0) * b;
      } else {
        row = random_row(rng, n);
      }
      level.A.row(i) = row;
      previous_rows.push_back(row);
      const double value = row.dot(reference);
      const double offset = feasible ? 0.0 : 3.0 * (2.0 * uniform(rng) - 1.0);
      if (i < num_eq) {
        level.lower(i) = level.upper(i) = value + offset;
        continue;
      }
      // Degenerate (bound exactly at the reference), loose, or one-sided.
      const double shape = uniform(rng);
      double lo = value - (shape < 0.3 ? 0.0 : uniform(rng));
      double up = value + (shape > 0.7 ? 0.0 : uniform(rng));
      if (!feasible) {
        // Push the interval away from the reference point.
        lo += offset + (offset > 0 ? 1.0 : -1.0);
        up += offset + (offset > 0 ? 1.0 : -1.0);
      }
      const double sides = uniform(rng);
      if (sides < 0.25)
        lo = -kInfinity;
      else if (sides < 0.5)
        up = kInfinity;
      level.lower(i) = lo;
      level.upper(i) = up;
    }
    if (options.row_scale_decades > 0.0) {
      std::uniform_real_distribution<double> decades(-options.row_scale_decades,
                                                     options.row_scale_decades);
      for (int i = 0; i < m; ++i) {
        const double factor = std::pow(10.0, decades(rng));
        level.A.row(i) *= factor;
        level.lower(i) *= factor;
        level.upper(i) *= factor;
      }
    }
    problem.levels.push_back(std::move(level));
  }
  return problem;
}

std::string check_lexicographic(const HqpProblem& problem,
                                const HqpSolution& solution, double tolerance) {
  const int n = problem.num_variables;
  const Eigen::VectorXd& x = solution.x;
  if (x.size() != n) return "x has the wrong size";
  // Rows of the higher levels, classified at x.
  Eigen::MatrixXd fixed_rows(0, n);
  struct Inequality {
    int global;
    Eigen::RowVectorXd a;
    double lower, upper, value;
  };
  std::vector<Inequality> inequalities;
  int offset = 0;
  for (std::size_t k = 0; k < problem.levels.size(); ++k) {
    const HqpLevel& level = problem.levels[k];
    const Eigen::VectorXd& multipliers = solution.levels[k].multipliers;
    const double scale = std::max(1.0, level.A.norm() + x.norm());
    // Gradient of 1/2 ||v_k||^2 at x.
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < level.num_rows(); ++i) {
      const double value = level.A.row(i).dot(x);
      const double violation =
          value - std::clamp(value, level.lower(i), level.upper(i));
      gradient += violation * level.A.row(i).transpose();
    }
    std::ostringstream error;
    error << "level " << k << ": ";
    // Rows the solver fixed (NaN multiplier) join the fixed set. Wrong if
    // the row is strictly inside its bounds; at (or slightly beyond) a bound
    // fixing is, to first order, an active inequality with free multiplier.
    for (const Inequality& row : inequalities) {
      if (!std::isnan(multipliers(row.global))) continue;
      const double margin =
          std::min(row.value - row.lower, row.upper - row.value);
      if (margin > 1e-6 * std::max(1.0, row.a.norm())) {
        error << "row " << row.global
              << " fixed while strictly inside its bounds";
        return error.str();
      }
      fixed_rows.conservativeResize(fixed_rows.rows() + 1, Eigen::NoChange);
      fixed_rows.bottomRows(1) = row.a;
    }
    // Projection onto the null space of the fixed rows (SVD computed here).
    Eigen::MatrixXd range(n, 0);
    if (fixed_rows.rows() > 0) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(fixed_rows, Eigen::ComputeFullV);
      const auto& sigma = svd.singularValues();
      int rank = 0;
      while (rank < sigma.size() &&
             sigma(rank) > 1e-9 * std::max(1.0, sigma(0))) {
        ++rank;
      }
      range = svd.matrixV().leftCols(rank);
    }
    const auto project = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return v - range * (range.transpose() * v);
    };
    const auto row_tolerance = [&](const Inequality& row) {
      return tolerance * std::max(1.0, row.a.norm()) *
             std::max(1.0, std::abs(row.value));
    };

    // 1) Certificate from the reported multipliers: signs, complementarity
    // at x, stationarity.
    std::string certificate_error;
    Eigen::VectorXd residual = gradient;
    for (const Inequality& row : inequalities) {
      const double lambda = multipliers(row.global);
      if (std::isnan(lambda)) continue;
      std::ostringstream why;
      if (lambda > tolerance * scale &&
          row.value > row.lower + row_tolerance(row)) {
        why << "row " << row.global << " has multiplier " << lambda
            << " but is " << row.value - row.lower << " above its lower bound";
      } else if (lambda < -tolerance * scale &&
                 row.value < row.upper - row_tolerance(row)) {
        why << "row " << row.global << " has multiplier " << lambda
            << " but is " << row.upper - row.value << " below its upper bound";
      }
      if (certificate_error.empty()) certificate_error = why.str();
      residual -= lambda * row.a.transpose();
    }
    const double residual_norm = project(residual).norm();
    if (certificate_error.empty() &&
        residual_norm > tolerance * scale * scale) {
      certificate_error =
          "stationarity residual " + std::to_string(residual_norm);
    }
    // 2) Multipliers at a degenerate optimum are not unique, and those of
    // the level's own solution may not fit the final x: look for any valid
    // set, by non-negative least squares over the rows at a bound at x.
    if (!certificate_error.empty()) {
      std::vector<Eigen::VectorXd> columns;
      for (const Inequality& row : inequalities) {
        if (std::isnan(multipliers(row.global))) continue;
        const Eigen::VectorXd a = row.a.transpose();
        if (row.value <= row.lower + row_tolerance(row)) {
          columns.push_back(project(a));
        }
        if (row.value >= row.upper - row_tolerance(row)) {
          columns.push_back(project(-a));
        }
      }
      Eigen::MatrixXd M(n, static_cast<Eigen::Index>(columns.size()));
      for (std::size_t c = 0; c < columns.size(); ++c) M.col(c) = columns[c];
      const double nnls_residual =
          nonnegative_least_squares_residual(M, project(gradient));
      if (nnls_residual > tolerance * scale * scale) {
        error << certificate_error << "; no valid multipliers either (residual "
              << nnls_residual << ")";
        return error.str();
      }
    }
    // Classify this level's rows for the levels below.
    for (int i = 0; i < level.num_rows(); ++i) {
      const double lo = level.lower(i);
      const double up = level.upper(i);
      if (lo == -kInfinity && up == kInfinity) continue;
      const double value = level.A.row(i).dot(x);
      const double violation = value - std::clamp(value, lo, up);
      if (lo == up ||
          std::abs(violation) > 1e-6 * std::max(1.0, level.A.row(i).norm())) {
        fixed_rows.conservativeResize(fixed_rows.rows() + 1, Eigen::NoChange);
        fixed_rows.bottomRows(1) = level.A.row(i);
      } else {
        inequalities.push_back({offset + i, level.A.row(i), lo, up, value});
      }
    }
    offset += level.num_rows();
  }
  return {};
}

bool scipy_available() {
  return std::system(
             "/usr/bin/python3 -c 'import scipy.optimize' >/dev/null 2>&1") ==
         0;
}

}  // namespace foothold::hqp::test
