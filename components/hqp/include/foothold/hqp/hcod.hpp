#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "foothold/hqp/hqp_solver.hpp"

namespace foothold::hqp {

struct HcodSettings {
  /// Cap on active-set changes (additions + removals) per solve.
  int max_iterations = 1000;
  /// A row is satisfied when its bound residual is within this times
  /// max(1, ||a_i||); also the threshold above which an active row counts as
  /// violated (its multiplier for the lower levels is then free).
  double feasibility_tolerance = 1e-9;
  /// Rank threshold of the HCOD: an active row whose component outside the
  /// span of the higher (and previously pivoted same-level) active rows is
  /// below this fraction of ||a_i|| is dependent; it then only enters its
  /// level's least-squares residual.
  double rank_tolerance = 1e-9;
  /// Wrong-signed multipliers are removed only if |lambda_i| ||a_i|| exceeds
  /// this times max(1, ||gradient of the level||).
  double multiplier_tolerance = 1e-10;
  /// Used only for reporting RowStatus at the returned x.
  double active_tolerance = 1e-7;
  /// Virtual last level min ||x||^2 over the lexicographic optimum.
  bool final_min_norm = true;
  /// Keep the final active set and start the next solve() from it.
  bool auto_warm_start = true;
  /// Cold searches (no warm start) first activate the rows violated at the first iterate,
  /// all at once, instead of one per iteration (a crash start; see README.md: ~21 % fewer
  /// instructions over random hierarchies, 53 % on the walking-sized bench's cold solve).
  /// Only the path changes: the optimal violations are the same (and x, when
  /// final_min_norm makes it unique).
  bool crash_start = true;
  /// Before the crash start, cold undamped searches solve min ||x||^2 with the rows of the
  /// leading levels as hard constraints, level by level while they are feasible together, by
  /// the dual active-set method of Goldfarb and Idnani on the HCOD's own factors (see
  /// README.md, "Dual start"). It adds one row per iteration and drops rows only when their
  /// multiplier for min ||x||^2 would change sign: the TSID-sized bench level (19 active
  /// inequality rows at the optimum) takes 27 iterations instead of the primal search's 81.
  /// Only the path changes, as with the crash start.
  bool dual_start = true;
};

/// Hierarchical active-set solver on a hierarchical complete orthogonal
/// decomposition (Escande, Mansard, Wieber, IJRR 2014). One primal active
/// search over all levels: each iteration computes the hierarchical
/// least-squares solution of the active rows (equalities plus inequalities
/// held at a bound), steps towards it, activates the first blocking row or,
/// after a full step, the most violated row of the highest level with a
/// violation, and otherwise removes the worst wrong-signed lexicographic
/// multiplier. See README.md ("HCOD algorithm") for details.
class HcodSolver final : public HqpSolver {
 public:
  HcodSolver() = default;
  explicit HcodSolver(const HcodSettings& settings) : settings_(settings) {}

  HcodSettings& settings() { return settings_; }
  const HcodSettings& settings() const { return settings_; }

  void solve(const HqpProblem& problem, HqpSolution& solution) override;
  /// Of the last solve's iterations, those of the dual start (see HcodSettings::dual_start).
  int dual_start_iterations() const { return dual_iterations_; }
  void set_warm_start(const HqpSolution& previous) override;
  void reset() override;

 private:
  enum : std::uint8_t { kFree, kEquality, kInequality };
  enum : std::uint8_t { kInactive = 0, kLower = 1, kUpper = 2, kEq = 3 };

  struct Level {
    int rows = 0, offset = 0;
    std::vector<int> active;  // local row indices, size num_active
    int num_active = 0;
    Eigen::MatrixXd A_act;       // m x n, active rows
    Eigen::VectorXd b_act;       // m, active bound
    Eigen::MatrixXd qr;          // n x m, pivoted QR of (A_act Z)^T
    Eigen::VectorXd qr_tau;      // m
    std::vector<int> perm;       // pivoted position -> active position
    int dim_in = 0;              // columns of Z_{k-1}
    int rank = 0;
    Eigen::MatrixXd Y;           // n x n: Z_{k-1} Q; [U_k | Z_k] (when y_formed)
    bool y_formed = true;        // else Q_k only as the reflectors in qr (see form_y)
    // U_{<k}^T A_act^T (n - dim_in rows, stacked coordinates; see decompose_level), valid
    // while `coupled`: computed when all the higher Y's were unformed, until a row update.
    Eigen::MatrixXd coupling;
    bool coupled = false;
    // Y unformed, but Y.leftCols(dim_in) holds Z_{k-1} (see decompose_level: a level with
    // more active rows than freedom left, e.g. a posture level).
    bool z_explicit = false;
    // Without dependent rows (!w_mode): L = A_p U, lower triangular
    // (rank == m). Otherwise A_p U = W [T; 0], T in L's upper triangle.
    Eigen::MatrixXd L;           // m x m
    Eigen::VectorXd L_tau;       // m
    Eigen::MatrixXd W;           // m x m, orthogonal (w_explicit)
    bool w_mode = false, w_explicit = false;
    Eigen::VectorXd x_star;      // n: hierarchical solution of levels 0..k
    Eigen::VectorXd lambda;      // m: multipliers per active position
  };

