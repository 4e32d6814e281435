// dynamic_task_stack: the walking stack of tasks of Ramos et al. 2012 on the decoupled
// dynamics, as an HQP problem for a solver component (hqp_hcod, hqp_cascade). The core is
// foothold::stack::WalkingStack (include/foothold/stack/walking_stack.hpp); this plugin
// converts messages.
//
// Ports:   robot_state (in)  +  walking_reference (in, asynchronous, optional)
//          +  detected_contacts (in, asynchronous, optional)
//          ->  hqp_problem (out)  +  walking_status (out)
// Without a fresh walking reference for `stale_ticks` updates the robot does not walk blind:
// it finishes the step it is in and stands (counted in walking_status.stale_references).
// Variables x = [u; f]; the output maps are eq. (8) (torques) and eq. (10) (accelerations),
// so the solver publishes the joint command itself.
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/model/sole.hpp"
#include "foothold/plugin.hpp"
#include "foothold/saved_state_io.hpp"
#include "foothold/stack/walking_stack.hpp"

namespace foothold::components {

namespace {

Eigen::Isometry3d to_isometry(const msg::Pose& pose) {
  const auto& p = pose.position();
  const auto& o = pose.orientation();   // (w, x, y, z)
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(o[0], o[1], o[2], o[3]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

void to_pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, msg::Pose& pose) {
  const Eigen::Quaterniond quat(R);
  for (int k = 0; k < 3; ++k) pose.position()[static_cast<std::size_t>(k)] = t[k];
  pose.orientation() = {quat.w(), quat.x(), quat.y(), quat.z()};
}

bool finite_pose(const msg::Pose& pose) {
  for (double x : pose.position()) if (!std::isfinite(x)) return false;
  for (double x : pose.orientation()) if (!std::isfinite(x)) return false;
  return true;
}

msg::LandingCase to_msg(stack::ContactCase c) {
  switch (c) {
    case stack::ContactCase::none: return msg::LANDING_NONE;
    case stack::ContactCase::one_point: return msg::LANDING_ONE_POINT;
    case stack::ContactCase::two_points_1_3: return msg::LANDING_TWO_POINTS_1_3;
    case stack::ContactCase::two_points_2_2: return msg::LANDING_TWO_POINTS_2_2;
    case stack::ContactCase::support: return msg::LANDING_SUPPORT;
    case stack::ContactCase::patch: return msg::LANDING_PATCH;
  }
  return msg::LANDING_NONE;
}

msg::FootMode to_msg(stack::FootMode m) {
  switch (m) {
    case stack::FootMode::support: return msg::FOOT_SUPPORT;
    case stack::FootMode::swing: return msg::FOOT_SWING;
    case stack::FootMode::landing: return msg::FOOT_LANDING;
  }
  return msg::FOOT_SUPPORT;
}

}  // namespace

class DynamicTaskStack final : public Component {
 public:
  void declare(Declarations& d) override {
    const stack::WalkingStackParameters p;
    d.input(state_in_, "robot_state");
    d.input(reference_in_, "walking_reference", InputOptions{0, false});
    d.input(contacts_in_, "detected_contacts", InputOptions{0, false});
    d.output(problem_out_, "hqp_problem");
    d.output(status_out_, "walking_status");
    d.parameter("robot", robot_, "", "robot description (sim/robots/README.md) or URDF, relative: to the deployment root; required");
    d.parameter("feet", feet_, "", "right and left foot links (the left mirrors the right; empty: the robot description's)");
    d.parameter("waist", waist_, "", "waist link (empty: the robot description's)");
    d.parameter("sole_box", sole_box_, {}, "sole box of the right foot in its frame: centre x y z, size x y z, m (mirrored in y for "
                "the left; empty: the robot description's, else the foot's URDF collision box, as the plant reads it)",
                {-10.0, 10.0});
    d.parameter("kp_com", p_.kp_com, p.kp_com, "CoM task gain, 1/s^2 (paper: 10)", {1e-3, 1e5});
    d.parameter("kp_waist", p_.kp_waist, p.kp_waist, "waist task gain, 1/s^2 (paper: 1000)", {1e-3, 1e6});
    d.parameter("kp_foot_orientation", p_.kp_foot_orientation, p.kp_foot_orientation,
                "swing sole orientation gain, 1/s^2", {1e-3, 1e6});
    d.parameter("kp_extreme", p_.kp_extreme, p.kp_extreme, "foot-extreme z task gain, 1/s^2", {1e-3, 1e6});
    d.parameter("extreme_depth", p_.extreme_depth, p.extreme_depth,
                "extremes are driven towards this far below the landing height (at most "
                "descent_velocity down), m", {0.0, 0.5});
    d.parameter("kv_posture", p_.kv_posture, p.kv_posture, "posture damping Kv, 1/s (Kp = Kv^2 / 4)", {0.0, 1e4});
    d.parameter("posture", p_.posture, {}, "reference joint angles, rad (empty: the first measured)",
                {-10.0, 10.0});
    d.parameter("friction", p_.friction, p.friction,
                "Coulomb coefficient of the linearised friction cone (4-sided pyramid per point; "
                "0: normal forces only, as in the paper)", {0.0, 5.0});
    d.parameter("torque_limits", p_.torque_limits, p.torque_limits, "torque limits of the URDF as inequality rows");
    d.parameter("step_height", p_.step_height, p.step_height, "swing apex above lift-off/landing, m", {0.0, 1.0});
    d.parameter("hold_below", p_.hold_below, p.hold_below, "eq. 24 holds its value below this time left, s", {0.0, 1.0});
    d.parameter("descent_velocity", p_.descent_velocity, p.descent_velocity,
                "downward velocity after the landing time without contact, m/s", {1e-3, 1.0});
    d.parameter("contact_damping", p_.contact_damping, p.contact_damping,
                "contact points accelerate at -kd times their velocity, 1/s", {0.0, 1e4});
    d.parameter("force_ramp_time", p_.force_ramp_time, p.force_ramp_time,
                "a new contact's normal force cap rises from 0 to the weight in this time, s", {1e-4, 1.0});
    d.parameter("unload_time", p_.unload_time, p.unload_time,
                "the foot lifted next is unloaded over this last part of the double support, s", {1e-4, 1.0});
    d.parameter("sole_tolerance", p_.sole_tolerance, p.sole_tolerance,
                "detected points farther than this from the sole are rejected, m", {1e-5, 0.1});
    d.parameter("min_support_area", p_.min_support_area, p.min_support_area,
                "contact points spanning less than this area are a line, not a support, m^2", {1e-6, 0.1});
    d.parameter("min_center_depth", p_.min_center_depth, p.min_center_depth,
                "a support polygon holds the point below the ankle at least this far inside, m "
                "(-1: area only)", {-1.0, 0.2});
    d.parameter("rotor_inertia", rotor_inertia_, {},
                "reflected rotor inertia per joint, kg m^2 (one value: all joints; empty: the "
                "URDF's transmissions), as in the plant", {0.0, 100.0});
    d.parameter("joint_damping", joint_damping_, {},
                "viscous joint friction per joint, N m s/rad (one value: all joints; empty: the "
                "URDF's <dynamics damping>), as in the plant", {0.0, 1e4});
    d.parameter("release_time", p_.release_time, p.release_time,
                "a contact point the detector no longer reports leaves the solver after this time, s (0: never)", {0.0, 1.0});
    d.parameter("stale_ticks", stale_ticks_, 20,
                "updates without a fresh walking reference before the robot stops walking", {1, 100000});
  }

