// Hierarchical QP by an active-set search on a hierarchical complete orthogonal
// decomposition, after Escande, Mansard and Wieber, "Hierarchical quadratic programming: Fast
// online humanoid-robot motion generation" (International Journal of Robotics Research
// 33(7), 2014); README.md gives the details and the departures:
//   1. sizes and factors allocated once per problem layout (prepare); the active set from
//      the equalities and the warm start (start_search);
//   2. the HCOD of the active rows, level by level (factorize, decompose_level: B = Z^T A^T,
//      its pivoted QR, L = W [T; 0]), and the hierarchical least-squares solution x*
//      (solve_levels);
//   3. a step towards x*, cut by the first inactive row it would violate, which enters
//      (blocking_row); at x*, the most violated inactive row of the highest level enters
//      (most_violated_row); rows enter and leave by updates of the factors (append_row,
//      remove_row);
//   4. with nothing violated, the lexicographic multipliers level by level from the top
//      (multipliers, verify_multipliers where dependent rows make them ambiguous); the first
//      wrong sign's row leaves (wrong_signed_row, leave_active_set); none: optimal;
//   5. cold solves may start with dual steps (dual_start) or a crash start
//      (activate_violated); damped levels and the final min-norm level are extra searches.
#include "foothold/hqp/hcod.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Householder>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "reflectors.hpp"
#include "row_structure.hpp"

