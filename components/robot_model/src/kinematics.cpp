// Forward kinematics, frame/point Jacobians and drifts, centre of mass.
#include "foothold/model/robot_model.hpp"
#include "internal.hpp"

namespace foothold::model {

using internal::checkFrame;
using internal::checkSize;
using internal::isRevolute;

RobotData make_data(const RobotModel& model) {
  RobotData d;
  const auto nb = static_cast<std::size_t>(model.nbodies());
  const int nv = model.nv();
  d.liMi.assign(nb, SE3::Identity());
  d.oMi.assign(nb, SE3::Identity());
  d.oMf.assign(static_cast<std::size_t>(model.nframes()), SE3::Identity());
  d.world_axis.assign(nb, Eigen::Vector3d::Zero());
  d.v.assign(nb, Motion::Zero());
  d.a.assign(nb, Motion::Zero());
  d.subtree_mass.assign(nb, 0.0);
  d.subtree_com.assign(nb, Eigen::Vector3d::Zero());
  d.Jcom = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv);
  d.Ycrb.assign(nb, Inertia::Zero());
  d.v_rnea.assign(nb, Motion::Zero());
  d.a_rnea.assign(nb, Motion::Zero());
  d.f.assign(nb, Force::Zero());
  d.A = Eigen::MatrixXd::Zero(nv, nv);
  d.b = Eigen::VectorXd::Zero(nv);
  d.g = Eigen::VectorXd::Zero(nv);
  d.tau = Eigen::VectorXd::Zero(nv);
  d.vdot = Eigen::VectorXd::Zero(nv);
  // Sized by a factorisation, not by LLT(nv): that constructor leaves its `info` unset, and
  // moving it reads the unset value (UBSan, found by the URDF fuzz test).
  d.A_llt.compute(Eigen::MatrixXd::Identity(nv, nv));
  d.zero_nv = Eigen::VectorXd::Zero(nv);
  return d;
}

namespace {

void placements(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const auto& bodies = model.bodies();
  internal::computeJointPlacements(model, data, q);
  data.oMi[0] = data.liMi[0];
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    const Body& body = bodies[i];
    data.oMi[i] = data.oMi[static_cast<std::size_t>(body.parent)] * data.liMi[i];
    data.world_axis[i] = data.oMi[i].rotation * body.axis;
  }
  const auto& frames = model.frames();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    data.oMf[f] = data.oMi[static_cast<std::size_t>(frames[f].body)] * frames[f].placement;
  }
}

/// Linear rows of the world Jacobian of a world point attached to body (columns of unrelated
/// joints untouched; caller zeroes). lin: 3 x nv block, ang: optional 3 x nv block for angular rows.
template <typename LinRows, typename AngRows>
void fillPointColumns(const RobotModel& model, const RobotData& data, int body, const Eigen::Vector3d& p_world,
                      LinRows&& lin, AngRows* ang) {
  const auto& bodies = model.bodies();
  const SE3& base = data.oMi[0];
  lin.template middleCols<3>(0) = base.rotation;
  lin.template middleCols<3>(3).noalias() = -skew(p_world - base.translation) * base.rotation;
  if (ang) {
    ang->template middleCols<3>(0).setZero();
    ang->template middleCols<3>(3) = base.rotation;
  }
  for (int j : model.support_chain(body)) {
    if (j == 0) break;
    const auto ju = static_cast<std::size_t>(j);
    const Eigen::Vector3d& axis = data.world_axis[ju];
    const int col = 6 + bodies[ju].joint;
    if (isRevolute(bodies[ju])) {
      lin.col(col) = axis.cross(p_world - data.oMi[ju].translation);
      if (ang) ang->col(col) = axis;
    } else {
      lin.col(col) = axis;
      if (ang) ang->col(col).setZero();
    }
  }
}

