// Hierarchical QP by a cascade of dense QPs, the scheme of Kanoun, Lamiraux and Wieber,
// "Kinematic control of redundant manipulators: generalizing the task-priority framework to
// inequality tasks" (IEEE Transactions on Robotics 27(4), 2011), over the null space of the
// levels above:
//   1. rows classified (equality, inequality, free), the search space Z = I (prepare);
//   2. for each level k in priority order (solve_level):
//      a. a feasible level without damping: its equalities eliminated exactly by a pivoted
//         QR, then the smallest step keeping the higher inequality rows in their bounds
//         (solve_feasible_level); otherwise
//      b. min ||A_eq (x + Z z) - b||^2 + ||w||^2 over z and slacks w of its inequality rows,
//         subject to the higher levels' satisfied inequality rows (level_shape,
//         level_objective; least_squares_step when no inequality can bind, level_qp_rows and
//         solve_level_qp otherwise, with proximal passes against the regularisation's bias);
//      c. the rows the level's optimum pins (equalities, active inequalities with a nonzero
//         multiplier) fixed for the levels below, Z shrunk to their null space (fix_rows);
//   3. a last level: the minimum-norm x among the optima of all levels.
#include "foothold/hqp/cascade.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Householder>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "reflectors.hpp"
#include "row_structure.hpp"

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
  for (int k = 0; k < num_levels; ++k) {
    const int m = problem.levels[k].num_rows();
    level_offset_[k + 1] = level_offset_[k] + m;
    max_level_rows = std::max(max_level_rows, m);
  }
  // The rows' kinds, norms and bounds; the largest level's inequality count.
  int max_level_inequalities = 0;
  const int total_inequalities = classify_rows(problem, max_level_inequalities);
  global_of_qp_row_.assign(total_inequalities, -1);

  x_.setZero(n);
  Z_.resize(n, n);
  Z_.setZero();  // (vectorised, unlike setIdentity)
  Z_.diagonal().setOnes();
  z_is_identity_ = true;
  level_eliminated_ = false;
  projected_equalities_ = 0;
  x_is_min_norm_ = true;  // x = 0
  row_work_.resize(n);
  rank_ = n;
  size_buffers(n, max_level_rows, max_level_inequalities, total_inequalities);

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

int CascadeHqpSolver::classify_rows(const HqpProblem& problem, int& max_level_inequalities) {
  const int num_levels = static_cast<int>(problem.levels.size());
  const int total_rows = level_offset_[num_levels];
  row_kind_.assign(total_rows, RowKind::free);
  row_fixed_.assign(total_rows, 0);
  // Row norms ||a_i||, accumulated column by column (contiguous reads).
  row_norm_.resize(total_rows);
  row_value_.resize(total_rows);
  for (int k = 0; k < num_levels; ++k) {
    const HqpLevel& level = problem.levels[k];
    const int m = level.num_rows();
    auto norms = row_norm_.segment(level_offset_[k], m);
    norms.setZero();
    for (int c = 0; c < level.A.cols(); ++c) {
      norms.array() += level.A.col(c).array().square();
    }
    norms = norms.cwiseSqrt();
  }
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
  return total_inequalities;
}

void CascadeHqpSolver::size_buffers(int n, int max_level_rows, int max_level_inequalities,
                                    int total_inequalities) {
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
  eq_tau_.resize(std::max(max_level_rows, 1));
  qr_norm2_.resize(std::max(max_level_rows, 1));
  qr_exact2_.resize(std::max(max_level_rows, 1));
  eq_rhs_.resize(std::max(max_level_rows, 1));
  eq_perm_.assign(std::max(max_level_rows, 1), 0);
  x_backup_.resize(n);
  z_backup_.resize(n, n);
  gather_.resize(n, std::max({max_level_rows, total_inequalities, 1}));
  reflector_work_.resize(n);
  single_entry_column_.assign(std::max(max_level_rows, 1), -1);
  factor_work_.resize(n, n);
  pin_inverse_.resize(n, n);
  x_trial_.resize(n);
  level_pins_x_ = false;
  no_rows_.resize(0, 0);
  no_entries_.resize(0);

}