  void configure(const ConfigureContext& context) override {
    // The robot as described once beside its URDF (links, sole, drives), unless a parameter
    // of this component says otherwise.
    const model::RobotDescription description = model::read_robot_parameter(robot_, context.resolve_path(robot_));
    const std::string& robot = description.urdf;
    model::JointDrives drives = model::joint_drives(robot, joint_damping_, rotor_inertia_);
    p_.joint_damping = std::move(drives.damping);
    model_ = std::make_unique<model::RobotModel>(model::load_with_rotor_inertia(robot, drives.rotor_inertia));
    p_.take_robot(description, feet_, waist_, sole_box_);
    stack_ = std::make_unique<stack::WalkingStack>(*model_, p_);   // validates
    q_.setZero(model_->nq());
    v_.setZero(model_->nv());
    stale_ = static_cast<unsigned long long>(stale_ticks_);   // nothing received yet
    stale_count_ = 0;
    contacts_.reserve(msg::CONTACT_SET_CAPACITY);   // no allocation in update() for any set
  }

  // The walk goes on where it was: the stack's state machine and the last reference (same
  // robot and parameters expected: the sizes are checked).
  bool save_state(SavedState& state) const override {
    StateWriter out(state, "dynamic_task_stack", 2);
    stack_->save_state(out);
    out.value(target_);
    out.value(have_target_);
    out.value(stale_);
    out.value(stale_count_);
    return true;
  }
  bool restore_state(const SavedState& state) override {
    StateReader in(state, "dynamic_task_stack", 2);
    if (!in.valid()) return false;
    stack_->restore_state(in);
    in.value(target_);
    in.value(have_target_);
    in.value(stale_);
    in.value(stale_count_);
    return true;
  }

