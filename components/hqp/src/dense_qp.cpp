// Dense strictly convex QP, the dual active-set method of Goldfarb and Idnani, "A
// numerically stable dual method for solving strictly convex quadratic programs"
// (Mathematical Programming 27, 1983), with two-sided inequality rows:
//   1. equality rows eliminated (eliminate_equalities: pivoted QR of C_eq^T, a particular
//      solution x_p and the null-space basis Z), the problem reduced to y in x = x_p + Z y
//      (reduce_problem);
//   2. the reduced Hessian's Cholesky factor, J = L^-T (factorize_hessian); the start is the
//      unconstrained minimum, the warm start's rows entering first (activate_warm_start);
//   3. the most violated inactive half-constraint enters (most_violated_half); primal and dual
//      step directions from J and the active set's QR (R); a partial step drops the active
//      row whose multiplier would turn negative, a full step makes the entering row active
//      (enter_half: updates of J and R, add_to_factorization / remove_from_factorization);
//   4. until no row is violated (optimal), or the iteration limit, or an entering row that
//      cannot be satisfied (infeasible).
#include "foothold/hqp/dense_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foothold::hqp {

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// half_active_ value of a row skipped as round-off (see solve()).
constexpr char kSkipped = 2;
}  // namespace

DenseQpSolver::DenseQpSolver(int max_variables, int max_equalities,
                             int max_inequalities) {
  resize(max_variables, max_equalities, max_inequalities);
}

void DenseQpSolver::resize(int max_variables, int max_equalities,
                           int max_inequalities) {
  max_n_ = std::max(max_variables, 0);
  max_eq_ = std::max(max_equalities, 0);
  max_in_ = std::max(max_inequalities, 0);
  eq_qr_.setZero(max_n_, max_eq_);
  eq_reflectors_.setZero(max_n_, max_eq_);
  z_eq_.setZero(max_n_, max_n_);
  hz_.setZero(max_n_, max_n_);
  reduced_hessian_.setZero(max_n_, max_n_);
  eq_beta_.setZero(max_eq_);
  x_particular_.setZero(max_n_);
  hx_particular_.setZero(max_n_);
  hessian_.setZero(max_n_, max_n_);
  g_full_.setZero(max_n_);
  eq_permutation_.assign(max_eq_, 0);
  full_normals_.setZero(max_n_, max_in_);
  normals_.setZero(max_n_, max_in_);
  row_norms_.setZero(max_in_);
  lower_.setZero(max_in_);
  upper_.setZero(max_in_);
  g_.setZero(max_n_);
  chol_.setZero(max_n_, max_n_);
  J_.setZero(max_n_, max_n_);
  R_.setZero(max_n_, max_n_);
  normal_.setZero(max_n_);
  reflector_.setZero(max_n_);
  d_.setZero(max_n_);
  step_primal_.setZero(max_n_);
  step_dual_.setZero(max_n_);
  work_.setZero(std::max(max_n_, max_in_));
  active_.assign(max_n_, -1);
  num_active_ = 0;
  active_mult_.setZero(max_n_);
  half_active_.assign(2 * max_in_, 0);
  warm_start_.assign(max_in_, RowStatus::inactive);
  row_status_.assign(max_in_, RowStatus::inactive);
  y_.setZero(max_n_);
  x_.setZero(max_n_);
  y_eq_.setZero(max_eq_);
  y_in_.setZero(max_in_);
  n_ = n_eq_ = n_in_ = n_reduced_ = 0;
}

void DenseQpSolver::set_warm_start(int row, RowStatus status) {
  if (row >= 0 && row < max_in_) warm_start_[row] = status;
}

void DenseQpSolver::clear_warm_start() {
  std::fill(warm_start_.begin(), warm_start_.end(), RowStatus::inactive);
}

void DenseQpSolver::warm_start_from_last_solution() {
  std::copy(row_status_.begin(), row_status_.end(), warm_start_.begin());
}