void CascadeHqpSolver::project_gathered(int m, int first) {
  const int r = rank_;
  auto W = fixed_columns_.block(0, first, r, m);
  if (z_is_identity_) {
    W = gather_.leftCols(m);
  } else {
    W.noalias() = Z_.leftCols(r).transpose() * gather_.leftCols(m);
  }
}

int CascadeHqpSolver::pivoted_qr(int m, double threshold) {
  const int r = rank_;
  auto W = fixed_columns_.topLeftCorner(r, m);
  int rank = 0;
  // Remaining squared column norms (detail::downdate_column_norms).
  auto partial2 = qr_norm2_.head(m);
  auto exact2 = qr_exact2_.head(m);
  for (int c = 0; c < m; ++c) partial2(c) = exact2(c) = W.col(c).squaredNorm();
  for (; rank < std::min(r, m); ++rank) {
    // Largest remaining column, compared squared (no root per column).
    int pivot = rank;
    double pivot_norm2 = -1.0;
    for (int c = rank; c < m; ++c) {
      if (partial2(c) > pivot_norm2) {
        pivot_norm2 = partial2(c);
        pivot = c;
      }
    }
    if (!(std::sqrt(pivot_norm2) > threshold)) break;
    if (pivot != rank) {
      W.col(rank).swap(W.col(pivot));
      std::swap(eq_rhs_(rank), eq_rhs_(pivot));
      std::swap(eq_perm_[rank], eq_perm_[pivot]);
      std::swap(partial2(rank), partial2(pivot));
      std::swap(exact2(rank), exact2(pivot));
    }
    detail::householder_step(W, rank, eq_tau_);
    detail::downdate_column_norms(W, rank, r, m, partial2, exact2);
  }
  return rank;
}

void CascadeHqpSolver::eliminate_columns(int rank) {
  const int r = rank_;
  if (rank == 0) return;
  if (rank == r) {  // no freedom left: the null space is empty
    rank_ = 0;
    z_is_identity_ = false;
    return;
  }
  detail::apply_reflectors_on_the_right(
      Z_.leftCols(r), fixed_columns_.topLeftCorner(r, rank), eq_tau_.head(rank),
      reflector_work_.data());  // (the first `rank` columns, dropped below, formed too)
  // Columns rank..r-1 move to the front (ascending copy is alias-safe).
  for (int c = 0; c < r - rank; ++c) Z_.col(c) = Z_.col(c + rank);
  rank_ = r - rank;
  z_is_identity_ = false;
}