  bool prepare(const HqpProblem& problem, HqpSolution& solution);
  /// prepare's steps for a new layout: the levels' factors (returns the number of rows) and
  /// the search's work buffers.
  int allocate_levels(const HqpProblem& problem);
  void allocate_work(int total);
  /// Active search over levels 0..num_levels-1 (then min ||x||^2 if
  /// min_norm), level `damped` (the last one, or -1) damped towards ref_.
  /// False when stopped (status and message set in `solution`).
  bool search(const HqpProblem& problem, int num_levels, bool min_norm,
              int damped, int& iterations, HqpSolution& solution);
  /// search's steps. A row entering or leaving the active set, at which bound, and the step
  /// length that reaches it (blocking rows).
  struct RowChange {
    int row = -1;
    std::uint8_t side = 0;
    double tau = 1.0;
  };
  /// The initial active set (equalities; with `warm`, the previous bounds); returns the
  /// number of rows of levels 0..num_levels-1.
  int start_search(const HqpProblem& problem, int num_levels, bool min_norm, int damped, bool warm);
  /// The first satisfied inactive row that the step towards x* (d_, ad_) would violate.
  RowChange blocking_row(int total) const;
  /// The most violated inactive row of the highest level with a violation, at x_.
  RowChange most_violated_row(int total) const;
  /// The row of the first wrong-signed multiplier, level by level from the top (-1: none).
  int wrong_signed_row(const HqpProblem& problem, HqpSolution& solution);
  /// Takes `remove` out of the active set (or switches its bound); returns the first level
  /// whose factors changed.
  int leave_active_set(int remove);
  /// Sets the iteration-limit status and message; returns false.
  bool stop_at_limit(const HqpProblem& problem, int iterations, HqpSolution& solution) const;
  /// After level k was solved with its damping: its rows keep their
  /// achieved values for the lower levels (effective bounds lo_, up_).
  void keep_achieved(const HqpProblem& problem, int k);
  void damped_step(int k);
  /// e = b_act - A_act x over level k's active rows, in pivoted order; rhs_.head(m).
  Eigen::VectorBlock<Eigen::VectorXd> active_residual(const Level& level, const Eigen::VectorXd& x);
  /// solution.levels[j].multipliers from levels_[*].lambda (computed first
  /// unless `compute` is false).
  void report_multipliers(const HqpProblem& problem, int j,
                          HqpSolution& solution, bool compute = true);
  void factorize(const HqpProblem& problem, int from);
  /// decompose_level, then form_y unless lazy_y_ (or the last level of an undamped search).
  void factorize_level(const HqpProblem& problem, int k);
  /// Level k's QR and L (or W [T; 0]) factors; Y_k stays as Q_k's reflectors.
  void decompose_level(const HqpProblem& problem, int k);
  /// decompose_level's steps: the active rows of level k (A_act, b_act); B = Z^T A_act^T into
  /// level.qr (Z: the higher levels' null space, `zsource` from column `zcol`, or their
  /// reflectors); B's pivoted Householder QR, returning its rank.
  void gather_active_rows(const HqpProblem& problem, int k);
  void project_active_rows(int k, int r, const Eigen::MatrixXd& zsource, int zcol);
  int pivoted_level_qr(Level& level, int r, int m);
  void solve_levels();
  /// Exact check of level j's sign-constrained multipliers, used when the
  /// HCOD ones have a wrong sign (they are not unique when the fixed rows
  /// are dependent): projects out the span of the fixed rows. Returns the
  /// worst wrong-signed row or -1.
  int verify_multipliers(int j);
  /// verify_multipliers' steps: the active rows above j sorted into fixed_rows_ (nf) and
  /// bound_ / bound_rows_ (nb); the fixed rows' pivoted QR (cached within a search), applied to
  /// g_ and the bound rows, returning its rank; the bound rows' least-squares multipliers on
  /// its complement (work_.head(rank)), returning their rank.
  void split_fixed_and_bound_rows(int j, int& nf, int& nb);
  int factor_fixed_rows(int nf, int nb);
  int bound_row_multipliers(int rf, int nb);
  /// g_ = gradient of level j at x; returns the own-level row whose residual
  /// has the wrong sign (worst), or -1.
  int gradient(int j, double& worst_value);
  /// Lexicographic multipliers of level j's problem (j == num levels: the
  /// min-norm level). Returns the global row with the worst wrong sign, -1
  /// if none; fills levels_[*].lambda for the higher levels.
  int multipliers(int j);
  /// Factor updates after activate(global) / the removal of active
  /// position `position` of level k, by Givens rotations and reflectors.
  /// Return the first level to refactorise: its own when no update applies,
  /// the next one when Z_k changed, p_ when nothing else changed.
  /// `known_c`, when given, holds Y_k^T a of the new row already (the dual start's step).
  int append_row(const HqpProblem& problem, int global,
                 const Eigen::VectorXd* known_c = nullptr);
  int remove_row(int k, int position);
  /// After a removal from level k (with dependent rows) left only rank - 1 directions of U
  /// spanned (T singular): moves the lost direction of U into Z_k and refactors the
  /// level's small T and W (a pivoted QR of T^T, a QR of the rest) instead of rebuilding
  /// the level. Returns k + 1, or k (rebuild) when the lost direction is not below the
  /// rank tolerance.
  int deflate_rank(int k);
  /// Level k (W explicit, m rows with the new last one at pivoted position m - 1, whose row
  /// of A_p U is l; l's entries past `rank` multiply columns the old rows do not reach):
  /// W <- diag(W, 1), then Givens rotations of l against the rows of T (l.size() columns)
  /// zero l's first rank entries, W's columns following.
  void rotate_into_w_factor(Level& level, int m, Eigen::Ref<Eigen::VectorXd> l);
  /// L (m x rank) = W [T; 0]: T in L's upper triangle, W as reflectors
  /// below it; form_w() makes W explicit (needed by row updates).
  void factor_w(Level& level, int m);
  /// Z_{k-1}: the identity for k == 0, else the null-space columns of levels_[k-1].Y.
  Eigen::Block<const Eigen::MatrixXd> z_above(int k) const;
  /// Makes Y_k explicit (and those of the levels above it) when factorize_level left it as
  /// reflectors (row updates need it). The formed levels are always a prefix 0..j.
  void form_y(int k);
  /// The deepest level <= k whose Y is explicit, or -1.
  int formed_prefix(int k) const;
  /// The first level whose reflectors a product with (unformed) Y_k goes through: after the
  /// deepest formed Y or at the deepest explicit Z (basis_above), else 0 (the identity).
  int reflector_start(int k) const;
  /// The explicit basis (n x dim_in) of level `start`'s input coordinates, start > 0.
  Eigen::Block<const Eigen::MatrixXd> basis_above(int start) const;
  void add_stacked(int from, int k, Eigen::Ref<Eigen::VectorXd> w, Eigen::VectorXd& x);
  void solve_levels_stacked();
  void project_min_norm();
  void apply_q_rows(const Level& level, double* top, Eigen::Index stride, Eigen::Index cols,
                    bool transpose);
  /// Z (n x dim_in of level k) <- Z_{k-1}, with Y_{k-1} not formed.
  void z_columns(int k, Eigen::Ref<Eigen::MatrixXd> Z);
  void y_transpose_times(int k, const Eigen::VectorXd& u, Eigen::Ref<Eigen::VectorXd> out);
  void add_y_times(int k, Eigen::Ref<Eigen::VectorXd> v, Eigen::VectorXd& x);
  void form_w(Level& level, int m);
  /// f = first rank entries of W^T e (e may be overwritten); mu = W [t; 0].
  void w_transpose_times(const Level& level, int m,
                         Eigen::Ref<Eigen::VectorXd> e,
                         Eigen::Ref<Eigen::VectorXd> f);
  void w_times(const Level& level, int m,
               const Eigen::Ref<const Eigen::VectorXd>& t,
               Eigen::Ref<Eigen::VectorXd> mu);
  void activate(int global, std::uint8_t side);
  /// Crash start (see HcodSettings::crash_start); false at the iteration cap.
  bool activate_violated(const HqpProblem& problem, int total, int& iterations);
  /// Dual start (see HcodSettings::dual_start); false at the iteration cap. Leaves the
  /// factors current and x_ = x* of the active set it reached.
  bool dual_start(const HqpProblem& problem, int& iterations);
  /// dual_start's steps: whether it applies (every equality met, some inequality violated);
  /// the inequality rows gathered in dual_rows_; the most violated of levels 0..k.
  bool dual_start_applies() const;
  void gather_dual_rows(const HqpProblem& problem);
  RowChange most_violated_dual_row(int k) const;
  /// One iteration of the dual start at levels 0..k for the violated row `add`: a full step
  /// activates it, a partial one drops the active row whose multiplier reaches zero first.
  /// Returns 1 (added), 0 (dropped a row) or -1 (infeasible: no step).
  int dual_step(const HqpProblem& problem, int k, int add, std::uint8_t side);
  /// Refactorises levels stale..k after a row update of the dual start (Y_k formed).
  void refactorize_prefix(const HqpProblem& problem, int stale, int k);
  /// levels_[k].lambda from t = U_k^T g (rank entries, overwritten): L^T mu = t, or
  /// mu = W [T^-T t; 0] with dependent rows.
  void lambda_from(Level& level, Eigen::Ref<Eigen::VectorXd> t);
  void deactivate(int global);
  void report(const HqpProblem& problem, HqpSolution& solution);
  /// out(rows of levels < num_levels) = A v, one product per level.
  void products(const HqpProblem& problem, int num_levels,
                const Eigen::VectorXd& v, Eigen::VectorXd& out);
  /// a_i x - bound of an active row (from ax_, kept equal to A x_).
  double residual(int global) const;
  // For a row held at one bound: the other bound's side when its value lies beyond it.
  std::uint8_t beyond_other_bound(int global) const;