void DenseQpSolver::load_normal(int half) {
  const int row = row_of_half(half);
  const int n = n_reduced_;
  if (is_upper_half(half)) {
    normal_.head(n) = -normals_.col(row).head(n);
    normal_bound_ = -upper_(row);
  } else {
    normal_.head(n) = normals_.col(row).head(n);
    normal_bound_ = lower_(row);
  }
}

double DenseQpSolver::half_slack(int half) const {
  const int row = row_of_half(half);
  const double value =
      normals_.col(row).head(n_reduced_).dot(y_.head(n_reduced_));
  return is_upper_half(half) ? upper_(row) - value : value - lower_(row);
}

void DenseQpSolver::apply_equality_q(Eigen::Ref<Eigen::VectorXd> y,
                                     bool transpose) const {
  // Q = H_0 H_1 ... H_{rank-1}, H_k = I - beta_k v_k v_k^T on rows k..n-1.
  const int n = n_;
  for (int step = 0; step < eq_rank_; ++step) {
    const int k = transpose ? step : eq_rank_ - 1 - step;
    const auto v = eq_reflectors_.col(k).segment(k, n - k);
    y.segment(k, n - k) -= (eq_beta_(k) * v.dot(y.segment(k, n - k))) * v;
  }
}

bool DenseQpSolver::eliminate_equalities(
    const Eigen::Ref<const Eigen::MatrixXd>& H,
    const Eigen::Ref<const Eigen::MatrixXd>& C_eq,
    const Eigen::Ref<const Eigen::VectorXd>& d_eq) {
  const int n = n_;
  const int m = n_eq_;
  auto E = eq_qr_.topLeftCorner(n, m);
  E = C_eq.transpose();
  double scale = 0.0;
  for (int i = 0; i < m; ++i) {
    eq_permutation_[i] = i;
    scale = std::max(scale, E.col(i).norm());
  }
  const double threshold =
      settings_.equality_rank_tolerance * std::max(scale, 1e-300);
  eq_rank_ = 0;
  for (int k = 0; k < std::min(n, m); ++k) {
    int pivot = k;
    double pivot_norm = -1.0;
    for (int c = k; c < m; ++c) {
      const double norm = E.col(c).segment(k, n - k).norm();
      if (norm > pivot_norm) {
        pivot_norm = norm;
        pivot = c;
      }
    }
    if (pivot_norm <= threshold) break;
    E.col(k).swap(E.col(pivot));
    std::swap(eq_permutation_[k], eq_permutation_[pivot]);
    auto v = eq_reflectors_.col(k).segment(k, n - k);
    v = E.col(k).segment(k, n - k);
    const double alpha = v(0) > 0.0 ? -pivot_norm : pivot_norm;
    eq_beta_(k) = 1.0 / (pivot_norm * (pivot_norm + std::abs(v(0))));
    v(0) -= alpha;
    E(k, k) = alpha;
    const int rest = m - k - 1;
    if (rest > 0) {
      auto block = E.block(k, k + 1, n - k, rest);
      work_.head(rest).noalias() = block.transpose() * v;
      block.noalias() -= (eq_beta_(k) * v) * work_.head(rest).transpose();
    }
    ++eq_rank_;
  }
  const int rank = eq_rank_;
  // C_eq x = d  <=>  R^T (Q^T x) = P^T d: the first `rank` rows give the
  // particular solution, the others must agree (redundant rows).
  auto c = x_particular_.head(n);
  c.setZero();
  for (int i = 0; i < rank; ++i) c(i) = d_eq(eq_permutation_[i]);
  E.topLeftCorner(rank, rank)
      .transpose()
      .triangularView<Eigen::Lower>()
      .solveInPlace(c.head(rank));
  for (int i = rank; i < m; ++i) {
    const int row = eq_permutation_[i];
    const double residual = E.col(i).head(rank).dot(c.head(rank)) - d_eq(row);
    const double row_norm = std::max(C_eq.row(row).norm(), 1e-300);
    if (std::abs(residual) / row_norm >
        100.0 * settings_.feasibility_tolerance * (1.0 + std::abs(d_eq(row)))) {
      return false;
    }
  }
  apply_equality_q(c, /*transpose=*/false);
  // Z_eq = Q [0; I], the reflectors applied to the whole block at once
  // (matrix-vector products rather than one column at a time).
  n_reduced_ = n - rank;
  const int nr = n_reduced_;
  auto Z = z_eq_.topLeftCorner(n, nr);
  Z.setZero();
  for (int j = 0; j < nr; ++j) Z(rank + j, j) = 1.0;
  for (int k = rank - 1; k >= 0 && nr > 0; --k) {
    const auto v = eq_reflectors_.col(k).segment(k, n - k);
    auto block = Z.middleRows(k, n - k);
    work_.head(nr).noalias() = block.transpose() * v;
    block.noalias() -= (eq_beta_(k) * v) * work_.head(nr).transpose();
  }
  hz_.topLeftCorner(n, n_reduced_).noalias() =
      H.selfadjointView<Eigen::Lower>() * Z;
  reduced_hessian_.topLeftCorner(n_reduced_, n_reduced_).noalias() =
      Z.transpose() * hz_.topLeftCorner(n, n_reduced_);
  return true;
}