CascadeHqpSolver::FastLevel CascadeHqpSolver::solve_feasible_level(
    const HqpProblem& problem, int k, HqpSolution& solution) {
  const int r = rank_;
  const int first_own_row = level_offset_[k];
  bool has_own_rows = false;
  for (int g = first_own_row; g < level_offset_[k + 1]; ++g) {
    has_own_rows = has_own_rows || row_kind_[g] != RowKind::free;
  }
  if (!has_own_rows) return FastLevel::rejected;  // nothing to decide
  // 1. The level's equality rows eliminated: pivoted QR of (A_eq Z)^T, c = R11^-T e_1.
  const int rank = factor_level_equalities(problem, k);
  if (rank < 0) return FastLevel::rejected;
  // Are there inequality rows for a QP after the elimination?
  bool has_rows = false;
  for (int g = 0; g < level_offset_[k + 1] && !has_rows; ++g) {
    has_rows = row_kind_[g] == RowKind::inequality && !row_fixed_[g];
  }
  if (has_rows) {
    x_backup_ = x_;
    z_backup_.leftCols(r) = Z_.leftCols(r);
  }
  const bool was_identity = z_is_identity_;
  // 2. The min-norm step Z Q [c; 0], then Z <- trailing columns of Z Q.
  if (rank > 0) {
    auto W = fixed_columns_.topLeftCorner(r, rank);
    auto step = step_.head(r);
    step.setZero();
    step.head(rank) = eq_rhs_.head(rank);
    for (int j = rank - 1; j >= 0; --j) {
      step.tail(r - j).applyHouseholderOnTheLeft(
          W.col(j).tail(r - j - 1), eq_tau_(j), row_work_.data());
    }
    if (z_is_identity_) {
      x_ += step;
    } else {
      x_.noalias() += Z_.leftCols(r) * step;
    }
    eliminate_columns(rank);
  }
  // 3. The correction may push higher rows out of their bounds: the smallest step in the
  //    remaining freedom brings them back if the level is feasible; else the state returns.
  if (has_rows) {
    // The QP below is min ||z||^2: when the step already keeps every
    // candidate row inside its bounds, z = 0 is its solution, and the
    // projection of the rows and the QP itself can be skipped.
    has_rows = !inequality_rows_hold(problem, level_offset_[k + 1], x_);
  }
  int num_rows = 0;
  if (has_rows && !restore_higher_rows(problem, k, solution, num_rows)) {
    x_ = x_backup_;
    Z_.leftCols(r) = z_backup_.leftCols(r);
    rank_ = r;
    z_is_identity_ = was_identity;
    return FastLevel::rejected;
  }
  // 4. The warm start; at a feasible level the objective and its gradient vanish: every
  //    multiplier of the level's problem is 0.
  std::vector<RowStatus>& next_warm = warm_[k];
  std::fill(next_warm.begin(), next_warm.end(), RowStatus::inactive);
  for (int row = 0; row < num_rows; ++row) {
    const int g = global_of_qp_row_[row];
    if (g < static_cast<int>(next_warm.size()))
      next_warm[g] = qp_.inequality_status(row);
  }
  Eigen::VectorXd& multipliers = solution.levels[k].multipliers;
  for (int g = 0; g < level_offset_[k + 1]; ++g) {
    const bool eliminated =
        g < first_own_row && row_kind_[g] != RowKind::free && row_fixed_[g];
    if (!eliminated) multipliers(g) = 0.0;
  }
  const HqpLevel& level = problem.levels[k];
  for (int i = 0; i < level.num_rows(); ++i) {
    const int g = first_own_row + i;
    if (row_kind_[g] == RowKind::equality)
      multipliers(g) = level.lower(i) - level.A.row(i).dot(x_);
  }
  level_eliminated_ = true;
  return FastLevel::accepted;
}

int CascadeHqpSolver::factor_level_equalities(const HqpProblem& problem, int k) {
  const HqpLevel& level = problem.levels[k];
  const int r = rank_;
  const int first_own_row = level_offset_[k];
  const double tol = settings_.violation_tolerance;
  // Equality rows: W = (A_eq Z)^T (r x m), e = b - A_eq x.
  int m = 0;
  for (int i = 0; i < level.num_rows(); ++i) {
    m += row_kind_[first_own_row + i] == RowKind::equality;
  }
  // More equality rows than freedom (a posture task): consistent only in
  // degenerate cases, leave it to the least-squares path.
  if (m > r) return -1;
  m = 0;
  double scale = 1.0;
  for (int i = 0; i < level.num_rows(); ++i) {
    if (row_kind_[first_own_row + i] != RowKind::equality) continue;
    gather_.col(m) = level.A.row(i).transpose();
    eq_rhs_(m) = level.lower(i) - gather_.col(m).dot(x_);
    eq_perm_[m] = i;
    scale = std::max(scale, gather_.col(m).norm());
    ++m;
  }
  // Pivoted Householder QR W P = Q [R; 0], stopped at the rank threshold.
  project_gathered(m, 0);
  auto W = fixed_columns_.topLeftCorner(r, m);
  const int rank = pivoted_qr(m, settings_.rank_tolerance * scale);
  // c = R11^-T e_1; the dependent rows must agree (else infeasible).
  auto c = eq_rhs_.head(rank);
  W.topLeftCorner(rank, rank)
      .transpose()
      .triangularView<Eigen::Lower>()
      .solveInPlace(c);
  for (int j = rank; j < m; ++j) {
    const int i = eq_perm_[j];
    const double value = W.col(j).head(rank).dot(c);
    if (std::abs(value - eq_rhs_(j)) >
        tol * std::max(1.0, row_norm_(first_own_row + i))) {
      return -1;
    }
  }
  return rank;
}

bool CascadeHqpSolver::outside_bounds(const HqpProblem& problem, int g) const {
  // Row g outside its (widened) bounds, at x_.
  int j = 0;
  while (level_offset_[j + 1] <= g) ++j;
  const HqpLevel& owner = problem.levels[j];
  const double value = owner.A.row(g - level_offset_[j]).dot(x_);
  const double clamped = std::clamp(value, lower_eff_(g), upper_eff_(g));
  return std::abs(value - clamped) > settings_.violation_tolerance * std::max(1.0, row_norm_(g));
}

