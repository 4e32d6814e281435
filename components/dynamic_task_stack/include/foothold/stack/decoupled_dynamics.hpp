// Section II of the paper: the decoupled dynamics (eqs. 4-12) on which every task and the
// contact constraints are written.
//
// Conventions (foothold's, see components/robot_model): v = [base twist in the base frame;
// joint velocities] (nv), A vdot + b = S^T tau + J_f^T f with f the force the ENVIRONMENT
// exerts on the robot at each contact point (world axes). The paper writes f for the force of
// the robot on the environment (its eq. 1); with ours the signs of the f terms flip and the
// unilateral condition S_n f >= 0 means "the ground pushes":
//
//   A^-1 = B B^T, B = U^-1 with U^T U = A (Cholesky, U upper triangular, so B^-T = U^T)
//   J_f = X J_c (eq. 12), G = J_f B, V = orthonormal basis of ker G, delta_c = -G^+ Jdot_f v
//   (7)  S0 U^T V u - S0 J_f^T f = -S0 (b + U^T delta_c)          S0: the 6 base rows
//   (8)  tau   = S (b + U^T delta_c) + S U^T V u - S J_f^T f       S: the actuated rows
//   (10) vdot  = B delta_c + B V u
//   (11) task: J B V u = edd* - Jdot v - J B delta_c
//
// Contact points are grouped by body: each body brings its 6D frame Jacobian J_c (world
// axes, about the frame origin: [linear; angular]) and the offsets p_i of its points from
// that origin (world axes). With 1 or 2 points X is rank deficient and V = ker(X J_c B) is
// computed from X J_c itself, never from J_c (section IV-B). The drift of each point is exact:
// X Jdot_c v + w x (w x p_i) (the paper drops the last term, assuming a body at rest).
#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/QR>

namespace foothold::stack {

/// One body in contact and its contact points.
struct ContactBody {
  Eigen::MatrixXd jacobian;                 ///< 6 x nv, [linear; angular], world axes
  Eigen::Matrix<double, 6, 1> drift;        ///< Jdot_c v, same convention (classical accel.)
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();   ///< of the body, world, rad/s
  std::vector<Eigen::Vector3d> points;      ///< offsets from the frame origin, world axes, m
};

class DecoupledDynamics {
 public:
  /// `rank_threshold`: singular directions of G below this (relative to its largest pivot)
  /// are treated as null (REFERENCES: 1e-3 was used with HRP-2; 1e-9 keeps exact ranks here).
  explicit DecoupledDynamics(double rank_threshold = 1e-9) : rank_threshold_(rank_threshold) {}

  /// A: nv x nv symmetric positive definite; b: nv. Throws std::invalid_argument on sizes or a
  /// non positive-definite A.
  void compute(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
               const std::vector<ContactBody>& contacts);

  int nv() const { return static_cast<int>(U_.rows()); }
  int contact_dimension() const { return static_cast<int>(J_f_.rows()); }   ///< 3 n_f
  int motion_dimension() const { return static_cast<int>(V_.cols()); }     ///< dim u = nv - rank G
  int rank() const { return rank_; }

  const Eigen::MatrixXd& U() const { return U_; }          ///< upper Cholesky factor of A
  const Eigen::MatrixXd& B() const { return B_; }          ///< U^-1
  const Eigen::MatrixXd& J_f() const { return J_f_; }      ///< 3 n_f x nv
  const Eigen::VectorXd& drift_f() const { return drift_f_; }  ///< Jdot_f v, 3 n_f
  const Eigen::MatrixXd& G() const { return G_; }          ///< J_f B
  const Eigen::MatrixXd& V() const { return V_; }          ///< nv x (nv - rank), orthonormal
  const Eigen::VectorXd& delta_c() const { return delta_c_; }

  /// Rows of (7): M_u u + M_f f = rhs, 6 rows.
  void dynamics_rows(Eigen::MatrixXd& M_u, Eigen::MatrixXd& M_f, Eigen::VectorXd& rhs) const;
  /// Eq. (8): tau = y0 + [Y_u Y_f] [u; f], nv - 6 rows.
  void torque_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u, Eigen::MatrixXd& Y_f) const;
  /// Eq. (10): vdot = y0 + Y_u u (nv rows; no f term).
  void acceleration_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u) const;
  /// Eq. (11) for a task of Jacobian J (k x nv), drift Jdot v (k) and reference acceleration
  /// (k): rows  M u = rhs, written into M (k x dim u) and rhs (k), e.g. blocks of the caller's
  /// level; k <= nv. Throws std::invalid_argument on other sizes.
  void task_rows(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& drift,
                 const Eigen::Ref<const Eigen::VectorXd>& reference, Eigen::Ref<Eigen::MatrixXd> M,
                 Eigen::Ref<Eigen::VectorXd> rhs) const;
  // compute() and the maps allocate nothing when the sizes (nv, contact points, rank) are those
  // of the previous call: every intermediate lives in a member below.

 private:
  /// Basic least-squares solution of qr's matrix times x = rhs, as Eigen's solve() computes
  /// it, with `work` in place of its temporary copy of rhs.
  static void least_squares_solve(const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr,
                                  const Eigen::VectorXd& rhs, Eigen::VectorXd& work, Eigen::VectorXd& x);

  double rank_threshold_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd U_, Ut_, B_, J_f_, G_, V_;
  Eigen::VectorXd b_, drift_f_, delta_c_;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;         // of G^T: rank and kernel
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> range_qr_;   // of G Q1: delta_c
  Eigen::MatrixXd Q_, GQ1_, point_rows_;
  Eigen::VectorXd householder_workspace_, rhs_work_, y_;
  mutable Eigen::MatrixXd JB_;          // task_rows' J B
  mutable Eigen::VectorXd product_;     // the maps' matrix-vector products (nv, heads used)
  int rank_ = 0;
};

/// Skew-symmetric matrix of p: skew(p) x = p x x.
Eigen::Matrix3d skew(const Eigen::Vector3d& p);

}  // namespace foothold::stack
