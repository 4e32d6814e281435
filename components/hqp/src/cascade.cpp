#include "foothold/hqp/cascade.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace foothold::hqp {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string level_label(const HqpProblem& problem, int k) {
  std::ostringstream out;
  if (k == static_cast<int>(problem.levels.size())) {
    out << "final minimum-norm level";
  } else {
    out << "level " << k;
    if (!problem.levels[k].name.empty()) {
      out << " ('" << problem.levels[k].name << "')";
    }
  }
  return out.str();
}

}  // namespace

void CascadeHqpSolver::reset() {
  // Keeps the storage: an all-inactive guess is a cold start.
  for (auto& guess : warm_) {
    std::fill(guess.begin(), guess.end(), RowStatus::inactive);
  }
}

void CascadeHqpSolver::project_row(
    const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& a,
    Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> out) const {
  if (z_is_identity_) {
    out = a;
  } else {
    out.noalias() = a * Z_.leftCols(rank_);
  }
}

void CascadeHqpSolver::set_warm_start(const HqpSolution& previous) {
  const int num_levels = static_cast<int>(previous.levels.size());
  warm_layout_.assign(num_levels, 0);
  std::vector<RowStatus> stacked;
  for (int k = 0; k < num_levels; ++k) {
    const auto& rows = previous.levels[k].active_set;
    warm_layout_[k] = static_cast<int>(rows.size());
    stacked.insert(stacked.end(), rows.begin(), rows.end());
  }
  // Level k's QP guesses every row of levels 0..k active where the
  // previous solution had it at a bound.
  warm_.assign(num_levels + 1, {});
  int end = 0;
  for (int k = 0; k <= num_levels; ++k) {
    if (k < num_levels) end += warm_layout_[k];
    warm_[k].assign(stacked.begin(), stacked.begin() + end);
  }
}

bool CascadeHqpSolver::warm_start_matches(const HqpProblem& problem) const {
  if (warm_layout_.size() != problem.levels.size()) return false;
  for (std::size_t k = 0; k < problem.levels.size(); ++k) {
    if (warm_layout_[k] != problem.levels[k].num_rows()) return false;
  }
  return true;
}

void CascadeHqpSolver::prepare(const HqpProblem& problem,
                               HqpSolution& solution) {
  const int n = problem.num_variables;
  const int num_levels = static_cast<int>(problem.levels.size());
  level_offset_.assign(num_levels + 1, 0);
  int max_level_rows = 0;
  int max_level_inequalities = 0;
  for (int k = 0; k < num_levels; ++k) {
    const int m = problem.levels[k].num_rows();
    level_offset_[k + 1] = level_offset_[k] + m;
    max_level_rows = std::max(max_level_rows, m);
  }
  const int total_rows = level_offset_[num_levels];
  row_kind_.assign(total_rows, RowKind::free);
  row_fixed_.assign(total_rows, 0);
  lower_eff_.resize(total_rows);
  upper_eff_.resize(total_rows);
  int total_inequalities = 0;
  for (int k = 0; k < num_levels; ++k) {
    const HqpLevel& level = problem.levels[k];
    int level_inequalities = 0;
    for (int i = 0; i < level.num_rows(); ++i) {
      const int g = level_offset_[k] + i;
      lower_eff_(g) = level.lower(i);
      upper_eff_(g) = level.upper(i);
      if (level.lower(i) == level.upper(i)) {
        row_kind_[g] = RowKind::equality;
      } else if (level.lower(i) > -kInfinity || level.upper(i) < kInfinity) {
        row_kind_[g] = RowKind::inequality;
        ++level_inequalities;
      }
    }
    total_inequalities += level_inequalities;
    max_level_inequalities =
        std::max(max_level_inequalities, level_inequalities);
  }
  global_of_qp_row_.assign(total_inequalities, -1);

  x_.setZero(n);
  Z_.setIdentity(n, n);
  z_is_identity_ = true;
  reflector_.resize(n);
  row_work_.resize(n);
  column_work_.resize(std::max(max_level_rows, 1));
  rank_ = n;

  const int max_qp_variables = n + max_level_inequalities;
  if (max_qp_variables > qp_max_variables_ ||
      total_inequalities > qp_max_inequalities_) {
    qp_max_variables_ = std::max(max_qp_variables, qp_max_variables_);
    qp_max_inequalities_ = std::max(total_inequalities, qp_max_inequalities_);
    qp_.resize(qp_max_variables_, 0, qp_max_inequalities_);
  }
  qp_.settings().max_iterations = settings_.max_iterations_per_level;
  AZ_.resize(std::max(max_level_rows, 1), n);
  fixed_columns_.resize(n, std::max(max_level_rows, 1));
  residual_.resize(std::max(max_level_rows, 1));
  H_.resize(max_qp_variables, max_qp_variables);
  C_in_.resize(std::max(total_inequalities, 1), max_qp_variables);
  g_.resize(max_qp_variables);
  g_base_.resize(n);
  z_prev_.resize(n);
  step_.resize(n);
  lower_.resize(std::max(total_inequalities, 1));
  upper_.resize(std::max(total_inequalities, 1));
  no_rows_.resize(0, 0);
  no_entries_.resize(0);

  solution.x.setZero(n);
  solution.levels.resize(num_levels);
  for (int k = 0; k < num_levels; ++k) {
    const int m = problem.levels[k].num_rows();
    solution.levels[k].violation.setZero(m);
    solution.levels[k].active_set.assign(m, RowStatus::inactive);
    solution.levels[k].multipliers.setConstant(level_offset_[k + 1], kNaN);
  }
  solution.iterations = 0;
  solution.message.clear();

  if (!warm_start_matches(problem)) {
    warm_layout_.resize(num_levels);
    for (int k = 0; k < num_levels; ++k) {
      warm_layout_[k] = problem.levels[k].num_rows();
    }
    warm_.assign(num_levels + 1, {});
    for (int k = 0; k <= num_levels; ++k) {
      warm_[k].assign(level_offset_[std::min(k + 1, num_levels)],
                      RowStatus::inactive);
    }
  }
}