/// Classical acceleration (world axes) of a point with body coordinates c, vdot = 0.
Eigen::Vector3d classicalPointAcceleration(const RobotData& data, int body, const Eigen::Vector3d& c) {
  const auto bu = static_cast<std::size_t>(body);
  const Motion& v = data.v[bu];
  const Motion& a = data.a[bu];
  const Eigen::Vector3d point_velocity = v.linear + v.angular.cross(c);
  return data.oMi[bu].rotation * (a.linear + a.angular.cross(c) + v.angular.cross(point_velocity));
}

void requireVelocity(const RobotData& data, const char* where) {
  if (!data.has_velocity) {
    throw std::logic_error(std::string(where) + ": call forward_kinematics(model, data, q, v) first");
  }
}

}  // namespace

void forward_kinematics(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkSize(q.size(), model.nq(), "q", "forward_kinematics");
  placements(model, data, q);
  data.has_velocity = false;
}

void forward_kinematics(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& v) {
  checkSize(q.size(), model.nq(), "q", "forward_kinematics");
  checkSize(v.size(), model.nv(), "v", "forward_kinematics");
  placements(model, data, q);
  const auto& bodies = model.bodies();
  data.v[0] = Motion(v.head<3>(), v.segment<3>(3));
  data.a[0] = Motion::Zero();  // vdot = 0: the base body twist is constant
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    const Body& body = bodies[i];
    const auto parent = static_cast<std::size_t>(body.parent);
    const Motion joint_twist = internal::jointMotion(body, v[6 + body.joint]);
    data.v[i] = data.liMi[i].act_inv(data.v[parent]) + joint_twist;
    data.a[i] = data.liMi[i].act_inv(data.a[parent]) + data.v[i].cross(joint_twist);
  }
  data.has_velocity = true;
}

const SE3& frame_placement(const RobotData& data, FrameIndex frame) {
  assert(frame >= 0 && static_cast<std::size_t>(frame) < data.oMf.size());
  return data.oMf[static_cast<std::size_t>(frame)];
}

Motion frame_velocity(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf) {
  checkFrame(model, frame, "frame_velocity");
  requireVelocity(data, "frame_velocity");
  const Frame& fr = model.frames()[static_cast<std::size_t>(frame)];
  const Motion local = fr.placement.act_inv(data.v[static_cast<std::size_t>(fr.body)]);
  if (rf == ReferenceFrame::Local) return local;
  const Eigen::Matrix3d& R = data.oMf[static_cast<std::size_t>(frame)].rotation;
  return {R * local.linear, R * local.angular};
}

void frame_jacobian(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf,
                    Eigen::Ref<Eigen::MatrixXd> J) {
  checkFrame(model, frame, "frame_jacobian");
  checkSize(J.rows(), 6, "J rows", "frame_jacobian");
  checkSize(J.cols(), model.nv(), "J cols", "frame_jacobian");
  const Frame& fr = model.frames()[static_cast<std::size_t>(frame)];
  const SE3& oMf = data.oMf[static_cast<std::size_t>(frame)];
  J.setZero();
  auto ang = J.bottomRows<3>();
  fillPointColumns(model, data, fr.body, oMf.translation, J.topRows<3>(), &ang);
  if (rf == ReferenceFrame::Local) {
    const Eigen::Matrix3d Rt = oMf.rotation.transpose();
    for (Eigen::Index c = 0; c < J.cols(); ++c) {
      const Eigen::Vector3d lin = Rt * J.col(c).head<3>();
      const Eigen::Vector3d an = Rt * J.col(c).tail<3>();
      J.col(c) << lin, an;
    }
  }
}

Vector6d frame_drift(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf) {
  checkFrame(model, frame, "frame_drift");
  requireVelocity(data, "frame_drift");
  const Frame& fr = model.frames()[static_cast<std::size_t>(frame)];
  const auto body = static_cast<std::size_t>(fr.body);
  const Motion a_local = fr.placement.act_inv(data.a[body]);
  Vector6d out;
  if (rf == ReferenceFrame::Local) {
    out << a_local.linear, a_local.angular;
    return out;
  }
  const Eigen::Matrix3d& R = data.oMf[static_cast<std::size_t>(frame)].rotation;
  out << classicalPointAcceleration(data, fr.body, fr.placement.translation), R * a_local.angular;
  return out;
}

