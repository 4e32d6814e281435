#pragma once

#include <Eigen/Core>
#include <vector>

#include "foothold/hqp/solution.hpp"

namespace foothold::hqp {

enum class QpStatus {
  optimal,
  infeasible,       ///< No point satisfies the constraints.
  iteration_limit,  ///< DenseQpSettings::max_iterations active-set changes.
  invalid_input,    ///< Sizes inconsistent, or H not positive definite on
                    ///< the null space of C_eq.
};

struct DenseQpSettings {
  int max_iterations = 1000;  ///< Cap on active-set changes per solve.
  /// A row is violated when its bound residual, divided by the row norm,
  /// is below -feasibility_tolerance.
  double feasibility_tolerance = 1e-10;
  /// Equality rows whose component outside the span of the previous ones
  /// is below this fraction of the largest row norm are redundant (and must
  /// then be consistent).
  double equality_rank_tolerance = 1e-10;
  /// A constraint is linearly dependent on the active ones when the norm of
  /// its component outside their span (in the H^-1 metric) is below this
  /// fraction of its full norm.
  double dependence_tolerance = 1e-9;
  /// A violated row that is linearly dependent on the active ones, with no
  /// active multiplier able to make room, proves infeasibility, unless its
  /// violation (distance units) is below this: then it is attributed to
  /// round-off on a row implied by the active ones and skipped.
  double negligible_violation = 1e-7;
  /// Added to the diagonal of the reduced Hessian Z_eq^T H Z_eq before
  /// factorisation. Goldfarb-Idnani needs it positive definite; a tiny value
  /// makes a semi-definite H usable at the price of an O(regularization)
  /// bias of the optimum. objective() excludes it.
  double hessian_regularization = 0.0;
};

/// Dense strictly convex QP, Goldfarb-Idnani dual active-set method:
///
///   min 1/2 x^T H x + g^T x   s.t.  C_eq x = d_eq,  lower <= C_in x <= upper.
///
/// Two-sided rows are native: each inequality row is active at most at one
/// side. Bounds may be +-infinity. The method starts from the unconstrained
/// minimum (or from a warm-start active set), adds the most violated
/// constraint and drops constraints whose multiplier would turn negative,
/// maintaining x optimal for the active set throughout. Linearly dependent
/// active constraints are handled by the method's pure dual steps.
/// Equalities are eliminated first (x = x_p + Z_eq y, from a column-pivoted
/// QR of C_eq^T, which also detects redundant and inconsistent rows), so the
/// active-set loop runs on n - rank(C_eq) variables.
///
/// Memory: resize() sets capacities; solve() on any problem within them does
/// not allocate. Problem matrices are passed as Eigen::Ref: pass MatrixXd /
/// VectorXd (or column-major blocks) to avoid a temporary copy.
class DenseQpSolver {
 public:
  DenseQpSolver() = default;
  DenseQpSolver(int max_variables, int max_equalities, int max_inequalities);

  /// Preallocates for n <= max_variables, n_eq <= max_equalities,
  /// n_in <= max_inequalities. Drops the warm start.
  void resize(int max_variables, int max_equalities, int max_inequalities);

  DenseQpSettings& settings() { return settings_; }
  const DenseQpSettings& settings() const { return settings_; }

  /// H: n x n symmetric, positive definite on the null space of C_eq (only
  /// its lower triangle is read).
  /// g: n. C_eq: n_eq x n, d_eq: n_eq. C_in: n_in x n, lower/upper: n_in.
  /// Grows the capacities (allocating) if the problem exceeds them.
  QpStatus solve(const Eigen::Ref<const Eigen::MatrixXd>& H,
                 const Eigen::Ref<const Eigen::VectorXd>& g,
                 const Eigen::Ref<const Eigen::MatrixXd>& C_eq,
                 const Eigen::Ref<const Eigen::VectorXd>& d_eq,
                 const Eigen::Ref<const Eigen::MatrixXd>& C_in,
                 const Eigen::Ref<const Eigen::VectorXd>& lower,
                 const Eigen::Ref<const Eigen::VectorXd>& upper);

  /// Re-solves the last (optimal) problem with a new linear term g (n),
  /// reusing its factorisation and active set: O(n^2) when the active set
  /// does not change. invalid_input if the last solve was not optimal.
  QpStatus resolve(const Eigen::Ref<const Eigen::VectorXd>& g);

  /// Warm start: initial status of inequality row j (inactive by default).
  /// Rows whose constraint is dependent or whose multiplier comes out
  /// negative are discarded by solve(); equalities are always active.
  void set_warm_start(int row, RowStatus status);
  void clear_warm_start();
  /// Seeds the next solve with the active set just found.
  void warm_start_from_last_solution();