bool DenseQpSolver::factorize_hessian(
    const Eigen::Ref<const Eigen::MatrixXd>& H) {
  const int n = n_reduced_;
  auto L = chol_.topLeftCorner(n, n);
  L = H;
  double max_diagonal = 0.0;
  for (int j = 0; j < n; ++j) {
    L(j, j) += settings_.hessian_regularization;
    max_diagonal = std::max(max_diagonal, std::abs(L(j, j)));
  }
  // Trailing rows without off-diagonal entries (the identity block of
  // slack variables, or a diagonal H) decouple: only the leading
  // `lead` x `lead` block needs a Cholesky factor and a triangular inverse.
  int lead = n;
  while (lead > 0 &&
         (lead == 1 || L.row(lead - 1).head(lead - 1).cwiseAbs().maxCoeff() ==
                           0.0)) {
    --lead;
  }
  // Left-looking column Cholesky; a pivot this small relative to the
  // largest diagonal entry means H is singular to working precision.
  const double min_pivot = 1e-13 * std::max(max_diagonal, 1e-300);
  for (int j = 0; j < n; ++j) {
    const int end = j < lead ? lead : j + 1;
    if (j > 0 && j < lead) {
      L.col(j).segment(j, end - j).noalias() -=
          L.block(j, 0, end - j, j) * L.row(j).head(j).transpose();
    }
    const double pivot = L(j, j);
    if (!(pivot > min_pivot)) return false;
    L(j, j) = std::sqrt(pivot);
    L.col(j).segment(j + 1, end - j - 1) /= L(j, j);
  }
  // J = L^-T. Eigen's blocked triangular solve keeps its workspace on the
  // stack for n up to ~120 (EIGEN_STACK_ALLOCATION_LIMIT), so no heap use.
  auto J = J_.topLeftCorner(n, n);
  J.setZero();
  J.topLeftCorner(lead, lead).setIdentity();
  L.topLeftCorner(lead, lead)
      .transpose()
      .triangularView<Eigen::Upper>()
      .solveInPlace(J.topLeftCorner(lead, lead));
  for (int j = lead; j < n; ++j) J(j, j) = 1.0 / L(j, j);
  return true;
}

bool DenseQpSolver::add_to_factorization(bool d_is_current) {
  const int n = n_reduced_;
  const int q = num_active_;
  if (q >= n) return false;
  auto J = J_.topLeftCorner(n, n);
  if (!d_is_current) d_.head(n).noalias() = J.transpose() * normal_.head(n);
  if (d_.segment(q, n - q).norm() <=
      settings_.dependence_tolerance * d_.head(n).norm()) {
    return false;
  }
  // One Householder reflector P folds d(q..n-1) onto d(q); J2 <- J2 P keeps
  // d = J^T normal true and leaves J1 (hence R) untouched.
  const int tail = n - q;
  auto v = reflector_.head(tail);
  v = d_.segment(q, tail);
  const double sigma = v.norm();
  const double alpha = v(0) > 0.0 ? -sigma : sigma;
  v(0) -= alpha;
  const double beta = 1.0 / (sigma * (sigma + std::abs(d_(q))));
  auto J2 = J.rightCols(tail);
  work_.head(n).noalias() = J2 * v;
  J2.noalias() -= (beta * work_.head(n)) * v.transpose();
  d_(q) = alpha;
  R_.col(q).head(q + 1) = d_.head(q + 1);
  return true;
}

