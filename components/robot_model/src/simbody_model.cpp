#include "foothold/model/simbody_model.hpp"

namespace foothold::model {

namespace {

SimTK::Vec3 toSim(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d toEigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }

SimTK::Rotation toSim(const Eigen::Matrix3d& R) {
  SimTK::Mat33 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = R(r, c);
  return SimTK::Rotation(m, true);  // already orthonormal
}
SimTK::Transform toSim(const SE3& M) { return {toSim(M.rotation), toSim(M.translation)}; }

SimTK::Body makeBody(const Inertia& in) {
  if (in.mass <= 0.0) return SimTK::Body::Massless();
  // Simbody wants the inertia about the body origin.
  const Eigen::Matrix3d Io = in.inertia_about_origin();
  const SimTK::Inertia inertia(Io(0, 0), Io(1, 1), Io(2, 2), Io(0, 1), Io(0, 2), Io(1, 2));
  return SimTK::Body::Rigid(SimTK::MassProperties(in.mass, toSim(in.com), inertia));
}

}  // namespace

SimbodyRobot::SimbodyRobot(const RobotModel& model)
    : nv_(model.nv()),
      matter_(system_),
      forces_(system_),
      gravity_(forces_, matter_, SimTK::Vec3(model.gravity().x(), model.gravity().y(), model.gravity().z())) {
  const auto& bodies = model.bodies();
  mobilized_bodies_.reserve(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const Body& body = bodies[i];
    masses_.push_back(body.inertia.mass);
    coms_.push_back(toSim(body.inertia.com));
    if (i == 0) {
      mobilized_bodies_.push_back(SimTK::MobilizedBody::Free(matter_.Ground(), SimTK::Transform(),
                                                             makeBody(body.inertia), SimTK::Transform()));
      continue;
    }
    SimTK::MobilizedBody& parent = mobilized_bodies_[static_cast<std::size_t>(body.parent)];
    // Mobilizer frames: align Simbody's joint axis (Pin: z, Slider: x) with the foothold axis.
    const bool revolute = body.joint_type != JointType::Prismatic;
    const Eigen::Vector3d simbody_axis = revolute ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const SE3 axis_frame(Eigen::Quaterniond::FromTwoVectors(simbody_axis, body.axis).toRotationMatrix(),
                         Eigen::Vector3d::Zero());
    const SimTK::Transform X_PF = toSim(body.joint_placement * axis_frame);
    const SimTK::Transform X_BM = toSim(axis_frame);
    if (revolute) {
      mobilized_bodies_.push_back(SimTK::MobilizedBody::Pin(parent, X_PF, makeBody(body.inertia), X_BM));
    } else {
      mobilized_bodies_.push_back(SimTK::MobilizedBody::Slider(parent, X_PF, makeBody(body.inertia), X_BM));
    }
  }
  system_.realizeTopology();
  state_ = system_.getDefaultState();
  system_.realizeModel(state_);
  u_index_.assign(static_cast<std::size_t>(nv_), -1);
  const int base_u = mobilized_bodies_[0].getFirstUIndex(state_);
  for (int k = 0; k < 3; ++k) {
    u_index_[static_cast<std::size_t>(k)] = base_u + 3 + k;      // linear -> Simbody u[3:6]
    u_index_[static_cast<std::size_t>(3 + k)] = base_u + k;      // angular -> Simbody u[0:3]
  }
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    u_index_[static_cast<std::size_t>(6 + bodies[i].joint)] = mobilized_bodies_[i].getFirstUIndex(state_);
  }
}

void SimbodyRobot::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const SE3 base = base_placement(q);
  const auto& free = static_cast<const SimTK::MobilizedBody::Free&>(mobilized_bodies_[0]);
  free.setQToFitTransform(state_, toSim(base));
  for (std::size_t i = 1; i < mobilized_bodies_.size(); ++i) mobilized_bodies_[i].setOneQ(state_, 0, q[static_cast<Eigen::Index>(6 + i)]);
  system_.realize(state_, SimTK::Stage::Position);
  const Eigen::Vector3d w_world = base.rotation * v.segment<3>(3);
  const Eigen::Vector3d v_world = base.rotation * v.head<3>();
  free.setUToFitVelocity(state_, SimTK::SpatialVec(toSim(w_world), toSim(v_world)));
  for (std::size_t i = 1; i < mobilized_bodies_.size(); ++i) mobilized_bodies_[i].setOneU(state_, 0, v[static_cast<Eigen::Index>(5 + i)]);
  system_.realize(state_, SimTK::Stage::Velocity);
}

Eigen::Matrix3d SimbodyRobot::base_rotation() const { return body_placement(0).rotation; }

Eigen::VectorXd SimbodyRobot::to_simbody_u(const Eigen::VectorXd& v) const {
  const Eigen::Matrix3d R = base_rotation();
  Eigen::VectorXd u(nv_);
  Eigen::VectorXd v_world = v;
  v_world.head<3>() = R * v.head<3>();
  v_world.segment<3>(3) = R * v.segment<3>(3);
  for (int k = 0; k < nv_; ++k) u[u_index_[static_cast<std::size_t>(k)]] = v_world[k];
  return u;
}

