// The tasks of the walking stack (Ramos et al. 2012), one class per task, each writing its
// rows into its level of the formulation (formulation.hpp). Where each equation lives:
//   eq. (7)  torque-free dynamics                      tasks::Dynamics
//   eq. (3)  unilateral normal forces, with the force
//            transitions of contacts that come and go  tasks::ContactForces
//            friction pyramid                          tasks::ContactForces
//   eq. (8)  torque limits                             tasks::TorqueLimits
//   eq. (11) a task on u (every task below)            LevelRows::add_task
//   CoM x, y (section IV-B)                            tasks::CenterOfMass
//   waist z, roll, pitch (IV-B)                        tasks::Waist
//   eq. (24) swing foot, two phases (IV-C)             tasks::SwingFoot (+ SwingFootTask)
//   foot extremes z, eqs. (25)/(26) (IV-D)             tasks::FootExtreme
//   posture                                            tasks::Posture
// A PD task's gain kv is 2 sqrt(kp) (critical damping) unless said otherwise.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "foothold/stack/formulation.hpp"
#include "foothold/stack/tasks.hpp"

namespace foothold::stack::tasks {

/// Eq. (7): the six rows of the dynamics that no torque acts on (the free-floating base).
class Dynamics final : public StackTask {
 public:
  Dynamics() : StackTask("dynamics") {}
  void write(const TaskContext& context, LevelRows& rows) override;
};

/// Eq. (3) for every contact point in the solver: 0 <= f_n <= cap and, with friction > 0, the
/// linearised pyramid |f_t| <= mu f_n, along the ground's normal under the point (world z,
/// the paper's horizontal contacts, unless the foot landed on a tilted 3D footstep).
/// The cap is the force transition: a point that enters the solver has its cap ramp from 0
/// to the robot's weight over `ramp_time`; the points of a foot about to be lifted have theirs
/// lowered to 0 over its last `unload_time` of double support. A cap at the weight is none.
class ContactForces final : public StackTask {
 public:
  ContactForces(double friction, double ramp_time, double unload_time, double weight);
  /// Starts the tick's list of points (in the order of the decoupled dynamics' forces).
  void clear() {
    caps_.clear();
    normals_.clear();
  }
  /// A point in the solver since `entered` (s) on a foot whose unloading has `time_left` (s;
  /// +inf: none) before lift-off, on ground whose normal (world, unit) is `normal`: its
  /// normal force and friction pyramid are taken along it.
  void add_point(double time, double entered, double unload_time_left,
                 const Eigen::Vector3d& normal = Eigen::Vector3d::UnitZ());
  const std::vector<double>& caps() const { return caps_; }   ///< N, +inf: no cap
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  double friction_, ramp_time_, unload_time_, weight_;
  std::vector<double> caps_;   // per point, N
  std::vector<Eigen::Vector3d> normals_;   // per point, world
};

/// The bounds of eq. (8): |tau_j| <= effort limit of joint j, for joints that have one.
class TorqueLimits final : public StackTask {
 public:
  TorqueLimits() : StackTask("torque_limits") {}
  void write(const TaskContext& context, LevelRows& rows) override;
};

/// CoM x, y: edd* = a_ref - kp (c - c_ref) - kv (cdot - v_ref).
class CenterOfMass final : public StackTask {
 public:
  explicit CenterOfMass(double kp) : StackTask("com"), kp_(kp) {}
  void set_reference(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                     const Eigen::Vector3d& acceleration);
  /// The CoM and its velocity measured when the rows were last written.
  const Eigen::Vector3d& measured() const { return com_; }
  const Eigen::Vector3d& measured_velocity() const { return com_velocity_; }
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  double kp_;
  Eigen::Vector3d position_ = Eigen::Vector3d::Zero(), velocity_ = Eigen::Vector3d::Zero(),
                  acceleration_ = Eigen::Vector3d::Zero(), com_ = Eigen::Vector3d::Zero(),
                  com_velocity_ = Eigen::Vector3d::Zero();
};

/// The waist's height tracked (its rate and acceleration fed forward) and its roll and pitch
/// zero (rows z, roll, pitch of its frame).
class Waist final : public StackTask {
 public:
  Waist(model::FrameIndex frame, double kp, int nv)
      : StackTask("waist"), frame_(frame), kp_(kp), J_(6, nv) {}
  void set_height(double height, double rate = 0.0, double acceleration = 0.0) {
    height_ = height;
    rate_ = rate;
    acceleration_ = acceleration;
  }
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  model::FrameIndex frame_;
  double kp_, height_ = 0.0, rate_ = 0.0, acceleration_ = 0.0;
  Eigen::MatrixXd J_;
};

/// A swing foot (section IV-C): the ankle follows eq. (24) through the mid point and down to
/// the landing target (SwingFootTask) until the landing time, then keeps coming down at
/// `descent_velocity` while it moves over the target; the sole is turned to the landing
/// orientation (kp_orientation): level at the landing yaw, or tilted as the ground under a 3D
/// footstep.
class SwingFoot final : public StackTask {
 public:
  SwingFoot(const char* name, model::FrameIndex frame, double kp_orientation, double descent_velocity,
            int nv);
  /// The trajectory of eq. (24) and where and when the foot lands.
  void set_target(SwingFootTask& trajectory, const Eigen::Vector3d& ankle_target,
                  const Eigen::Matrix3d& sole_rotation, double landing_time);
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  model::FrameIndex frame_;
  double kp_, descent_velocity_;
  SwingFootTask* trajectory_ = nullptr;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  double landing_time_ = 0.0;
  Eigen::MatrixXd J_;
};

/// A sole corner of a landing foot brought down (section IV-D, z only): a PD towards `depth`
/// below the landing height with its velocity capped at `descent_velocity`, so that a corner
/// above a drop (the heel past an obstacle's edge) keeps coming down at a bounded speed until
/// it touches, instead of stopping at a height it guessed.
class FootExtreme final : public StackTask {
 public:
  FootExtreme(const char* name, model::FrameIndex frame, const Eigen::Vector3d& corner, double kp,
              double depth, double descent_velocity, int nv);
  /// The landing height of the sole (world z, m).
  void set_ground(double ground) { ground_ = ground; }
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  model::FrameIndex frame_;
  Eigen::Vector3d corner_;
  double kp_, depth_, descent_velocity_, ground_ = 0.0;
  Eigen::MatrixXd J_;
};

/// qdd_a = -kp (q - q_ref) - kv qd on the actuated joints, kp = kv^2 / 4, through eq. (10).
class Posture final : public StackTask {
 public:
  explicit Posture(double kv) : StackTask("posture"), kv_(kv) {}
  void set_reference(const Eigen::VectorXd& reference) { reference_ = &reference; }
  void write(const TaskContext& context, LevelRows& rows) override;

 private:
  double kv_;
  const Eigen::VectorXd* reference_ = nullptr;
};

}  // namespace foothold::stack::tasks
