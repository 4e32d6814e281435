// simbody_plant: a URDF humanoid simulated by Simbody on a terrain scene, torque controlled.
//
// Ports:   joint_command (in, JointCommand effort mode, delay 1: the command of the previous tick)
//          robot_state   (out, RobotState: base pose and twist in world axes, joint q/qd/applied
//                         tau in model order, per-foot contact wrench about the foot link origin
//                         in world axes)
//          contacts      (out, ContactSet: the robot points within `contact_report_margin` of
//                         the terrain, with world/local position, normal, signed distance)
// At tick k the plant applies the latest valid command, integrates from t(k-1) to t(k) and
// publishes the state of t(k); tick 0 publishes the initial state. A command with NaN/Inf or
// of the wrong size (or in position mode: this plant has no servo) is not applied: the last
// valid one is held, counted, and reported with UpdateStatus::warning. When no valid command
// arrived for `command_timeout` (and until the first one), the plant applies the safe command
// `on_command_loss` (command_loss.hpp), says so on its status and counts it; commands apply
// again as soon as valid ones arrive. A fall (base below
// `fall_height`, or a non-foot shape touching the terrain) ends the run (stop_run) with the
// verdict as message. The physics lives in PlantCore (plant_core.hpp), testable without DDS.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Simbody.h>

#include "foothold/plant/command_loss.hpp"
#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"
#include "foothold/plugin.hpp"
#include "foothold/saved_state_io.hpp"