  UpdateStatus update(const Tick& tick) noexcept override {
    const msg::RobotState* state = state_in_.get();
    if (!state || !state_in_.fresh()) return UpdateStatus::ok;
    UpdateStatus status = UpdateStatus::ok;
    try {
      read_state(*state);
      const stack::WalkingTarget* target = read_reference();
      const bool have_contacts = read_contacts();
      const auto rejected_before = stack_->counters().rejected_contacts;
      stack_->update(tick.time, q_, v_, target, have_contacts ? &contacts_ : nullptr);
      const auto rejected = stack_->counters().rejected_contacts - rejected_before;
      if (rejected > 0) {
        report("detected_contacts: %llu point(s) rejected at tick %llu (non-finite, unknown body or off the sole; %llu so far)",
               static_cast<unsigned long long>(rejected), static_cast<unsigned long long>(tick.index),
               static_cast<unsigned long long>(stack_->counters().rejected_contacts));
        status = UpdateStatus::warning;
      }
      publish_problem();
      publish_status(target != nullptr);
    } catch (const std::exception& error) {
      report("task stack: %s", error.what());
      return UpdateStatus::error;
    }
    return status;
  }

 private:
  void read_state(const msg::RobotState& s) {
    const int nj = model_->nj();
    if (static_cast<int>(s.joint_position().size()) != nj || static_cast<int>(s.joint_velocity().size()) != nj)
      throw std::invalid_argument("robot_state has " + std::to_string(s.joint_position().size()) +
                                  " joints, the model " + std::to_string(nj));
    const auto& p = s.base_pose().position();
    const auto& o = s.base_pose().orientation();   // (w, x, y, z)
    const Eigen::Quaterniond quat(o[0], o[1], o[2], o[3]);
    q_.head<3>() << p[0], p[1], p[2];
    q_.segment<4>(3) << o[1], o[2], o[3], o[0];
    // The message's base twist is in world axes; the model's is in the base frame.
    const Eigen::Matrix3d Rt = quat.normalized().toRotationMatrix().transpose();
    const auto& lv = s.base_linear_velocity();
    const auto& av = s.base_angular_velocity();
    v_.head<3>() = Rt * Eigen::Vector3d(lv[0], lv[1], lv[2]);
    v_.segment<3>(3) = Rt * Eigen::Vector3d(av[0], av[1], av[2]);
    for (int j = 0; j < nj; ++j) {
      q_[7 + j] = s.joint_position()[static_cast<std::size_t>(j)];
      v_[6 + j] = s.joint_velocity()[static_cast<std::size_t>(j)];
    }
  }