bool CascadeHqpSolver::solve_level(const HqpProblem& problem, int k,
                                   HqpSolution& solution) {
  const int num_levels = static_cast<int>(problem.levels.size());
  const bool final_level = k == num_levels;
  const int r = rank_;
  const int first_own_row = level_offset_[k];
  Eigen::VectorXd* multipliers =
      final_level ? nullptr : &solution.levels[k].multipliers;
  const auto Z = Z_.leftCols(r);

  // Multipliers of rows absent from the QP: eliminated rows are NaN (already
  // set), rows that cannot bind are 0.
  if (multipliers != nullptr) {
    for (int g = 0; g < first_own_row; ++g) {
      if (row_kind_[g] == RowKind::free ||
          (row_kind_[g] == RowKind::inequality && !row_fixed_[g])) {
        (*multipliers)(g) = 0.0;
      }
    }
  }

  // Objective in z: equality rows in least squares, inequality rows through
  // slacks w (QP variables r .. r + num_slacks).
  int num_equalities = 0;
  int num_slacks = 0;
  if (!final_level) {
    const HqpLevel& level = problem.levels[k];
    for (int i = 0; i < level.num_rows(); ++i) {
      const RowKind kind = row_kind_[level_offset_[k] + i];
      if (kind == RowKind::equality) {
        project_row(level.A.row(i), AZ_.row(num_equalities).head(r));
        residual_(num_equalities) = level.A.row(i).dot(x_) - level.lower(i);
        ++num_equalities;
      } else if (kind == RowKind::inequality) {
        ++num_slacks;
      }
    }
  }
  const int num_qp_variables = r + num_slacks;
  if (r == 0 || (!final_level && num_equalities == 0 && num_slacks == 0)) {
    // Nothing to decide: x stays; own multipliers follow from violations.
    if (multipliers != nullptr) {
      const HqpLevel& level = problem.levels[k];
      for (int i = 0; i < level.num_rows(); ++i) {
        const double value = level.A.row(i).dot(x_);
        const double clamped =
            std::clamp(value, level.lower(i), level.upper(i));
        (*multipliers)(first_own_row + i) = clamped - value;
      }
    }
    return true;
  }
  auto H = H_.topLeftCorner(num_qp_variables, num_qp_variables);
  H.setZero();
  g_.head(num_qp_variables).setZero();
  double regularization = 0.0;
  if (final_level) {
    // min 1/2 ||x + Z z||^2, Z orthonormal.
    H.topLeftCorner(r, r).setIdentity();
    g_base_.head(r).noalias() = Z.transpose() * x_;
  } else {
    const auto AZ = AZ_.topLeftCorner(num_equalities, r);
    H.topLeftCorner(r, r).noalias() = AZ.transpose() * AZ;
    // At least 1e-12 of the largest curvature, so that badly scaled rows do
    // not make the Hessian numerically singular.
    regularization = std::max(
        settings_.regularization,
        1e-12 * (r > 0 ? H.topLeftCorner(r, r).diagonal().maxCoeff() : 0.0));
    H.topLeftCorner(r, r).diagonal().array() +=
        regularization + problem.levels[k].damping;
    H.bottomRightCorner(num_slacks, num_slacks).setIdentity();
    g_base_.head(r).noalias() = AZ.transpose() * residual_.head(num_equalities);
  }
  g_.head(r) = g_base_.head(r);

  // Inequality rows: own rows with their slack, then the satisfied rows of
  // higher levels (all levels for the final one).
  int num_rows = 0;
  qp_.clear_warm_start();
  const std::vector<RowStatus>& warm = warm_[k];
  // Appends a row, unless it is (nearly) constant over the remaining
  // freedom and without slack: such a row cannot bind.
  auto add_row = [&](int g, const HqpLevel& level, int i, int slack) {
    C_in_.row(num_rows).head(num_qp_variables).setZero();
    project_row(level.A.row(i), C_in_.row(num_rows).head(r));
    if (slack < 0 &&
        C_in_.row(num_rows).head(r).norm() <=
            settings_.rank_tolerance * std::max(1.0, level.A.row(i).norm())) {
      return;
    }
    const double value = level.A.row(i).dot(x_);
    if (slack >= 0) C_in_(num_rows, r + slack) = -1.0;
    lower_(num_rows) = lower_eff_(g) - value;
    upper_(num_rows) = upper_eff_(g) - value;
    global_of_qp_row_[num_rows] = g;
    if (g < static_cast<int>(warm.size()))
      qp_.set_warm_start(num_rows, warm[g]);
    ++num_rows;
  };
  if (!final_level) {
    const HqpLevel& level = problem.levels[k];
    int slack = 0;
    for (int i = 0; i < level.num_rows(); ++i) {
      const int g = level_offset_[k] + i;
      if (row_kind_[g] == RowKind::inequality) add_row(g, level, i, slack++);
    }
  }
  for (int j = 0; j < k; ++j) {
    const HqpLevel& level = problem.levels[j];
    for (int i = 0; i < level.num_rows(); ++i) {
      const int g = level_offset_[j] + i;
      if (row_kind_[g] != RowKind::inequality || row_fixed_[g]) continue;
      add_row(g, level, i, -1);
    }
  }

  const auto check = [&](QpStatus status) {
    solution.iterations += qp_.iterations();
    if (status == QpStatus::optimal) return true;
    solution.status = status == QpStatus::iteration_limit
                          ? HqpStatus::iteration_limit
                          : HqpStatus::numerical_failure;
    solution.message = level_label(problem, k) +
                       (status == QpStatus::iteration_limit
                            ? ": QP iteration limit reached"
                            : ": QP failed (ill-conditioned sub-problem)");
    return false;
  };
  // Proximal re-solves, min f + eps/2 ||z - z_prev||^2, remove the bias of
  // the regularisation toward z = 0 along directions f does not fix.
  const int proximal_passes =
      !final_level && regularization > 0.0 ? settings_.proximal_iterations : 0;
  auto step = step_.head(r);
  if (num_rows == 0) {
    // No inequality: a damped least-squares problem; one Cholesky factor
    // serves every proximal pass.
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> cholesky(H);
    if (cholesky.info() != Eigen::Success) {
      solution.status = HqpStatus::numerical_failure;
      solution.message =
          level_label(problem, k) + ": singular normal equations";
      return false;
    }
    step = -g_.head(r);
    cholesky.solveInPlace(step);
    for (int pass = 0; pass < proximal_passes; ++pass) {
      step = regularization * step - g_base_.head(r);
      cholesky.solveInPlace(step);
    }
  } else {
    const auto solve_qp = [&]() {
      return qp_.solve(H, g_.head(num_qp_variables), no_rows_, no_entries_,
                       C_in_.topLeftCorner(num_rows, num_qp_variables),
                       lower_.head(num_rows), upper_.head(num_rows));
    };
    QpStatus status = solve_qp();
    if (status == QpStatus::infeasible) {
      // The level QP is feasible by construction: a nearly dependent row was
      // taken for a dependent one. Retry once with a finer dependence test.
      solution.iterations += qp_.iterations();
      const double dependence = qp_.settings().dependence_tolerance;
      qp_.settings().dependence_tolerance = 1e-3 * dependence;
      status = solve_qp();
      qp_.settings().dependence_tolerance = dependence;
    }
    if (!check(status)) return false;
    for (int pass = 0; pass < proximal_passes; ++pass) {
      z_prev_.head(r) = qp_.x().head(r);
      g_.head(r) = g_base_.head(r) - regularization * z_prev_.head(r);
      if (!check(qp_.resolve(g_.head(num_qp_variables)))) return false;
      if ((qp_.x().head(r) - z_prev_.head(r)).norm() <=
          1e-12 * (1.0 + z_prev_.head(r).norm())) {
        break;
      }
    }
    step = qp_.x().head(r);
  }
  if (z_is_identity_) {
    x_ += step;
  } else {
    x_.noalias() += Z * step;
  }

  std::vector<RowStatus>& next_warm = warm_[k];
  std::fill(next_warm.begin(), next_warm.end(), RowStatus::inactive);
  for (int row = 0; row < num_rows; ++row) {
    const int g = global_of_qp_row_[row];
    if (g < static_cast<int>(next_warm.size())) {
      next_warm[g] = qp_.inequality_status(row);
    }
    if (multipliers != nullptr) {
      (*multipliers)(g) = qp_.inequality_multipliers()(row);
    }
  }
  if (multipliers != nullptr) {
    const HqpLevel& level = problem.levels[k];
    for (int i = 0; i < level.num_rows(); ++i) {
      const int g = first_own_row + i;
      if (row_kind_[g] == RowKind::equality) {
        (*multipliers)(g) = level.lower(i) - level.A.row(i).dot(x_);
      } else if (row_kind_[g] == RowKind::free) {
        (*multipliers)(g) = 0.0;
      }
    }
  }
  return true;
}