bool CascadeHqpSolver::restore_higher_rows(const HqpProblem& problem, int k, HqpSolution& solution,
                                           int& num_rows) {
  // min 1/2 ||z||^2: the smallest step keeping every row in its bounds.
  const int rz = rank_;
  num_rows = 0;
  qp_.clear_warm_start();
  const std::vector<RowStatus>& warm = warm_[k];
  // Candidate rows a_i Z by one matrix product, then compacted.
  int candidates = 0;
  for (int g = 0; g < level_offset_[k + 1]; ++g) {
    if (row_kind_[g] != RowKind::inequality || row_fixed_[g]) continue;
    int j = 0;
    while (level_offset_[j + 1] <= g) ++j;
    gather_.col(candidates) =
        problem.levels[j].A.row(g - level_offset_[j]).transpose();
    global_of_qp_row_[candidates++] = g;
  }
  if (rz > 0) {
    C_in_.topLeftCorner(candidates, rz).noalias() =
        gather_.leftCols(candidates).transpose() * Z_.leftCols(rz);
  }
  for (int q = 0; q < candidates; ++q) {
    const int g = global_of_qp_row_[q];
    const double norm = gather_.col(q).norm();
    if (rz == 0 || C_in_.row(q).head(rz).norm() <=
                       settings_.rank_tolerance * std::max(1.0, norm)) {
      // Constant over the remaining freedom: it must already hold.
      if (outside_bounds(problem, g)) return false;
      continue;
    }
    if (q != num_rows) C_in_.row(num_rows).head(rz) = C_in_.row(q).head(rz);
    set_qp_row(num_rows++, g, gather_.col(q).dot(x_), warm);
  }
  if (num_rows == 0) return true;
  auto H = H_.topLeftCorner(rz, rz);
  H.setZero();
  H.diagonal().setOnes();
  g_.head(rz).setZero();
  const QpStatus status =
      qp_.solve(H, g_.head(rz), no_rows_, no_entries_,
                C_in_.topLeftCorner(num_rows, rz), lower_.head(num_rows),
                upper_.head(num_rows));
  solution.iterations += qp_.iterations();
  if (status != QpStatus::optimal) return false;
  x_.noalias() += Z_.leftCols(rz) * qp_.x();
  for (int row = 0; row < num_rows; ++row)
    if (outside_bounds(problem, global_of_qp_row_[row])) return false;
  return true;
}

void CascadeHqpSolver::set_qp_row(int row, int g, double value,
                                  const std::vector<RowStatus>& warm) {
  lower_(row) = lower_eff_(g) - value;
  upper_(row) = upper_eff_(g) - value;
  global_of_qp_row_[row] = g;
  if (g < static_cast<int>(warm.size())) qp_.set_warm_start(row, warm[g]);
}

