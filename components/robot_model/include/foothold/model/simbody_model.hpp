// Simbody 3.7 twin of a foothold RobotModel (reference for tests; reused by the Simbody plant).
//
// Mapping (see robot_model.hpp for the foothold convention):
//  * body i of the RobotModel -> mobilized_bodies()[i]; the base uses MobilizedBody::Free with
//    F = Ground frame and M = base body frame; each revolute/continuous joint is a
//    MobilizedBody::Pin whose F/M frames have their z axis along the joint axis, each prismatic
//    joint a MobilizedBody::Slider with x along the axis, so Simbody's joint q/u equal foothold's.
//  * Simbody Free: q = (quaternion w,x,y,z ; position in world), u = (angular velocity in world ;
//    linear velocity in world). foothold: q base = (position ; quaternion x,y,z,w),
//    v base = (linear ; angular) in the BASE frame. Hence u = P(q) v with
//    u_ang = R v[3:6], u_lin = R v[0:3], joints identity; and foothold generalized forces are
//    P^T times Simbody's.
#pragma once

#include <Simbody.h>

#include <memory>
#include <vector>

#include "foothold/model/robot_model.hpp"

namespace foothold::model {

class SimbodyRobot;
/// Convenience: heap-allocated twin (SimbodyRobot is neither copyable nor movable).
std::unique_ptr<SimbodyRobot> make_simbody_robot(const RobotModel& model);

class SimbodyRobot {
 public:
  /// Builds the Simbody system (with uniform gravity (0, 0, -9.81)) and realizes its topology.
  explicit SimbodyRobot(const RobotModel& model);
  SimbodyRobot(const SimbodyRobot&) = delete;
  SimbodyRobot& operator=(const SimbodyRobot&) = delete;
  int nq() const { return nv_ + 1; }
  int nv() const { return nv_; }

  SimTK::MultibodySystem& system() { return system_; }
  SimTK::SimbodyMatterSubsystem& matter() { return matter_; }
  SimTK::GeneralForceSubsystem& forces() { return forces_; }
  SimTK::State& state() { return state_; }
  /// Index = foothold body index.
  const std::vector<SimTK::MobilizedBody>& mobilized_bodies() const { return mobilized_bodies_; }

  /// Sets state q/u from foothold q (nq) and v (nv) and realizes to Stage::Velocity.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  /// Reads back foothold q (nq) / v (nv) from the Simbody state (e.g. after a Simbody step).
  Eigen::VectorXd foothold_configuration() const;
  Eigen::VectorXd foothold_velocity() const;
  /// u = P v at the current base orientation. P is orthogonal, so the same map turns foothold
  /// generalized forces into Simbody mobility forces (tau_sim = P tau).
  Eigen::VectorXd to_simbody_u(const Eigen::VectorXd& v) const;
  /// P (nv x nv) with u = P v at the current base orientation.
  Eigen::MatrixXd velocity_map() const;
  /// 6 x nv Jacobian (linear; angular, world axes, wrt foothold v) of the frame of foothold
  /// body `body` moved to `point` (body coordinates), from Simbody's calcFrameJacobian.
  Eigen::MatrixXd frame_jacobian(int body, const Eigen::Vector3d& point) const;
  /// A = P^T M P at the current state (nv x nv).
  Eigen::MatrixXd mass_matrix() const;
  /// Generalized forces (foothold coordinates) P^T (M udot + c - gravity) for foothold vdot.
  Eigen::VectorXd inverse_dynamics(const Eigen::VectorXd& vdot) const;
  Eigen::Vector3d center_of_mass() const;
  /// World placement of foothold body i at the current state.
  SE3 body_placement(int body) const;

 private:
  Eigen::Matrix3d base_rotation() const;
  int nv_;
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  std::vector<SimTK::MobilizedBody> mobilized_bodies_;
  std::vector<double> masses_;
  std::vector<SimTK::Vec3> coms_;
  std::vector<int> u_index_;  ///< Simbody u index of foothold v index
  SimTK::State state_;
};

}  // namespace foothold::model