  // The generator's sample, or null when it is stale (or malformed: counted as stale).
  const stack::WalkingTarget* read_reference() {
    const msg::WalkingReference* r = reference_in_.get();
    if (r && reference_in_.fresh()) {
      bool ok = finite_pose(r->left_foot()) && finite_pose(r->right_foot());
      for (int k = 0; k < 3; ++k)
        ok = ok && std::isfinite(r->com_position()[k]) && std::isfinite(r->com_velocity()[k]) &&
             std::isfinite(r->com_acceleration()[k]);
      if (ok) {
        stale_ = 0;
        fill_target(*r);
        return &target_;
      }
    }
    ++stale_;
    if (stale_ >= static_cast<unsigned long long>(stale_ticks_)) {
      ++stale_count_;
      return nullptr;
    }
    return have_target_ ? &target_ : nullptr;   // a short gap: the last reference holds
  }

  void fill_target(const msg::WalkingReference& r) {
    auto& t = target_;
    for (int k = 0; k < 3; ++k) {
      t.com[k] = r.com_position()[k];
      t.com_velocity[k] = r.com_velocity()[k];
      t.com_acceleration[k] = r.com_acceleration()[k];
    }
    t.swing_foot = r.phase() == msg::SUPPORT_LEFT ? 0 : r.phase() == msg::SUPPORT_RIGHT ? 1 : -1;
    t.foot_reference[0] = to_isometry(r.right_foot());
    t.foot_reference[1] = to_isometry(r.left_foot());
    t.has_landing = {false, false};
    t.next_lift = -1;
    t.time_to_lift = std::numeric_limits<double>::infinity();
    for (const auto& step : r.next_steps()) {
      const std::size_t f = step.foot() == msg::FOOT_RIGHT ? 0 : 1;
      if (t.next_lift < 0) t.next_lift = static_cast<int>(f);
      if (t.has_landing[f] || !finite_pose(step.sole_pose()) || !std::isfinite(step.landing_time())) continue;
      t.has_landing[f] = true;
      t.landing[f] = to_isometry(step.sole_pose());
      t.landing_time[f] = step.landing_time();
    }
    if (t.swing_foot < 0 && std::isfinite(r.phase_time_left())) t.time_to_lift = r.phase_time_left();
    if (t.swing_foot >= 0) t.next_lift = -1;
    have_target_ = true;
  }

  // False when no detector sample arrived this tick (then the assumed contacts stay).
  bool read_contacts() {
    contacts_.clear();
    const msg::ContactSet* set = contacts_in_.get();
    if (!set || !contacts_in_.fresh()) return false;
    for (const auto& point : set->points()) {
      stack::ObservedContact c;
      c.foot = point.body() == p_.feet[0] ? 0 : point.body() == p_.feet[1] ? 1 : -1;
      const auto& l = point.position_local();
      c.local = Eigen::Vector3d(l[0], l[1], l[2]);
      contacts_.push_back(c);   // the stack rejects unknown bodies and bad points, counted
    }
    return true;
  }