void point_jacobian(const RobotModel& model, const RobotData& data, FrameIndex frame, const Eigen::Vector3d& p_local,
                    Eigen::Ref<Eigen::MatrixXd> J) {
  checkFrame(model, frame, "point_jacobian");
  checkSize(J.rows(), 3, "J rows", "point_jacobian");
  checkSize(J.cols(), model.nv(), "J cols", "point_jacobian");
  const Frame& fr = model.frames()[static_cast<std::size_t>(frame)];
  J.setZero();
  fillPointColumns(model, data, fr.body, data.oMf[static_cast<std::size_t>(frame)].act(p_local), J,
                   static_cast<Eigen::Ref<Eigen::MatrixXd>*>(nullptr));
}

Eigen::Vector3d point_drift(const RobotModel& model, const RobotData& data, FrameIndex frame,
                            const Eigen::Vector3d& p_local) {
  checkFrame(model, frame, "point_drift");
  requireVelocity(data, "point_drift");
  const Frame& fr = model.frames()[static_cast<std::size_t>(frame)];
  return classicalPointAcceleration(data, fr.body, fr.placement.act(p_local));
}

namespace {
void subtreeCom(const RobotModel& model, RobotData& data) {
  const auto& bodies = model.bodies();
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    data.subtree_mass[i] = bodies[i].inertia.mass;
    data.subtree_com[i] = bodies[i].inertia.mass * data.oMi[i].act(bodies[i].inertia.com);  // mass-weighted
  }
  for (std::size_t i = bodies.size() - 1; i > 0; --i) {
    const auto parent = static_cast<std::size_t>(bodies[i].parent);
    data.subtree_mass[parent] += data.subtree_mass[i];
    data.subtree_com[parent] += data.subtree_com[i];
  }
  data.com = data.subtree_com[0] / model.total_mass();
}
}  // namespace

const Eigen::Vector3d& center_of_mass(const RobotModel& model, RobotData& data) {
  const auto& bodies = model.bodies();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    weighted += bodies[i].inertia.mass * data.oMi[i].act(bodies[i].inertia.com);
  }
  data.com = weighted / model.total_mass();
  return data.com;
}

const Eigen::Matrix<double, 3, Eigen::Dynamic>& com_jacobian(const RobotModel& model, RobotData& data) {
  subtreeCom(model, data);
  const auto& bodies = model.bodies();
  const double inv_mass = 1.0 / model.total_mass();
  const SE3& base = data.oMi[0];
  data.Jcom.leftCols<3>() = base.rotation;
  data.Jcom.middleCols<3>(3).noalias() = -skew(data.com - base.translation) * base.rotation;
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    const int col = 6 + bodies[i].joint;
    const Eigen::Vector3d& axis = data.world_axis[i];
    if (isRevolute(bodies[i])) {
      data.Jcom.col(col) =
          axis.cross(data.subtree_com[i] - data.subtree_mass[i] * data.oMi[i].translation) * inv_mass;
    } else {
      data.Jcom.col(col) = axis * (data.subtree_mass[i] * inv_mass);
    }
  }
  return data.Jcom;
}

const Eigen::Vector3d& com_drift(const RobotModel& model, RobotData& data) {
  requireVelocity(data, "com_drift");
  const auto& bodies = model.bodies();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].inertia.mass <= 0.0) continue;
    weighted += bodies[i].inertia.mass * classicalPointAcceleration(data, static_cast<int>(i), bodies[i].inertia.com);
  }
  data.com_drift = weighted / model.total_mass();
  return data.com_drift;
}

}  // namespace foothold::model
