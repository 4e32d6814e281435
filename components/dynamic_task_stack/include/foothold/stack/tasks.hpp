// Tasks of the stack (section II-C and IV-A): reference accelerations for task features.
// A task is "feature e with Jacobian J and drift Jdot v"; what these pieces decide is the
// reference acceleration edd* that eq. (11) asks the stack to realise.
#pragma once

#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

namespace foothold::stack {

/// PD reference edd* = -Kp e - Kv edot with Kv = 2 sqrt(Kp) (critical damping), applied to the
/// selected axes only (a partial task: e.g. the waist's z, roll and pitch).
class PdTask {
 public:
  /// `kp` > 0 (1/s^2); `axes`: 1 for a controlled row, 0 for a free one.
  PdTask(double kp, Eigen::VectorXd axes);
  double kp() const { return kp_; }
  double kv() const { return kv_; }
  /// Rows of the controlled axes, in order (size = number of selected axes).
  const Eigen::VectorXi& selected() const { return selected_; }
  /// e, edot: full-size error and its rate; returns edd* on the selected axes.
  Eigen::VectorXd reference(const Eigen::VectorXd& error, const Eigen::VectorXd& error_rate) const;
  /// The selected rows of a full Jacobian or drift.
  Eigen::MatrixXd select(const Eigen::MatrixXd& full) const;

 private:
  double kp_, kv_;
  Eigen::VectorXi selected_;
  Eigen::Index size_;
};

/// Eq. (24): the acceleration that brings a feature from (x0, v0) to (x_final, v_final) in
/// the time left T with a linear acceleration profile:
///   xdd0 = 6 (x_final - x0) / T^2 - 2 (v_final + 2 v0) / T.
/// Below `hold_below` seconds left the previous value is kept (section IV-A: T -> 0 blows up).
class InterpolationTask {
 public:
  explicit InterpolationTask(double hold_below = 0.01) : hold_below_(hold_below) {}
  Eigen::Vector3d reference(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
                            const Eigen::Vector3d& x_final, const Eigen::Vector3d& v_final,
                            double time_left);
  void reset() { previous_.setZero(); }

  /// The value held below hold_below (a runtime swap hands it over).
  template <class Self, class Archive>
  static void state_fields(Self& task, Archive& a) { a.value(task.previous_); }

 private:
  double hold_below_;
  Eigen::Vector3d previous_ = Eigen::Vector3d::Zero();
};

/// The swing foot of section IV-C: a first interpolation to the mid point (halfway between
/// lift-off and landing, `step_height` above the higher of the two), then a second one down to
/// the landing position given by the pattern generator. Positions in world, m.
class SwingFootTask {
 public:
  SwingFootTask(double step_height, double hold_below = 0.01)
      : step_height_(step_height), interpolation_(hold_below) {}
  /// Starts a swing at time `t_lift` from `lift_off`, to land at `landing` at `t_land`.
  void start(const Eigen::Vector3d& lift_off, const Eigen::Vector3d& landing, double t_lift,
             double t_land);
  /// The landing target may be updated by the pattern generator during the swing.
  void set_landing(const Eigen::Vector3d& landing) { landing_ = landing; }

  /// The swing under way (a runtime swap hands it over).
  template <class Self, class Archive>
  static void state_fields(Self& task, Archive& a) {
    InterpolationTask::state_fields(task.interpolation_, a);
    a.value(task.lift_off_);
    a.value(task.landing_);
    a.value(task.t_lift_);
    a.value(task.t_land_);
  }
  /// Reference acceleration at time t for the foot at (x, v).
  Eigen::Vector3d reference(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v);
  bool in_second_phase(double t) const { return t >= 0.5 * (t_lift_ + t_land_); }
  Eigen::Vector3d mid_point() const;

 private:
  double step_height_;
  InterpolationTask interpolation_;
  Eigen::Vector3d lift_off_ = Eigen::Vector3d::Zero(), landing_ = Eigen::Vector3d::Zero();
  double t_lift_ = 0.0, t_land_ = 0.0;
};

}  // namespace foothold::stack