  void publish_problem() {
    const hqp::HqpProblem& problem = stack_->problem();
    const int n = problem.num_variables;
    msg::HqpProblem& out = problem_out_.sample();
    out.num_variables(static_cast<std::uint32_t>(n));
    out.levels().clear();
    out.a().clear();
    out.lower().clear();
    out.upper().clear();
    out.equality().clear();
    for (const auto& level : problem.levels) {
      msg::HqpLevel l;
      l.name(level.name);
      l.first_row(static_cast<std::uint32_t>(out.lower().size()));
      l.row_count(static_cast<std::uint32_t>(level.num_rows()));
      l.damping(level.damping);
      out.levels().push_back(l);
      for (Eigen::Index i = 0; i < level.A.rows(); ++i) {
        for (Eigen::Index j = 0; j < n; ++j) out.a().push_back(level.A(i, j));
        out.lower().push_back(level.lower[i]);
        out.upper().push_back(level.upper[i]);
        out.equality().push_back(level.lower[i] == level.upper[i]);
      }
    }
    const int nj = model_->nj();
    const Eigen::VectorXd& tau0 = stack_->torque_offset();
    const Eigen::MatrixXd& T = stack_->torque_matrix();
    out.output_kind(msg::OUTPUT_JOINT_EFFORT);
    out.output_size(static_cast<std::uint32_t>(nj));
    out.y0().assign(tau0.data(), tau0.data() + nj);
    out.y_matrix().clear();
    for (int i = 0; i < nj; ++i)
      for (int j = 0; j < n; ++j) out.y_matrix().push_back(T(i, j));
    const Eigen::VectorXd& qdd0 = stack_->acceleration_offset();
    const Eigen::MatrixXd& Q = stack_->acceleration_matrix();
    out.output2_size(static_cast<std::uint32_t>(nj));
    out.y0_2().assign(qdd0.data(), qdd0.data() + nj);
    out.y_matrix_2().clear();
    for (int i = 0; i < nj; ++i)
      for (int j = 0; j < n; ++j) out.y_matrix_2().push_back(Q(i, j));
    problem_out_.publish();
  }

  void fill_foot(int f, msg::FootStatus& out) const {
    const stack::FootState& foot = stack_->foot(f);
    out.mode(to_msg(foot.mode));
    out.contact_points(static_cast<std::uint32_t>(foot.solver_points()));
    out.first_case(to_msg(foot.first_case));
    const model::SE3& placement = stack_->foot_placement(f);
    to_pose(placement.rotation, placement.translation, out.measured());
    if (have_target_) {
      const Eigen::Isometry3d& ref = target_.foot_reference[static_cast<std::size_t>(f)];
      // The generator's sole pose, raised to the foot frame (ankle) like `measured`.
      to_pose(ref.linear(), ref.translation() - ref.linear() * Eigen::Vector3d(0, 0, p_.sole_height), out.reference());
    } else {
      to_pose(placement.rotation, placement.translation, out.reference());
    }
    for (int k = 0; k < 3; ++k) out.target()[static_cast<std::size_t>(k)] = foot.target[k];
  }

  void publish_status(bool walking) {
    msg::WalkingStatus& s = status_out_.sample();
    s.walking(walking);
    for (int k = 0; k < 3; ++k) {
      s.com_measured()[static_cast<std::size_t>(k)] = stack_->com()[k];
      s.com_reference()[static_cast<std::size_t>(k)] = stack_->com_reference()[k];
      s.com_velocity_measured()[static_cast<std::size_t>(k)] = stack_->com_velocity()[k];
    }
    fill_foot(1, s.left());
    fill_foot(0, s.right());
    const stack::WalkingCounters& c = stack_->counters();
    s.steps(c.steps);
    s.one_point_landings(c.one_point_landings);
    s.two_point_landings(c.two_point_landings);
    s.patch_landings(c.patch_landings);
    s.rejected_contacts(c.rejected_contacts);
    s.stale_references(stale_count_);
    status_out_.publish();
  }

  InputPort<msg::RobotState> state_in_;
  InputPort<msg::WalkingReference> reference_in_;
  InputPort<msg::ContactSet> contacts_in_;
  OutputPort<msg::HqpProblem> problem_out_;
  OutputPort<msg::WalkingStatus> status_out_;
  stack::WalkingStackParameters p_;
  std::string robot_, feet_, waist_;
  std::vector<double> sole_box_, rotor_inertia_, joint_damping_;
  std::int64_t stale_ticks_ = 20;
  std::unique_ptr<model::RobotModel> model_;
  std::unique_ptr<stack::WalkingStack> stack_;
  Eigen::VectorXd q_, v_;
  stack::WalkingTarget target_;
  bool have_target_ = false;
  unsigned long long stale_ = 0, stale_count_ = 0;
  std::vector<stack::ObservedContact> contacts_;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::DynamicTaskStack, "dynamic_task_stack",
                "walking stack of tasks on the decoupled dynamics: robot_state + walking_reference + "
                "detected_contacts -> hqp_problem + walking_status")
