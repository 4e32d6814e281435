#pragma once

#include <Eigen/Core>
#include <cstdint>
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
    Eigen::MatrixXd Y;           // n x n: Z_{k-1} Q; [U_k | Z_k]
    Eigen::MatrixXd L;           // m x m: QR of R^T = W [T; 0]
    Eigen::VectorXd L_tau;       // m
    Eigen::VectorXd x_star;      // n: hierarchical solution of levels 0..k
    Eigen::VectorXd lambda;      // m: multipliers per active position
  };

  bool prepare(const HqpProblem& problem, HqpSolution& solution);
  void factorize(const HqpProblem& problem, int from);
  void factorize_level(const HqpProblem& problem, int k);
  void solve_levels();
  /// Exact check of level j's sign-constrained multipliers, used when the
  /// HCOD ones have a wrong sign (they are not unique when the fixed rows
  /// are dependent): projects out the span of the fixed rows. Returns the
  /// worst wrong-signed row or -1.
  int verify_multipliers(const HqpProblem& problem, int j);
  /// g_ = gradient of level j at x; returns the own-level row whose residual
  /// has the wrong sign (worst), or -1.
  int gradient(const HqpProblem& problem, int j, double& worst_value);
  /// Lexicographic multipliers of level j's problem (j == num levels: the
  /// min-norm level). Returns the global row with the worst wrong sign, -1
  /// if none; fills levels_[*].lambda for the higher levels.
  int multipliers(const HqpProblem& problem, int j);
  void activate(int global, std::uint8_t side);
  void deactivate(int global);
  void report(const HqpProblem& problem, HqpSolution& solution);
  double residual(const HqpProblem& problem, int global) const;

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
  Eigen::MatrixXd fixed_, bound_;  // n x total rows, verify_multipliers
  Eigen::VectorXd fixed_tau_, bound_tau_, lambda_;
  std::vector<int> bound_rows_, bound_perm_;
  // Rows at a bound with a nonzero multiplier for some level (then at that
  // bound on the whole optimal set of that level: fixed for lower levels),
  // and the first level that made them so (for the report).
  std::vector<std::uint8_t> strong_;
  static constexpr int kLockAfter = 2;
  std::vector<std::uint8_t> locked_;
  std::vector<int> removals_;  // immediate re-activations after removal
  int last_removed_ = -1;
  std::vector<int> strong_level_;
  Eigen::VectorXd verified_;
  double g_norm_ = 0.0;
  bool strong_of_level(int global, int j) const {
    return strong_[global] && strong_level_[global] < j;
  }
  void mark_strong(const HqpProblem& problem, int j, bool from_verify);

  std::vector<std::uint8_t> warm_;
  std::vector<int> warm_layout_;
  int warm_n_ = -1;
};

}  // namespace foothold::hqp