Eigen::MatrixXd SimbodyRobot::velocity_map() const {
  // u = P v: base twist rotated from base to world axes, coordinates reordered.
  Eigen::MatrixXd order = Eigen::MatrixXd::Zero(nv_, nv_);
  for (int k = 0; k < nv_; ++k) order(u_index_[static_cast<std::size_t>(k)], k) = 1.0;
  const Eigen::Matrix3d R = base_rotation();
  Eigen::MatrixXd rot = Eigen::MatrixXd::Identity(nv_, nv_);
  rot.block<3, 3>(0, 0) = R;
  rot.block<3, 3>(3, 3) = R;
  return order * rot;
}

Eigen::MatrixXd SimbodyRobot::mass_matrix() const {
  SimTK::Matrix M;
  matter_.calcM(state_, M);
  Eigen::MatrixXd Msim(nv_, nv_);
  for (int r = 0; r < nv_; ++r)
    for (int c = 0; c < nv_; ++c) Msim(r, c) = M(r, c);
  const Eigen::MatrixXd P = velocity_map();
  return P.transpose() * Msim * P;   // A = P^T M P
}

Eigen::MatrixXd SimbodyRobot::frame_jacobian(int body, const Eigen::Vector3d& point) const {
  // Simbody: 6 x nu, rows (angular; linear) in Ground, for the frame at `point` on the body.
  SimTK::Matrix J;
  matter_.calcFrameJacobian(state_, mobilized_bodies_[static_cast<std::size_t>(body)].getMobilizedBodyIndex(),
                            SimTK::Vec3(point.x(), point.y(), point.z()), J);
  Eigen::MatrixXd J_u(6, nv_);
  for (int c = 0; c < nv_; ++c)
    for (int r = 0; r < 3; ++r) {
      J_u(r, c) = J(3 + r, c);   // linear first, as foothold orders twists
      J_u(3 + r, c) = J(r, c);
    }
  return J_u * velocity_map();
}

Eigen::VectorXd SimbodyRobot::inverse_dynamics(const Eigen::VectorXd& vdot) const {
  // udot = P vdot + Pdot v; Pdot v only has the base linear term R (w_local x v_local).
  const SE3 base = body_placement(0);
  const SimTK::SpatialVec V = mobilized_bodies_[0].getBodyVelocity(state_);  // (w, v) world
  const Eigen::Vector3d w_local = base.rotation.transpose() * toEigen(V[0]);
  const Eigen::Vector3d v_local = base.rotation.transpose() * toEigen(V[1]);
  Eigen::VectorXd udot_foothold_order = vdot;
  udot_foothold_order.head<3>() = base.rotation * (vdot.head<3>() + w_local.cross(v_local));
  udot_foothold_order.segment<3>(3) = base.rotation * vdot.segment<3>(3);
  SimTK::Vector udot(nv_);
  for (int k = 0; k < nv_; ++k) udot[u_index_[static_cast<std::size_t>(k)]] = udot_foothold_order[k];

  SimTK::Vector_<SimTK::SpatialVec> body_forces(matter_.getNumBodies());
  body_forces.setToZero();
  const SimTK::Vec3 g = gravity_.getDefaultGravityVector();
  for (std::size_t i = 0; i < mobilized_bodies_.size(); ++i) {
    matter_.addInStationForce(state_, mobilized_bodies_[i].getMobilizedBodyIndex(), coms_[i], masses_[i] * g,
                              body_forces);
  }
  SimTK::Vector residual;
  matter_.calcResidualForceIgnoringConstraints(state_, SimTK::Vector(), body_forces, udot, residual);
  Eigen::VectorXd tau_sim_order(nv_);
  for (int k = 0; k < nv_; ++k) tau_sim_order[k] = residual[u_index_[static_cast<std::size_t>(k)]];
  // P^T: base blocks rotate back to the base frame.
  Eigen::VectorXd tau = tau_sim_order;
  tau.head<3>() = base.rotation.transpose() * tau_sim_order.head<3>();
  tau.segment<3>(3) = base.rotation.transpose() * tau_sim_order.segment<3>(3);
  return tau;
}

std::unique_ptr<SimbodyRobot> make_simbody_robot(const RobotModel& model) {
  return std::make_unique<SimbodyRobot>(model);
}

Eigen::VectorXd SimbodyRobot::foothold_configuration() const {
  const SE3 base = body_placement(0);
  const Eigen::Quaterniond quat(base.rotation);
  Eigen::VectorXd q(nq());
  q.head<3>() = base.translation;
  q.segment<4>(3) = quat.coeffs();  // (x, y, z, w)
  for (std::size_t i = 1; i < mobilized_bodies_.size(); ++i) {
    q[static_cast<Eigen::Index>(6 + i)] = mobilized_bodies_[i].getOneQ(state_, 0);
  }
  return q;
}

Eigen::VectorXd SimbodyRobot::foothold_velocity() const {
  const Eigen::Matrix3d R = base_rotation();
  const SimTK::Vector& u = state_.getU();
  Eigen::VectorXd v(nv_);
  for (int k = 0; k < nv_; ++k) v[k] = u[u_index_[static_cast<std::size_t>(k)]];
  v.head<3>() = R.transpose() * v.head<3>();
  v.segment<3>(3) = R.transpose() * v.segment<3>(3);
  return v;
}

Eigen::Vector3d SimbodyRobot::center_of_mass() const {
  return toEigen(matter_.calcSystemMassCenterLocationInGround(state_));
}

SE3 SimbodyRobot::body_placement(int body) const {
  const SimTK::Transform& X = mobilized_bodies_[static_cast<std::size_t>(body)].getBodyTransform(state_);
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = X.R().asMat33()(r, c);
  return {R, toEigen(X.p())};
}

}  // namespace foothold::model