namespace foothold::hqp {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Dual start: a held row's multiplier moving slower than this (relative to the entering row,
// in units of ||a_i||) does not limit the step.
constexpr double kRateTolerance = 1e-12;

std::string level_label(const HqpProblem& problem, int k) {
  std::ostringstream out;
  out << "level " << k;
  if (!problem.levels[k].name.empty()) {
    out << " ('" << problem.levels[k].name << "')";
  }
  return out.str();
}

// (x, y) <- (cs x + sn y, cs y - sn x) elementwise: a Givens rotation of
// two distinct contiguous columns (vectorised).
void rotate(double* __restrict x, double* __restrict y, int length,
            double cs, double sn) {
  for (int i = 0; i < length; ++i) {
    const double left = x[i], right = y[i];
    x[i] = cs * left + sn * right;
    y[i] = cs * right - sn * left;
  }
}

// Rows row+1 .. rows-1 of the first `cols` columns of M move up by one
// (row `row` dropped), column by column (contiguous copies).
template <typename Matrix>
void drop_row(Matrix&& M, int row, int rows, int cols) {
  for (int c = 0; c < cols; ++c) {
    double* column = &M(0, c);
    std::copy(column + row + 1, column + rows, column + row);
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Sizing and active-set bookkeeping.

bool HcodSolver::prepare(const HqpProblem& problem, HqpSolution& solution) {
  const int n = problem.num_variables;
  const int p = static_cast<int>(problem.levels.size());
  bool same = n == n_ && static_cast<int>(layout_.size()) == p;
  for (int k = 0; same && k < p; ++k) {
    same = layout_[k] == problem.levels[k].num_rows();
  }
  if (!same) {   // a new layout: every buffer sized once for it
    const int total = allocate_levels(problem);
    allocate_work(total);
  }
  solution.x.resize(n);
  solution.levels.resize(p);
  int offset = 0;
  for (int k = 0; k < p; ++k) {
    const int m = layout_[k];
    offset += m;
    HqpLevelSolution& out = solution.levels[k];
    out.violation.resize(m);
    out.active_set.resize(m);
    out.multipliers.resize(offset);
  }
  return same;
}

int HcodSolver::allocate_levels(const HqpProblem& problem) {
  const int n = problem.num_variables;
  const int p = static_cast<int>(problem.levels.size());
  n_ = n;
  layout_.resize(p);
  levels_.clear();
  levels_.resize(p);
  int total = 0;
  for (int k = 0; k < p; ++k) {
    const int m = problem.levels[k].num_rows();
    layout_[k] = m;
    Level& level = levels_[k];
    level.rows = m;
    level.offset = total;
    total += m;
    level.active.assign(m, 0);
    level.A_act.resize(m, n);
    level.b_act.resize(m);
    level.qr.resize(n, m);
    level.qr_tau.resize(m);
    level.perm.assign(m, 0);
    level.Y.resize(n, n);
    level.coupling.resize(n, m);
    level.L.resize(m, m);
    level.L_tau.resize(m);
    level.x_star.resize(n);
    level.lambda.resize(m);
    level.W.resize(m, m);
  }
  level_of_.assign(total, 0);
  local_of_.assign(total, 0);
  for (int k = 0; k < p; ++k) {
    for (int i = 0; i < layout_[k]; ++i) {
      level_of_[levels_[k].offset + i] = k;
      local_of_[levels_[k].offset + i] = i;
    }
  }
  return total;
}

void HcodSolver::allocate_work(int total) {
  const int n = n_;
  const int p = static_cast<int>(layout_.size());
  kind_.assign(total, kFree);
  status_.assign(total, kInactive);
  position_.assign(total, -1);
  row_norm_.resize(total);
  crash_order_.reserve(total);
  dual_kappa_.resize(total);
  dual_rows_.resize(total, n);
  dual_rows_index_.assign(total, 0);
  dual_rows_end_.assign(p, 0);
  dual_r_.resize(total);
  dual_a_.resize(n);
  dual_c_.resize(n);
  dual_z_.resize(n);
  identity_ = Eigen::MatrixXd::Identity(n, n);
  int max_m = 1;
  for (int k = 0; k < p; ++k) max_m = std::max(max_m, layout_[k]);
  x_.resize(n);
  x_star_.resize(n);
  d_.resize(n);
  g_.resize(n);
  work_.resize(std::max(n, total) + 2 * max_m + 1);
  lo_.resize(total);
  ax_.resize(total);
  ad_.resize(total);
  up_.resize(total);
  ref_.resize(n);
  basis_work_.resize(n);
  y_work_.resize(n);
  w_stacked_.resize(n);
  z_work_.resize(n, n);
  damp_c_.resize(n);
  damp_y_.resize(max_m);
  damp_m_.resize(max_m, max_m);
  multipliers_done_.assign(p, 0);
  reflector_work_.resize(std::max(n, max_m));
  damp_t_.resize(max_m, max_m);
  damp_f_.resize(max_m);
  act_work_.resize(max_m);
  single_entry_column_.assign(max_m, -1);
  damp_r_.resize(max_m + 1, max_m + 1);
  deflate_pivot_.assign(max_m, 0);
  rhs_.resize(4 * max_m + n + 1);
  strong_.assign(total, 0);
  locked_.assign(total, 0);
  removals_.assign(total, 0);
  strong_level_.assign(total, 0);
  verified_.resize(total + 1);
  fixed_.resize(n, total);
  bound_.resize(n, total);
  fixed_tau_.resize(total + 1);
  bound_tau_.resize(total + 1);
  lambda_.resize(total + 1);
  bound_rows_.assign(total + 1, 0);
  fixed_rows_.assign(total + 1, 0);
  cached_fixed_rows_.assign(total + 1, 0);
  bound_perm_.assign(total + 1, 0);
}

void HcodSolver::activate(int global, std::uint8_t side) {
  Level& level = levels_[level_of_[global]];
  status_[global] = side;
  position_[global] = level.num_active;
  level.active[level.num_active++] = local_of_[global];
}

void HcodSolver::deactivate(int global) {
  Level& level = levels_[level_of_[global]];
  const int pos = position_[global];
  status_[global] = kInactive;
  position_[global] = -1;
  // Keep the order of the other rows (the factorisation is rebuilt anyway).
  for (int t = pos; t + 1 < level.num_active; ++t) {
    level.active[t] = level.active[t + 1];
    position_[level.offset + level.active[t]] = t;
  }
  --level.num_active;
}

// ---------------------------------------------------------------------------
// Updates of one level's factors after a change of its active rows, valid
// while the level has no dependent rows (rank == num_active, L = R^T lower
// triangular with A_p U = L). The levels below depend on Z_k and are
// refactorised by the caller.

int HcodSolver::append_row(const HqpProblem& problem, int global,
                           const Eigen::VectorXd* known_c) {
  const int k = level_of_[global];
  Level& level = levels_[k];
  const int m = level.num_active;  // the new row is active position m - 1
  const int rank = level.rank;
  const int r = level.dim_in;
  if (!level.w_mode && rank != m - 1) return k;
  level.coupled = false;  // its columns are the old active rows
  const HqpLevel& data = problem.levels[k];
  const int i = local_of_[global];
  level.A_act.row(m - 1) = data.A.row(i);
  level.b_act(m - 1) = status_[global] == kUpper ? up_(global) : lo_(global);
  // c = Y^T a: components along U_k and Z_k.
  auto c = rhs_.head(r);
  if (known_c != nullptr) {
    c = known_c->head(r);
  } else if (r > 0) {
    basis_work_ = data.A.row(i).transpose();
    y_transpose_times(k, basis_work_, c);
  }
  const double outside = rank < r ? c.tail(r - rank).norm() : 0.0;
  if (outside > settings_.rank_tolerance *
                    std::max(row_norm_(global),
                             std::numeric_limits<double>::min())) {
    // One reflector on Z_k folds the new component onto column `rank`.
    form_y(k);
    double tau, beta;
    c.tail(r - rank).makeHouseholderInPlace(tau, beta);
    detail::apply_reflectors_on_the_right_unblocked(
        &level.Y.coeffRef(0, rank), n_, r - rank, level.Y.outerStride(), c.tail(r - rank).data(),
        0, &tau, 1, reflector_work_.data());
    if (!level.w_mode) {
      level.L.row(rank).head(rank) = c.head(rank).transpose();
      level.L(rank, rank) = beta;
      level.perm[rank] = m - 1;
      level.rank = rank + 1;
      return k + 1;  // Z_k changed
    }
    // With dependent rows (a degenerate vertex, e.g. a friction pyramid's apex): the old rows
    // have no component along the new column u of U, so A_p [U u] stacks W [T 0; 0 0] over
    // the new row l = (c_U, beta). W <- diag(W, 1); Givens rotations of l against the rows
    // of [T 0] leave l = (0, .., 0, beta'), which becomes row `rank` of the new [T'; 0] (a
    // swap of W's columns: that row of the old stack was zero, old m - 1 > rank).
    if (!level.w_explicit) form_w(level, m - 1);
    level.L.col(rank).head(rank).setZero();
    auto l = c.head(rank + 1);
    l(rank) = beta;
    rotate_into_w_factor(level, m, l);
    level.L.row(rank).head(rank).setZero();
    level.L(rank, rank) = l(rank);
    level.W.col(rank).head(m).swap(level.W.col(m - 1).head(m));
    level.perm[m - 1] = m - 1;
    level.rank = rank + 1;
    return k + 1;  // Z_k changed
  }
  // Dependent row: U_k and Z_k stay, the new row of A_p U is l = c_U.
  if (!level.w_mode) {
    level.L.topLeftCorner(m - 1, m - 1)
        .triangularView<Eigen::StrictlyUpper>()
        .setZero();
    factor_w(level, m - 1);
  }
  if (!level.w_explicit) form_w(level, m - 1);
  // The new row becomes zero: [T; 0] is restored.
  rotate_into_w_factor(level, m, c.head(rank));
  level.perm[m - 1] = m - 1;
  return p_;  // the lower levels' factors are unchanged
}

void HcodSolver::rotate_into_w_factor(Level& level, int m, Eigen::Ref<Eigen::VectorXd> l) {
  const int rank = level.rank;
  const int cols = static_cast<int>(l.size());
  auto W = level.W.topLeftCorner(m, m);
  W.row(m - 1).setZero();
  W.col(m - 1).setZero();
  W(m - 1, m - 1) = 1.0;
  auto T = level.L.topLeftCorner(rank, cols);
  for (int j = 0; j < rank; ++j) {
    const double a = T(j, j), b = l(j);
    if (b == 0.0) continue;
    const double h = std::hypot(a, b);
    const double cs = a / h, sn = b / h;
    for (int col = j; col < cols; ++col) {
      const double top = T(j, col), bottom = l(col);
      T(j, col) = cs * top + sn * bottom;
      l(col) = cs * bottom - sn * top;
    }
    rotate(&W(0, j), &W(0, m - 1), m, cs, sn);
  }
}

int HcodSolver::remove_row(int k, int position) {
  Level& level = levels_[k];
  const int m = level.num_active + 1;  // before the removal
  const int rank = level.rank;
  if (!level.w_mode && rank != m) return k;
  level.coupled = false;  // its columns are the old active rows
  int q = 0;
  while (level.perm[q] != position) ++q;
  bool rank_drops = false;
  if (level.w_mode) {
    // Rank kept (the remaining rows still span U) unless the removed row
    // was needed: rotate row q of W onto e_0 by Givens rotations of its
    // columns; [T; 0] becomes upper Hessenberg, and dropping row q of W,
    // its column 0 and row 0 of the rotated R leaves W' [T'; 0].
    if (m - 1 < rank) return k;
    if (!level.w_explicit) form_w(level, m);
    auto W = level.W.topLeftCorner(m, m);
    // Rt = R^T ((rank) x (rank + 1)): R's rows are Rt's (contiguous)
    // columns. Rows i-1 and i of R are zero left of column i-1 when they
    // are rotated (upper Hessenberg), so only columns i-1.. are touched.
    auto Rt = damp_r_.topLeftCorner(rank, rank + 1);
    Rt.setZero();
    Rt.leftCols(rank).triangularView<Eigen::Lower>() =
        level.L.topLeftCorner(rank, rank).transpose();
    for (int i = m - 1; i >= 1; --i) {
      const double a = W(q, i - 1), b = W(q, i);
      if (b == 0.0) continue;
      const double h = std::hypot(a, b);
      const double cs = a / h, sn = b / h;
      rotate(&W(0, i - 1), &W(0, i), m, cs, sn);
      if (i <= rank) {
        rotate(&Rt(i - 1, i - 1), &Rt(i - 1, i), rank - i + 1, cs, sn);
      }
    }
    const auto R = Rt.transpose();
    // T' = rows 1..rank of R; a diagonal entry this small against the
    // rows' norms means the rank drops: deflate_rank then moves the lost
    // direction into Z_k (or rebuilds the level).
    double scale = 0.0, smallest = kInfinity;
    for (int t = 0; t + 1 < m; ++t) {
      scale = std::max(scale, row_norm_(level.offset + level.active[t]));
    }
    for (int j = 0; j < rank; ++j) {
      scale = std::max(scale, std::abs(R(j + 1, j)));
      smallest = std::min(smallest, std::abs(R(j + 1, j)));
    }
    rank_drops = rank > 0 && !(smallest > 1e-6 * scale);
    for (int j = 0; j < rank; ++j) {
      level.L.row(j).segment(j, rank - j) = R.row(j + 1).segment(j, rank - j);
    }
    for (int col = 0; col + 1 < m; ++col) W.col(col) = W.col(col + 1);
    drop_row(W, q, m, m - 1);
  }
  // Drop row q of L / perm (pivoted order) and the row of A_act / b_act.
  if (!level.w_mode) {
    drop_row(level.L, q, m, m);
  }
  for (int t = q; t + 1 < m; ++t) level.perm[t] = level.perm[t + 1];
  for (int t = 0; t + 1 < m; ++t) {
    if (level.perm[t] > position) --level.perm[t];
  }
  drop_row(level.A_act, position, m, n_);
  for (int t = position; t + 1 < m; ++t) level.b_act(t) = level.b_act(t + 1);
  if (level.w_mode) return rank_drops ? deflate_rank(k) : p_;  // else U_k, Z_k unchanged
  form_y(k);  // the rotations below act on U_k
  // Rows q.. now have one entry above the diagonal: Givens rotations of
  // columns (t, t + 1), applied to U as well, restore the lower triangle;
  // the last column of U then belongs to Z_k.
  auto L = level.L.topLeftCorner(m - 1, m);
  for (int t = q; t + 1 < m; ++t) {
    const double a = L(t, t);
    const double b = L(t, t + 1);
    if (b == 0.0) continue;
    const double h = std::hypot(a, b);
    const double cs = a / h, sn = b / h;
    rotate(&L(t, t), &L(t, t + 1), m - 1 - t, cs, sn);
    L(t, t + 1) = 0.0;
    rotate(level.Y.col(t).data(), level.Y.col(t + 1).data(), n_, cs, sn);
  }
  level.rank = m - 1;
  return k + 1;  // Z_k gained a column
}

int HcodSolver::deflate_rank(int k) {
  Level& level = levels_[k];
  const int m = level.num_active;
  const int rank = level.rank;
  // T' (rank x rank, upper triangular, singular) = S^T; S P = Q_c R_c with column pivoting,
  // so T' Q_c = P R_c^T: its last column R_c(rank-1, rank-1) e_last is the lost direction.
  auto S = damp_m_.topLeftCorner(rank, rank);
  S = level.L.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().transpose();
  auto tau = damp_y_.head(rank);
  for (int j = 0; j < rank; ++j) {
    int best = j;
    double best_norm = -1.0;
    for (int c = j; c < rank; ++c) {
      const double norm = S.col(c).tail(rank - j).squaredNorm();
      if (norm > best_norm) best_norm = norm, best = c;
    }
    S.col(j).swap(S.col(best));
    deflate_pivot_[j] = best;
    detail::householder_step(S, j, tau);
  }
  double min_norm = kInfinity;
  for (int t = 0; t < m; ++t) {
    min_norm = std::min(min_norm, row_norm_(level.offset + level.active[t]));
  }
  if (!(std::abs(S(rank - 1, rank - 1)) <= settings_.rank_tolerance * min_norm)) return k;
  // U <- U Q_c (Y formed: its first rank columns); the last one then belongs to Z_k.
  form_y(k);
  for (int j = 0; j < rank; ++j) {
    level.Y.middleCols(j, rank - j)
        .applyHouseholderOnTheRight(S.col(j).tail(rank - j - 1), tau(j), work_.data());
  }
  // N = P R_c^T without its last column (rank x rank-1): row perm(j) is column j of R_c
  // (the swaps applied in reverse give the permutation).
  auto N = damp_r_.topLeftCorner(rank, rank - 1);
  for (int j = 0; j < rank; ++j) {
    for (int c = 0; c + 1 < rank; ++c) N(j, c) = c <= j ? S(c, j) : 0.0;
  }
  for (int j = rank - 1; j >= 0; --j) N.row(j).swap(N.row(deflate_pivot_[j]));
  // N = Q_n [T_new; 0], W <- W diag(Q_n, I).
  auto tau_n = damp_f_.head(std::max(rank - 1, 1));
  for (int j = 0; j + 1 < rank; ++j) detail::householder_step(N, j, tau_n);
  auto W = level.W.topLeftCorner(m, m);
  for (int j = 0; j + 1 < rank; ++j) {
    W.middleCols(j, rank - j)
        .applyHouseholderOnTheRight(N.col(j).tail(rank - j - 1), tau_n(j), work_.data());
  }
  for (int j = 0; j + 1 < rank; ++j) {
    level.L.row(j).segment(j, rank - 1 - j) = N.row(j).segment(j, rank - 1 - j);
  }
  level.rank = rank - 1;
  return k + 1;  // Z_k gained a column
}

void HcodSolver::products(const HqpProblem& problem, int num_levels,
                          const Eigen::VectorXd& v, Eigen::VectorXd& out) {
  for (int k = 0; k < num_levels; ++k) {
    const Level& level = levels_[k];
    if (level.rows > 0) {
      out.segment(level.offset, level.rows).noalias() = problem.levels[k].A * v;
    }
  }
}

std::uint8_t HcodSolver::beyond_other_bound(int global) const {
  const double tol = settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
  const double value = ax_(global);
  if (status_[global] == kLower && value > up_(global) + tol) return kUpper;
  if (status_[global] == kUpper && value < lo_(global) - tol) return kLower;
  return kInactive;
}

double HcodSolver::residual(int global) const {
  const double value = ax_(global);
  switch (status_[global]) {
    case kLower:
    case kEq:
      return value - lo_(global);
    case kUpper:
      return value - up_(global);
    default:
      return 0.0;
  }
}

// ---------------------------------------------------------------------------
// HCOD of the active rows. Level k: M = A_act Z_{k-1} (m x r). Pivoted
// Householder QR M^T P = Q [R; 0] reveals the rank (rows whose remaining
// component is below rank_tolerance * ||a_i|| are dependent); then
// R^T = W [T; 0] (Householder QR). Hence A_act [U_k Z_k] = P W [T 0; 0 0],
// with Y_k = Z_{k-1} Q = [U_k | Z_k], Z_k the null space passed down. Y_k is formed
// except at the last level of an undamped search (see factorize_level, form_y).

void HcodSolver::factorize(const HqpProblem& problem, int from) {
  const int p = p_;
  for (int k = std::max(from, 0); k < p; ++k) factorize_level(problem, k);
}

void HcodSolver::factorize_level(const HqpProblem& problem, int k) {
  decompose_level(problem, k);
  // After an active-set change more updates are likely, and each forms the Y's above its
  // level: formed now, products with them cost less than through the reflectors. Nothing
  // reads the last level's Z_k in an undamped search.
  if (!lazy_y_ && !(k == p_ - 1 && damped_ < 0)) form_y(k);
}

void HcodSolver::decompose_level(const HqpProblem& problem, int k) {
  Level& level = levels_[k];
  const int n = n_;
  const int m = level.num_active;
  // Z_{k-1} and x*_{k-1}.
  int r;
  const Eigen::MatrixXd* zsource;
  int zcol;
  if (k == 0) {
    r = n;
    zsource = &identity_;
    zcol = 0;
  } else {
    const Level& above = levels_[k - 1];
    r = above.dim_in - above.rank;
    zsource = &above.Y;
    zcol = above.rank;
  }
  level.dim_in = r;
  level.rank = 0;
  level.coupled = k == 0;  // level 0 has no higher levels
  level.z_explicit = false;
  // Y_k = Z_{k-1} Q_k is kept as Q_k's reflectors (see "Lazy Y" in README.md): a warm solve
  // whose active set stays needs only products with vectors; a row update forms it (form_y).
  level.y_formed = false;
  gather_active_rows(problem, k);
  level.w_mode = false;
  if (m == 0 || r == 0) {
    // Dependent rows only (r == 0): W = I, T empty.
    if (m > 0) factor_w(level, m);
    return;
  }
  // 1. B = M^T = Z^T A_act^T (r x m); 2. its pivoted QR, B P = Q R.
  project_active_rows(k, r, *zsource, zcol);
  const int rank = pivoted_level_qr(level, r, m);
  level.rank = rank;
  if (rank == 0) {
    factor_w(level, m);
    return;
  }
  // 3. L = R^T in pivoted row order (m x rank), then L = W [T; 0]; without
  // dependent rows (rank == m) L stays R^T, lower triangular (W = I).
  auto B = level.qr.topLeftCorner(r, m);
  auto L = level.L.topLeftCorner(m, rank);
  for (int c = 0; c < rank; ++c) {
    for (int i = 0; i < m; ++i) L(i, c) = i >= c ? B(c, i) : 0.0;
  }
  if (rank == m) return;
  factor_w(level, m);
}

void HcodSolver::gather_active_rows(const HqpProblem& problem, int k) {
  // The level's active rows in A_act and their targets in b_act, unpivoted.
  Level& level = levels_[k];
  const HqpLevel& data = problem.levels[k];
  const int m = level.num_active;
  bool contiguous = true;  // active rows = a range of A's rows, in order
  for (int t = 0; t < m; ++t) {
    const int i = level.active[t];
    const int global = level.offset + i;
    contiguous = contiguous && i == level.active[0] + t;
    level.b_act(t) = status_[global] == kUpper ? up_(global) : lo_(global);
    level.perm[t] = t;
  }
  if (contiguous && m > 0) {
    level.A_act.topRows(m) = data.A.middleRows(level.active[0], m);
  } else {
    for (int t = 0; t < m; ++t) level.A_act.row(t) = data.A.row(level.active[t]);
  }
}

void HcodSolver::project_active_rows(int k, int r, const Eigen::MatrixXd& zsource, int zcol) {
  Level& level = levels_[k];
  const int n = n_;
  const int m = level.num_active;
  auto B = level.qr.topLeftCorner(r, m);
  const auto A = level.A_act.topRows(m);
  if (k == 0) {
    B = A.transpose();
  } else if (levels_[k - 1].y_formed || r < m) {
    // Z explicit: Y_{k-1}'s columns, or formed here (into level k's unused Y) when that costs
    // less than taking the m rows through the reflectors (r < m: e.g. a posture level).
    const bool formed = levels_[k - 1].y_formed;
    if (!formed) {
      z_columns(k, level.Y.leftCols(r));
      level.z_explicit = true;
    }
    const Eigen::MatrixXd& zstore = formed ? zsource : level.Y;
    const auto Z = zstore.block(0, formed ? zcol : 0, n, r);
    if (detail::single_entry_rows(A, single_entry_column_)) {
      // Selection-like rows: column t of B is one scaled row of Z.
      detail::gather_single_entry_rows(A, single_entry_column_, Z, B.transpose());
    } else {
      B.noalias() = Z.transpose() * A.transpose();
    }
  } else {
    // The rows through the higher levels' reflectors: (Y_{k-1}^T a)'s last r entries.
    auto C = level.qr.leftCols(m);  // n x m, stacked coordinates (apply_q_rows)
    const int start = reflector_start(k - 1);
    if (start == 0) {
      C = A.transpose();
    } else {
      C.bottomRows(levels_[start].dim_in).noalias() =
          basis_above(start).transpose() * A.transpose();
    }
    for (int i = start; i < k; ++i) {
      apply_q_rows(levels_[i], &C.coeffRef(n - levels_[i].dim_in, 0), C.outerStride(), m,
                   true);
    }
    // The first n - r rows are U_{<k}^T A_act^T (multipliers() reads them); B = the last r
    // rows, moved up (column-major: each column's copy moves towards its start, which
    // std::copy allows).
    if (start == 0) {
      level.coupling.topLeftCorner(n - r, m) = C.topRows(n - r);
      level.coupled = true;
    }
    if (r < n) {
      for (int c = 0; c < m; ++c) {
        std::copy(&C.coeffRef(n - r, c), &C.coeffRef(n - r, c) + r, &C.coeffRef(0, c));
      }
    }
  }
}

int HcodSolver::pivoted_level_qr(Level& level, int r, int m) {
  // Householder QR of B with column pivoting in place (level.qr, level.qr_tau, level.perm).
  const int n = n_;
  auto B = level.qr.topLeftCorner(r, m);
  const double tol = settings_.rank_tolerance;
  int rank = 0;
  const int steps = std::min(r, m);
  // Pivot = largest remaining norm relative to ||a_i||, compared squared;
  // inverse_scale2 = ||a_i||^-2; the remaining squared norms are kept by
  // detail::downdate_column_norms.
  auto inverse_scale2 = rhs_.segment(n + 1, m);
  auto partial2 = rhs_.segment(n + 1 + m, m);
  auto exact2 = rhs_.segment(n + 1 + 2 * m, m);
  for (int c = 0; c < m; ++c) {
    const double scale =
        std::max(row_norm_(level.offset + level.active[c]), 1e-150);
    inverse_scale2(c) = 1.0 / (scale * scale);
    partial2(c) = exact2(c) = B.col(c).squaredNorm();
  }
  for (int j = 0; j < steps; ++j) {
    int best = -1;
    double best_value = tol * tol;
    for (int c = j; c < m; ++c) {
      const double relative = partial2(c) * inverse_scale2(c);
      if (relative > best_value) {
        best_value = relative;
        best = c;
      }
    }
    if (best < 0) break;
    if (best != j) {
      B.col(j).swap(B.col(best));
      std::swap(level.perm[j], level.perm[best]);
      std::swap(inverse_scale2(j), inverse_scale2(best));
      std::swap(partial2(j), partial2(best));
      std::swap(exact2(j), exact2(best));
    }
    detail::householder_step(B, j, level.qr_tau);
    if (j + 1 < m) detail::downdate_column_norms(B, j, r, m, partial2, exact2);
    ++rank;
  }
  return rank;
}

Eigen::Block<const Eigen::MatrixXd> HcodSolver::z_above(int k) const {
  if (k == 0) return identity_.block(0, 0, n_, n_);
  const Level& above = levels_[k - 1];
  return levels_[k - 1].Y.block(0, above.rank, n_, above.dim_in - above.rank);
}

void HcodSolver::form_y(int k) {
  Level& level = levels_[k];
  if (level.y_formed) return;
  if (k > 0) form_y(k - 1);  // z_above(k) reads Y_{k-1}
  level.z_explicit = false;
  const int r = level.dim_in, rank = level.rank;
  level.Y.leftCols(r) = z_above(k);
  if (rank > 0) {
    detail::apply_reflectors_on_the_right(
        level.Y.leftCols(r), level.qr.topLeftCorner(r, rank), level.qr_tau.head(rank),
        reflector_work_.data());
  }
  level.y_formed = true;
}

int HcodSolver::formed_prefix(int k) const {
  while (k >= 0 && !levels_[k].y_formed) --k;
  return k;
}

int HcodSolver::reflector_start(int k) const {
  for (int i = k; i >= 0; --i) {
    if (levels_[i].y_formed) return i + 1;
    if (levels_[i].z_explicit) return i;
  }
  return 0;
}

Eigen::Block<const Eigen::MatrixXd> HcodSolver::basis_above(int start) const {
  const Level& level = levels_[start];
  if (level.z_explicit && !level.y_formed) return level.Y.block(0, 0, n_, level.dim_in);
  return z_above(start);
}

// Q_k (transpose: Q_k^T), Q_k = H_0 .. H_{rank-1} the reflectors of level k's QR, applied
// to `cols` columns of dim_in rows, the first at `top`, the next ones `stride` apart.
void HcodSolver::apply_q_rows(const Level& level, double* top, Eigen::Index stride,
                              Eigen::Index cols, bool transpose) {
  const int r = level.dim_in;
  for (int step = 0; step < level.rank; ++step) {
    const int j = transpose ? step : level.rank - 1 - step;
    detail::apply_householder_to_columns(&level.qr.coeffRef(j + 1, j), r - j - 1,
                                         level.qr_tau(j), top + j, stride, cols);
  }
}

void HcodSolver::z_columns(int k, Eigen::Ref<Eigen::MatrixXd> Z) {
  const int n = n_, r = levels_[k].dim_in;
  const int start = reflector_start(k - 1);
  // [0; I] in level k-1's coordinates, taken up through the reflectors of levels k-1..start
  // (stacked coordinates: rows above a level's input stay zero), then through the explicit
  // basis above `start`, if any.
  auto S = start == 0 ? Eigen::Ref<Eigen::MatrixXd>(Z)
                      : Eigen::Ref<Eigen::MatrixXd>(z_work_.leftCols(r));
  S.setZero();
  S.bottomRows(r).setIdentity();
  for (int i = k - 1; i >= start; --i) {
    apply_q_rows(levels_[i], &S.coeffRef(n - levels_[i].dim_in, 0), S.outerStride(), r, false);
  }
  if (start > 0) Z.noalias() = basis_above(start) * S.bottomRows(levels_[start].dim_in);
}

// out <- Y_k^T u (r entries), through the reflectors of the levels below the explicit basis.
void HcodSolver::y_transpose_times(int k, const Eigen::VectorXd& u, Eigen::Ref<Eigen::VectorXd> out) {
  const Level& level = levels_[k];
  const int r = level.dim_in;
  if (level.y_formed) {
    out.noalias() = level.Y.leftCols(r).transpose() * u;
    return;
  }
  const int start = reflector_start(k);
  auto v = y_work_.head(n_);  // stacked coordinates: level i's are the last dim_in entries
  if (start == 0) {
    v = u;
  } else {
    v.tail(levels_[start].dim_in).noalias() = basis_above(start).transpose() * u;
  }
  for (int i = start; i <= k; ++i) {
    apply_q_rows(levels_[i], v.data() + n_ - levels_[i].dim_in, n_, 1, true);
  }
  out = v.tail(r);
}

// x <- x + Y_k v (v: r entries).
void HcodSolver::add_y_times(int k, Eigen::Ref<Eigen::VectorXd> v, Eigen::VectorXd& x) {
  const Level& level = levels_[k];
  const int r = level.dim_in;
  if (level.y_formed) {
    x.noalias() += level.Y.leftCols(r) * v;
    return;
  }
  const int start = reflector_start(k);
  auto w = y_work_.head(n_);
  w.head(n_ - r).setZero();
  w.tail(r) = v;
  for (int i = k; i >= start; --i) {
    apply_q_rows(levels_[i], w.data() + n_ - levels_[i].dim_in, n_, 1, false);
  }
  if (start == 0) {
    x += w;
  } else {
    x.noalias() += basis_above(start) * w.tail(levels_[start].dim_in);
  }
}

// x <- x + Q w: w (stacked coordinates, zero outside the segments of levels from..k) is
// taken up through the reflectors of levels k..0, or to an explicit Z (then zeroed).
void HcodSolver::add_stacked(int from, int k, Eigen::Ref<Eigen::VectorXd> w,
                             Eigen::VectorXd& x) {
  for (int i = k; i >= 0; --i) {
    const Level& level = levels_[i];
    auto tail = w.tail(level.dim_in);
    apply_q_rows(level, tail.data(), n_, 1, false);
    if (level.z_explicit) {
      x.noalias() += level.Y.leftCols(level.dim_in) * tail;
      tail.setZero();
      if (i <= from) return;  // nothing above: the levels from..k are all below level i's input
    }
  }
  x += w;
  w.setZero();
}

void HcodSolver::factor_w(Level& level, int m) {
  const int rank = level.rank;
  auto L = level.L.topLeftCorner(m, rank);
  for (int j = 0; j < rank; ++j) detail::householder_step(L, j, level.L_tau);
  level.w_mode = true;
  level.w_explicit = false;
}

void HcodSolver::form_w(Level& level, int m) {
  const int rank = level.rank;
  auto W = level.W.topLeftCorner(m, m);
  W.setIdentity();
  detail::apply_reflectors_on_the_right(
      W, level.L.topLeftCorner(m, rank), level.L_tau.head(rank), reflector_work_.data());
  level.w_explicit = true;
}

void HcodSolver::w_transpose_times(const Level& level, int m,
                                   Eigen::Ref<Eigen::VectorXd> e,
                                   Eigen::Ref<Eigen::VectorXd> f) {
  const int rank = level.rank;
  if (level.w_explicit) {
    f.noalias() = level.W.topLeftCorner(m, rank).transpose() * e;
    return;
  }
  const auto L = level.L.topLeftCorner(m, rank);
  for (int j = 0; j < rank; ++j) {
    e.tail(m - j).applyHouseholderOnTheLeft(L.col(j).tail(m - j - 1),
                                            level.L_tau(j), work_.data() + m);
  }
  f = e.head(rank);
}

void HcodSolver::w_times(const Level& level, int m,
                         const Eigen::Ref<const Eigen::VectorXd>& t,
                         Eigen::Ref<Eigen::VectorXd> mu) {
  const int rank = level.rank;
  if (level.w_explicit) {
    mu.noalias() = level.W.topLeftCorner(m, rank) * t;
    return;
  }
  const auto L = level.L.topLeftCorner(m, rank);
  mu.setZero();
  mu.head(rank) = t;
  for (int q = rank - 1; q >= 0; --q) {
    mu.tail(m - q).applyHouseholderOnTheLeft(L.col(q).tail(m - q - 1),
                                             level.L_tau(q), work_.data() + m);
  }
}

// Hierarchical least-squares solution of the active rows, as the smallest
// correction of the current x level by level (then, if final_min_norm, the
// projection of x onto the range of the active rows).
void HcodSolver::solve_levels() {
  const int p = p_;
  if (damped_ < 0 && p > 0 && formed_prefix(p - 1) < 0) {
    solve_levels_stacked();
    return;
  }
  for (int k = 0; k < p; ++k) {
    Level& level = levels_[k];
    const Eigen::VectorXd& before = k == 0 ? x_ : levels_[k - 1].x_star;
    level.x_star = before;
    const int m = level.num_active;
    const int rank = level.rank;
    if (k == damped_) {
      damped_step(k);
      continue;
    }
    if (rank == 0) continue;
    auto e = active_residual(level, before);
    auto L = level.L.topLeftCorner(m, rank);
    auto y = work_.head(rank);
    if (!level.w_mode) {  // A_p U = L lower triangular
      y = e;
      L.triangularView<Eigen::Lower>().solveInPlace(y);
    } else {  // A_p U = W [T; 0]
      w_transpose_times(level, m, e, y);
      L.topLeftCorner(rank, rank)
          .triangularView<Eigen::Upper>()
          .solveInPlace(y);
    }
    if (level.y_formed) {
      level.x_star.noalias() += level.Y.leftCols(rank) * y;
    } else {
      auto v = basis_work_.head(level.dim_in);
      v.head(rank) = y;
      v.tail(level.dim_in - rank).setZero();
      add_y_times(k, v, level.x_star);
    }
  }
  x_star_ = p == 0 ? x_ : levels_[p - 1].x_star;
  project_min_norm();
}

// With every Y as reflectors (a warm start's first factorisation): x* = x + Q w, w the levels'
// corrections in stacked coordinates (level k's y in the first rank entries of its input).
// Level k's residual needs A_k Q w = coupling^T w over the entries above its input (its
// active rows have no component beyond U_k); a level without a coupling block first takes
// the pending w into x* (add_stacked).
void HcodSolver::solve_levels_stacked() {
  const int p = p_;
  auto w = w_stacked_.head(n_);
  w.setZero();
  x_star_ = x_;
  int pending = -1;  // first level with a segment in w
  for (int k = 0; k < p; ++k) {
    const Level& level = levels_[k];
    const int m = level.num_active;
    const int rank = level.rank;
    if (rank == 0) continue;
    if (pending >= 0 && !level.coupled) {
      add_stacked(pending, k - 1, w, x_star_);
      pending = -1;
    }
    auto e = active_residual(level, x_star_);
    const int above = n_ - level.dim_in;
    if (pending >= 0) {
      auto c = act_work_.head(m);  // active order
      c.noalias() = level.coupling.topLeftCorner(above, m).transpose() * w.head(above);
      for (int i = 0; i < m; ++i) e(i) -= c(level.perm[i]);
    }
    auto L = level.L.topLeftCorner(m, rank);
    auto y = w.segment(above, rank);
    if (!level.w_mode) {  // A_p U = L lower triangular
      y = e;
      L.triangularView<Eigen::Lower>().solveInPlace(y);
    } else {  // A_p U = W [T; 0]
      w_transpose_times(level, m, e, y);
      L.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().solveInPlace(y);
    }
    if (pending < 0) pending = k;
  }
  if (pending >= 0) add_stacked(pending, p - 1, w, x_star_);
  project_min_norm();
}

// x* <- x* - Z Z^T x* (Z the last level's null space), when the search asks for min ||x||.
void HcodSolver::project_min_norm() {
  const int p = p_;
  if (!min_norm_) return;
  if (p == 0) {
    x_star_.setZero();
    return;
  }
  const Level& level = levels_[p - 1];
  const int r = level.dim_in - level.rank;
  if (r > 0 && level.y_formed) {
    auto Z = level.Y.block(0, level.rank, n_, r);
    auto c = work_.head(r);
    c.noalias() = Z.transpose() * x_star_;
    x_star_.noalias() -= Z * c;
  } else if (r > 0) {  // x* - Y_k [0; Z_k^T x*]
    auto c = basis_work_.head(level.dim_in);
    y_transpose_times(p - 1, x_star_, c);
    c.head(level.rank).setZero();
    c.tail(r) = -c.tail(r);
    add_y_times(p - 1, c, x_star_);
  }
}

Eigen::VectorBlock<Eigen::VectorXd> HcodSolver::active_residual(const Level& level,
                                                               const Eigen::VectorXd& x) {
  const int m = level.num_active;
  auto e = rhs_.head(m);
  auto values = act_work_.head(m);  // A_act x in active order
  values.noalias() = level.A_act.topRows(m) * x;
  for (int i = 0; i < m; ++i) {
    const int t = level.perm[i];
    e(i) = level.b_act(t) - values(t);
  }
  return e;
}

// Damped last level k: min 1/2 ||A_act x - b||^2 + damping/2 ||x - ref||^2
// over x = before + Y z, Y = [U | Z_k]: the Z_k part is Z_k^T (ref - before),
// the U part solves (T^T T + damping I) y = T^T f + damping U^T (ref - before)
// with A_p U = W [T; 0] (or L) and f the matching part of W^T e.
void HcodSolver::damped_step(int k) {
  Level& level = levels_[k];
  form_y(k);
  const Eigen::VectorXd& before = k == 0 ? x_ : levels_[k - 1].x_star;
  const int m = level.num_active;
  const int rank = level.rank;
  const int r = level.dim_in;
  level.x_star = before;
  d_ = ref_ - before;  // d_ is free until the step after solve_levels()
  auto c = damp_c_.head(r);
  c.noalias() = level.Y.leftCols(r).transpose() * d_;
  level.x_star.noalias() +=
      level.Y.middleCols(rank, r - rank) * c.tail(r - rank);
  if (rank == 0) return;
  auto e = active_residual(level, before);
  auto L = level.L.topLeftCorner(m, rank);
  auto M = damp_m_.topLeftCorner(rank, rank);
  auto y = damp_y_.head(rank);
  // T (rank x rank, lower L when rank == m) copied without the reflectors
  // stored beside it.
  auto T = damp_t_.topLeftCorner(rank, rank);
  auto f = damp_f_.head(rank);
  if (!level.w_mode) {
    T = L.triangularView<Eigen::Lower>();
    f = e;
  } else {
    T = L.topLeftCorner(rank, rank).triangularView<Eigen::Upper>();
    w_transpose_times(level, m, e, f);
  }
  M.noalias() = T.transpose() * T;
  y.noalias() = T.transpose() * f;
  M.diagonal().array() += damping_;
  y += damping_ * c.head(rank);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> cholesky(M);
  cholesky.solveInPlace(y);
  level.x_star.noalias() += level.Y.leftCols(rank) * y;
}

// ---------------------------------------------------------------------------
// Lexicographic multipliers of level j: g = grad f_j at x (plus the damping
// term), in the row space of the higher active rows; back substitution
// level by level: lambda_k = P W [T^-T U_k^T g; 0], g -= A_k^T lambda_k.

int HcodSolver::gradient(int j,
                         double& worst_value) {
  const int p = p_;
  int worst = -1;
  worst_value = 0.0;
  if (j < p) {
    const Level& level = levels_[j];
    double scale = 0.0, largest_norm = 0.0;
    const int m = level.num_active;
    auto residuals = rhs_.head(m);
    for (int t = 0; t < m; ++t) {
      const int global = level.offset + level.active[t];
      const double r = residual(global);
      residuals(t) = r;
      scale += std::abs(r) * row_norm_(global);
      largest_norm = std::max(largest_norm, row_norm_(global));
    }
    if (m > 0) {
      g_.noalias() = level.A_act.topRows(m).transpose() * residuals;
    } else {
      g_.setZero();
    }
    if (j == damped_) g_.noalias() += damping_ * (x_ - ref_);
    // An own row's multiplier is -r_i. Its noise is the level's least-squares noise,
    // threshold / ||a_max|| in value units for every row: a row of small norm held inside
    // its bound is released like any other (compared with its own norm, it stayed held,
    // fixing the lower levels' values of a row they could move).
    const double threshold =
        settings_.multiplier_tolerance * std::max(1.0, scale);
    for (int t = 0; t < level.num_active; ++t) {
      const int global = level.offset + level.active[t];
      if (kind_[global] != kInequality || locked_[global]) continue;
      const double r = residual(global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      const double wrong = status_[global] == kLower ? r : -r;
      if (wrong > tol && wrong * largest_norm > threshold &&
          wrong * row_norm_(global) > worst_value) {
        worst_value = wrong * row_norm_(global);
        worst = global;
      }
    }
  } else {
    g_ = x_;
  }
  g_norm_ = g_.norm();
  return worst;
}

int HcodSolver::multipliers(int j) {
  const int p = p_;
  double worst_value;
  int worst = gradient(j, worst_value);
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_norm_);
  // Only the multipliers of active inequality rows are read (sign checks,
  // strong rows, report); the levels below the lowest one holding such a
  // row need no back substitution.
  int lowest = std::min(j, p);
  for (int k = 0; k < std::min(j, p) && lowest == std::min(j, p); ++k) {
    const Level& level = levels_[k];
    for (int a = 0; a < level.num_active; ++a) {
      if (kind_[level.offset + level.active[a]] == kInequality) {
        lowest = k;
        break;
      }
    }
  }
  for (int k = lowest - 1; k >= 0; --k) {
    levels_[k].lambda.head(levels_[k].num_active).setZero();
  }
  // Through unformed Y's: y_work_ holds g_ in the stacked coordinates of the levels above
  // (see y_transpose_times) while `fresh`. Level j's own gradient A_act^T r starts there as
  // its coupling block times r (gradient() left r in rhs_).
  bool fresh = false;
  if (j < p && j != damped_ && levels_[j].coupled && !levels_[j].y_formed &&
      reflector_start(j) == 0) {
    const Level& level = levels_[j];
    const int above = n_ - level.dim_in;
    y_work_.head(above).noalias() =
        level.coupling.topLeftCorner(above, level.num_active) * rhs_.head(level.num_active);
    fresh = true;
  }
  for (int k = std::min(j, p) - 1; k >= lowest; --k) {
    Level& level = levels_[k];
    const int m = level.num_active;
    level.lambda.head(m).setZero();
    const int rank = level.rank;
    if (rank == 0) {
      fresh = false;
      continue;
    }
    auto t = work_.head(rank);
    if (level.y_formed) {
      t.noalias() = level.Y.leftCols(rank).transpose() * g_;
    } else {
      if (!fresh) {
        auto c = basis_work_.head(level.dim_in);
        y_transpose_times(k, g_, c);
      }
      t = y_work_.segment(n_ - level.dim_in, rank);
    }
    lambda_from(level, t);
    g_.noalias() -= level.A_act.topRows(m).transpose() * level.lambda.head(m);
    // The levels above read g_'s stacked coordinates above level k's input only, where the
    // change is the coupling block times lambda: no new pass through the reflectors. (The
    // rows' components along U_k and Z_k are orthogonal to the higher U's.)
    fresh = !level.y_formed && level.coupled && reflector_start(k) == 0;
    if (fresh) {
      const int above = n_ - level.dim_in;
      y_work_.head(above).noalias() -=
          level.coupling.topLeftCorner(above, m) * level.lambda.head(m);
    }
    // Sign check for the inequality rows held at (not beyond) their bound.
    for (int a = 0; a < m; ++a) {
      const int global = level.offset + level.active[a];
      if (kind_[global] != kInequality) continue;
      const double r = residual(global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      // Violated, or strongly active for a level above j: fixed for j.
      if (std::abs(r) > tol || strong_[global]) continue;
      const double lambda = level.lambda(a);
      const double wrong =
          (status_[global] == kLower ? -lambda : lambda) * row_norm_(global);
      if (wrong > threshold && wrong > worst_value && !locked_[global]) {
        worst_value = wrong;
        worst = global;
      }
    }
  }
  return worst;
}

void HcodSolver::lambda_from(Level& level, Eigen::Ref<Eigen::VectorXd> t) {
  const int m = level.num_active;
  const int rank = level.rank;
  auto L = level.L.topLeftCorner(m, rank);
  auto mu = rhs_.head(m);
  if (!level.w_mode) {  // L^T mu = U^T g
    L.triangularView<Eigen::Lower>().transpose().solveInPlace(t);
    mu = t;
  } else {  // mu = W [T^-T U^T g; 0]
    L.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().transpose().solveInPlace(t);
    w_times(level, m, t, mu);
  }
  for (int i = 0; i < m; ++i) level.lambda(level.perm[i]) = mu(i);
}

int HcodSolver::verify_multipliers(int j) {
  double worst_value;
  int worst = gradient(j, worst_value);
  if (worst >= 0) return worst;  // own-level residual of the wrong sign
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_.norm());
  // 1. The active rows above j: fixed (equalities, rows off their bound, strong rows) or
  //    bound (inequalities at their bound, whose multipliers are in question).
  int nf = 0, nb = 0;
  split_fixed_and_bound_rows(j, nf, nb);
  if (nb == 0) return -1;
  // 2. The fixed rows' QR, applied to g and the bound rows; 3. the bound rows' multipliers
  //    on its complement, by least squares.
  const int rf = factor_fixed_rows(nf, nb);
  const int rb = bound_row_multipliers(rf, nb);
  if (rb == 0) return -1;
  const auto lam = work_.head(rb);
  // 4. The worst wrong sign among them.
  worst = -1;
  worst_value = 0.0;
  for (int q = 0; q < nb; ++q) verified_(bound_rows_[q]) = 0.0;
  for (int q = 0; q < rb; ++q) verified_(bound_rows_[bound_perm_[q]]) = lam(q);
  for (int q = 0; q < rb; ++q) {
    const int global = bound_rows_[bound_perm_[q]];
    const double wrong =
        (status_[global] == kLower ? -lam(q) : lam(q)) * row_norm_(global);
    if (wrong > threshold && wrong > worst_value && !locked_[global]) {
      worst_value = wrong;
      worst = global;
    }
  }
  return worst;
}

void HcodSolver::split_fixed_and_bound_rows(int j, int& nf, int& nb) {
  const int p = p_;
  for (int k = 0; k < std::min(j, p); ++k) {
    const Level& level = levels_[k];
    for (int a = 0; a < level.num_active; ++a) {
      const int global = level.offset + level.active[a];
      const double r = residual(global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      if (kind_[global] != kInequality || std::abs(r) > tol ||
          strong_[global]) {
        fixed_rows_[nf++] = global;
      } else {
        bound_.col(nb) = level.A_act.row(a).transpose();
        bound_rows_[nb++] = global;
      }
    }
  }
}

int HcodSolver::factor_fixed_rows(int nf, int nb) {
  const int n = n_;
  // Householder QR of the fixed rows (n x nf), rank revealing by column
  // pivoting, kept while the fixed rows are the same (within a search);
  // then Q^T applied to g and to the bound rows.
  const bool cached =
      cached_fixed_ == nf &&
      std::equal(fixed_rows_.begin(), fixed_rows_.begin() + nf,
                 cached_fixed_rows_.begin());
  int rf = cached ? cached_rank_ : 0;
  if (!cached) {
    for (int q = 0; q < nf; ++q) {
      const int global = fixed_rows_[q];
      const Level& level = levels_[level_of_[global]];
      fixed_.col(q) = level.A_act.row(position_[global]).transpose();
      lambda_(q) = fixed_.col(q).norm();
      cached_fixed_rows_[q] = global;
    }
  }
  for (int q = 0; q < rf; ++q) {
    bound_.block(q, 0, n - q, nb)
        .applyHouseholderOnTheLeft(fixed_.col(q).tail(n - q - 1),
                                   fixed_tau_(q), work_.data());
    g_.tail(n - q).applyHouseholderOnTheLeft(fixed_.col(q).tail(n - q - 1),
                                             fixed_tau_(q), work_.data());
  }
  while (!cached && rf < std::min(nf, n)) {
    int best = -1;
    double best_value = settings_.rank_tolerance;
    for (int q = rf; q < nf; ++q) {
      const double relative =
          fixed_.col(q).tail(n - rf).norm() /
          std::max(lambda_(q), std::numeric_limits<double>::min());
      if (relative > best_value) {
        best_value = relative;
        best = q;
      }
    }
    if (best < 0) break;
    if (best != rf) {
      fixed_.col(rf).swap(fixed_.col(best));
      std::swap(lambda_(rf), lambda_(best));
    }
    double beta;
    fixed_.col(rf).tail(n - rf).makeHouseholderInPlace(fixed_tau_(rf), beta);
    fixed_(rf, rf) = beta;
    if (rf + 1 < nf) {
      fixed_.block(rf, rf + 1, n - rf, nf - rf - 1)
          .applyHouseholderOnTheLeft(fixed_.col(rf).tail(n - rf - 1),
                                     fixed_tau_(rf), work_.data());
    }
    bound_.block(rf, 0, n - rf, nb)
        .applyHouseholderOnTheLeft(fixed_.col(rf).tail(n - rf - 1),
                                   fixed_tau_(rf), work_.data());
    g_.tail(n - rf).applyHouseholderOnTheLeft(fixed_.col(rf).tail(n - rf - 1),
                                              fixed_tau_(rf), work_.data());
    ++rf;
  }
  cached_fixed_ = nf;
  cached_rank_ = rf;
  return rf;
}

int HcodSolver::bound_row_multipliers(int rf, int nb) {
  const int n = n_;
  // Least squares on the complement: min || B2 lambda - g2 ||, B2 the last
  // n - rf rows of Q^T B, by pivoted QR (basic solution).
  const int rows = n - rf;
  auto B2 = bound_.block(rf, 0, rows, nb);
  auto g2 = g_.tail(rows);
  for (int q = 0; q < nb; ++q) {
    bound_perm_[q] = q;
    lambda_(q) = std::max(row_norm_(bound_rows_[q]),
                          std::numeric_limits<double>::min());
  }
  int rb = 0;
  while (rb < std::min(nb, rows)) {
    int best = -1;
    double best_value = settings_.rank_tolerance;
    for (int q = rb; q < nb; ++q) {
      const double relative = B2.col(q).tail(rows - rb).norm() / lambda_(q);
      if (relative > best_value) {
        best_value = relative;
        best = q;
      }
    }
    if (best < 0) break;
    if (best != rb) {
      B2.col(rb).swap(B2.col(best));
      std::swap(lambda_(rb), lambda_(best));
      std::swap(bound_perm_[rb], bound_perm_[best]);
    }
    detail::householder_step(B2, rb, bound_tau_);
    g2.tail(rows - rb).applyHouseholderOnTheLeft(
        B2.col(rb).tail(rows - rb - 1), bound_tau_(rb), work_.data());
    ++rb;
  }
  if (rb == 0) return 0;
  auto lam = work_.head(rb);
  lam = g2.head(rb);
  B2.topLeftCorner(rb, rb).triangularView<Eigen::Upper>().solveInPlace(lam);
  return rb;
}

void HcodSolver::mark_strong(int j,
                             bool from_verify) {
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_norm_);
  for (int k = 0; k < j; ++k) {
    const Level& level = levels_[k];
    for (int a = 0; a < level.num_active; ++a) {
      const int global = level.offset + level.active[a];
      if (kind_[global] != kInequality || strong_[global]) continue;
      const double r = residual(global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      if (std::abs(r) > tol) continue;
      const double lambda = from_verify ? verified_(global) : level.lambda(a);
      if (std::abs(lambda) * row_norm_(global) > threshold) {
        strong_[global] = 1;
        strong_level_[global] = j;
      }
    }
  }
  // Level j's own rows held beyond their bound by less than the feasibility tolerance but
  // by more than the round-off of their value (and above the level's gradient noise): level
  // j's optimum violates them, so the lower levels keep their values, as for rows violated
  // beyond the tolerance. Released for a lower level's multiplier instead, level j pulls
  // them back at once (a step of 0), and the search went round until the iteration limit
  // or stopped with the wrong sign.
  if (j >= p_) return;
  const Level& level = levels_[j];
  const double x_scale = std::max(1.0, x_.norm());
  for (int a = 0; a < level.num_active; ++a) {
    const int global = level.offset + level.active[a];
    if (kind_[global] != kInequality || strong_[global]) continue;
    const double r = residual(global);
    const bool outside = status_[global] == kLower ? r < 0.0 : r > 0.0;
    const double round_off = settings_.multiplier_tolerance * row_norm_(global) * x_scale;
    if (outside && std::abs(r) > round_off && std::abs(r) * row_norm_(global) > threshold) {
      strong_[global] = 1;
      strong_level_[global] = j;
    }
  }
}

// ---------------------------------------------------------------------------

void HcodSolver::report(const HqpProblem& problem, HqpSolution& solution) {
  const int p = static_cast<int>(levels_.size());
  solution.x = x_;
  // A successful final search (over all levels) leaves ax_ = A x_.
  if (solution.status != HqpStatus::optimal) products(problem, p, x_, ax_);
  for (int k = 0; k < p; ++k) {
    const HqpLevel& level = problem.levels[k];
    HqpLevelSolution& out = solution.levels[k];
    const int offset = levels_[k].offset;
    for (int i = 0; i < level.num_rows(); ++i) {
      const int global = offset + i;
      const double value = ax_(global);
      const double clamped = std::clamp(value, level.lower(i), level.upper(i));
      out.violation(i) = value - clamped;
      const double tolerance =
          settings_.active_tolerance * std::max(1.0, row_norm_(global));
      if (level.lower(i) == level.upper(i)) {
        out.active_set[i] = RowStatus::equality;
      } else if (level.lower(i) == -kInfinity && level.upper(i) == kInfinity) {
        out.active_set[i] = RowStatus::inactive;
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
  // Multipliers of each level's problem for the higher rows (damped
  // levels: already taken at their own solution).
  for (int j = 0; j < p; ++j) {
    if (!multipliers_done_[j]) report_multipliers(problem, j, solution);
  }
}

void HcodSolver::report_multipliers(const HqpProblem& problem, int j,
                                    HqpSolution& solution, bool compute) {
  {
    HqpLevelSolution& out = solution.levels[j];
    const HqpLevel& data = problem.levels[j];
    if (compute) multipliers(j);
    for (int k = 0; k < j; ++k) {
      const Level& level = levels_[k];
      for (int i = 0; i < level.rows; ++i) {
        const int global = level.offset + i;
        double value = 0.0;
        if (kind_[global] == kEquality) {
          value = std::numeric_limits<double>::quiet_NaN();
        } else if (position_[global] >= 0) {
          const double r = residual(global);
          const double tol = settings_.feasibility_tolerance *
                             std::max(1.0, row_norm_(global));
          value = std::abs(r) > tol || strong_of_level(global, j)
                      ? std::numeric_limits<double>::quiet_NaN()
                      : level.lambda(position_[global]);
        }
        out.multipliers(global) = value;
      }
    }
    for (int i = 0; i < data.num_rows(); ++i) {
      const double value = ax_(levels_[j].offset + i);
      out.multipliers(levels_[j].offset + i) =
          std::clamp(value, data.lower(i), data.upper(i)) - value;
    }
  }
}

void HcodSolver::solve(const HqpProblem& problem, HqpSolution& solution) {
  if (reject_invalid(problem, solution)) return;
  prepare(problem, solution);
  const int p = static_cast<int>(levels_.size());
  for (int k = 0; k < p; ++k) {
    // Row norms accumulated column by column (contiguous reads).
    const HqpLevel& level = problem.levels[k];
    auto norms = row_norm_.segment(levels_[k].offset, levels_[k].rows);
    norms.setZero();
    for (int c = 0; c < level.A.cols(); ++c) {
      norms.array() += level.A.col(c).array().square();
    }
    norms = norms.cwiseSqrt();
    lo_.segment(levels_[k].offset, levels_[k].rows) = level.lower;
    up_.segment(levels_[k].offset, levels_[k].rows) = level.upper;
  }
  solution.status = HqpStatus::optimal;
  solution.message.clear();
  std::fill(multipliers_done_.begin(), multipliers_done_.end(), 0);
  int iterations = 0;
  dual_iterations_ = 0;
  bool ok = true;
  // Damped level k (see README): reference = minimum-norm solution of
  // levels 0..k-1, then levels 0..k with k damped; the lower levels keep
  // its achieved values (effective bounds).
  for (int k = 0; k < p && ok; ++k) {
    if (problem.levels[k].damping == 0.0) continue;
    if (k == 0) {
      ref_.setZero();
    } else {
      ok = search(problem, k, true, -1, iterations, solution);
      ref_ = x_;
    }
    if (ok) ok = search(problem, k + 1, false, k, iterations, solution);
    if (!ok) break;
    report_multipliers(problem, k, solution);
    multipliers_done_[k] = 1;
    keep_achieved(problem, k);
  }
  if (ok && search(problem, p, settings_.final_min_norm, -1, iterations,
                   solution)) {
    std::fill(multipliers_done_.begin(), multipliers_done_.end(), 1);
  }
  solution.iterations = iterations;
  report(problem, solution);
  if (settings_.auto_warm_start && solution.status == HqpStatus::optimal) {
    warm_n_ = n_;
    warm_layout_ = layout_;
    warm_ = status_;
  } else if (!settings_.auto_warm_start) {
    reset();
  }
}

void HcodSolver::keep_achieved(const HqpProblem& problem, int k) {
  const Level& level = levels_[k];
  for (int i = 0; i < level.rows; ++i) {
    const int g = level.offset + i;
    if (kind_[g] == kFree) continue;
    const double value = problem.levels[k].A.row(i).dot(x_);
    const double violation = value - std::clamp(value, lo_(g), up_(g));
    const double tol =
        settings_.feasibility_tolerance * std::max(1.0, row_norm_(g));
    if (kind_[g] == kEquality || std::abs(violation) > tol) {
      lo_(g) = up_(g) = value;
    } else {
      lo_(g) = std::min(lo_(g), value);
      up_(g) = std::max(up_(g), value);
    }
  }
}

int HcodSolver::start_search(const HqpProblem& problem, int num_levels, bool min_norm, int damped,
                             bool warm) {
  p_ = num_levels;
  min_norm_ = min_norm;
  damped_ = damped;
  damping_ = damped >= 0 ? problem.levels[damped].damping : 0.0;
  const int p = p_;
  const int total = p == 0 ? 0 : levels_[p - 1].offset + levels_[p - 1].rows;
  for (Level& level : levels_) level.num_active = 0;
  // Equalities are active from the start, and with a warm start the inequality rows held at
  // a bound last time; rows of the levels beyond num_levels stay inactive.
  for (int g = 0; g < static_cast<int>(kind_.size()); ++g) {
    const double lo = lo_(g), up = up_(g);
    status_[g] = kInactive;
    position_[g] = -1;
    if (lo == up) {
      kind_[g] = kEquality;
      if (g < total) activate(g, kEq);
    } else if (lo == -kInfinity && up == kInfinity) {
      kind_[g] = kFree;
    } else {
      kind_[g] = kInequality;
      if (warm && g < total) {
        const std::uint8_t side = warm_[g];
        if ((side == kLower && lo > -kInfinity) ||
            (side == kUpper && up < kInfinity)) {
          activate(g, side);
        }
      }
    }
  }
  std::fill(removals_.begin(), removals_.end(), 0);
  std::fill(locked_.begin(), locked_.end(), 0);
  last_removed_ = -1;
  cached_fixed_ = -1;  // the problem's rows may have changed
  return total;
}

HcodSolver::RowChange HcodSolver::blocking_row(int total) const {
  // The step x -> x + tau d, d = x* - x: the first satisfied inactive row it would violate
  // blocks it.
  const double ftol = settings_.feasibility_tolerance;
  RowChange blocking;
  for (int g = 0; g < total; ++g) {
    if (kind_[g] != kInequality || status_[g] != kInactive) continue;
    const double tol = ftol * std::max(1.0, row_norm_(g));
    const double ax = ax_(g);
    const double ad = ad_(g);
    const double lo = lo_(g), up = up_(g);
    if (ax < lo - tol || ax > up + tol) continue;  // already violated
    if (ax + ad < lo - tol) {
      const double t = std::clamp((lo - ax) / ad, 0.0, 1.0);
      if (t < blocking.tau) {
        blocking.tau = t;
        blocking.row = g;
        blocking.side = kLower;
      }
    } else if (ax + ad > up + tol) {
      const double t = std::clamp((up - ax) / ad, 0.0, 1.0);
      if (t < blocking.tau) {
        blocking.tau = t;
        blocking.row = g;
        blocking.side = kUpper;
      }
    }
  }
  return blocking;
}

HcodSolver::RowChange HcodSolver::most_violated_row(int total) const {
  // The most violated inactive row of the highest level with a violation (relative to the
  // row's norm).
  const double ftol = settings_.feasibility_tolerance;
  RowChange add;
  double worst = 0.0;
  int add_level = p_;
  for (int g = 0; g < total; ++g) {
    if (level_of_[g] > add_level) break;
    if (kind_[g] != kInequality || status_[g] != kInactive) continue;
    const double tol = ftol * std::max(1.0, row_norm_(g));
    const double ax = ax_(g);
    const double scale = std::max(row_norm_(g), 1e-300);
    if (ax < lo_(g) - tol) {
      const double v = (lo_(g) - ax) / scale;
      if (v > worst) {
        worst = v;
        add.row = g;
        add.side = kLower;
        add_level = level_of_[g];
      }
    } else if (ax > up_(g) + tol) {
      const double v = (ax - up_(g)) / scale;
      if (v > worst) {
        worst = v;
        add.row = g;
        add.side = kUpper;
        add_level = level_of_[g];
      }
    }
  }
  return add;
}

int HcodSolver::wrong_signed_row(const HqpProblem& problem, HqpSolution& solution) {
  // Wrong-signed multipliers, level by level from the top: the first level with one gives
  // the row to remove (-1: none, optimal).
  const int p = p_;
  int remove = -1;
  const int last = min_norm_ ? p : p - 1;
  std::fill(strong_.begin(), strong_.end(), 0);
  // The final search reports each level's multipliers as it goes: the optimal pass leaves
  // them right (report() need not recompute).
  const bool report_now = damped_ < 0 && p == static_cast<int>(levels_.size());
  for (int j = 0; j <= last && remove < 0; ++j) {
    remove = multipliers(j);
    if (report_now && j < p && !multipliers_done_[j]) report_multipliers(problem, j, solution, false);
    bool from_verify = false;
    // HCOD multipliers of dependent fixed rows are not unique: confirm. Without dependent
    // active rows above j (each level's rank equals its active rows) they are unique and the
    // check would agree.
    bool dependent = false;
    for (int k = 0; k < std::min(j, p) && !dependent; ++k) dependent = levels_[k].rank != levels_[k].num_active;
    if (remove >= 0 && dependent) {
      remove = verify_multipliers(j);
      from_verify = true;
    }
    if (remove < 0 && j < p) mark_strong(j, from_verify);
  }
  return remove;
}

int HcodSolver::leave_active_set(int remove) {
  const int position = position_[remove];
  // An own-level row held at one bound whose value lies beyond the other bound (a narrow
  // two-sided row of an infeasible level): its least-squares target switches sides, the
  // factors (same row) stay. Removing it instead, the step ignores it (it is violated) and it
  // re-enters at the other side one iteration later; such pairs of changes among several rows
  // cycled (of 20000 random hierarchies, 3 with rows scaled by 10^+-2 and 4 by 10^+-1 hit the
  // iteration limit).
  if (const std::uint8_t other = beyond_other_bound(remove); other != kInactive) {
    status_[remove] = other;
    levels_[level_of_[remove]].b_act(position) = other == kUpper ? up_(remove) : lo_(remove);
    last_removed_ = -1;
    return p_;  // the active rows are the same
  }
  // Anti-cycling (see search): remember the removed row.
  deactivate(remove);
  last_removed_ = remove;
  return remove_row(level_of_[remove], position);
}

bool HcodSolver::stop_at_limit(const HqpProblem& problem, int iterations, HqpSolution& solution) const {
  solution.status = HqpStatus::iteration_limit;
  solution.message = "HCOD active search stopped after " + std::to_string(iterations) + " iterations";
  if (p_ > 0) solution.message += " (" + level_label(problem, 0) + " .. " + level_label(problem, p_ - 1) + ")";
  return false;
}

bool HcodSolver::search(const HqpProblem& problem, int num_levels,
                        bool min_norm, int damped, int& iterations,
                        HqpSolution& solution) {
  const bool warm = warm_n_ == n_ && warm_layout_ == layout_;
  const int total = start_search(problem, num_levels, min_norm, damped, warm);
  const int p = p_;
  int unlocks = 0;
  int dirty = 0;
  bool first = true;
  for (;;) {
    // 1. The hierarchical least-squares solution x* of the active rows. Lazy only where the
    //    active set is expected to stay: a warm start's first factorisation.
    lazy_y_ = first && warm;
    factorize(problem, dirty);
    dirty = p;
    if (first) x_.setZero();
    solve_levels();
    const Eigen::VectorXd& target = x_star_;
    if (!target.allFinite()) {
      solution.status = HqpStatus::numerical_failure;
      solution.message = "non-finite hierarchical least-squares solution";
      return false;
    }
    if (first) {
      x_ = target;
      products(problem, p, x_, ax_);
      first = false;
      if (!warm && damped_ < 0 && settings_.dual_start && !dual_start(problem, iterations))
        return stop_at_limit(problem, iterations, solution);
      if (!warm && settings_.crash_start && !activate_violated(problem, total, iterations))
        return stop_at_limit(problem, iterations, solution);
    } else {
      // 2. Step towards x*, unless an inactive row blocks it: that row becomes active.
      d_ = target - x_;
      products(problem, p, d_, ad_);
      const RowChange blocking = blocking_row(total);
      if (blocking.row >= 0) {
        if (iterations >= settings_.max_iterations) return stop_at_limit(problem, iterations, solution);
        // Anti-cycling: a row that blocks right after its removal (tau ~ 0) kLockAfter times
        // is kept active from then on (round-off can make its multiplier flip sign on every
        // removal).
        if (blocking.row == last_removed_ && blocking.tau <= 1e-6 && ++removals_[blocking.row] >= kLockAfter)
          locked_[blocking.row] = 1;
        last_removed_ = -1;
        x_.noalias() += blocking.tau * d_;
        products(problem, p, x_, ax_);
        activate(blocking.row, blocking.side);
        dirty = append_row(problem, blocking.row);
        ++iterations;
        continue;
      }
      x_ = target;
      products(problem, p, x_, ax_);
    }
    // 3. At x*: the most violated inactive row of the highest level enters.
    const RowChange add = most_violated_row(total);
    if (add.row >= 0) {
      if (iterations >= settings_.max_iterations) return stop_at_limit(problem, iterations, solution);
      last_removed_ = -1;
      activate(add.row, add.side);
      dirty = append_row(problem, add.row);
      ++iterations;
      continue;
    }
    // 4. None violated: the first wrong-signed multiplier's row leaves; none, optimal.
    const int remove = wrong_signed_row(problem, solution);
    if (remove < 0) {
      // Optimal, unless a locked row hides a wrong sign: unlock (a few times per search) and
      // check again.
      const bool any_locked = std::find(locked_.begin(), locked_.begin() + total, 1) != locked_.begin() + total;
      if (!any_locked || unlocks >= kMaxUnlocks) return true;
      ++unlocks;
      std::fill(locked_.begin(), locked_.end(), 0);
      std::fill(removals_.begin(), removals_.end(), 0);
      continue;
    }
    if (iterations >= settings_.max_iterations) return stop_at_limit(problem, iterations, solution);
    dirty = leave_active_set(remove);
    ++iterations;
  }
}

// Crash start of a cold search: the inequality rows violated at the first iterate are
// activated at their violated bound, level by level and the most violated (relative to
// ||a_i||) first, while the level has freedom left (a row beyond it could only enter as a
// dependent row); one row update each, the stale levels refactorised once, and x jumps to x*
// of that set. The search then goes on from there as from any active set: one
// refactorisation replaces the one per row that adding them one step at a time costs when
// each change of Z_k refactorises the levels below.
bool HcodSolver::activate_violated(const HqpProblem& problem, int total, int& iterations) {
  const int p = p_;
  crash_order_.clear();
  for (int g = 0; g < total; ++g) {
    if (kind_[g] != kInequality || status_[g] != kInactive) continue;
    const double tol = settings_.feasibility_tolerance * std::max(1.0, row_norm_(g));
    const double violation = std::max(lo_(g) - ax_(g), ax_(g) - up_(g));
    if (violation > tol) {
      crash_order_.emplace_back(violation / std::max(row_norm_(g), 1e-300), g);
    }
  }
  if (crash_order_.empty()) return true;
  lazy_y_ = false;
  std::sort(crash_order_.begin(), crash_order_.end(), [this](const auto& a, const auto& b) {
    const int ka = level_of_[a.second], kb = level_of_[b.second];
    return ka != kb ? ka < kb : a.first > b.first;
  });
  int stale = p;  // first level whose factors are out of date
  int current = -1;
  for (const auto& [violation, g] : crash_order_) {
    const int k = level_of_[g];
    if (k != current && stale <= k) {  // level k's updates need its factors up to date
      for (int j = stale; j <= k; ++j) factorize_level(problem, j);
      stale = k + 1;
    }
    current = k;
    if (levels_[k].rank >= levels_[k].dim_in) continue;  // no freedom left at level k
    if (iterations >= settings_.max_iterations) {
      factorize(problem, stale);  // the report reads the factors of this active set
      return false;
    }
    activate(g, ax_(g) < lo_(g) ? kLower : kUpper);
    int first_stale = append_row(problem, g);
    if (first_stale <= k) {  // no update applies: refactorise the level itself
      factorize_level(problem, k);
      first_stale = k + 1;
    }
    stale = std::min(stale, first_stale);
    ++iterations;
  }
  factorize(problem, stale);
  solve_levels();
  // A non-finite x* stays out of x: the next iteration computes it again and reports it.
  if (x_star_.allFinite()) {
    x_ = x_star_;
    products(problem, p, x_, ax_);
  }
  return true;
}

// Dual start of a cold undamped search: min 1/2 ||x||^2 with the rows of levels 0..k as hard
// constraints, for k = 0, 1, .. while they are feasible together, by the dual active-set
// method of Goldfarb and Idnani (Math. Programming 27, 1983) on the HCOD's factors. x stays
// the minimum-norm point of the active rows (x = sum kappa_i a_i, every active inequality's
// kappa of its bound's sign) while the most violated row enters: along the step
// z = Z_k Z_k^T (+-a) the active rows keep their values and the multipliers move by the row's
// projection onto them, so a row whose multiplier would change sign first leaves (a partial
// step). A level's equality rows enter at once, at its start. It stops at a level with
// equality rows below held inequality rows, or at a violated row that no step can satisfy
// (the level is infeasible with the higher ones), keeping the active set it reached: the
// primal search goes on from there, as after the crash start.
bool HcodSolver::dual_start_applies() const {
  // Only where the first iterate meets every equality row (a level of equality rows beyond
  // the freedom left, e.g. a posture level, sets the lower levels' optimum far from the
  // minimum-norm one, and rows entering the levels above it refactorise the levels between:
  // the walking-sized cold solve took 18 iterations instead of 10) and violates some
  // inequality row (else the primal search has no row to add).
  bool violated = false;
  for (int g = 0; g < static_cast<int>(kind_.size()) && level_of_[g] < p_; ++g) {
    const double tol = settings_.feasibility_tolerance * std::max(1.0, row_norm_(g));
    if (kind_[g] == kEquality && !(std::abs(ax_(g) - lo_(g)) <= tol)) return false;
    if (kind_[g] == kInequality && (ax_(g) < lo_(g) - tol || ax_(g) > up_(g) + tol)) {
      violated = true;
    }
  }
  return violated;
}

void HcodSolver::gather_dual_rows(const HqpProblem& problem) {
  // The inequality rows, gathered: a step updates only their values (A z), level by level.
  int gathered = 0;
  for (int k = 0; k < p_; ++k) {
    const Level& level = levels_[k];
    const Eigen::MatrixXd& A = problem.levels[k].A;
    const int first = gathered;
    for (int i = 0; i < level.rows; ++i) {
      if (kind_[level.offset + i] == kInequality) dual_rows_index_[gathered++] = level.offset + i;
    }
    for (int c = 0; c < n_; ++c) {
      for (int j = first; j < gathered; ++j) {
        dual_rows_(j, c) = A(local_of_[dual_rows_index_[j]], c);
      }
    }
    dual_rows_end_[k] = gathered;
  }
}

HcodSolver::RowChange HcodSolver::most_violated_dual_row(int k) const {
  // The most violated inactive inequality row of levels 0..k, relative to ||a_i||.
  RowChange add;
  double worst = 0.0;
  for (int i = 0; i < dual_rows_end_[k]; ++i) {
    const int g = dual_rows_index_[i];
    if (status_[g] != kInactive) continue;
    const double tol = settings_.feasibility_tolerance * std::max(1.0, row_norm_(g));
    const double below = lo_(g) - ax_(g), above = ax_(g) - up_(g);
    const double violation = std::max(below, above);
    if (violation <= tol) continue;
    const double relative = violation / std::max(row_norm_(g), 1e-300);
    if (relative > worst) {
      worst = relative;
      add.row = g;
      add.side = below > above ? kLower : kUpper;
    }
  }
  return add;
}

bool HcodSolver::dual_start(const HqpProblem& problem, int& iterations) {
  const int p = p_;
  if (!dual_start_applies()) return true;
  gather_dual_rows(problem);
  const bool min_norm = min_norm_;
  min_norm_ = true;
  bool ok = true, changed = false, stop = false;
  int current = p;  // levels_[current..] are stale once `changed`
  for (int k = 0; k < p && !stop; ++k) {
    Level& level = levels_[k];
    // Equality rows below held inequality rows: stop. Entering one by one (a step each, with
    // partial steps), they made QPs with a least-squares cost level ~18 % slower: the steps
    // mostly find the level infeasible. Entering at once, with a check that the held rows'
    // multipliers keep their sign, they did no better than stopping.
    bool held = false;
    for (int g = 0; g < level.offset && !held; ++g) {
      held = status_[g] == kLower || status_[g] == kUpper;
    }
    if (held && level.num_active > 0) break;
    p_ = k + 1;
    if (changed) factorize_level(problem, k);  // Z_{k-1} moved since the search's factorisation
    form_y(k);
    current = k + 1;
    // x_ + the minimum-norm correction: the minimum-norm point of the active rows (a single
    // level with the min-norm level: the search's first iterate is that point already).
    if (!(p == 1 && min_norm)) {
      solve_levels();
      if (!x_star_.allFinite()) break;
      x_ = x_star_;
      products(problem, k + 1, x_, ax_);
    }
    // Dual steps: the most violated row of levels 0..k enters, the held rows' multipliers
    // keep their signs, until none is violated.
    for (RowChange add = most_violated_dual_row(k); add.row >= 0 && !stop; add = most_violated_dual_row(k)) {
      dual_kappa_(add.row) = 0.0;  // accumulates over partial steps
      int outcome = 0;
      while (outcome == 0) {
        if (iterations >= settings_.max_iterations) {
          ok = false;
          break;
        }
        outcome = dual_step(problem, k, add.row, add.side);
        if (outcome >= 0) {
          changed = true;
          ++iterations;
          ++dual_iterations_;
        }
      }
      stop = outcome < 0 || !ok;  // infeasible with the higher levels, or the cap
    }
  }
  p_ = p;
  min_norm_ = min_norm;
  if (changed) factorize(problem, current);
  solve_levels();
  if (x_star_.allFinite()) x_ = x_star_;
  products(problem, p, x_, ax_);
  return ok;
}

int HcodSolver::dual_step(const HqpProblem& problem, int k, int add, std::uint8_t side) {
  const Level& deep = levels_[k];
  const int r = deep.dim_in, rank = deep.rank, free = r - rank;
  const double sign = side == kLower ? 1.0 : -1.0;  // the direction that reduces the violation
  const double violation = sign * ((side == kLower ? lo_(add) : up_(add)) - ax_(add));
  dual_a_ = problem.levels[level_of_[add]].A.row(local_of_[add]).transpose();
  auto c = dual_c_.head(r);  // Y_k^T a: along U_k, then Z_k
  c.noalias() = deep.Y.leftCols(r).transpose() * dual_a_;
  const double outside2 = free > 0 ? c.tail(free).squaredNorm() : 0.0;
  const bool full = std::sqrt(outside2) >
                    settings_.rank_tolerance *
                        std::max(row_norm_(add), std::numeric_limits<double>::min());
  // a's projection onto the active rows = sum r_i a_i: back substitution from level k up.
  g_ = dual_a_;
  for (int j = k; j >= 0; --j) {
    Level& lj = levels_[j];
    const int m = lj.num_active;
    if (m == 0) continue;
    lj.lambda.head(m).setZero();
    if (lj.rank > 0) {
      auto t = work_.head(lj.rank);
      if (j == k) {
        t = c.head(rank);
      } else {
        t.noalias() = lj.Y.leftCols(lj.rank).transpose() * g_;
      }
      lambda_from(lj, t);
      if (j > 0) g_.noalias() -= lj.A_act.topRows(m).transpose() * lj.lambda.head(m);
    }
    for (int a = 0; a < m; ++a) dual_r_(lj.offset + lj.active[a]) = lj.lambda(a);
  }
  // Largest step that keeps every active inequality's multiplier of its sign (only theirs
  // are read: the equality rows' kappa are not kept).
  const int rows = dual_rows_end_[k];
  double partial = kInfinity;
  int drop = -1;
  for (int i = 0; i < rows; ++i) {
    const int g = dual_rows_index_[i];
    const std::uint8_t status = status_[g];
    if (status == kInactive) continue;
    const double sigma = status == kLower ? 1.0 : -1.0;
    const double rate = sign * sigma * dual_r_(g);
    if (!(rate * row_norm_(g) > kRateTolerance * row_norm_(add))) continue;  // round-off
    const double t = std::max(sigma * dual_kappa_(g), 0.0) / rate;
    if (t < partial) {
      partial = t;
      drop = g;
    }
  }
  const double step_full = full ? std::max(violation, 0.0) / outside2 : kInfinity;
  if (drop < 0 && !full) return -1;
  const double t = std::min(partial, step_full);
  if (full && t > 0.0) {
    Eigen::VectorXd& z = dual_z_;
    z.noalias() = deep.Y.middleCols(rank, free) * c.tail(free);
    x_.noalias() += (sign * t) * z;
    auto az = ad_.head(rows);
    az.noalias() = dual_rows_.topRows(rows) * z;
    for (int i = 0; i < rows; ++i) ax_(dual_rows_index_[i]) += sign * t * az(i);
  }
  for (int i = 0; i < rows; ++i) {
    const int g = dual_rows_index_[i];
    if (status_[g] != kInactive) dual_kappa_(g) -= sign * t * dual_r_(g);
  }
  dual_kappa_(add) += sign * t;
  if (step_full <= partial) {
    activate(add, side);
    const bool own = level_of_[add] == k;  // c is Y_k^T a, as append_row would compute it
    refactorize_prefix(problem, append_row(problem, add, own ? &dual_c_ : nullptr), k);
    return 1;
  }
  const int level_of_drop = level_of_[drop];
  const int position = position_[drop];
  deactivate(drop);
  refactorize_prefix(problem, remove_row(level_of_drop, position), k);
  return 0;
}

void HcodSolver::refactorize_prefix(const HqpProblem& problem, int stale, int k) {
  for (int j = stale; j <= k; ++j) factorize_level(problem, j);
  form_y(k);
}

void HcodSolver::set_warm_start(const HqpSolution& previous) {
  int total = 0;
  warm_layout_.resize(previous.levels.size());
  for (std::size_t k = 0; k < previous.levels.size(); ++k) {
    warm_layout_[k] = static_cast<int>(previous.levels[k].active_set.size());
    total += warm_layout_[k];
  }
  warm_.assign(total, kInactive);
  int g = 0;
  for (const auto& level : previous.levels) {
    for (RowStatus s : level.active_set) {
      warm_[g++] = s == RowStatus::active_lower   ? kLower
                   : s == RowStatus::active_upper ? kUpper
                                                  : kInactive;
    }
  }
  warm_n_ = static_cast<int>(previous.x.size());
}

void HcodSolver::reset() {
  warm_n_ = -1;
  warm_layout_.clear();
  warm_.clear();
}

}  // namespace foothold::hqp
