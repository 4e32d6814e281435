#include "foothold/stack/decoupled_dynamics.hpp"

#include <stdexcept>
#include <string>

namespace foothold::stack {

Eigen::Matrix3d skew(const Eigen::Vector3d& p) {
  Eigen::Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

void DecoupledDynamics::compute(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                const std::vector<ContactBody>& contacts) {
  const Eigen::Index nv = A.rows();
  if (A.cols() != nv || b.size() != nv || nv < 6)
    throw std::invalid_argument("decoupled dynamics: A is " + std::to_string(A.rows()) + "x" +
                                std::to_string(A.cols()) + ", b has " + std::to_string(b.size()) +
                                " entries; expected nv x nv and nv with nv >= 6");
  llt_.compute(A);
  if (llt_.info() != Eigen::Success)
    throw std::invalid_argument("decoupled dynamics: A is not positive definite");
  U_ = llt_.matrixU();
  B_ = U_.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nv, nv));
  b_ = b;

  Eigen::Index rows = 0;
  for (const auto& body : contacts) {
    if (body.jacobian.rows() != 6 || body.jacobian.cols() != nv)
      throw std::invalid_argument("decoupled dynamics: a contact Jacobian is " +
                                  std::to_string(body.jacobian.rows()) + "x" +
                                  std::to_string(body.jacobian.cols()) + "; expected 6 x nv");
    rows += 3 * static_cast<Eigen::Index>(body.points.size());
  }
  J_f_.resize(rows, nv);
  drift_f_.resize(rows);
  Eigen::Index row = 0;
  for (const auto& body : contacts) {
    const Eigen::Vector3d& w = body.angular_velocity;
    for (const auto& p : body.points) {
      // X_i = [I, -skew(p_i)]: v_point = v_origin + w x p = v_origin - skew(p) w.
      J_f_.middleRows(row, 3) = body.jacobian.topRows(3) - skew(p) * body.jacobian.bottomRows(3);
      drift_f_.segment(row, 3) = body.drift.head<3>() - skew(p) * body.drift.tail<3>() +
                                 w.cross(w.cross(p));
      row += 3;
    }
  }
  G_ = J_f_ * B_;

  if (rows == 0) {
    rank_ = 0;
    V_ = Eigen::MatrixXd::Identity(nv, nv);
    delta_c_ = Eigen::VectorXd::Zero(nv);
    return;
  }
  // ker G from a column-pivoting QR of G^T: G^T P = Q R, the last nv - rank columns of Q.
  qr_.setThreshold(rank_threshold_);
  qr_.compute(G_.transpose());
  rank_ = static_cast<int>(qr_.rank());
  const Eigen::MatrixXd Q = qr_.householderQ();
  V_ = Q.rightCols(nv - rank_);
  // delta_c = -G^+ drift_f: the minimum-norm w with G w = -drift_f lies in range(G^T), the
  // first `rank` columns of Q: G Q1 y = -drift_f in the least-squares sense.
  const Eigen::MatrixXd Q1 = Q.leftCols(rank_);
  const Eigen::MatrixXd GQ1 = G_ * Q1;
  delta_c_ = -Q1 * GQ1.colPivHouseholderQr().solve(drift_f_);
}

void DecoupledDynamics::dynamics_rows(Eigen::MatrixXd& M_u, Eigen::MatrixXd& M_f,
                                      Eigen::VectorXd& rhs) const {
  const Eigen::MatrixXd Ut = U_.transpose();
  M_u = Ut.topRows(6) * V_;
  M_f = -J_f_.transpose().topRows(6);
  rhs = -(b_.head(6) + Ut.topRows(6) * delta_c_);
}

void DecoupledDynamics::torque_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u,
                                   Eigen::MatrixXd& Y_f) const {
  const Eigen::Index n = nv() - 6;
  const Eigen::MatrixXd Ut = U_.transpose();
  y0 = b_.tail(n) + Ut.bottomRows(n) * delta_c_;
  Y_u = Ut.bottomRows(n) * V_;
  Y_f = -J_f_.transpose().bottomRows(n);
}

void DecoupledDynamics::acceleration_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u) const {
  y0 = B_ * delta_c_;
  Y_u = B_ * V_;
}

void DecoupledDynamics::task_rows(const Eigen::MatrixXd& J, const Eigen::VectorXd& drift,
                                  const Eigen::VectorXd& reference, Eigen::MatrixXd& M,
                                  Eigen::VectorXd& rhs) const {
  const Eigen::MatrixXd JB = J * B_;
  M = JB * V_;
  rhs = reference - drift - JB * delta_c_;
}

}  // namespace foothold::stack