void DenseQpSolver::remove_from_factorization(int position) {
  const int n = n_reduced_;
  const int q = num_active_;
  half_active_[active_[position]] = 0;
  // Skipped rows may be relevant again once the active set shrinks.
  std::replace(half_active_.begin(), half_active_.end(), kSkipped, char{0});
  for (int k = position + 1; k < q; ++k) {
    R_.col(k - 1).head(k + 1) = R_.col(k).head(k + 1);
    active_[k - 1] = active_[k];
    active_mult_(k - 1) = active_mult_(k);
  }
  // R is now upper Hessenberg from column `position`; restore it.
  auto J = J_.topLeftCorner(n, n);
  for (int k = position; k < q - 1; ++k) {
    const double a = R_(k, k);
    const double b = R_(k + 1, k);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);  // |a|,|b| << 1e150
    const double c = a / h;
    const double s = b / h;
    R_(k, k) = h;
    R_(k + 1, k) = 0.0;
    for (int col = k + 1; col < q - 1; ++col) {
      const double top = R_(k, col);
      const double bottom = R_(k + 1, col);
      R_(k, col) = c * top + s * bottom;
      R_(k + 1, col) = c * bottom - s * top;
    }
    work_.head(n) = J.col(k);
    J.col(k) = c * J.col(k) + s * J.col(k + 1);
    J.col(k + 1) = c * J.col(k + 1) - s * work_.head(n);
  }
  --num_active_;
}

void DenseQpSolver::solve_on_active_set() {
  // With N^T J1 = R^T, N^T J2 = 0 and J^T H J = I, the equality-constrained
  // optimum is x = J1 R^-T b - J2 J2^T g, multipliers R^-1 (R^-T b + J1^T g).
  const int n = n_reduced_;
  const int q = num_active_;
  for (int k = 0; k < q; ++k) {
    load_normal(active_[k]);
    work_(k) = normal_bound_;
  }
  const auto R = R_.topLeftCorner(q, q);
  R.transpose().triangularView<Eigen::Lower>().solveInPlace(work_.head(q));
  const auto J = J_.topLeftCorner(n, n);
  d_.head(n).noalias() = J.transpose() * g_.head(n);
  y_.head(n).noalias() = J.leftCols(q) * work_.head(q);
  y_.head(n).noalias() -= J.rightCols(n - q) * d_.segment(q, n - q);
  active_mult_.head(q) = work_.head(q) + d_.head(q);
  R.triangularView<Eigen::Upper>().solveInPlace(active_mult_.head(q));
}

void DenseQpSolver::restore_dual_feasibility() {
  // Solve on the active set from scratch, then shed inequalities with
  // negative multipliers, most negative first. Round-off level negatives
  // (degenerate rows) are kept.
  solve_on_active_set();
  for (;;) {
    const double largest =
        num_active_ > 0 ? active_mult_.head(num_active_).cwiseAbs().maxCoeff()
                        : 0.0;
    int worst = -1;
    double worst_mult = -1e-12 * (1.0 + largest);
    for (int k = 0; k < num_active_; ++k) {
      if (active_mult_(k) < worst_mult) {
        worst_mult = active_mult_(k);
        worst = k;
      }
    }
    if (worst < 0) return;
    remove_from_factorization(worst);
    ++iterations_;
    solve_on_active_set();
  }
}

