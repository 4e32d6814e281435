#include "foothold/stack/stack_tasks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace foothold::stack::tasks {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Rotation vector of R_error = R * R_target^T (world axes): the PD drives it to zero.
Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_target) {
  const Eigen::AngleAxisd aa(R * R_target.transpose());
  return aa.angle() * aa.axis();
}

/// A frame's Jacobian (into J), drift, velocity and placement, in world-aligned axes.
struct FrameState {
  model::Vector6d drift;
  model::Motion velocity;
  const model::SE3& placement;
};

FrameState frame_state(const TaskContext& context, model::FrameIndex frame, Eigen::MatrixXd& J) {
  const auto& model = context.model;
  auto& data = context.data;
  model::frame_jacobian(model, data, frame, model::ReferenceFrame::LocalWorldAligned, J);
  const model::Vector6d drift = model::frame_drift(model, data, frame, model::ReferenceFrame::LocalWorldAligned);
  const model::Motion velocity = model::frame_velocity(model, data, frame, model::ReferenceFrame::LocalWorldAligned);
  return FrameState{drift, velocity, model::frame_placement(data, frame)};
}

}  // namespace

void Dynamics::write(const TaskContext& context, LevelRows& rows) {
  const DynamicsMaps& maps = context.maps;
  for (int i = 0; i < 6; ++i)
    rows.add_row(maps.dynamics_u.row(i), maps.dynamics_f.row(i), maps.dynamics_rhs[i], maps.dynamics_rhs[i]);
}

ContactForces::ContactForces(double friction, double ramp_time, double unload_time, double weight)
    : StackTask("contact_forces"), friction_(friction), ramp_time_(ramp_time), unload_time_(unload_time),
      weight_(weight) {
  caps_.reserve(8);   // a foot holds at most four points in the solver
  normals_.reserve(8);
}

void ContactForces::add_point(double time, double entered, double unload_time_left, const Eigen::Vector3d& normal) {
  normals_.push_back(normal);
  const double unload = std::clamp(unload_time_left / unload_time_, 0.0, 1.0);   // +inf: 1
  const double ramp = std::clamp((time - entered) / ramp_time_, 0.0, 1.0);
  const double s = std::min(ramp, unload);
  caps_.push_back(s >= 1.0 ? kInfinity : std::max(s, 0.02) * weight_);
}

void ContactForces::write(const TaskContext& context, LevelRows& rows) {
  for (int k = 0; k < context.nf / 3; ++k) {
    const auto index = static_cast<std::size_t>(k);
    const Eigen::Vector3d& n = normals_[index];
    const int column = context.nu + 3 * k;
    auto normal_row = rows.new_row(0.0, caps_[index]);   // 0 <= n . f <= cap
    for (int i = 0; i < 3; ++i) normal_row[column + i] = n[i];
    if (!(friction_ > 0.0)) continue;
    // Tangents: world x projected on the ground (the ground is never a wall: a footstep's
    // tilt is bounded), and n x t1. On level ground: world x and y.
    const Eigen::Vector3d t1 = (Eigen::Vector3d::UnitX() - n.x() * n).normalized();
    const Eigen::Vector3d t2 = n.cross(t1);
    for (const Eigen::Vector3d* t : {&t1, &t2}) {
      for (double sign : {1.0, -1.0}) {
        auto cone = rows.new_row(-kInfinity, 0.0);   // sign t . f - mu n . f <= 0
        for (int i = 0; i < 3; ++i) cone[column + i] = sign * (*t)[i] - friction_ * n[i];
      }
    }
  }
}

void TorqueLimits::write(const TaskContext& context, LevelRows& rows) {
  const DynamicsMaps& maps = context.maps;
  for (int j = 0; j < context.model.nj(); ++j) {
    const double limit = context.model.joints()[static_cast<std::size_t>(j)].effort_limit;
    if (!(limit > 0.0) || !std::isfinite(limit)) continue;
    rows.add_row(maps.torque_u.row(j), maps.torque_f.row(j), -limit - maps.tau0[j], limit - maps.tau0[j]);
  }
}

void CenterOfMass::set_reference(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                                 const Eigen::Vector3d& acceleration) {
  position_ = position;
  velocity_ = velocity;
  acceleration_ = acceleration;
}

void CenterOfMass::write(const TaskContext& context, LevelRows& rows) {
  com_ = model::center_of_mass(context.model, context.data);
  const auto& Jcom = model::com_jacobian(context.model, context.data);
  const Eigen::Vector3d com_drift = model::com_drift(context.model, context.data);
  com_velocity_ = Jcom * context.v;
  const double kp = kp_, kv = 2.0 * std::sqrt(kp);
  Eigen::Vector2d reference, drift;
  for (int k = 0; k < 2; ++k) {
    reference[k] = acceleration_[k] - kp * (com_[k] - position_[k]) - kv * (com_velocity_[k] - velocity_[k]);
    drift[k] = com_drift[k];
  }
  rows.add_task(Jcom.topRows(2), drift, reference);
}

