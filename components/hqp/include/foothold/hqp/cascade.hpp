#pragma once

#include <Eigen/Core>
#include <vector>

#include "foothold/hqp/dense_qp.hpp"
#include "foothold/hqp/hqp_solver.hpp"

namespace foothold::hqp {

struct CascadeSettings {
  int max_iterations_per_level = 1000;  ///< Active-set changes per QP.
  /// Added to the Hessian of every level in null-space coordinates so that
  /// Goldfarb-Idnani applies to levels with a semi-definite objective. It
  /// biases each level's optimum by O(regularization * ||step||^2) and
  /// prefers small steps among equivalent optima.
  double regularization = 1e-9;
  /// Extra re-solves of each level with the regularisation re-centred at
  /// the previous iterate (proximal point), shrinking its bias.
  int proximal_iterations = 1;
  /// An inequality row whose optimal violation exceeds this (times
  /// max(1, ||a_i||)) becomes an equality for the lower levels; below it
  /// the row stays an inequality with its bounds widened to the achieved
  /// value.
  double violation_tolerance = 1e-8;
  /// Rank threshold of the null-space update, relative to the norms of the
  /// rows being eliminated: a row whose component outside the span of the
  /// already fixed rows is below this is treated as redundant.
  double rank_tolerance = 1e-9;
  /// Used only for reporting RowStatus at the returned x.
  double active_tolerance = 1e-7;
  /// After the last level, minimise ||x||^2 over the set of lexicographic
  /// optima. Disable when the last user level already pins x down.
  bool final_min_norm = true;
  /// Keep each level's active set and reuse it in the next solve().
  bool auto_warm_start = true;
};

/// Cascade of QPs: level k is solved as one dense QP in z-coordinates,
/// x = x_{k-1} + Z_{k-1} z, where Z_{k-1} (n x r, orthonormal) spans the
/// null space of every row fixed so far (equality rows of higher levels and
/// the higher inequality rows they could not satisfy), from a column-pivoted
/// Householder QR, which also removes redundant rows. Inequality rows of level
/// k get one free slack w_i each (a_i x - w_i in [lower_i, upper_i], min
/// ||w||^2). Satisfied higher inequality rows remain constraints of the QP. QP
/// variables: r + (inequality rows of level k); levels without any
/// inequality are solved by Cholesky instead.
///
/// Warm start: each level's QP active set is kept for the next solve() (see
/// auto_warm_start). solve() does not allocate once a problem of the same
/// layout (levels, rows per level, which rows are equalities) was solved.
class CascadeHqpSolver final : public HqpSolver {
 public:
  CascadeHqpSolver() = default;
  explicit CascadeHqpSolver(const CascadeSettings& settings)
      : settings_(settings) {}

  CascadeSettings& settings() { return settings_; }
  const CascadeSettings& settings() const { return settings_; }

  void solve(const HqpProblem& problem, HqpSolution& solution) override;
  void set_warm_start(const HqpSolution& previous) override;
  void reset() override;

 private:
  enum class RowKind : std::uint8_t { free, equality, inequality };