QpStatus DenseQpSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& H,
                              const Eigen::Ref<const Eigen::VectorXd>& g,
                              const Eigen::Ref<const Eigen::MatrixXd>& C_eq,
                              const Eigen::Ref<const Eigen::VectorXd>& d_eq,
                              const Eigen::Ref<const Eigen::MatrixXd>& C_in,
                              const Eigen::Ref<const Eigen::VectorXd>& lower,
                              const Eigen::Ref<const Eigen::VectorXd>& upper) {
  const int n = static_cast<int>(H.rows());
  const int n_eq = static_cast<int>(C_eq.rows());
  const int n_in = static_cast<int>(C_in.rows());
  iterations_ = 0;
  num_active_ = 0;
  const bool sizes_ok =
      H.cols() == n && g.size() == n && (n_eq == 0 || C_eq.cols() == n) &&
      d_eq.size() == n_eq && (n_in == 0 || C_in.cols() == n) &&
      lower.size() == n_in && upper.size() == n_in;
  if (!sizes_ok) {
    n_ = n_eq_ = n_in_ = n_reduced_ = 0;
    finish(QpStatus::invalid_input);
    return status_;
  }
  if (n > max_n_ || n_eq > max_eq_ || n_in > max_in_) {
    resize(std::max(n, max_n_), std::max(n_eq, max_eq_),
           std::max(n_in, max_in_));
  }
  n_ = n;
  n_eq_ = n_eq;
  n_in_ = n_in;
  hessian_.topLeftCorner(n, n) = H;
  g_full_.head(n) = g;
  if (n_in > 0) full_normals_.topLeftCorner(n, n_in) = C_in.transpose();
  for (int row = 0; row < n_in; ++row) {
    row_norms_(row) = std::max(full_normals_.col(row).head(n).norm(), 1e-300);
  }
  std::fill(half_active_.begin(), half_active_.end(), 0);

  // The reduced problem in y (reduce_problem), or the problem itself without equalities.
  const Eigen::MatrixXd* hessian = nullptr;
  if (n_eq > 0) {
    eq_rank_ = 0;
    if (!eliminate_equalities(H, C_eq, d_eq)) {
      n_reduced_ = eq_rank_ = 0;
      x_particular_.head(n).setZero();
      finish(QpStatus::infeasible);
      return status_;
    }
    reduce_problem(H, g, lower, upper);
    hessian = &reduced_hessian_;
  } else {
    eq_rank_ = 0;
    n_reduced_ = n;
    x_particular_.head(n).setZero();
    g_.head(n) = g;
    if (n_in > 0)
      normals_.topLeftCorner(n, n_in) = full_normals_.topLeftCorner(n, n_in);
    lower_.head(n_in) = lower;
    upper_.head(n_in) = upper;
  }
  const int nr = n_reduced_;
  const bool factorized =
      hessian != nullptr ? factorize_hessian(hessian->topLeftCorner(nr, nr))
                         : factorize_hessian(H);
  if (!factorized) {
    y_.head(nr).setZero();
    finish(QpStatus::invalid_input);
    return status_;
  }

  activate_warm_start();
  restore_dual_feasibility();
  return run_active_set();
}

void DenseQpSolver::activate_warm_start() {
  // The rows the previous solve held at a bound enter first.
  for (int row = 0; row < n_in_; ++row) {
    const RowStatus guess = warm_start_[row];
    const bool upper_side = guess == RowStatus::active_upper;
    if (guess != RowStatus::active_lower && !upper_side) continue;
    if (!std::isfinite(upper_side ? upper_(row) : lower_(row))) continue;
    const int half = 2 * row + (upper_side ? 1 : 0);
    load_normal(half);
    if (add_to_factorization()) {
      active_[num_active_++] = half;
      half_active_[half] = 1;
    }
  }
}