void CascadeHqpSolver::fix_rows(const HqpProblem& problem, int k) {
  const HqpLevel& level = problem.levels[k];
  const int r = rank_;
  int num_fixed = 0;
  double scale = 1.0;
  for (int i = 0; i < level.num_rows(); ++i) {
    const int g = level_offset_[k] + i;
    if (row_kind_[g] == RowKind::free) continue;
    const double value = level.A.row(i).dot(x_);
    const double row_norm = level.A.row(i).norm();
    bool fix = row_kind_[g] == RowKind::equality;
    if (!fix) {
      const double violation =
          value - std::clamp(value, level.lower(i), level.upper(i));
      fix = std::abs(violation) >
            settings_.violation_tolerance * std::max(1.0, row_norm);
    }
    if (fix) {
      row_fixed_[g] = 1;
      if (r > 0)
        project_row(level.A.row(i),
                    fixed_columns_.col(num_fixed++).head(r).transpose());
      scale = std::max(scale, row_norm);
    } else {
      lower_eff_(g) = std::min(lower_eff_(g), value);
      upper_eff_(g) = std::max(upper_eff_(g), value);
    }
  }
  // Keep every surviving higher row feasible at the current x despite the
  // QP's feasibility tolerance.
  for (int g = 0; g < level_offset_[k]; ++g) {
    if (row_kind_[g] != RowKind::inequality || row_fixed_[g]) continue;
    int j = 0;
    while (level_offset_[j + 1] <= g) ++j;
    const double value = problem.levels[j].A.row(g - level_offset_[j]).dot(x_);
    lower_eff_(g) = std::min(lower_eff_(g), value);
    upper_eff_(g) = std::max(upper_eff_(g), value);
  }
  if (num_fixed == 0 || r == 0) return;

  // Null space of B = A_fixed Z: Householder QR with column pivoting of
  // W = B^T (r x num_fixed), stopped when the largest remaining column is
  // below the rank threshold (redundant rows). With W P = Q R and
  // Q = H_0 ... H_{rank-1}, the last r - rank columns of Z Q span the new
  // null space. In place, without allocation.
  auto W = fixed_columns_.topLeftCorner(r, num_fixed);
  const double threshold = settings_.rank_tolerance * scale;
  auto Z = Z_.leftCols(r);
  int rank = 0;
  for (; rank < std::min(r, num_fixed); ++rank) {
    int pivot = rank;
    double pivot_norm = -1.0;
    for (int c = rank; c < num_fixed; ++c) {
      const double norm = W.col(c).tail(r - rank).norm();
      if (norm > pivot_norm) {
        pivot_norm = norm;
        pivot = c;
      }
    }
    if (pivot_norm <= threshold) break;
    W.col(rank).swap(W.col(pivot));
    // Reflector I - beta v v^T mapping W(rank.., rank) onto e_0.
    auto v = reflector_.head(r - rank);
    v = W.col(rank).tail(r - rank);
    const double alpha = v(0) > 0.0 ? -pivot_norm : pivot_norm;
    const double beta = 1.0 / (pivot_norm * (pivot_norm + std::abs(v(0))));
    v(0) -= alpha;
    const int remaining = num_fixed - rank - 1;
    if (remaining > 0) {
      auto rest = W.block(rank, rank + 1, r - rank, remaining);
      column_work_.head(remaining).noalias() = rest.transpose() * v;
      rest.noalias() -= (beta * v) * column_work_.head(remaining).transpose();
    }
    auto Z_tail = Z.rightCols(r - rank);
    row_work_.head(Z.rows()).noalias() = Z_tail * v;
    Z_tail.noalias() -= (beta * row_work_.head(Z.rows())) * v.transpose();
  }
  if (rank == 0) return;
  // Columns rank..r-1 move to the front (ascending copy is alias-safe).
  for (int c = 0; c < r - rank; ++c) Z_.col(c) = Z_.col(c + rank);
  rank_ = r - rank;
  z_is_identity_ = false;
}