  void prepare(const HqpProblem& problem, HqpSolution& solution);
  /// prepare's steps: each row's kind, norm and (effective) bounds, returning the number of
  /// inequality rows (and the largest level's); the work buffers for those sizes.
  int classify_rows(const HqpProblem& problem, int& max_level_inequalities);
  void size_buffers(int n, int max_level_rows, int max_level_inequalities, int total_inequalities);
  bool warm_start_matches(const HqpProblem& problem) const;
  /// QP of level k (or of the final min-norm level when k == num levels,
  /// or with `recentre` the min-norm step over levels 0..k-1); false if it
  /// could not be solved (status set in `solution`).
  bool solve_level(const HqpProblem& problem, int k, HqpSolution& solution,
                   bool recentre = false);
  /// solve_level's steps. How many equality rows and slacks a level brings (its equality
  /// rows projected into AZ_, their residuals in residual_).
  struct LevelShape {
    int num_equalities = 0;
    int num_slacks = 0;
    bool only_equalities = false;
  };
  LevelShape level_shape(const HqpProblem& problem, int k);
  /// H_ and g_ of the level's QP in (z, w); returns the regularisation added to H.
  double level_objective(const HqpProblem& problem, int k, bool final_level, const LevelShape& shape,
                         int num_qp_variables);
  /// The regularised least-squares minimiser (step_, with the proximal passes) of a level
  /// without own inequality rows; true when it keeps the higher inequality rows inside their
  /// bounds (then it is the QP's solution). `factorized`: whether H was positive definite.
  bool least_squares_step(const HqpProblem& problem, int k, double regularization, int proximal_passes,
                          bool& factorized);
  /// The QP's inequality rows (C_in_, lower_, upper_); returns their number.
  int level_qp_rows(const HqpProblem& problem, int k, bool final_level, int num_qp_variables,
                    const std::vector<RowStatus>& warm);
  /// Solves the level's QP (once more with a finer dependence test if it seems infeasible),
  /// then its proximal passes; false with the status set in `solution`.
  bool solve_level_qp(const HqpProblem& problem, int k, int num_qp_variables, int num_rows,
                      double regularization, int proximal_passes, HqpSolution& solution);
  /// The QP rows' statuses as the next warm start, and level k's multipliers (if asked).
  void store_level_result(const HqpProblem& problem, int k, int num_rows, std::vector<RowStatus>& next_warm,
                          Eigen::VectorXd* multipliers);
  enum class FastLevel { accepted, rejected };
  /// Level k when it is feasible (the usual case for the walking stack's
  /// first levels): its equality rows are eliminated exactly (pivoted QR of
  /// (A_eq Z)^T, min-norm correction), then a QP without slacks,
  /// min ||z||^2 under its inequality rows and the higher satisfied ones,
  /// gives the min-norm step. `rejected` (state restored) when the level
  /// turns out infeasible: the slack formulation then decides.
  FastLevel solve_feasible_level(const HqpProblem& problem, int k,
                                 HqpSolution& solution);
  /// solve_feasible_level's steps: the pivoted QR of level k's equality rows (in
  /// fixed_columns_, c = R11^-T e_1 in eq_rhs_); its rank, or -1 when the level cannot be
  /// solved that way (more equalities than freedom, dependent rows that disagree).
  int factor_level_equalities(const HqpProblem& problem, int k);
  /// The smallest step in the remaining freedom that brings the higher inequality rows back
  /// inside their bounds (its QP rows: num_rows); false when the level is infeasible.
  bool restore_higher_rows(const HqpProblem& problem, int k, HqpSolution& solution, int& num_rows);
  /// Global row g outside its (widened) bounds at x_.
  bool outside_bounds(const HqpProblem& problem, int g) const;
  /// Columns first.. first+m-1 of fixed_columns_ (r rows) = (A_rows Z)^T
  /// for the rows gathered as the first m columns of gather_ (one matrix
  /// product).
  void project_gathered(int m, int first);
  /// Householder QR with column pivoting of fixed_columns_ (r x m) in
  /// place (R above, reflectors below the diagonal, taus in eq_tau_; the
  /// pivots also permute eq_rhs_ and eq_perm_), stopped when the largest
  /// remaining column norm is <= threshold. Returns the rank.
  int pivoted_qr(int m, double threshold);
  /// Z <- Z H_0 .. H_{rank-1} (reflectors of pivoted_qr), then drops the
  /// first rank columns: the null space of the factorised rows.
  void eliminate_columns(int rank);
  /// True when `point` keeps every unfixed inequality row among the global
  /// rows 0..end-1 inside its (widened) bounds.
  bool inequality_rows_hold(const HqpProblem& problem, int end,
                            const Eigen::VectorXd& point) const;
  /// True when x + Z step keeps every unfixed inequality row of the levels
  /// above k inside its (widened) bounds.
  bool higher_rows_hold(const HqpProblem& problem, int k,
                        const Eigen::Ref<const Eigen::VectorXd>& step);
  /// True when the equality rows of level k alone leave no freedom: their
  /// projection AZ (num_equalities x r) has full column rank with a margin
  /// that the rank-revealing QR of fix_rows would also see. `normal` is
  /// (AZ)^T AZ (r x r, before any regularisation).
  bool equalities_pin_x(const HqpProblem& problem, int k, int num_equalities,
                        const Eigen::Ref<const Eigen::MatrixXd>& normal);
  void fix_rows(const HqpProblem& problem, int k);
  /// out = a Z (1 x r), skipping the product while Z is the identity.
  void project_row(
      const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& a,
      Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> out) const;
  void report_level(const HqpProblem& problem, int k, HqpSolution& solution);
  /// row_value_ of level k's rows = A_k x (one matrix-vector product).
  void level_values(const HqpProblem& problem, int k);
  // Bounds, global row and warm start of QP inequality `row`, for the global row `g` whose
  // value at the current x is `value`.
  void set_qp_row(int row, int g, double value, const std::vector<RowStatus>& warm);