bool CascadeHqpSolver::solve_level(const HqpProblem& problem, int k,
                                   HqpSolution& solution, bool recentre) {
  const int num_levels = static_cast<int>(problem.levels.size());
  // The minimum-norm step over levels 0..k-1: the final level, or the
  // re-centring before a damped level k.
  const bool final_level = k == num_levels || recentre;
  level_pins_x_ = false;
  const int r = rank_;
  const int first_own_row = level_offset_[k];
  Eigen::VectorXd* multipliers =
      final_level ? nullptr : &solution.levels[k].multipliers;
  // 1. A feasible level without damping: its equalities eliminated exactly, no slacks.
  if (!final_level && problem.levels[k].damping == 0.0 && r > 0) {
    const FastLevel fast = solve_feasible_level(problem, k, solution);
    if (fast == FastLevel::accepted) {
      // The exact min-norm step from the min-norm point of an affine set
      // (no unfixed inequality row above) lands on the min-norm point of
      // the new set (Pythagoras): the final level then has nothing to do.
      for (int g = 0; g < level_offset_[k] && x_is_min_norm_; ++g) {
        x_is_min_norm_ = row_kind_[g] != RowKind::inequality || row_fixed_[g];
      }
      return true;
    }
  }
  x_is_min_norm_ = false;

  // Multipliers of rows absent from the QP: eliminated rows are NaN (already
  // set), rows that cannot bind are 0.
  if (multipliers != nullptr)
    for (int g = 0; g < first_own_row; ++g)
      if (row_kind_[g] == RowKind::free || (row_kind_[g] == RowKind::inequality && !row_fixed_[g]))
        (*multipliers)(g) = 0.0;

  // 2. The level's rows in z: equalities projected, inequalities counted as slacks.
  const LevelShape shape = final_level ? LevelShape{} : level_shape(problem, k);
  const int num_qp_variables = r + shape.num_slacks;
  if (r == 0 || (!final_level && shape.num_equalities == 0 && shape.num_slacks == 0)) {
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
  // 3. The objective (H, g) and, without own inequalities, its regularised least-squares
  //    minimiser; when that keeps every higher inequality row inside its bounds, it is the
  //    QP's solution.
  const double regularization = level_objective(problem, k, final_level, shape, num_qp_variables);
  const int proximal_passes =
      !final_level && regularization > 0.0 ? settings_.proximal_iterations : 0;
  bool factorized = false;
  const bool solved = shape.num_slacks == 0 &&
                      least_squares_step(problem, k, regularization, proximal_passes, factorized);

  // 4. Otherwise a QP over the level's inequality rows (with their slacks) and the higher
  //    satisfied ones.
  // The re-centring QP keeps no warm start of its own.
  const std::vector<RowStatus>& warm = recentre ? no_warm_ : warm_[k];
  qp_.clear_warm_start();
  const int num_rows = solved ? 0 : level_qp_rows(problem, k, final_level, num_qp_variables, warm);
  auto step = step_.head(r);
  if (solved) {
    // step is the least-squares minimiser computed above.
  } else if (num_rows == 0) {
    // Every higher row is constant over the remaining freedom: the
    // least-squares minimiser above is the answer.
    if (!factorized) {
      solution.status = HqpStatus::numerical_failure;
      solution.message =
          level_label(problem, k) + ": singular normal equations";
      return false;
    }
  } else {
    if (!solve_level_qp(problem, k, num_qp_variables, num_rows, regularization, proximal_passes, solution))
      return false;
    step = qp_.x().head(r);
  }
  if (z_is_identity_) {
    x_ += step;
  } else {
    x_.noalias() += Z_.leftCols(r) * step;
  }

  // 5. The warm start of the next solve and the level's multipliers.
  store_level_result(problem, k, num_rows, recentre ? no_warm_ : warm_[k], multipliers);
  return true;
}

void CascadeHqpSolver::store_level_result(const HqpProblem& problem, int k, int num_rows,
                                          std::vector<RowStatus>& next_warm, Eigen::VectorXd* multipliers) {
  const int first_own_row = level_offset_[k];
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
}

CascadeHqpSolver::LevelShape CascadeHqpSolver::level_shape(const HqpProblem& problem, int k) {
  // Objective in z: equality rows in least squares (their residual at x and A_eq Z in AZ_),
  // inequality rows through slacks w (QP variables r .. r + num_slacks).
  const int r = rank_;
  const auto Z = Z_.leftCols(r);
  LevelShape shape;
  const HqpLevel& level = problem.levels[k];
  for (int i = 0; i < level.num_rows(); ++i) {
    const RowKind kind = row_kind_[level_offset_[k] + i];
    shape.num_equalities += kind == RowKind::equality;
    shape.num_slacks += kind == RowKind::inequality;
  }
  const int num_equalities_counted = shape.num_equalities;
  shape.only_equalities = num_equalities_counted > 0 && num_equalities_counted == level.num_rows();
  if (shape.only_equalities) {   // then A_eq is the level's A itself
    residual_.head(shape.num_equalities).noalias() = level.A * x_;
    residual_.head(shape.num_equalities) -= level.lower;
  } else {
    shape.num_equalities = 0;
    for (int i = 0; i < level.num_rows(); ++i) {
      if (row_kind_[level_offset_[k] + i] != RowKind::equality) continue;
      gather_.col(shape.num_equalities) = level.A.row(i).transpose();
      residual_(shape.num_equalities) =
          gather_.col(shape.num_equalities).dot(x_) - level.lower(i);
      ++shape.num_equalities;
    }
  }
  const int num_equalities = shape.num_equalities;
  if (num_equalities > 0 && r > 0) {  // A_eq Z by one matrix product
    auto AZ = AZ_.topLeftCorner(num_equalities, r);
    if (shape.only_equalities) {
      if (z_is_identity_) {
        AZ = level.A;
      } else if (detail::single_entry_rows(level.A, single_entry_column_)) {
        // Selection-like rows (posture, joint-space tasks).
        detail::gather_single_entry_rows(level.A, single_entry_column_, Z, AZ);
      } else {
        AZ.noalias() = level.A * Z;
      }
    } else if (z_is_identity_) {
      AZ = gather_.leftCols(num_equalities).transpose();
    } else {
      AZ.noalias() = gather_.leftCols(num_equalities).transpose() * Z;
    }
    projected_equalities_ = num_equalities;  // reused by fix_rows
  }
  return shape;
}

double CascadeHqpSolver::level_objective(const HqpProblem& problem, int k, bool final_level,
                                         const LevelShape& shape, int num_qp_variables) {
  const int r = rank_;
  const auto Z = Z_.leftCols(r);
  auto H = H_.topLeftCorner(num_qp_variables, num_qp_variables);
  H.setZero();
  g_.head(num_qp_variables).setZero();
  double regularization = 0.0;
  if (final_level) {
    // min 1/2 ||x + Z z||^2, Z orthonormal.
    H.topLeftCorner(r, r).diagonal().setOnes();  // H is zero already
    g_base_.head(r).noalias() = Z.transpose() * x_;
  } else {
    const int num_equalities = shape.num_equalities;
    const auto AZ = AZ_.topLeftCorner(num_equalities, r);
    H.topLeftCorner(r, r).noalias() = AZ.transpose() * AZ;
    level_pins_x_ =
        equalities_pin_x(problem, k, num_equalities, H.topLeftCorner(r, r));
    // At least 1e-12 of the largest curvature, so that badly scaled rows do
    // not make the Hessian numerically singular.
    regularization = std::max(
        settings_.regularization,
        1e-12 * (r > 0 ? H.topLeftCorner(r, r).diagonal().maxCoeff() : 0.0));
    H.topLeftCorner(r, r).diagonal().array() +=
        regularization + problem.levels[k].damping;
    H.bottomRightCorner(shape.num_slacks, shape.num_slacks).diagonal().setOnes();
    g_base_.head(r).noalias() = AZ.transpose() * residual_.head(num_equalities);
  }
  g_.head(r) = g_base_.head(r);
  return regularization;
}

bool CascadeHqpSolver::least_squares_step(const HqpProblem& problem, int k, double regularization,
                                          int proximal_passes, bool& factorized) {
  // Proximal re-solves, min f + eps/2 ||z - z_prev||^2, remove the bias of
  // the regularisation toward z = 0 along directions f does not fix.
  // Without own inequality rows the level is a regularised least-squares
  // problem: one Cholesky factor gives its minimiser for every proximal
  // pass. When every pass keeps each higher inequality row inside its
  // bounds, it is also the QP's solution (the QP is strictly convex: its
  // unique optimum is the unconstrained one when that one is feasible), and
  // the rows are never projected: the usual case on the walking stack,
  // whose contact and joint-limit rows seldom bind at the lower levels.
  const int r = rank_;
  auto step = step_.head(r);
  auto L = factor_work_.topLeftCorner(r, r);
  L = H_.topLeftCorner(r, r);
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> cholesky(L);
  factorized = cholesky.info() == Eigen::Success;
  if (!factorized) return false;
  step = -g_.head(r);
  cholesky.solveInPlace(step);
  bool solved = higher_rows_hold(problem, k, step);
  for (int pass = 0; pass < proximal_passes; ++pass) {
    step = regularization * step - g_base_.head(r);
    cholesky.solveInPlace(step);
    solved = solved && higher_rows_hold(problem, k, step);
  }
  return solved;
}

int CascadeHqpSolver::level_qp_rows(const HqpProblem& problem, int k, bool final_level,
                                    int num_qp_variables, const std::vector<RowStatus>& warm) {
  // Inequality rows: own rows with their slack, then the satisfied rows of higher levels
  // (all levels for the final one), projected row by row: one matrix product for all of them
  // was 4 % cheaper on the walking stack but its round-off turned one more problem of the
  // badly scaled agreement test into a disagreement.
  const int r = rank_;
  int num_rows = 0;
  // Appends a row, unless it is (nearly) constant over the remaining
  // freedom and without slack: such a row cannot bind.
  auto add_row = [&](int g, const HqpLevel& level, int i, int slack) {
    C_in_.row(num_rows).head(num_qp_variables).setZero();
    project_row(level.A.row(i), C_in_.row(num_rows).head(r));
    if (slack < 0 &&
        C_in_.row(num_rows).head(r).norm() <=
            settings_.rank_tolerance * std::max(1.0, row_norm_(g))) {
      return;
    }
    if (slack >= 0) C_in_(num_rows, r + slack) = -1.0;
    set_qp_row(num_rows++, g, level.A.row(i).dot(x_), warm);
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
  return num_rows;
}

bool CascadeHqpSolver::solve_level_qp(const HqpProblem& problem, int k, int num_qp_variables, int num_rows,
                                      double regularization, int proximal_passes, HqpSolution& solution) {
  const int r = rank_;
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
  auto H = H_.topLeftCorner(num_qp_variables, num_qp_variables);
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
  return true;
}

bool CascadeHqpSolver::inequality_rows_hold(const HqpProblem& problem, int end,
                                            const Eigen::VectorXd& point) const {
  for (int j = 0; level_offset_[j] < end; ++j) {
    const HqpLevel& level = problem.levels[j];
    for (int i = 0; i < level.num_rows() && level_offset_[j] + i < end; ++i) {
      const int g = level_offset_[j] + i;
      if (row_kind_[g] != RowKind::inequality || row_fixed_[g]) continue;
      const double value = level.A.row(i).dot(point);
      if (!(value >= lower_eff_(g) && value <= upper_eff_(g))) return false;
    }
  }
  return true;
}

bool CascadeHqpSolver::higher_rows_hold(const HqpProblem& problem, int k,
                                        const Eigen::Ref<const Eigen::VectorXd>& step) {
  if (z_is_identity_) {
    x_trial_ = x_ + step;
  } else {
    x_trial_.noalias() = x_ + Z_.leftCols(rank_) * step;
  }
  return inequality_rows_hold(problem, level_offset_[k], x_trial_);
}

bool CascadeHqpSolver::equalities_pin_x(
    const HqpProblem& problem, int k, int num_equalities,
    const Eigen::Ref<const Eigen::MatrixXd>& normal) {
  const int r = rank_;
  if (r == 0 || num_equalities < r) return false;
  // sigma_min(AZ)^2 = lambda_min(L L^T) >= 1 / trace((L L^T)^-1)
  // = 1 / ||L^-1||_F^2: a lower bound from an r x r Cholesky factor, far
  // cheaper than the pivoted QR of the r x m block W it replaces.
  auto L = factor_work_.topLeftCorner(r, r);
  L = normal;
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> cholesky(L);
  if (cholesky.info() != Eigen::Success) return false;
  auto inverse = pin_inverse_.topLeftCorner(r, r);
  inverse.setIdentity();
  L.triangularView<Eigen::Lower>().solveInPlace(inverse);
  const double sigma_min2 = 1.0 / inverse.squaredNorm();
  // Round-off: forming and factoring (A Z)^T A Z errs by ~r eps ||.||, so a
  // rank-deficient A Z can leave a tiny positive bound. Far above that,
  // at 1e-8 of the trace (the largest eigenvalue at most), the bound is
  // the matrix's and not round-off's.
  if (!(sigma_min2 > 1e-8 * normal.trace())) return false;
  // fix_rows stops its QR at a remaining column norm <= threshold; it
  // cannot stop before rank r while sigma_min > sqrt(m) threshold. The scale
  // here bounds the one fix_rows uses (over a superset of its rows); the
  // factor 10 is a margin.
  double scale = 1.0;
  for (int g = level_offset_[k]; g < level_offset_[k + 1]; ++g) {
    if (row_kind_[g] != RowKind::free) scale = std::max(scale, row_norm_(g));
  }
  const double threshold = settings_.rank_tolerance * scale;
  const double m = problem.levels[k].num_rows();
  return sigma_min2 > 100.0 * m * threshold * threshold;
}

void CascadeHqpSolver::level_values(const HqpProblem& problem, int k) {
  const HqpLevel& level = problem.levels[k];
  if (level.num_rows() > 0) {
    row_value_.segment(level_offset_[k], level.num_rows()).noalias() =
        level.A * x_;
  }
}

void CascadeHqpSolver::fix_rows(const HqpProblem& problem, int k) {
  const HqpLevel& level = problem.levels[k];
  const int r = rank_;
  level_values(problem, k);
  int num_reused = 0, num_gathered = 0;
  double scale = 1.0;
  for (int i = 0; i < level.num_rows(); ++i) {
    const int g = level_offset_[k] + i;
    if (row_kind_[g] == RowKind::free) continue;
    const double value = row_value_(g);
    const double row_norm = row_norm_(g);
    bool fix = row_kind_[g] == RowKind::equality;
    if (!fix) {
      const double violation =
          value - std::clamp(value, level.lower(i), level.upper(i));
      fix = std::abs(violation) >
            settings_.violation_tolerance * std::max(1.0, row_norm);
    }
    if (fix) {
      row_fixed_[g] = 1;
      scale = std::max(scale, row_norm);
      // Equality rows already eliminated by solve_feasible_level.
      const bool eliminated =
          level_eliminated_ && row_kind_[g] == RowKind::equality;
      if (r > 0 && !eliminated) {
        if (projected_equalities_ > 0 && row_kind_[g] == RowKind::equality) {
          // Projected by the level's least-squares objective (same Z).
          fixed_columns_.col(num_reused).head(r) =
              AZ_.row(num_reused).head(r).transpose();
          ++num_reused;
        } else {
          gather_.col(num_gathered++) = level.A.row(i).transpose();
        }
      }
    } else {
      lower_eff_(g) = std::min(lower_eff_(g), value);
      upper_eff_(g) = std::max(upper_eff_(g), value);
    }
  }
  level_eliminated_ = false;
  projected_equalities_ = 0;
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
  const int num_fixed = num_reused + num_gathered;
  if (num_fixed == 0 || r == 0) return;
  if (level_pins_x_) {
    // The level's equality rows alone have rank r (equalities_pin_x): the
    // QR below would find that rank and leave an empty null space.
    level_pins_x_ = false;
    rank_ = 0;
    z_is_identity_ = false;
    return;
  }

  // Null space of B = A_fixed Z: Householder QR with column pivoting of
  // W = B^T (r x num_fixed), stopped when the largest remaining column is
  // below the rank threshold (redundant rows). With W P = Q R, the last
  // r - rank columns of Z Q span the new null space.
  project_gathered(num_gathered, num_reused);
  eliminate_columns(pivoted_qr(num_fixed, settings_.rank_tolerance * scale));
}

void CascadeHqpSolver::report_level(const HqpProblem& problem, int k,
                                    HqpSolution& solution) {
  const HqpLevel& level = problem.levels[k];
  HqpLevelSolution& out = solution.levels[k];
  level_values(problem, k);
  for (int i = 0; i < level.num_rows(); ++i) {
    const int g = level_offset_[k] + i;
    const double value = row_value_(g);
    const double clamped = std::clamp(value, level.lower(i), level.upper(i));
    out.violation(i) = value - clamped;
    const double tolerance =
        settings_.active_tolerance * std::max(1.0, row_norm_(g));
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
    // A damped level's reference is the minimum-norm solution of the
    // higher levels (as in HcodSolver).
    if (k > 0 && problem.levels[k].damping > 0.0) {
      ok = solve_level(problem, k, solution, /*recentre=*/true);
    }
    if (ok) ok = solve_level(problem, k, solution);
    if (ok) fix_rows(problem, k);
  }
  if (ok && settings_.final_min_norm && !x_is_min_norm_) {
    solve_level(problem, num_levels, solution);
  }
  solution.x = x_;
  for (int k = 0; k < num_levels; ++k) report_level(problem, k, solution);
  if (!settings_.auto_warm_start) reset();
}

}  // namespace foothold::hqp