void DenseQpSolver::reduce_problem(const Eigen::Ref<const Eigen::MatrixXd>& H,
                                   const Eigen::Ref<const Eigen::VectorXd>& g,
                                   const Eigen::Ref<const Eigen::VectorXd>& lower,
                                   const Eigen::Ref<const Eigen::VectorXd>& upper) {
  // In the null space Z of the equalities, about the particular solution x_p:
  // min 1/2 y^T (Z^T H Z) y + (Z^T (H x_p + g))^T y, lower - C_in x_p <= C_in Z y <= upper - C_in x_p.
  const int n = n_, n_in = n_in_;
  const int nr = n_reduced_;
  const auto Z = z_eq_.topLeftCorner(n, nr);
  hx_particular_.head(n).noalias() =
      H.selfadjointView<Eigen::Lower>() * x_particular_.head(n);
  work_.head(n) = hx_particular_.head(n) + g;
  g_.head(nr).noalias() = Z.transpose() * work_.head(n);
  if (n_in > 0) {
    normals_.topLeftCorner(nr, n_in).noalias() =
        Z.transpose() * full_normals_.topLeftCorner(n, n_in);
    work_.head(n_in).noalias() =
        full_normals_.topLeftCorner(n, n_in).transpose() *
        x_particular_.head(n);
    lower_.head(n_in) = lower - work_.head(n_in);
    upper_.head(n_in) = upper - work_.head(n_in);
  }
}

QpStatus DenseQpSolver::resolve(const Eigen::Ref<const Eigen::VectorXd>& g) {
  if (status_ != QpStatus::optimal || g.size() != n_) {
    status_ = QpStatus::invalid_input;
    return status_;
  }
  // Same Hessian and active set: J and R stay valid, only the iterate and
  // multipliers move; the active-set loop repairs any change.
  const int n = n_;
  const int nr = n_reduced_;
  iterations_ = 0;
  g_full_.head(n) = g;
  if (n_eq_ > 0) {
    work_.head(n) = hx_particular_.head(n) + g;
    g_.head(nr).noalias() =
        z_eq_.topLeftCorner(n, nr).transpose() * work_.head(n);
  } else {
    g_.head(n) = g;
  }
  std::replace(half_active_.begin(), half_active_.end(), kSkipped, char{0});
  restore_dual_feasibility();
  return run_active_set();
}

QpStatus DenseQpSolver::run_active_set() {
  // Goldfarb-Idnani: the most violated constraint enters; dual steps drop active ones whose
  // multipliers would turn negative, until it is satisfied (or found dependent).
  for (;;) {
    const int entering = most_violated_half();
    if (entering < 0) break;
    if (!enter_half(entering)) return status_;
  }
  finish(QpStatus::optimal);
  return status_;
}

int DenseQpSolver::most_violated_half() {
  const int n_in = n_in_;
  const int nr = n_reduced_;
  // Most violated inactive half, measured in distance units (-1: none).
  int entering = -1;
  double most_violated = -settings_.feasibility_tolerance;
  if (n_in > 0) {
    work_.head(n_in).noalias() =
        normals_.topLeftCorner(nr, n_in).transpose() * y_.head(nr);
  }
  for (int row = 0; row < n_in; ++row) {
    const int half = 2 * row;
    if (!half_active_[half] && lower_(row) > -kInfinity) {
      const double slack = (work_(row) - lower_(row)) / row_norms_(row);
      if (slack < most_violated) {
        most_violated = slack;
        entering = half;
      }
    }
    if (!half_active_[half + 1] && upper_(row) < kInfinity) {
      const double slack = (upper_(row) - work_(row)) / row_norms_(row);
      if (slack < most_violated) {
        most_violated = slack;
        entering = half + 1;
      }
    }
  }
  return entering;
}