  CascadeSettings settings_;
  DenseQpSolver qp_;

  // Global row g = level_offset_[k] + row.
  std::vector<int> level_offset_;
  std::vector<RowKind> row_kind_;
  std::vector<char> row_fixed_;            // eliminated by the null space
  Eigen::VectorXd lower_eff_, upper_eff_;  // bounds widened to achievable
  Eigen::VectorXd row_norm_;   // ||a_g|| per global row
  Eigen::VectorXd row_value_;  // a_g x, filled by level_values()
  std::vector<int> global_of_qp_row_;      // QP inequality row -> global

  Eigen::VectorXd x_;
  Eigen::MatrixXd Z_;          // n x r null-space basis (capacity n x n)
  int rank_ = 0;               // r
  bool z_is_identity_ = true;  // no row fixed yet

  // QP data, sized to capacity and used through top-left blocks.
  Eigen::MatrixXd AZ_, H_, C_in_, no_rows_;
  Eigen::VectorXd g_, g_base_, lower_, upper_, no_entries_, residual_, z_prev_,
      step_;
  int qp_max_variables_ = -1, qp_max_inequalities_ = -1;
  Eigen::MatrixXd fixed_columns_;  // (a_i Z)^T of the rows fixed at a level
  Eigen::VectorXd row_work_;
  // solve_feasible_level(): QR taus, right-hand sides, pivots, backup.
  Eigen::VectorXd eq_tau_, eq_rhs_, x_backup_;
  Eigen::VectorXd qr_norm2_, qr_exact2_;  // pivoted_qr(): column norms^2
  std::vector<int> eq_perm_;
  Eigen::MatrixXd z_backup_;
  Eigen::MatrixXd gather_;                 // n x rows: a_i^T as columns
  Eigen::VectorXd reflector_work_;         // n: apply_reflectors_on_the_right
  bool level_eliminated_ = false;  // solve_feasible_level fixed the rows
  bool level_pins_x_ = false;      // equalities_pin_x held for the level
  // Cholesky factors (equalities_pin_x, least-squares levels), the inverse
  // of equalities_pin_x, the trial point of higher_rows_hold.
  Eigen::MatrixXd factor_work_, pin_inverse_;
  Eigen::VectorXd x_trial_;
  std::vector<int> single_entry_column_;  // detail::single_entry_rows() result
  int projected_equalities_ = 0;   // AZ_ rows valid for fix_rows
  bool x_is_min_norm_ = true;      // x = min-norm point of the levels so far

  // Warm start: per level, status of the global rows 0..offset(k+1) in that
  // level's QP.
  std::vector<std::vector<RowStatus>> warm_;
  std::vector<int> warm_layout_;  // rows per level of the warm start
  std::vector<RowStatus> no_warm_;  // always empty
};

}  // namespace foothold::hqp