  QpStatus status() const { return status_; }
  int num_variables() const { return n_; }
  /// n; the last iterate (optimal when status() == optimal).
  Eigen::Ref<const Eigen::VectorXd> x() const { return x_.head(n_); }
  double objective() const { return objective_; }
  int iterations() const { return iterations_; }
  /// n_eq; sign such that H x + g = C_eq^T y_eq + C_in^T y_in; redundant
  /// equality rows get 0.
  Eigen::Ref<const Eigen::VectorXd> equality_multipliers() const {
    return y_eq_.head(n_eq_);
  }
  /// n_in; >= 0 at a lower bound, <= 0 at an upper bound, 0 if inactive.
  Eigen::Ref<const Eigen::VectorXd> inequality_multipliers() const {
    return y_in_.head(n_in_);
  }
  /// Status of inequality row j at the last solution.
  RowStatus inequality_status(int row) const { return row_status_[row]; }

 private:
  // A "half" is one side of inequality row j: 2 j at its lower bound,
  // 2 j + 1 at its upper bound, each written normal^T y >= bound in the
  // reduced variables y (x = x_particular + Z_eq y).
  static int row_of_half(int half) { return half / 2; }
  static bool is_upper_half(int half) { return (half & 1) == 1; }
  void load_normal(int half);         // -> normal_, normal_bound_
  double half_slack(int half) const;  // normal^T y - bound

  /// Null-space elimination of the equalities; false if inconsistent.
  bool eliminate_equalities(const Eigen::Ref<const Eigen::MatrixXd>& H,
                            const Eigen::Ref<const Eigen::MatrixXd>& C_eq,
                            const Eigen::Ref<const Eigen::VectorXd>& d_eq);
  /// y <- Q y (transpose = false) or Q^T y, Q from the equality QR.
  void apply_equality_q(Eigen::Ref<Eigen::VectorXd> y, bool transpose) const;
  bool factorize_hessian(const Eigen::Ref<const Eigen::MatrixXd>& H);
  /// Appends normal_ (false if dependent); d_ = J^T normal_ may be reused.
  bool add_to_factorization(bool d_is_current = false);
  void remove_from_factorization(int position);
  void solve_on_active_set();  // y, active multipliers from scratch
  void restore_dual_feasibility();
  QpStatus run_active_set();  // main Goldfarb-Idnani loop, then finish()
  /// solve's steps: the reduced problem in the equalities' null space (g_, normals_, bounds);
  /// the warm start's rows entering first.
  void reduce_problem(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                      const Eigen::Ref<const Eigen::VectorXd>& lower, const Eigen::Ref<const Eigen::VectorXd>& upper);
  void activate_warm_start();
  /// run_active_set's steps: the most violated inactive half-constraint (-1: none); its
  /// entry (primal and dual steps until it is active or skipped as dependent), false when
  /// the QP stops (iteration limit, infeasible: status_ set).
  int most_violated_half();
  bool enter_half(int entering);
  void finish(QpStatus status);

  DenseQpSettings settings_;
  int max_n_ = 0, max_eq_ = 0, max_in_ = 0;
  int n_ = 0, n_eq_ = 0, n_in_ = 0;  // the problem's sizes
  int n_reduced_ = 0;                // n - rank(C_eq)

  // Equalities: C_eq^T P = Q R by Householder QR with column pivoting
  // (reflectors in eq_reflectors_, R in eq_qr_), Z_eq = trailing columns of
  // Q, x_particular the minimum-norm solution of C_eq x = d_eq.
  Eigen::MatrixXd eq_qr_, eq_reflectors_, z_eq_, hz_, reduced_hessian_;
  Eigen::VectorXd eq_beta_, x_particular_, hx_particular_, g_full_;
  Eigen::MatrixXd hessian_;  // copy of H
  std::vector<int> eq_permutation_;
  int eq_rank_ = 0;

  // Inequalities: original normals C_in^T, reduced normals Z_eq^T C_in^T as
  // columns (contiguous access), row norms of C_in, shifted bounds.
  Eigen::MatrixXd full_normals_, normals_;
  Eigen::VectorXd row_norms_, lower_, upper_, g_;

  // Factorisation: J = L^-T Q and upper triangular R with L^-1 N = Q [R; 0],
  // N the active normals (Goldfarb-Idnani notation).
  Eigen::MatrixXd chol_, J_, R_;
  Eigen::VectorXd normal_, reflector_, d_, step_primal_, step_dual_, work_;
  double normal_bound_ = 0.0;

  std::vector<int> active_;  // halves, in factorisation order
  int num_active_ = 0;
  Eigen::VectorXd active_mult_;    // multiplier per active position
  std::vector<char> half_active_;  // per half: 0 no, 1 active, 2 skipped
  std::vector<RowStatus> warm_start_, row_status_;

  Eigen::VectorXd y_, x_, y_eq_, y_in_;  // y_ reduced iterate, x_ = full
  double objective_ = 0.0;
  int iterations_ = 0;
  QpStatus status_ = QpStatus::invalid_input;
};

}  // namespace foothold::hqp