bool DenseQpSolver::enter_half(int entering) {
  const int nr = n_reduced_;
  load_normal(entering);
  double entering_mult = 0.0;
  for (;;) {
    if (iterations_ >= settings_.max_iterations) {
      finish(QpStatus::iteration_limit);
      return false;
    }
    const int q = num_active_;
    const auto J = J_.topLeftCorner(nr, nr);
    d_.head(nr).noalias() = J.transpose() * normal_.head(nr);
    // Primal step direction (in the null space of the active normals)
    // and the corresponding change of the active multipliers.
    step_primal_.head(nr).noalias() =
        J.rightCols(nr - q) * d_.segment(q, nr - q);
    step_dual_.head(q) = d_.head(q);
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(
        step_dual_.head(q));
    const bool dependent =
        q >= nr || d_.segment(q, nr - q).norm() <=
                       settings_.dependence_tolerance * d_.head(nr).norm();
    if (dependent &&
        -half_slack(entering) / row_norms_(row_of_half(entering)) <=
            settings_.negligible_violation) {
      // Round-off on a row implied by the active ones: freeing room for
      // it with dual steps would only chase noise.
      half_active_[entering] = kSkipped;
      if (entering_mult > 0.0) restore_dual_feasibility();
      return true;
    }
    double dual_step = kInfinity;
    int leaving = -1;
    for (int k = 0; k < q; ++k) {
      if (step_dual_(k) <= 0.0) continue;
      const double ratio = active_mult_(k) / step_dual_(k);
      if (ratio < dual_step) {
        dual_step = ratio;
        leaving = k;
      }
    }
    double primal_step = kInfinity;
    if (!dependent) {
      primal_step =
          std::max(0.0, -half_slack(entering) /
                            step_primal_.head(nr).dot(normal_.head(nr)));
    }
    const double step = std::min(dual_step, primal_step);
    if (step == kInfinity) {
      finish(QpStatus::infeasible);
      return false;
    }
    ++iterations_;
    if (!dependent) y_.head(nr) += step * step_primal_.head(nr);
    active_mult_.head(q) -= step * step_dual_.head(q);
    entering_mult += step;
    if (primal_step <= dual_step) {
      if (add_to_factorization(/*d_is_current=*/true)) {
        active_[num_active_] = entering;
        active_mult_(num_active_) = entering_mult;
        ++num_active_;
        half_active_[entering] = 1;
      }
      return true;
    }
    remove_from_factorization(leaving);
  }
  return true;
}

void DenseQpSolver::finish(QpStatus status) {
  status_ = status;
  const int n = n_;
  y_in_.head(n_in_).setZero();
  std::fill(row_status_.begin(), row_status_.begin() + n_in_,
            RowStatus::inactive);
  for (int k = 0; k < num_active_; ++k) {
    const int half = active_[k];
    const int row = row_of_half(half);
    if (is_upper_half(half)) {
      y_in_(row) = -active_mult_(k);
      row_status_[row] = RowStatus::active_upper;
    } else {
      y_in_(row) = active_mult_(k);
      row_status_[row] = RowStatus::active_lower;
    }
  }
  y_eq_.head(n_eq_).setZero();
  if (n == 0) {
    objective_ = 0.0;
    return;
  }
  // x = x_p + Z_eq y (Z_eq = I without equalities).
  if (n_eq_ > 0) {
    x_.head(n) = x_particular_.head(n);
    if (n_reduced_ > 0) {
      x_.head(n).noalias() +=
          z_eq_.topLeftCorner(n, n_reduced_) * y_.head(n_reduced_);
    }
  } else {
    x_.head(n) = y_.head(n);
  }
  const auto H = hessian_.topLeftCorner(n, n);
  work_.head(n).noalias() = H.selfadjointView<Eigen::Lower>() * x_.head(n);
  objective_ =
      0.5 * x_.head(n).dot(work_.head(n)) + g_full_.head(n).dot(x_.head(n));
  if (n_eq_ == 0 || eq_rank_ == 0) return;
  // Equality multipliers: C_eq^T y_eq = H x + g - C_in^T y_in =: s. With
  // C_eq^T P = Q [R11 R12], redundant rows get 0 and R11 t = (Q^T s)_1.
  auto s = step_primal_.head(n);
  s = work_.head(n) + g_full_.head(n);
  if (n_in_ > 0) {
    s.noalias() -= full_normals_.topLeftCorner(n, n_in_) * y_in_.head(n_in_);
  }
  apply_equality_q(s, /*transpose=*/true);
  eq_qr_.topLeftCorner(eq_rank_, eq_rank_)
      .triangularView<Eigen::Upper>()
      .solveInPlace(s.head(eq_rank_));
  for (int i = 0; i < eq_rank_; ++i) y_eq_(eq_permutation_[i]) = s(i);
}

}  // namespace foothold::hqp
