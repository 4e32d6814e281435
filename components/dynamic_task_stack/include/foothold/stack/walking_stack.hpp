// The walking stack of tasks of Ramos et al. 2012 (sections II and IV), without DDS: from the
// measured state, the pattern generator's reference and the detected sole contacts, the HQP
// problem  (7) dynamics  <  (3) unilateral forces, friction, torque limits  <  CoM x/y  <
// waist z/roll/pitch  <  swing foot (eq. 24, two phases)  <  foot extremes z (IV-D)  <
// posture,  on the variables x = [u; f] of the decoupled dynamics, with the output maps of
// eqs. (8) and (10).
//
// Feet: index 0 and 1 in the order of the `feet` parameter (HRP-2: right, left). Each foot is
// in one of three modes:
//   support  its contact points are in the solver (initially the four sole corners; after a
//            landing, the points the detector found, and any found later);
//   swing    lifted by the pattern generator: no contact; the ankle follows the interpolation
//            of eq. (24) through the mid point `step_height` above, then down to the landing
//            target, the sole turned to the landing's orientation (its yaw, and its tilt when
//            the pattern generator plans the step on a slope). Contacts are only
//            accepted once the foot comes down (second phase);
//   landing  one or two points touch: they enter the solver at once, the swing task stops and
//            the extremes chosen by eqs. (25)/(26) are brought down by z tasks; each new
//            contact removes the task of the closest extreme; three points spanning an area
//            that holds the point below the ankle make it a support. Beyond the paper, for
//            rigid obstacle edges: a patch of points that misses that point tips over its edge
//            facing it, and a landing foot holds in the solver only the one or two points it
//            rotates about (select_extremes' pivots).
// The pattern generator runs open loop on its own timeline; a foot is lifted only when the
// other one is a support (a late landing postpones the next lift-off, counted).
//
// Force transitions (docs/walking.md): a contact that appears has its normal force capped by a
// ramp from 0 to the robot's weight over `force_ramp_time`; the foot that the pattern
// generator will lift next has its cap lowered from the weight to 0 over the last
// `unload_time` of the double support, so that neither making nor breaking a contact steps
// the forces. Contact points are also damped: their acceleration is -contact_damping times
// their velocity instead of 0 (a foot that lands moving is stopped, not kept moving).
//
// The pieces: the formulation holds the levels (formulation.hpp), one class per task writes
// each level's rows (stack_tasks.hpp, which maps every equation to its class), the
// supervisor runs the feet's contact state machine and retargets the tasks
// (walking_supervisor.hpp); this class wires them to the model and the decoupled dynamics.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "foothold/hqp/problem.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/decoupled_dynamics.hpp"
#include "foothold/stack/formulation.hpp"
#include "foothold/stack/stack_tasks.hpp"
#include "foothold/stack/walking_supervisor.hpp"
#include "foothold/stack/walking_types.hpp"

namespace foothold::stack {

class WalkingStack {
 public:
  /// Keeps a reference to `model` (must outlive the stack). Throws std::invalid_argument
  /// naming the parameter (unknown link, wrong posture size, ...).
  WalkingStack(const model::RobotModel& model, const WalkingStackParameters& parameters);
  WalkingStack(const WalkingStack&) = delete;   // the supervisor and the tasks point into it
  WalkingStack& operator=(const WalkingStack&) = delete;

  /// One control tick. q, v in the model's convention; `target` null when no fresh reference
  /// (the robot finishes any step, then stands with its CoM over the middle of its feet).
  /// `contacts`: the points the detector reports touching now (null: no detector, the assumed
  /// contacts stay); invalid ones (non finite, off the sole) are skipped and counted; points
  /// not reported for `release_time` leave the solver. Fills problem() and the output maps.
  void update(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
              const WalkingTarget* target, const std::vector<ObservedContact>* contacts);

  const hqp::HqpProblem& problem() const { return problem_; }
  /// Eq. (8): tau = tau0 + T x;  eq. (10): qdd_actuated = qdd0 + Q x.
  const Eigen::VectorXd& torque_offset() const { return maps_.tau0; }
  const Eigen::MatrixXd& torque_matrix() const { return T_; }
  const Eigen::VectorXd& acceleration_offset() const { return qdd0_; }
  const Eigen::MatrixXd& acceleration_matrix() const { return Q_; }