void CascadeHqpSolver::report_level(const HqpProblem& problem, int k,
                                    HqpSolution& solution) {
  const HqpLevel& level = problem.levels[k];
  HqpLevelSolution& out = solution.levels[k];
  for (int i = 0; i < level.num_rows(); ++i) {
    const int g = level_offset_[k] + i;
    const double value = level.A.row(i).dot(x_);
    const double clamped = std::clamp(value, level.lower(i), level.upper(i));
    out.violation(i) = value - clamped;
    const double tolerance =
        settings_.active_tolerance * std::max(1.0, level.A.row(i).norm());
    if (row_kind_[g] == RowKind::equality) {
      out.active_set[i] = RowStatus::equality;
    } else if (value <= level.lower(i) + tolerance) {
      out.active_set[i] = RowStatus::active_lower;
    } else if (value >= level.upper(i) - tolerance) {
      out.active_set[i] = RowStatus::active_upper;
    } else {
      out.active_set[i] = RowStatus::inactive;
    }
  }
  out.violation_norm = out.violation.norm();
}

void CascadeHqpSolver::solve(const HqpProblem& problem, HqpSolution& solution) {
  if (reject_invalid(problem, solution)) return;
  prepare(problem, solution);
  solution.status = HqpStatus::optimal;
  const int num_levels = static_cast<int>(problem.levels.size());
  bool ok = true;
  for (int k = 0; k < num_levels && ok; ++k) {
    ok = solve_level(problem, k, solution);
    if (ok) fix_rows(problem, k);
  }
  if (ok && settings_.final_min_norm) {
    solve_level(problem, num_levels, solution);
  }
  solution.x = x_;
  for (int k = 0; k < num_levels; ++k) report_level(problem, k, solution);
  if (!settings_.auto_warm_start) reset();
}

}  // namespace foothold::hqp
