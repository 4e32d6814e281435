// CRBA, RNEA (bias, gravity), forward dynamics, kinetic energy.
#include "foothold/model/robot_model.hpp"
#include "internal.hpp"

namespace foothold::model {

using internal::checkSize;

const Eigen::MatrixXd& crba(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkSize(q.size(), model.nq(), "q", "crba");
  const auto& bodies = model.bodies();
  internal::computeJointPlacements(model, data, q);
  for (std::size_t i = 0; i < bodies.size(); ++i) data.Ycrb[i] = bodies[i].inertia;

  Eigen::MatrixXd& A = data.A;
  // Children have larger indices than parents, so Ycrb[i] is complete when i is reached.
  for (std::size_t i = bodies.size() - 1; i > 0; --i) {
    const Body& body = bodies[i];
    const Eigen::Index col = 6 + body.joint;
    Force F = data.Ycrb[i] * internal::jointMotion(body, 1.0);
    A(col, col) = internal::jointProject(body, F);
    // Propagate the column's force up the support chain.
    std::size_t j = i;
    while (true) {
      F = data.liMi[j].act(F);
      j = static_cast<std::size_t>(bodies[j].parent);
      if (j == 0) {
        A.block<3, 1>(0, col) = F.linear;
        A.block<3, 1>(3, col) = F.angular;
        A.block<1, 3>(col, 0) = F.linear.transpose();
        A.block<1, 3>(col, 3) = F.angular.transpose();
        break;
      }
      const Eigen::Index row = 6 + bodies[j].joint;
      A(row, col) = A(col, row) = internal::jointProject(bodies[j], F);
    }
    const auto parent = static_cast<std::size_t>(body.parent);
    data.Ycrb[parent] += data.Ycrb[i].transformed(data.liMi[i]);
  }
  A.topLeftCorner<6, 6>() = data.Ycrb[0].matrix();
  return A;
}

namespace {

/// RNEA core; with_velocity / with_acceleration = false treat v / vdot as zero.
template <bool with_velocity, bool with_acceleration>
void rneaImpl(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& vdot,
              Eigen::VectorXd& out) {
  const auto& bodies = model.bodies();
  internal::computeJointPlacements(model, data, q);
  // Gravity enters as an upward acceleration of the base (fictitious).
  const Eigen::Vector3d gravity_in_base = data.liMi[0].rotation.transpose() * model.gravity();
  data.v_rnea[0] = with_velocity ? Motion(v.head<3>(), v.segment<3>(3)) : Motion::Zero();
  data.a_rnea[0] = with_acceleration ? Motion(vdot.head<3>(), vdot.segment<3>(3)) : Motion::Zero();
  data.a_rnea[0].linear -= gravity_in_base;
  {
    const Inertia& I = bodies[0].inertia;
    data.f[0] = I * data.a_rnea[0];
    if (with_velocity) data.f[0] += data.v_rnea[0].cross(I * data.v_rnea[0]);
  }
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    const Body& body = bodies[i];
    const auto parent = static_cast<std::size_t>(body.parent);
    const Eigen::Index iv = 6 + body.joint;
    const Inertia& I = body.inertia;
    data.a_rnea[i] = data.liMi[i].act_inv(data.a_rnea[parent]);
    if (with_acceleration) data.a_rnea[i] += internal::jointMotion(body, vdot[iv]);
    if (with_velocity) {
      const Motion joint_twist = internal::jointMotion(body, v[iv]);
      data.v_rnea[i] = data.liMi[i].act_inv(data.v_rnea[parent]) + joint_twist;
      data.a_rnea[i] += data.v_rnea[i].cross(joint_twist);
      data.f[i] = I * data.a_rnea[i] + data.v_rnea[i].cross(I * data.v_rnea[i]);
    } else {
      data.f[i] = I * data.a_rnea[i];
    }
  }
  for (std::size_t i = bodies.size() - 1; i > 0; --i) {
    const Body& body = bodies[i];
    out[6 + body.joint] = internal::jointProject(body, data.f[i]);
    data.f[static_cast<std::size_t>(body.parent)] += data.liMi[i].act(data.f[i]);
  }
  out.head<3>() = data.f[0].linear;
  out.segment<3>(3) = data.f[0].angular;
}

}  // namespace

const Eigen::VectorXd& rnea(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& vdot) {
  checkSize(q.size(), model.nq(), "q", "rnea");
  checkSize(v.size(), model.nv(), "v", "rnea");
  checkSize(vdot.size(), model.nv(), "vdot", "rnea");
  rneaImpl<true, true>(model, data, q, v, vdot, data.tau);
  return data.tau;
}

const Eigen::VectorXd& nonlinear_effects(const RobotModel& model, RobotData& data,
                                         const Eigen::Ref<const Eigen::VectorXd>& q,
                                         const Eigen::Ref<const Eigen::VectorXd>& v) {
  checkSize(q.size(), model.nq(), "q", "nonlinear_effects");
  checkSize(v.size(), model.nv(), "v", "nonlinear_effects");
  rneaImpl<true, false>(model, data, q, v, data.zero_nv, data.b);
  return data.b;
}

const Eigen::VectorXd& generalized_gravity(const RobotModel& model, RobotData& data,
                                           const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkSize(q.size(), model.nq(), "q", "generalized_gravity");
  rneaImpl<false, false>(model, data, q, data.zero_nv, data.zero_nv, data.g);
  return data.g;
}

const Eigen::VectorXd& forward_dynamics(const RobotModel& model, RobotData& data,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& v,
                                        const Eigen::Ref<const Eigen::VectorXd>& tau_generalized) {
  checkSize(tau_generalized.size(), model.nv(), "tau_generalized", "forward_dynamics");
  crba(model, data, q);
  nonlinear_effects(model, data, q, v);
  data.A_llt.compute(data.A);
  if (data.A_llt.info() != Eigen::Success) throw std::runtime_error("forward_dynamics: mass matrix not positive definite");
  data.vdot = tau_generalized - data.b;
  data.A_llt.solveInPlace(data.vdot);
  return data.vdot;
}

double kinetic_energy(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& v) {
  checkSize(q.size(), model.nq(), "q", "kinetic_energy");
  checkSize(v.size(), model.nv(), "v", "kinetic_energy");
  const auto& bodies = model.bodies();
  internal::computeJointPlacements(model, data, q);
  data.v_rnea[0] = Motion(v.head<3>(), v.segment<3>(3));
  double energy = data.v_rnea[0].dot(bodies[0].inertia * data.v_rnea[0]);
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    const Body& body = bodies[i];
    data.v_rnea[i] = data.liMi[i].act_inv(data.v_rnea[static_cast<std::size_t>(body.parent)]) +
                     internal::jointMotion(body, v[6 + body.joint]);
    energy += data.v_rnea[i].dot(body.inertia * data.v_rnea[i]);
  }
  return 0.5 * energy;
}

}  // namespace foothold::model