void Waist::write(const TaskContext& context, LevelRows& rows) {
  const FrameState frame = frame_state(context, frame_, J_);
  const model::Vector6d& drift6 = frame.drift;
  const model::Motion& velocity = frame.velocity;
  const model::SE3& waist = frame.placement;
  // Roll/pitch error: the tilt of the waist's z axis (world x, y of z_waist x z).
  const Eigen::Vector3d tilt = waist.rotation.col(2).cross(Eigen::Vector3d::UnitZ());
  const double kp = kp_, kv = 2.0 * std::sqrt(kp);
  // z, roll, pitch: rows 2, 3, 4 of the frame Jacobian, consecutive.
  Eigen::Vector3d drift, reference;
  drift << drift6[2], drift6[3], drift6[4];
  reference << acceleration_ - kp * (waist.translation.z() - height_) - kv * (velocity.linear.z() - rate_),
      kp * tilt.x() - kv * velocity.angular.x(), kp * tilt.y() - kv * velocity.angular.y();
  rows.add_task(J_.middleRows(2, 3), drift, reference);
}

SwingFoot::SwingFoot(const char* name, model::FrameIndex frame, double kp_orientation, double descent_velocity,
                     int nv)
    : StackTask(name), frame_(frame), kp_(kp_orientation), descent_velocity_(descent_velocity), J_(6, nv) {
  set_active(false);
}

void SwingFoot::set_target(SwingFootTask& trajectory, const Eigen::Vector3d& ankle_target,
                           const Eigen::Matrix3d& sole_rotation, double landing_time) {
  trajectory_ = &trajectory;
  target_ = ankle_target;
  rotation_ = sole_rotation;
  landing_time_ = landing_time;
}

void SwingFoot::write(const TaskContext& context, LevelRows& rows) {
  const FrameState frame = frame_state(context, frame_, J_);
  const model::Vector6d& drift = frame.drift;
  const model::Motion& velocity = frame.velocity;
  const model::SE3& placement = frame.placement;
  Eigen::Vector3d linear;
  if (context.time < landing_time_) {
    linear = trajectory_->reference(context.time, placement.translation, velocity.linear);
  } else {   // past the landing time without contact: over the target, coming down slowly
    const double kp = kp_, kv = 2.0 * std::sqrt(kp);
    linear.head<2>() = -kp * (placement.translation.head<2>() - target_.head<2>()) - kv * velocity.linear.head<2>();
    linear.z() = -kv * (velocity.linear.z() + descent_velocity_);
  }
  const double kp = kp_, kv = 2.0 * std::sqrt(kp);
  const Eigen::Vector3d angular = -kp * orientation_error(placement.rotation, rotation_) - kv * velocity.angular;
  model::Vector6d reference;
  reference << linear, angular;
  rows.add_task(J_, drift, reference);
}

FootExtreme::FootExtreme(const char* name, model::FrameIndex frame, const Eigen::Vector3d& corner, double kp,
                         double depth, double descent_velocity, int nv)
    : StackTask(name), frame_(frame), corner_(corner), kp_(kp), depth_(depth), descent_velocity_(descent_velocity),
      J_(3, nv) {
  set_active(false);
}

void FootExtreme::write(const TaskContext& context, LevelRows& rows) {
  const auto& model = context.model;
  auto& data = context.data;
  model::point_jacobian(model, data, frame_, corner_, J_);
  const Eigen::Vector3d drift = model::point_drift(model, data, frame_, corner_);
  const model::SE3& placement = model::frame_placement(data, frame_);
  const Eigen::Vector3d position = placement.rotation * corner_ + placement.translation;
  const double z_velocity = J_.row(2).dot(context.v);
  const double kp = kp_, kv = 2.0 * std::sqrt(kp);
  const double velocity_target =
      std::clamp(-(kp / kv) * (position.z() - (ground_ - depth_)), -descent_velocity_, descent_velocity_);
  const Eigen::Matrix<double, 1, 1> reference(-kv * (z_velocity - velocity_target)), drift_z(drift.z());
  rows.add_task(J_.middleRows(2, 1), drift_z, reference);
}

void Posture::write(const TaskContext& context, LevelRows& rows) {
  const DynamicsMaps& maps = context.maps;
  const double kv = kv_, kp = 0.25 * kv * kv;
  const Eigen::VectorXd& q = context.q;
  const Eigen::VectorXd& v = context.v;
  for (int j = 0; j < context.model.nj(); ++j) {
    const double reference = -kp * (q[7 + j] - (*reference_)[j]) - kv * v[6 + j];
    const double value = reference - maps.qdd0[6 + j];
    rows.new_row(value, value).head(context.nu) = maps.acceleration_u.row(6 + j);
  }
}

}  // namespace foothold::stack::tasks
