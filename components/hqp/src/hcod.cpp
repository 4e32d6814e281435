#include "foothold/hqp/hcod.hpp"

#include <Eigen/Householder>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace foothold::hqp {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::string level_label(const HqpProblem& problem, int k) {
  std::ostringstream out;
  out << "level " << k;
  if (!problem.levels[k].name.empty()) {
    out << " ('" << problem.levels[k].name << "')";
  }
  return out.str();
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
  if (!same) {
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
      level.L.resize(m, m);
      level.L_tau.resize(m);
      level.x_star.resize(n);
      level.lambda.resize(m);
    }
    level_of_.assign(total, 0);
    local_of_.assign(total, 0);
    for (int k = 0; k < p; ++k) {
      for (int i = 0; i < layout_[k]; ++i) {
        level_of_[levels_[k].offset + i] = k;
        local_of_[levels_[k].offset + i] = i;
      }
    }
    kind_.assign(total, kFree);
    status_.assign(total, kInactive);
    position_.assign(total, -1);
    row_norm_.resize(total);
    identity_ = Eigen::MatrixXd::Identity(n, n);
    int max_m = 1;
    for (int k = 0; k < p; ++k) max_m = std::max(max_m, layout_[k]);
    x_.resize(n);
    x_star_.resize(n);
    d_.resize(n);
    g_.resize(n);
    work_.resize(std::max(n, total) + 2 * max_m + 1);
    rhs_.resize(2 * max_m + n + 1);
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
    bound_perm_.assign(total + 1, 0);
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

double HcodSolver::residual(const HqpProblem& problem, int global) const {
  const HqpLevel& level = problem.levels[level_of_[global]];
  const int i = local_of_[global];
  const double value = level.A.row(i).dot(x_);
  switch (status_[global]) {
    case kLower:
    case kEq:
      return value - level.lower(i);
    case kUpper:
      return value - level.upper(i);
    default:
      return 0.0;
  }
}

// ---------------------------------------------------------------------------
// HCOD of the active rows. Level k: M = A_act Z_{k-1} (m x r). Pivoted
// Householder QR M^T P = Q [R; 0] reveals the rank (rows whose remaining
// component is below rank_tolerance * ||a_i|| are dependent); then
// R^T = W [T; 0] (Householder QR). Hence A_act [U_k Z_k] = P W [T 0; 0 0],
// with Y_k = Z_{k-1} Q = [U_k | Z_k], Z_k the null space passed down.

void HcodSolver::factorize(const HqpProblem& problem, int from) {
  const int p = static_cast<int>(levels_.size());
  for (int k = std::max(from, 0); k < p; ++k) factorize_level(problem, k);
}

void HcodSolver::factorize_level(const HqpProblem& problem, int k) {
  Level& level = levels_[k];
  const HqpLevel& data = problem.levels[k];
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
  auto Z = zsource->block(0, zcol, n, r);
  level.Y.leftCols(r) = Z;
  for (int t = 0; t < m; ++t) {
    const int i = level.active[t];
    const int global = level.offset + i;
    level.A_act.row(t) = data.A.row(i);
    level.b_act(t) =
        status_[global] == kUpper ? data.upper(i) : data.lower(i);
  }
  if (m == 0 || r == 0) return;
  // B = M^T = Z^T A_act^T (r x m).
  auto B = level.qr.topLeftCorner(r, m);
  B.noalias() = Z.transpose() * level.A_act.topRows(m).transpose();
  for (int t = 0; t < m; ++t) level.perm[t] = t;
  const double tol = settings_.rank_tolerance;
  int rank = 0;
  const int steps = std::min(r, m);
  for (int j = 0; j < steps; ++j) {
    int best = -1;
    double best_value = tol;
    for (int c = j; c < m; ++c) {
      const double norm = B.col(c).tail(r - j).norm();
      const double scale =
          std::max(row_norm_(level.offset + level.active[level.perm[c]]),
                   std::numeric_limits<double>::min());
      const double relative = norm / scale;
      if (relative > best_value) {
        best_value = relative;
        best = c;
      }
    }
    if (best < 0) break;
    if (best != j) {
      B.col(j).swap(B.col(best));
      std::swap(level.perm[j], level.perm[best]);
    }
    double beta;
    B.col(j).tail(r - j).makeHouseholderInPlace(level.qr_tau(j), beta);
    B(j, j) = beta;
    if (j + 1 < m) {
      B.block(j, j + 1, r - j, m - j - 1)
          .applyHouseholderOnTheLeft(B.col(j).tail(r - j - 1),
                                     level.qr_tau(j), work_.data());
    }
    ++rank;
  }
  level.rank = rank;
  if (rank == 0) return;
  // Y = Z Q (first rank reflectors).
  for (int j = 0; j < rank; ++j) {
    level.Y.block(0, j, n, r - j)
        .applyHouseholderOnTheRight(B.col(j).tail(r - j - 1), level.qr_tau(j),
                                    work_.data());
  }
  // L = R^T in pivoted row order (m x rank), then L = W [T; 0].
  auto L = level.L.topLeftCorner(m, rank);
  for (int c = 0; c < rank; ++c) {
    for (int i = 0; i < m; ++i) L(i, c) = i >= c ? B(c, i) : 0.0;
  }
  for (int j = 0; j < rank; ++j) {
    double beta;
    L.col(j).tail(m - j).makeHouseholderInPlace(level.L_tau(j), beta);
    L(j, j) = beta;
    if (j + 1 < rank) {
      L.block(j, j + 1, m - j, rank - j - 1)
          .applyHouseholderOnTheLeft(L.col(j).tail(m - j - 1), level.L_tau(j),
                                     work_.data());
    }
  }
}

