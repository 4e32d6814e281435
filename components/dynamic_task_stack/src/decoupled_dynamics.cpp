#include "foothold/stack/decoupled_dynamics.hpp"

#include <stdexcept>
#include <string>

namespace foothold::stack {

Eigen::Matrix3d skew(const Eigen::Vector3d& p) {
  Eigen::Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

// Every product below is evaluated into a preallocated member (noalias, or a member
// temporary where Eigen would make one): nothing is allocated once the sizes are those of the
// previous call, and the arithmetic is the same as with Eigen's own temporaries.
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
  Ut_ = U_.transpose();
  B_ = U_.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nv, nv));
  b_ = b;

  Eigen::Index rows = 0;
  for (const auto& body : contacts) {
    if (body.points.empty()) continue;   // a body without points brings no rows
    if (body.jacobian.rows() != 6 || body.jacobian.cols() != nv)
      throw std::invalid_argument("decoupled dynamics: a contact Jacobian is " +
                                  std::to_string(body.jacobian.rows()) + "x" +
                                  std::to_string(body.jacobian.cols()) + "; expected 6 x nv");
    rows += 3 * static_cast<Eigen::Index>(body.points.size());
  }
  J_f_.resize(rows, nv);
  drift_f_.resize(rows);
  product_.resize(nv);
  point_rows_.resize(3, nv);
  Eigen::Index row = 0;
  for (const auto& body : contacts) {
    const Eigen::Vector3d& w = body.angular_velocity;
    for (const auto& p : body.points) {
      // X_i = [I, -skew(p_i)]: v_point = v_origin + w x p = v_origin - skew(p) w.
      point_rows_.noalias() = skew(p) * body.jacobian.bottomRows(3);
      J_f_.middleRows(row, 3) = body.jacobian.topRows(3) - point_rows_;
      drift_f_.segment(row, 3) = body.drift.head<3>() - skew(p) * body.drift.tail<3>() +
                                 w.cross(w.cross(p));
      row += 3;
    }
  }
  G_.noalias() = J_f_ * B_;

  if (rows == 0) {
    rank_ = 0;
    V_.setIdentity(nv, nv);
    delta_c_.setZero(nv);
    return;
  }
  // ker G from a column-pivoting QR of G^T: G^T P = Q R, the last nv - rank columns of Q.
  qr_.setThreshold(rank_threshold_);
  qr_.compute(G_.transpose());
  rank_ = static_cast<int>(qr_.rank());
  qr_.householderQ().evalTo(Q_, householder_workspace_);
  V_ = Q_.rightCols(nv - rank_);
  // delta_c = -G^+ drift_f: the minimum-norm w with G w = -drift_f lies in range(G^T), the
  // first `rank` columns of Q: G Q1 y = -drift_f in the least-squares sense (a basic solution
  // by a pivoted QR, written out as Eigen's solve() does it, without its temporary).
  const auto Q1 = Q_.leftCols(rank_);
  GQ1_.noalias() = G_ * Q1;
  range_qr_.compute(GQ1_);
  least_squares_solve(range_qr_, drift_f_, rhs_work_, y_);
  delta_c_.noalias() = -Q1 * y_;
}

void DecoupledDynamics::least_squares_solve(const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr,
                                            const Eigen::VectorXd& rhs, Eigen::VectorXd& work,
                                            Eigen::VectorXd& x) {
  x.resize(qr.cols());
  const Eigen::Index nonzero = qr.nonzeroPivots();
  if (nonzero == 0) {
    x.setZero();
    return;
  }
  // work = Q^T rhs, reflector by reflector as Eigen's applyHouseholderOnTheLeft does it (its
  // outer-product update of a vector allocates).
  work = rhs;
  const Eigen::Index m = work.size();
  for (Eigen::Index k = 0; k < nonzero; ++k) {
    const double tau = qr.hCoeffs()[k];
    auto segment = work.tail(m - k);
    if (segment.size() == 1) {
      segment[0] *= 1.0 - tau;
    } else if (tau != 0.0) {
      const auto essential = qr.matrixQR().col(k).tail(m - k - 1);
      auto bottom = segment.tail(m - k - 1);
      double t = essential.dot(bottom);
      t += segment[0];
      segment[0] -= tau * t;
      bottom -= t * (tau * essential);
    }
  }
  qr.matrixQR().topLeftCorner(nonzero, nonzero).triangularView<Eigen::Upper>().solveInPlace(work.head(nonzero));
  const auto& permutation = qr.colsPermutation().indices();
  for (Eigen::Index i = 0; i < nonzero; ++i) x[permutation[i]] = work[i];
  for (Eigen::Index i = nonzero; i < qr.cols(); ++i) x[permutation[i]] = 0.0;
}

void DecoupledDynamics::dynamics_rows(Eigen::MatrixXd& M_u, Eigen::MatrixXd& M_f,
                                      Eigen::VectorXd& rhs) const {
  M_u.noalias() = Ut_.topRows(6) * V_;
  M_f = -J_f_.transpose().topRows(6);
  auto product = product_.head(6);
  product.noalias() = Ut_.topRows(6) * delta_c_;
  rhs = -(b_.head(6) + product);
}

void DecoupledDynamics::torque_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u,
                                   Eigen::MatrixXd& Y_f) const {
  const Eigen::Index n = nv() - 6;
  auto product = product_.head(n);
  product.noalias() = Ut_.bottomRows(n) * delta_c_;
  y0 = b_.tail(n) + product;
  Y_u.noalias() = Ut_.bottomRows(n) * V_;
  Y_f = -J_f_.transpose().bottomRows(n);
}

void DecoupledDynamics::acceleration_map(Eigen::VectorXd& y0, Eigen::MatrixXd& Y_u) const {
  y0.noalias() = B_ * delta_c_;
  Y_u.noalias() = B_ * V_;
}

void DecoupledDynamics::task_rows(const Eigen::Ref<const Eigen::MatrixXd>& J,
                                  const Eigen::Ref<const Eigen::VectorXd>& drift,
                                  const Eigen::Ref<const Eigen::VectorXd>& reference, Eigen::Ref<Eigen::MatrixXd> M,
                                  Eigen::Ref<Eigen::VectorXd> rhs) const {
  const Eigen::Index k = J.rows();
  if (J.cols() != nv() || drift.size() != k || reference.size() != k || M.rows() != k ||
      M.cols() != motion_dimension() || rhs.size() != k || k > nv())
    throw std::invalid_argument("decoupled dynamics: task_rows got a " + std::to_string(J.rows()) + "x" +
                                std::to_string(J.cols()) + " Jacobian, drift " + std::to_string(drift.size()) +
                                ", reference " + std::to_string(reference.size()) + ", M " +
                                std::to_string(M.rows()) + "x" + std::to_string(M.cols()) + ", rhs " +
                                std::to_string(rhs.size()) + "; expected k x nv, k, k, k x dim u, k (k <= nv)");
  if (JB_.rows() < nv() || JB_.cols() != nv()) JB_.resize(nv(), nv());   // room for any k <= nv
  auto JB = JB_.topRows(k);
  JB.noalias() = J * B_;
  M.noalias() = JB * V_;
  auto product = product_.head(k);
  product.noalias() = JB * delta_c_;
  rhs = reference - drift - product;
}

}  // namespace foothold::stack