  HcodSettings settings_;
  int n_ = 0;
  std::vector<int> layout_;  // rows per level of the prepared layout
  std::vector<Level> levels_;
  std::vector<int> level_of_, local_of_;
  std::vector<std::uint8_t> kind_, status_;
  std::vector<int> position_;  // active position within its level, or -1
  Eigen::VectorXd row_norm_;
  Eigen::MatrixXd identity_;
  Eigen::VectorXd x_, x_star_, d_, g_, work_, rhs_;
  Eigen::VectorXd reflector_work_;  // apply_reflectors_on_the_right
  // The search in progress: levels, final min-norm level, damped level.
  int p_ = 0;
  bool min_norm_ = true;
  int damped_ = -1;
  double damping_ = 0.0;
  Eigen::VectorXd lo_, up_;  // effective bounds per global row
  Eigen::VectorXd ax_, ad_;  // A x_ and A d_ per global row
  Eigen::VectorXd ref_;      // damping reference of the damped level
  Eigen::VectorXd basis_work_;  // n: coordinates in a level's Y basis
  bool lazy_y_ = true;          // factorize leaves Y_k as reflectors (first factorisation)
  Eigen::VectorXd y_work_, w_stacked_;      // n: products through unformed Y (stacked coordinates)
  Eigen::MatrixXd z_work_;      // n x n: z_columns when it starts from an explicit basis
  std::vector<std::pair<double, int>> crash_order_;  // (relative violation, row), crash start
  // Dual start: multipliers for min ||x||^2 (x = sum kappa_i a_i over the active rows), the
  // coefficients of a row's projection onto the active rows, and n-vectors.
  Eigen::VectorXd dual_kappa_, dual_r_, dual_a_, dual_c_, dual_z_;
  int dual_iterations_ = 0;
  Eigen::MatrixXd dual_rows_;          // the inequality rows, levels in order
  std::vector<int> dual_rows_index_;   // their global index
  std::vector<int> dual_rows_end_;     // per level: inequality rows of levels 0..k
  Eigen::VectorXd damp_c_, damp_y_, damp_f_;
  Eigen::VectorXd act_work_;  // per active row of one level
  std::vector<int> single_entry_column_;  // detail::single_entry_rows() result
  Eigen::MatrixXd damp_m_, damp_r_;  // also deflate_rank's scratch (no damping step then)
  Eigen::MatrixXd damp_t_;           // damped_step's T
  std::vector<int> deflate_pivot_;
  std::vector<char> multipliers_done_;  // per level, reported already
  Eigen::MatrixXd fixed_, bound_;  // n x total rows, verify_multipliers
  Eigen::VectorXd fixed_tau_, bound_tau_, lambda_;
  std::vector<int> bound_rows_, bound_perm_;
  // verify_multipliers: fixed rows, and those of the kept QR in fixed_.
  std::vector<int> fixed_rows_, cached_fixed_rows_;
  int cached_fixed_ = -1, cached_rank_ = 0;
  // Rows at a bound with a nonzero multiplier for some level (then at that
  // bound on the whole optimal set of that level: fixed for lower levels),
  // and the first level that made them so (for the report).
  std::vector<std::uint8_t> strong_;
  static constexpr int kLockAfter = 2;
  static constexpr int kMaxUnlocks = 3;  // per search, at optimality
  std::vector<std::uint8_t> locked_;
  std::vector<int> removals_;  // immediate re-activations after removal
  int last_removed_ = -1;
  std::vector<int> strong_level_;
  Eigen::VectorXd verified_;
  double g_norm_ = 0.0;
  bool strong_of_level(int global, int j) const {
    return strong_[global] && strong_level_[global] < j;
  }
  void mark_strong(int j, bool from_verify);

  std::vector<std::uint8_t> warm_;
  std::vector<int> warm_layout_;
  int warm_n_ = -1;
};

}  // namespace foothold::hqp