namespace foothold::components {

class SimbodyPlant final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(command_, "joint_command", {1, true});
    d.output(state_, "robot_state");
    d.output(contacts_, "contacts");
    d.parameter("robot", robot_, "", "robot description (sim/robots/README.md) or URDF, relative: to the deployment root; required");
    d.parameter("scene", scene_, "sim/scenes/flat.xml", "terrain scene file (sim/scenes/README.md)");
    d.parameter("scene_seed", scene_seed_, -1,
                "seed of the scene's random obstacles (-1: the file's); give the plant and the "
                "detector the same", {-1, 1000000000000000});
    d.parameter("posture", posture_, "",
                "initial joint angles file, 'joint angle' per line (empty: the robot description's, else all zero)");
    d.parameter("feet", feet_, "", "foot links (empty: the robot description's)");
    d.parameter("sole_box", sole_box_, {},
                "sole box of the first foot in its frame: centre x y z, size x y z, m (mirrored in y for "
                "the second; empty: the robot description's, else the foot's URDF collision box)", {-10.0, 10.0});
    d.parameter("sole_grid", sole_grid_, {3, 2},
                "contact points on each sole: nx ny grid over its bottom face, corners included", {2.0, 20.0}, 2);
    d.parameter("initial_base_xy", base_xy_, {0.0, 0.0}, "initial base x y, m", {-1e3, 1e3}, 2);
    d.parameter("initial_base_yaw", options_.initial_base_yaw, 0.0,
                "initial base yaw about the vertical, rad (e.g. 1e-9: a perturbed start)",
                {-3.2, 3.2});
    d.parameter("drop_height", options_.drop_height, 0.0,
                "lowest sole point above the terrain at t = 0, m (0: feet exactly on it)", {0.0, 2.0});
    d.parameter("joint_damping", joint_damping_, {},
                "viscous joint damping, N m s/rad (one value: all joints; or one per joint; "
                "empty: the URDF's <dynamics damping>)", {0.0, 1e3});
    d.parameter("rotor_inertia", rotor_inertia_, {},
                "reflected rotor inertia (armature) per joint, kg m^2 (one value: all joints; "
                "empty: the URDF's transmissions)", {0.0, 100.0});
    d.parameter("effort_limit_scale", options_.effort_limit_scale, 1.0,
                "commands are clamped to this times the URDF effort limits", {0.0, 100.0});
    d.parameter("contact_stiffness", options_.contact_stiffness, 1e5, "normal stiffness per contact point, N/m", {1.0, 1e8});
    d.parameter("contact_damping", options_.contact_damping, 250.0, "normal damping per contact point, N s/m", {0.0, 1e6});
    d.parameter("tangential_stiffness", options_.tangential_stiffness, 5e4,
                "stick spring per contact point, N/m", {1.0, 1e8});
    d.parameter("tangential_damping", options_.tangential_damping, 150.0,
                "tangential damping per contact point, N s/m", {0.0, 1e6});
    d.parameter("edge_contacts", options_.edge_contacts, true,
                "the edges of the obstacles' top faces push on the soles too (off: sole points only, "
                "which lets edges cut into tilted soles)");
    d.parameter("friction_scale", options_.friction_scale, 1.0, "multiplies the scene's friction coefficients", {0.0, 10.0});
    d.parameter("fall_height", options_.fall_height, 0.4, "base height below which the robot fell, m", {-1e3, 1e3});
    d.parameter("integrator", integrator_, "semi_explicit_euler",
                "semi_explicit_euler (fixed step, allocation free) or runge_kutta_merson (error controlled)",
                {"semi_explicit_euler", "runge_kutta_merson"});
    d.parameter("integrator_step", options_.integrator_step, 5e-4, "semi_explicit_euler step, s", {1e-6, 1e-2});
    d.parameter("accuracy", options_.accuracy, 1e-9, "runge_kutta_merson relative accuracy", {1e-14, 1e-1});
    d.parameter("gravity", options_.gravity, true, "uniform gravity (0, 0, -9.81)");
    d.parameter("visualizer", visualizer_, false,
                "show the run in Simbody's visualizer (needs a display; off: headless)");
    d.parameter("visualizer_rate", visualizer_rate_, 30.0, "visualizer frames per simulated second",
                {1.0, 1000.0});
    d.parameter("on_command_loss", loss_kind_, "hold",
                "safe command when no valid joint_command arrived for command_timeout, and before "
                "the first one: hold (last torques + PD to the posture), damp, zero",
                {"hold", "damp", "zero"});
    d.parameter("command_timeout", loss_.timeout, 0.0025,
                "s without a valid joint_command before the safe command applies (2.5 periods "
                "at 1 kHz; raise it for a controller slower than the plant)", {0.0, 10.0});
    d.parameter("safe_bandwidth", loss_.bandwidth, 20.0,
                "Hz, of the safe command's joint PD: kp = I (2 pi f)^2, kd = 2 zeta I (2 pi f), "
                "I the joint's inertia at the initial posture", {0.1, 200.0});
    d.parameter("safe_damping_ratio", loss_.damping_ratio, 1.0, "zeta of the safe joint PD",
                {0.0, 10.0});
    d.parameter("contact_report_margin", report_margin_, 0.01,
                "points closer than this to the terrain are published on `contacts`, m", {0.0, 10.0});
  }

  void configure(const ConfigureContext& context) override {
    options_.sole_grid_x = static_cast<int>(sole_grid_[0]);
    options_.sole_grid_y = static_cast<int>(sole_grid_[1]);
    const model::RobotDescription description = model::read_robot_parameter(robot_, context.resolve_path(robot_));
    options_.feet = model::described_feet(description, feet_);
    options_.sole_box = model::described_sole(description, sole_box_);
    if (options_.feet.size() > 8) throw std::invalid_argument("parameter 'feet': at most 8 feet");
    options_.integrator = integrator_ == "runge_kutta_merson" ? plant::Integrator::runge_kutta_merson
                                                              : plant::Integrator::semi_explicit_euler;
    options_.initial_base_xy = {base_xy_[0], base_xy_[1]};
    options_.initial_joints.clear();
    const std::string posture =
        model::described_posture(description, posture_.empty() ? "" : context.resolve_path(posture_));
    if (!posture.empty()) options_.initial_joints = model::read_posture(posture);
    // The robot's drives, written once beside its links, unless the deployment says otherwise.
    const std::string& robot = description.urdf;
    model::JointDrives drives = model::joint_drives(robot, joint_damping_, rotor_inertia_);
    options_.joint_damping = std::move(drives.damping);
    options_.rotor_inertia = std::move(drives.rotor_inertia);
    const sim::Scene scene = sim::load_scene(context.resolve_path(scene_), sim::SceneOverrides{scene_seed_});
    core_ = std::make_unique<plant::PlantCore>(robot, scene, options_);
    const auto joints = static_cast<std::size_t>(core_->joint_count());
    command_buffer_.assign(joints, 0.0);
    joint_q_.assign(joints, 0.0);
    joint_qd_.assign(joints, 0.0);
    rejected_commands_ = 0;
    loss_.kind = plant::parse_safe_command(loss_kind_);
    watchdog_.configure(loss_, core_->joint_inertias());
    viewer_.reset();
    if (visualizer_) {
      // Opt-in only: the visualizer is a separate process (simbody-visualizer) fed from
      // update(), which then does I/O. Body frames are drawn; shapes are not decorated yet.
      viewer_ = std::make_unique<SimTK::Visualizer>(core_->system());
      viewer_->setMode(SimTK::Visualizer::PassThrough);
      frame_every_ = std::max<std::uint64_t>(
          1, static_cast<std::uint64_t>(1.0 / (visualizer_rate_ * context.period()) + 0.5));
    }
  }

  void activate() override {
    const std::size_t feet = core_->feet().size();
    state_.preallocate([feet](msg::RobotState& s) {
      s.joint_position().reserve(msg::MAX_JOINTS);
      s.joint_velocity().reserve(msg::MAX_JOINTS);
      s.joint_effort().reserve(msg::MAX_JOINTS);
      s.contact_wrenches().reserve(8);
      s.contact_wrenches().resize(feet);   // the generated default constructor allocates
    });
    contacts_.preallocate([](msg::ContactSet& c) { c.points().reserve(msg::CONTACT_SET_CAPACITY); });
  }

  UpdateStatus update(const Tick& tick) noexcept override {
    UpdateStatus status = UpdateStatus::ok;
    if (tick.index > 0) {
      status = apply_command(tick);
      try {
        core_->step_to(tick.time);
      } catch (const std::exception& error) {
        report("Simbody failed to integrate to t = %.6f s: %s", tick.time, error.what());
        return UpdateStatus::error;
      }
    }
    publish_state();
    publish_contacts();
    if (viewer_ && tick.index % frame_every_ == 0) viewer_->report(core_->state());
    const char* verdict = core_->fall_verdict();
    if (verdict[0] != '\0') {
      report("%s", verdict);
      return UpdateStatus::stop_run;
    }
    return status;
  }

  std::uint64_t rejected_commands() const { return rejected_commands_; }

  // The robot goes on where it is: the Simbody state, the contact laws' memory, the torques
  // held and the command watchdog (same robot, scene and options expected: sizes checked).
  bool save_state(SavedState& state) const override {
    StateWriter out(state, "simbody_plant", 1);
    core_->save_state(out);
    watchdog_.save_state(out);
    out.value(rejected_commands_);
    return true;
  }
  bool restore_state(const SavedState& state) override {
    StateReader in(state, "simbody_plant", 1);
    if (!in.valid()) return false;
    core_->restore_state(in);
    watchdog_.restore_state(in);
    in.value(rejected_commands_);
    return true;
  }

 private:
  bool visualizer_ = false;
  double visualizer_rate_ = 30.0;
  std::unique_ptr<SimTK::Visualizer> viewer_;
  std::uint64_t frame_every_ = 1;

 public:

 private:
  UpdateStatus apply_command(const Tick& tick) noexcept {
    UpdateStatus status = UpdateStatus::ok;
    const msg::JointCommand* command = command_.get();
    if (command && command_.fresh()) {
      const char* why = invalid(*command);
      if (!why) {
        core_->set_torques(command->effort().data());
        const double since = tick.time - watchdog_.last_command_time();
        if (watchdog_.command_applied(tick.time)) {
          report("joint_command back after %.1f ms without one: applying commands again (%llu "
                 "command losses so far)", since * 1e3,
                 static_cast<unsigned long long>(watchdog_.losses()));
          return UpdateStatus::warning;
        }
        return UpdateStatus::ok;
      }
      ++rejected_commands_;
      report("joint_command of tick %llu rejected (%s, %zu values for %zu joints): holding the "
             "last valid one; %llu rejected so far",
             static_cast<unsigned long long>(command_.sample_tick()), why, command->effort().size(),
             command_buffer_.size(), static_cast<unsigned long long>(rejected_commands_));
      status = UpdateStatus::warning;
    }
    if (!watchdog_.due(tick.time)) return status;   // a short gap: the last torques hold
    read_joints();
    if (!watchdog_.engaged()) {
      watchdog_.engage(tick.time, joint_q_.data(), core_->applied_torques().data());
      // The wall clock (Unix time) lets an operator or a test line this up with the fault.
      const double now = std::chrono::duration<double>(
                             std::chrono::system_clock::now().time_since_epoch()).count();
      if (watchdog_.ever_commanded())
        report("no valid joint_command for %.1f ms (since tick %llu): safe command '%s' from "
               "t = %.3f s (wall clock %.6f s); %llu command losses so far",
               (tick.time - watchdog_.last_command_time()) * 1e3,
               static_cast<unsigned long long>(command_.sample_tick()),
               plant::to_string(loss_.kind), tick.time, now,
               static_cast<unsigned long long>(watchdog_.losses()));
      else
        report("no joint_command yet: safe command '%s' from t = %.3f s (wall clock %.6f s)",
               plant::to_string(loss_.kind), tick.time, now);
      status = UpdateStatus::warning;
    }
    watchdog_.safe_torques(joint_q_.data(), joint_qd_.data(), command_buffer_.data());
    core_->set_torques(command_buffer_.data());
    return status;
  }

  const char* invalid(const msg::JointCommand& command) const noexcept {
    const auto& effort = command.effort();
    if (command.mode() != msg::COMMAND_EFFORT) return "position mode (this plant takes efforts)";
    if (effort.size() != command_buffer_.size()) return "wrong size";
    for (double value : effort)
      if (!std::isfinite(value)) return "NaN or Inf value";
    return nullptr;
  }

  void read_joints() noexcept {
    for (std::size_t j = 0; j < joint_q_.size(); ++j) {
      joint_q_[j] = core_->joint_position(static_cast<int>(j));
      joint_qd_[j] = core_->joint_velocity(static_cast<int>(j));
    }
  }

  void publish_state() noexcept {
    msg::RobotState& out = state_.sample();
    const Eigen::Vector3d p = core_->base_position();
    const Eigen::Vector4d quat = core_->base_quaternion_wxyz();
    const Eigen::Vector3d v = core_->base_linear_velocity(), w = core_->base_angular_velocity();
    out.base_pose().position() = {p.x(), p.y(), p.z()};
    out.base_pose().orientation() = {quat[0], quat[1], quat[2], quat[3]};
    out.base_linear_velocity() = {v.x(), v.y(), v.z()};
    out.base_angular_velocity() = {w.x(), w.y(), w.z()};
    const auto n = static_cast<std::size_t>(core_->joint_count());
    out.joint_position().resize(n);
    out.joint_velocity().resize(n);
    out.joint_effort().resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      out.joint_position()[i] = core_->joint_position(static_cast<int>(i));
      out.joint_velocity()[i] = core_->joint_velocity(static_cast<int>(i));
      out.joint_effort()[i] = core_->applied_torques()[i];
    }
    const auto& wrenches = core_->foot_wrenches();
    out.contact_wrenches().resize(wrenches.size());
    for (std::size_t f = 0; f < wrenches.size(); ++f) {
      msg::EndEffectorWrench& e = out.contact_wrenches()[f];
      e.frame() = core_->feet()[f].c_str();
      e.measured().force() = {wrenches[f].force.x(), wrenches[f].force.y(), wrenches[f].force.z()};
      e.measured().moment() = {wrenches[f].moment.x(), wrenches[f].moment.y(), wrenches[f].moment.z()};
      e.in_contact(wrenches[f].in_contact);
    }
    state_.publish();
  }

  void publish_contacts() noexcept {
    msg::ContactSet& out = contacts_.sample();
    out.points().clear();
    const auto& points = core_->contact_points();
    const auto& samples = core_->contact_samples();
    for (std::size_t i = 0; i < points.size() && out.points().size() < msg::CONTACT_SET_CAPACITY; ++i) {
      if (samples[i].distance >= report_margin_) continue;
      // Copy a blank: the generated default constructor registers the type (allocates), the
      // copy constructor does not.
      out.points().push_back(blank_point_);
      msg::ContactPoint& c = out.points().back();
      c.body() = points[i].link.c_str();
      c.position_local() = {points[i].local.x(), points[i].local.y(), points[i].local.z()};
      c.position_world() = {samples[i].position.x(), samples[i].position.y(), samples[i].position.z()};
      c.normal_world() = {samples[i].normal.x(), samples[i].normal.y(), samples[i].normal.z()};
      c.distance(samples[i].distance);
    }
    // Terrain edges under the soles, where they are (their depth as a negative distance).
    for (const auto& edge : core_->edge_contacts()) {
      if (!edge.active || out.points().size() >= msg::CONTACT_SET_CAPACITY) continue;
      out.points().push_back(blank_point_);
      msg::ContactPoint& c = out.points().back();
      c.body() = core_->feet()[static_cast<std::size_t>(edge.foot)].c_str();
      c.position_local() = {edge.local.x(), edge.local.y(), edge.local.z()};
      c.position_world() = {edge.position.x(), edge.position.y(), edge.position.z()};
      c.normal_world() = {edge.normal.x(), edge.normal.y(), edge.normal.z()};
      c.distance(-edge.depth);
    }
    contacts_.publish();
  }

  InputPort<msg::JointCommand> command_;
  OutputPort<msg::RobotState> state_;
  OutputPort<msg::ContactSet> contacts_;
  msg::ContactPoint blank_point_;
  std::string robot_, scene_, posture_, feet_, integrator_;
  std::vector<double> sole_box_;
  std::vector<double> base_xy_, sole_grid_, joint_damping_, rotor_inertia_;
  double report_margin_ = 0.01;
  std::int64_t scene_seed_ = -1;
  plant::PlantOptions options_;
  std::unique_ptr<plant::PlantCore> core_;
  std::vector<double> command_buffer_, joint_q_, joint_qd_;
  std::uint64_t rejected_commands_ = 0;
  std::string loss_kind_;
  plant::CommandLossOptions loss_;
  plant::CommandWatchdog watchdog_;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::SimbodyPlant, "simbody_plant",
                "URDF humanoid on a terrain scene in Simbody: joint_command (effort) -> robot_state, contacts")