// Hierarchical least-squares solution of the active rows, as the smallest
// correction of the current x level by level (then, if final_min_norm, the
// projection of x onto the range of the active rows).
void HcodSolver::solve_levels() {
  const int p = static_cast<int>(levels_.size());
  for (int k = 0; k < p; ++k) {
    Level& level = levels_[k];
    const Eigen::VectorXd& before = k == 0 ? x_ : levels_[k - 1].x_star;
    level.x_star = before;
    const int m = level.num_active;
    const int rank = level.rank;
    if (rank == 0) continue;
    auto e = rhs_.head(m);
    for (int i = 0; i < m; ++i) {
      const int t = level.perm[i];
      e(i) = level.b_act(t) - level.A_act.row(t).dot(before);
    }
    auto L = level.L.topLeftCorner(m, rank);
    for (int j = 0; j < rank; ++j) {
      e.tail(m - j).applyHouseholderOnTheLeft(L.col(j).tail(m - j - 1),
                                              level.L_tau(j),
                                              work_.data() + rank);
    }
    auto y = work_.head(rank);
    y = e.head(rank);
    L.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().solveInPlace(y);
    level.x_star.noalias() += level.Y.leftCols(rank) * y;
  }
  const Eigen::VectorXd& last = p == 0 ? x_ : levels_[p - 1].x_star;
  x_star_ = last;
  if (settings_.final_min_norm) {
    if (p == 0) {
      x_star_.setZero();
    } else {
      const Level& level = levels_[p - 1];
      const int r = level.dim_in - level.rank;
      if (r > 0) {
        auto Z = level.Y.block(0, level.rank, n_, r);
        auto c = work_.head(r);
        c.noalias() = Z.transpose() * last;
        x_star_.noalias() -= Z * c;
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Lexicographic multipliers of level j: g = grad f_j at x (plus the damping
// term), in the row space of the higher active rows; back substitution
// level by level: lambda_k = P W [T^-T U_k^T g; 0], g -= A_k^T lambda_k.

int HcodSolver::gradient(const HqpProblem& problem, int j,
                         double& worst_value) {
  const int p = static_cast<int>(levels_.size());
  int worst = -1;
  worst_value = 0.0;
  if (j < p) {
    const Level& level = levels_[j];
    g_.setZero();
    double scale = 0.0;
    for (int t = 0; t < level.num_active; ++t) {
      const int global = level.offset + level.active[t];
      const double r = residual(problem, global);
      g_.noalias() += r * level.A_act.row(t).transpose();
      scale += std::abs(r) * row_norm_(global);
    }
    // An own row's multiplier is -r_i: compared in gradient units with the
    // level's least-squares noise, like the higher rows' multipliers.
    const double threshold =
        settings_.multiplier_tolerance * std::max(1.0, scale);
    for (int t = 0; t < level.num_active; ++t) {
      const int global = level.offset + level.active[t];
      if (kind_[global] != kInequality || locked_[global]) continue;
      const double r = residual(problem, global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      const double wrong = status_[global] == kLower ? r : -r;
      if (wrong > tol && wrong * row_norm_(global) > threshold &&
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

int HcodSolver::multipliers(const HqpProblem& problem, int j) {
  const int p = static_cast<int>(levels_.size());
  double worst_value;
  int worst = gradient(problem, j, worst_value);
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_.norm());
  for (int k = std::min(j, p) - 1; k >= 0; --k) {
    Level& level = levels_[k];
    const int m = level.num_active;
    level.lambda.head(m).setZero();
    const int rank = level.rank;
    if (rank == 0) continue;
    auto t = work_.head(rank);
    t.noalias() = level.Y.leftCols(rank).transpose() * g_;
    auto L = level.L.topLeftCorner(m, rank);
    L.topLeftCorner(rank, rank)
        .triangularView<Eigen::Upper>()
        .transpose()
        .solveInPlace(t);
    auto mu = rhs_.head(m);
    mu.setZero();
    mu.head(rank) = t;
    for (int q = rank - 1; q >= 0; --q) {
      mu.tail(m - q).applyHouseholderOnTheLeft(L.col(q).tail(m - q - 1),
                                               level.L_tau(q),
                                               work_.data() + rank);
    }
    for (int i = 0; i < m; ++i) level.lambda(level.perm[i]) = mu(i);
    g_.noalias() -= level.A_act.topRows(m).transpose() * level.lambda.head(m);
    // Sign check for the inequality rows held at (not beyond) their bound.
    for (int a = 0; a < m; ++a) {
      const int global = level.offset + level.active[a];
      if (kind_[global] != kInequality) continue;
      const double r = residual(problem, global);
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

int HcodSolver::verify_multipliers(const HqpProblem& problem, int j) {
  const int p = static_cast<int>(levels_.size());
  const int n = n_;
  double worst_value;
  int worst = gradient(problem, j, worst_value);
  if (worst >= 0) return worst;  // own-level residual of the wrong sign
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_.norm());
  int nf = 0, nb = 0;
  for (int k = 0; k < std::min(j, p); ++k) {
    const Level& level = levels_[k];
    for (int a = 0; a < level.num_active; ++a) {
      const int global = level.offset + level.active[a];
      const double r = residual(problem, global);
      const double tol =
          settings_.feasibility_tolerance * std::max(1.0, row_norm_(global));
      if (kind_[global] != kInequality || std::abs(r) > tol ||
          strong_[global]) {
        fixed_.col(nf++) = level.A_act.row(a).transpose();
      } else {
        bound_.col(nb) = level.A_act.row(a).transpose();
        bound_rows_[nb++] = global;
      }
    }
  }
  if (nb == 0) return -1;
  // Householder QR of the fixed rows (n x nf), rank revealing by column
  // pivoting; apply Q^T to g and to the bound rows.
  int rf = 0;
  for (int q = 0; q < nf; ++q) lambda_(q) = fixed_.col(q).norm();
  while (rf < std::min(nf, n)) {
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
    double beta;
    B2.col(rb).tail(rows - rb).makeHouseholderInPlace(bound_tau_(rb), beta);
    B2(rb, rb) = beta;
    if (rb + 1 < nb) {
      B2.block(rb, rb + 1, rows - rb, nb - rb - 1)
          .applyHouseholderOnTheLeft(B2.col(rb).tail(rows - rb - 1),
                                     bound_tau_(rb), work_.data());
    }
    g2.tail(rows - rb).applyHouseholderOnTheLeft(
        B2.col(rb).tail(rows - rb - 1), bound_tau_(rb), work_.data());
    ++rb;
  }
  if (rb == 0) return -1;
  auto lam = work_.head(rb);
  lam = g2.head(rb);
  B2.topLeftCorner(rb, rb).triangularView<Eigen::Upper>().solveInPlace(lam);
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

void HcodSolver::mark_strong(const HqpProblem& problem, int j,
                             bool from_verify) {
  const double threshold =
      settings_.multiplier_tolerance * std::max(1.0, g_norm_);
  for (int k = 0; k < j; ++k) {
    const Level& level = levels_[k];
    for (int a = 0; a < level.num_active; ++a) {
      const int global = level.offset + level.active[a];
      if (kind_[global] != kInequality || strong_[global]) continue;
      const double r = residual(problem, global);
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
}

// ---------------------------------------------------------------------------

void HcodSolver::report(const HqpProblem& problem, HqpSolution& solution) {
  const int p = static_cast<int>(levels_.size());
  solution.x = x_;
  for (int k = 0; k < p; ++k) {
    const HqpLevel& level = problem.levels[k];
    HqpLevelSolution& out = solution.levels[k];
    const int offset = levels_[k].offset;
    for (int i = 0; i < level.num_rows(); ++i) {
      const int global = offset + i;
      const double value = level.A.row(i).dot(x_);
      const double clamped = std::clamp(value, level.lower(i), level.upper(i));
      out.violation(i) = value - clamped;
      const double tolerance =
          settings_.active_tolerance * std::max(1.0, row_norm_(global));
      if (kind_[global] == kEquality) {
        out.active_set[i] = RowStatus::equality;
      } else if (kind_[global] == kFree) {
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
  // Multipliers of each level's problem for the higher rows.
  for (int j = 0; j < p; ++j) {
    HqpLevelSolution& out = solution.levels[j];
    multipliers(problem, j);
    for (int k = 0; k < j; ++k) {
      const Level& level = levels_[k];
      for (int i = 0; i < level.rows; ++i) {
        const int global = level.offset + i;
        double value = 0.0;
        if (kind_[global] == kEquality) {
          value = std::numeric_limits<double>::quiet_NaN();
        } else if (position_[global] >= 0) {
          const double r = residual(problem, global);
          const double tol = settings_.feasibility_tolerance *
                             std::max(1.0, row_norm_(global));
          value = std::abs(r) > tol || strong_of_level(global, j)
                      ? std::numeric_limits<double>::quiet_NaN()
                      : level.lambda(position_[global]);
        }
        out.multipliers(global) = value;
      }
    }
    out.multipliers.tail(levels_[j].rows) = -out.violation;
  }
}

void HcodSolver::solve(const HqpProblem& problem, HqpSolution& solution) {
  if (reject_invalid(problem, solution)) return;
  prepare(problem, solution);
  const int p = static_cast<int>(levels_.size());
  const int total = static_cast<int>(kind_.size());
  bool warm = warm_n_ == n_ && warm_layout_ == layout_;
  for (int k = 0; k < p; ++k) levels_[k].num_active = 0;
  for (int g = 0; g < total; ++g) {
    const HqpLevel& level = problem.levels[level_of_[g]];
    const int i = local_of_[g];
    row_norm_(g) = level.A.row(i).norm();
    const double lo = level.lower(i), up = level.upper(i);
    status_[g] = kInactive;
    position_[g] = -1;
    if (lo == up) {
      kind_[g] = kEquality;
      activate(g, kEq);
    } else if (lo == -kInfinity && up == kInfinity) {
      kind_[g] = kFree;
    } else {
      kind_[g] = kInequality;
      if (warm) {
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
  solution.status = HqpStatus::optimal;
  solution.message.clear();
  int iterations = 0;
  int dirty = 0;
  bool first = true;
  const double ftol = settings_.feasibility_tolerance;
  for (;;) {
    factorize(problem, dirty);
    dirty = p;
    if (first) x_.setZero();
    solve_levels();
    const Eigen::VectorXd& target = x_star_;
    if (!target.allFinite()) {
      solution.status = HqpStatus::numerical_failure;
      solution.message = "non-finite hierarchical least-squares solution";
      break;
    }
    if (first) {
      x_ = target;
      first = false;
    } else {
      // Step towards x*; the first satisfied inactive row it would violate
      // blocks it.
      d_ = target - x_;
      double tau = 1.0;
      int blocking = -1;
      std::uint8_t side = kInactive;
      for (int g = 0; g < total; ++g) {
        if (kind_[g] != kInequality || status_[g] != kInactive) continue;
        const HqpLevel& level = problem.levels[level_of_[g]];
        const int i = local_of_[g];
        const double tol = ftol * std::max(1.0, row_norm_(g));
        const double ax = level.A.row(i).dot(x_);
        const double ad = level.A.row(i).dot(d_);
        const double lo = level.lower(i), up = level.upper(i);
        if (ax < lo - tol || ax > up + tol) continue;  // already violated
        if (ax + ad < lo - tol) {
          const double t = std::clamp((lo - ax) / ad, 0.0, 1.0);
          if (t < tau) {
            tau = t;
            blocking = g;
            side = kLower;
          }
        } else if (ax + ad > up + tol) {
          const double t = std::clamp((up - ax) / ad, 0.0, 1.0);
          if (t < tau) {
            tau = t;
            blocking = g;
            side = kUpper;
          }
        }
      }
      if (blocking >= 0) {
        if (iterations >= settings_.max_iterations) goto limit;
        // Anti-cycling: a row that blocks right after its removal (tau ~ 0)
        // kLockAfter times is kept active from then on (round-off can make
        // its multiplier flip sign on every removal).
        if (blocking == last_removed_ && tau <= 1e-6 &&
            ++removals_[blocking] >= kLockAfter) {
          locked_[blocking] = 1;
        }
        last_removed_ = -1;
        x_.noalias() += tau * d_;
        activate(blocking, side);
        dirty = level_of_[blocking];
        ++iterations;
        continue;
      }
      x_ = target;
    }
    {
      // Most violated inactive row of the highest level with a violation.
      int add = -1;
      std::uint8_t side = kInactive;
      double worst = 0.0;
      int add_level = p;
      for (int g = 0; g < total; ++g) {
        if (level_of_[g] > add_level) break;
        if (kind_[g] != kInequality || status_[g] != kInactive) continue;
        const HqpLevel& level = problem.levels[level_of_[g]];
        const int i = local_of_[g];
        const double tol = ftol * std::max(1.0, row_norm_(g));
        const double ax = level.A.row(i).dot(x_);
        const double scale = std::max(row_norm_(g), 1e-300);
        if (ax < level.lower(i) - tol) {
          const double v = (level.lower(i) - ax) / scale;
          if (v > worst) {
            worst = v;
            add = g;
            side = kLower;
            add_level = level_of_[g];
          }
        } else if (ax > level.upper(i) + tol) {
          const double v = (ax - level.upper(i)) / scale;
          if (v > worst) {
            worst = v;
            add = g;
            side = kUpper;
            add_level = level_of_[g];
          }
        }
      }
      if (add >= 0) {
        if (iterations >= settings_.max_iterations) goto limit;
        last_removed_ = -1;
        activate(add, side);
        dirty = level_of_[add];
        ++iterations;
        continue;
      }
    }
    {
      // Wrong-signed multipliers, level by level from the top.
      int remove = -1;
      const int last = settings_.final_min_norm ? p : p - 1;
      std::fill(strong_.begin(), strong_.end(), 0);
      for (int j = 0; j <= last && remove < 0; ++j) {
        remove = multipliers(problem, j);
        bool from_verify = false;
        // HCOD multipliers of dependent fixed rows are not unique: confirm.
        if (remove >= 0) {
          remove = verify_multipliers(problem, j);
          from_verify = true;
        }
        if (remove < 0 && j < p) mark_strong(problem, j, from_verify);
      }
      if (remove < 0) break;  // optimal
      if (iterations >= settings_.max_iterations) goto limit;
      // Anti-cycling (see the blocking step): remember the removed row.
      deactivate(remove);
      last_removed_ = remove;
      dirty = level_of_[remove];
      ++iterations;
      continue;
    }
  limit:
    solution.status = HqpStatus::iteration_limit;
    solution.message = "HCOD active search stopped after " +
                       std::to_string(iterations) + " iterations";
    if (p > 0) {
      solution.message += " (" + level_label(problem, 0) + " .. " +
                          level_label(problem, p - 1) + ")";
    }
    break;
  }
  solution.iterations = iterations;
  report(problem, solution);
  if (solution.status == HqpStatus::optimal) {
    for (const HqpLevel& level : problem.levels) {
      if (level.damping > 0.0) {
        solution.message = "damping is not supported by HcodSolver: ignored";
        break;
      }
    }
  }
  if (settings_.auto_warm_start && solution.status == HqpStatus::optimal) {
    warm_n_ = n_;
    warm_layout_ = layout_;
    warm_ = status_;
  } else if (!settings_.auto_warm_start) {
    reset();
  }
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