  /// The levels and their tasks (names, order), for inspection.
  const Formulation& formulation() const { return formulation_; }
  const FootState& foot(int f) const { return supervisor_.foot(f); }
  const WalkingCounters& counters() const { return supervisor_.counters(); }
  const Eigen::Vector3d& com() const { return com_task_->measured(); }
  const Eigen::Vector3d& com_velocity() const { return com_task_->measured_velocity(); }
  const Eigen::Vector3d& com_reference() const { return com_reference_; }
  const model::SE3& foot_placement(int f) const;
  const DecoupledDynamics& dynamics() const { return dynamics_; }
  const model::RobotData& data() const { return data_; }
  /// Contact points in the solver, both feet.
  int contact_points() const;
  /// Sole corner i of foot f in its frame (z = sole height).
  Eigen::Vector3d sole_corner(int f, int i) const { return supervisor_.sole_corner(f, i); }
  const SoleGeometry& sole(int f) const { return soles_[static_cast<std::size_t>(f)]; }

  /// Everything update() carries from one tick to the next (the feet's contact state
  /// machine, the swings, the stance, the counters), so that a stack of the same model and
  /// parameters continues exactly: a runtime swap. `Archive`: foothold::StateWriter /
  /// StateReader (saved_state_io.hpp) or anything with the same value/matrix/vector calls.
  /// Restoring may allocate (the feet's point lists take the saved sizes).
  template <class Archive>
  void save_state(Archive& archive) const { state_fields(*this, archive); }
  template <class Archive>
  void restore_state(Archive& archive) { state_fields(*this, archive); }

 private:
  template <class Self, class Archive>
  static void state_fields(Self& s, Archive& a) {
    WalkingSupervisor::state_fields(s.supervisor_, a);
    a.value(s.com_reference_);
    a.value(s.stand_point_);
    a.value(s.waist_height_);
    a.value(s.generator_com_z0_);
    a.value(s.initialised_);
    a.value(s.ever_walked_);
    a.matrix(s.posture_reference_, true);
  }

  /// The levels of the paper's stack and their tasks, in priority order.
  void make_tasks();
  /// The CoM reference: the generator's, else held (over the middle of the feet once a walk
  /// happened).
  void set_com_reference(const WalkingTarget* target);
  void build(double time, const WalkingTarget* target);

  const model::RobotModel& model_;
  WalkingStackParameters p_;
  model::RobotData data_;
  std::array<model::FrameIndex, 2> foot_frames_{};
  model::FrameIndex waist_frame_ = 0;
  std::array<SoleGeometry, 2> soles_;
  WalkingSupervisor supervisor_;
  DecoupledDynamics dynamics_;
  DynamicsMaps maps_;
  std::vector<ContactBody> bodies_ = std::vector<ContactBody>(2);   // one per foot, in foot order
  double weight_ = 0.0;

  Formulation formulation_;
  std::unique_ptr<tasks::Dynamics> dynamics_task_;
  std::unique_ptr<tasks::ContactForces> contact_forces_;
  std::unique_ptr<tasks::TorqueLimits> torque_limits_;
  std::unique_ptr<tasks::CenterOfMass> com_task_;
  std::unique_ptr<tasks::Waist> waist_task_;
  std::array<std::unique_ptr<tasks::SwingFoot>, 2> swing_tasks_;
  std::array<std::array<std::unique_ptr<tasks::FootExtreme>, 4>, 2> extreme_tasks_;
  std::unique_ptr<tasks::Posture> posture_task_;
  WalkingTasks walking_tasks_;   // the supervisor's view of them

  Eigen::VectorXd q_, v_, posture_reference_, damping_, b_;
  Eigen::Vector3d com_reference_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d stand_point_ = Eigen::Vector3d::Zero();
  double waist_height_ = 0.0;
  /// The generator's first CoM height: the waist rises and sinks with its CoM (slopes, stairs).
  double generator_com_z0_ = 0.0;
  bool initialised_ = false, ever_walked_ = false;

  hqp::HqpProblem problem_;
  Eigen::VectorXd qdd0_;
  Eigen::MatrixXd T_, Q_;
};

}  // namespace foothold::stack
