// herdt_pattern_generator: the Herdt et al. 2010 velocity-reference walking MPC as a
// component (core: include/foothold/walking/pattern_generator.hpp).
//
// Ports:  walking_command (in, WalkingCommand, asynchronous, may be absent: the robot
//         stands), walking_status (in, WalkingStatus, delay 1, asynchronous: read only with
//         initial_feet = measured)  ->  walking_reference (out, WalkingReference).
// initial_feet = measured: the first plan starts from the feet and the CoM that the task
// stack measures (walking_status), not from initial_right_foot, so that a controller
// restarted after the robot walked away from its start plans from where the robot stands.
// Until a walking_status has come nothing is published (the stack holds its stance).
// The component's period is the generator's control period; `sampling_period` must be a
// whole multiple of it. Bad input: a command beyond the limits is clamped (reported once per
// episode, status warning); a non-finite command is ignored, the last valid one holds, and
// counted (status warning); a failed MPC solve follows the previous plan (status warning).
// No CoM feedback: the generator runs open loop (its own state), as Herdt et al. do.
// The robot's numbers (sole, CoM height, standing feet) come from the `robot` description
// unless given (model::standing_stance).
// With `scene`, footsteps are planned in 3D on its terrain (SceneGround): height and tilt of
// each step from the terrain under its sole, the CoM height following the feet, a next step
// over an edge moved to the nearest flat place (a warning when none is feasible).
#include <array>
#include <cmath>
#include <memory>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "foothold/model/robot_description.hpp"
#include "foothold/plugin.hpp"
#include "foothold/saved_state_io.hpp"
#include "foothold/sim/scene.hpp"
#include "foothold/walking/pattern_generator.hpp"
#include "foothold/walking/scene_ground.hpp"

namespace foothold::components {

namespace {

using walking::FootPose;
using walking::HerdtPatternGenerator;
using walking::PatternGeneratorParameters;
using walking::SceneGround;

walking::Box2d box_from(const std::vector<double>& v, const char* name) {
  if (v.size() != 4)
    throw std::invalid_argument(std::string("parameter '") + name +
                                "' needs 4 values: x_min x_max y_min y_max");
  return walking::Box2d{v[0], v[1], v[2], v[3]};
}

void to_pose(const walking::FootReference& foot, msg::Pose& pose) {
  pose.position()[0] = foot.pose.position.x();
  pose.position()[1] = foot.pose.position.y();
  pose.position()[2] = foot.pose.z + foot.height;
  Eigen::Quaterniond q(std::cos(foot.pose.yaw / 2), 0.0, 0.0, std::sin(foot.pose.yaw / 2));   // yaw about z
  // A tilted sole: the heading turned onto the ground (the tilt that takes z to the normal).
  if (foot.pose.normal != Eigen::Vector3d::UnitZ())
    q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), foot.pose.normal) * q;
  pose.orientation()[0] = q.w();   // (w, x, y, z)
  pose.orientation()[1] = q.x();
  pose.orientation()[2] = q.y();
  pose.orientation()[3] = q.z();
}

}  // namespace

class HerdtPatternGeneratorComponent final : public Component {
 public:
  void declare(Declarations& d) override {
    const PatternGeneratorParameters p;  // the defaults
    d.input(command_in_, "walking_command", InputOptions{0, false});
    d.input(status_in_, "walking_status", InputOptions{1, false});
    d.output(reference_out_, "walking_reference");
    d.parameter("sampling_period", p_.sampling_period, p.sampling_period,
                "MPC sample T, s (a whole multiple of the component period)", {1e-3, 1.0});
    d.parameter("horizon", horizon_, p.horizon, "MPC horizon N, samples", {2, 200});
    d.parameter("single_support_duration", p_.single_support_duration,
                p.single_support_duration, "s, a whole multiple of T", {1e-3, 10.0});
    d.parameter("double_support_duration", p_.double_support_duration,
                p.double_support_duration, "s, a whole multiple of T", {1e-3, 10.0});
    d.parameter("start_double_support_duration", p_.start_double_support_duration,
                p.start_double_support_duration,
                "double support before the first step, s (whole multiple of T)", {1e-3, 10.0});
    d.parameter("robot", robot_, "",
                "robot description (or URDF): the sole, the standing feet and the CoM height of its "
                "posture, base at the origin (model::standing_stance), for the parameters left unset");
    d.parameter("com_height", p_.com_height, 0.0,
                "CoM height above the ground, m (0: the robot's, standing in its posture)", {0.0, 5.0});
    d.parameter("gravity", p_.gravity, p.gravity, "m/s^2", {0.1, 100.0});
    d.parameter("ground_height", p_.ground_height, p.ground_height, "world z of the ground, m");
    d.parameter("step_height", p_.step_height, p.step_height, "swing-foot apex, m", {0.0, 1.0});
    d.parameter("velocity_weight", p_.velocity_weight, p.velocity_weight,
                "alpha, windowed CoM velocity error", {0.0, 1e6});
    d.parameter("velocity_window", velocity_window_, p.velocity_window,
                "samples averaged in the velocity error (1: instantaneous)", {1, 100});
    d.parameter("instantaneous_velocity_weight", p_.instantaneous_velocity_weight,
                p.instantaneous_velocity_weight, "instantaneous CoM velocity error weight",
                {0.0, 1e6});
    d.parameter("zmp_weight", p_.zmp_weight, p.zmp_weight, "beta, ZMP centring (walking)",
                {0.0, 1e6});
    d.parameter("standing_zmp_weight", p_.standing_zmp_weight, p.standing_zmp_weight,
                "beta while standing and stopping", {0.0, 1e6});
    d.parameter("jerk_weight", p_.jerk_weight, p.jerk_weight, "gamma, CoM jerk", {0.0, 1e6});
    d.parameter("right_sole", right_sole_, {},
                "right sole in its frame: x_min x_max y_min y_max, m (left: mirrored; empty: the "
                "robot's)", {-1.0, 1.0});
    d.parameter("zmp_margin_x", p_.zmp_margin_x, p.zmp_margin_x,
                "ZMP security margin per side along the foot, m", {0.0, 1.0});
    d.parameter("zmp_margin_y", p_.zmp_margin_y, p.zmp_margin_y,
                "ZMP security margin per side across the foot, m", {0.0, 1.0});
    d.parameter("reachability", reachability_,
                {p.reachability.x_min, p.reachability.x_max, p.reachability.y_min,
                 p.reachability.y_max},
                "new step in the previous foot's frame: x_min x_max |y|_min |y|_max, m",
                {-2.0, 2.0}, 4);
    d.parameter("max_step_yaw", p_.max_step_yaw, p.max_step_yaw,
                "|yaw change| between consecutive steps, rad", {0.0, 1.5});
    d.parameter("standing_feet_distance", p_.standing_feet_distance, 0.0,
                "lateral distance of the feet when standing, m (0: the robot's posture)", {0.0, 2.0});
    d.parameter("stopping_steps", stopping_steps_, p.stopping_steps,
                "free steps at zero velocity before the last one after a stop", {0, 10});
    d.parameter("landing_freeze_duration", p_.landing_freeze_duration,
                p.landing_freeze_duration,
                "s before touch-down during which the landing target stays (multiple of T)",
                {0.0, 10.0});
    d.parameter("capture_point_constraint", p_.capture_point_constraint,
                p.capture_point_constraint,
                "constrain the capture point at the end of the horizon to the last support");
    d.parameter("qp_max_iterations", qp_max_iterations_, p.qp_max_iterations,
                "active-set changes per QP solve", {1, 100000});
    d.parameter("max_forward_velocity", p_.max_forward_velocity, p.max_forward_velocity,
                "|forward| command limit, m/s", {0.0, 5.0});
    d.parameter("max_lateral_velocity", p_.max_lateral_velocity, p.max_lateral_velocity,
                "|lateral| command limit, m/s", {0.0, 5.0});
    d.parameter("max_yaw_rate", p_.max_yaw_rate, p.max_yaw_rate, "|yaw rate| command limit, rad/s",
                {0.0, 10.0});
    d.parameter("zero_velocity_threshold", p_.zero_velocity_threshold,
                p.zero_velocity_threshold, "below it a command means stand, m/s and rad/s",
                {1e-9, 1.0});
    d.parameter("initial_right_foot", initial_right_foot_, {},
                "standing right sole: x y (m) yaw (rad), the left one beside it (empty: the robot's "
                "posture, base at the origin)", {-1e3, 1e3});
    d.parameter("scene", scene_, "",
                "terrain scene file the footsteps are planned on (3D footsteps: height and tilt of "
                "each step from the terrain under its sole); empty: the plane z = ground_height");
    d.parameter("scene_seed", scene_seed_, -1,
                "seed of the scene's random obstacles (-1: the file's); the plant's and the "
                "detector's", {-1, 1000000000000000});
    d.parameter("footstep_flatness", footstep_flatness_, 0.005,
                "m: a sole whose terrain leaves a larger gap under its fitted plane does not rest "
                "flat (an edge under it): planned level at the lowest point under it", {0.0, 1.0});
    d.parameter("max_footstep_tilt", max_footstep_tilt_, 0.35,
                "rad: a steeper fitted plane does not rest flat either", {0.0, 1.2});
    d.parameter("footstep_margin", footstep_margin_, 0.01,
                "m added to the sole on every side when the terrain under a step is looked at",
                {0.0, 0.2});
    d.parameter("footstep_search_radius", p_.footstep_search_radius, 0.1,
                "m: with a scene, a next step that does not rest flat moves to the nearest place "
                "within this radius where it does, the MPC solved again with it there (0: off)",
                {0.0, 0.5});
    d.parameter("initial_feet", initial_feet_, "configured",
                "where the first plan starts: configured (initial_right_foot) or measured (the "
                "feet and CoM of the first walking_status: a restart away from the start)",
                {"configured", "measured"});
  }

  void configure(const ConfigureContext& context) override {
    // The generator's parameters from the declared ones (left as set: a second configure
    // derives them again).
    PatternGeneratorParameters p = p_;
    p.horizon = static_cast<int>(horizon_);
    p.velocity_window = static_cast<int>(velocity_window_);
    p.stopping_steps = static_cast<int>(stopping_steps_);
    p.qp_max_iterations = static_cast<int>(qp_max_iterations_);
    p.control_period = context.period();
    std::vector<double> right_sole = right_sole_, right_foot = initial_right_foot_;
    take_robot_stance(context, p, right_sole, right_foot);
    p.right_sole = box_from(right_sole, "right_sole");
    p.reachability = box_from(reachability_, "reachability");
    // The footstep search needs a terrain: without a scene it is off, and the QP has no
    // capture-point rows for it.
    if (scene_.empty()) p.footstep_search_radius = 0.0;
    generator_.reset();
    generator_.emplace(p);  // validates (names the parameter) and preallocates
    ground_.reset();
    if (!scene_.empty()) {
      ground_ = std::make_unique<SceneGround>(
          sim::load_scene(context.resolve_path(scene_), sim::SceneOverrides{scene_seed_}), p.right_sole,
          footstep_margin_, footstep_flatness_, max_footstep_tilt_);
      generator_->set_ground_model(ground_.get());
    }
    if (right_foot.size() != 3)
      throw std::invalid_argument("parameter 'initial_right_foot' needs 3 values: x y yaw");
    initial_right_ = FootPose{Eigen::Vector2d(right_foot[0], right_foot[1]), right_foot[2]};
  }

  void activate() override {
    if (restored_) {   // a swap: restore_state() came first, the walk goes on
      restored_ = false;
      started_at_tick_ = true;
    } else {
      generator_->reset(initial_right_, 0.0);
      failure_reported_ = 0;
    }
    reference_out_.preallocate(
        [](msg::WalkingReference& r) { r.next_steps().reserve(walking::kMaxPreviewedSteps); });
  }

  UpdateStatus update(const Tick& tick) noexcept override {
    UpdateStatus status = UpdateStatus::ok;
    if (!started_at_tick_) {  // the generator's clock starts with the component's
      if (initial_feet_ == "measured") {
        if (!start_from_measured(tick.time)) return UpdateStatus::warning;
      } else {
        generator_->reset(initial_right_, tick.time);
      }
      started_at_tick_ = true;
    }
    const msg::WalkingCommand* command = command_in_.get();
    // fresh(): a new sample since the previous update (commands from a tool or another DDS
    // vendor carry ticks of their own, so their tick says nothing).
    if (command && command_in_.fresh()) {
      const walking::CommandResult result = generator_->set_command(walking::VelocityCommand{
          command->forward_velocity(), command->lateral_velocity(), command->yaw_rate(),
          command->walk()});
      if (generator_->clamp_episode_started()) {
        report("walking_command (%.3f m/s, %.3f m/s, %.3f rad/s) beyond the limits: clamped",
               command->forward_velocity(), command->lateral_velocity(), command->yaw_rate());
        status = UpdateStatus::warning;
      } else if (result == walking::CommandResult::rejected_non_finite) {
        report("non-finite walking_command ignored (%llu so far); the last valid one holds",
               static_cast<unsigned long long>(generator_->non_finite_commands()));
        status = UpdateStatus::warning;
      }
    }

    const walking::WalkingSample& s = generator_->update();
    if (s.sample_boundary && s.mpc_status != walking::MpcStatus::optimal &&
        generator_->failed_solves() != failure_reported_) {
      failure_reported_ = generator_->failed_solves();
      report("MPC QP failed (%llu so far): %s", static_cast<unsigned long long>(failure_reported_),
             s.mpc_status == walking::MpcStatus::fallback_shifted
                 ? "following the previous plan shifted by one sample"
                 : "previous plan used up, damping the CoM acceleration");
      status = UpdateStatus::warning;
    }

    if (generator_->unplaceable_steps() != unplaceable_reported_) {
      unplaceable_reported_ = generator_->unplaceable_steps();
      report("the next step rests over an edge and no flat place within footstep_search_radius was "
             "feasible (%llu so far): it lands where the MPC put it",
             static_cast<unsigned long long>(unplaceable_reported_));
      status = UpdateStatus::warning;
    }

    msg::WalkingReference& out = reference_out_.sample();
    for (int k = 0; k < 3; ++k) {
      out.com_position()[k] = s.com_position(k);
      out.com_velocity()[k] = s.com_velocity(k);
      out.com_acceleration()[k] = s.com_acceleration(k);
    }
    out.zmp()[0] = s.zmp.x();
    out.zmp()[1] = s.zmp.y();
    out.phase(s.phase == walking::SupportPhase::double_support ? msg::SUPPORT_DOUBLE
              : s.phase == walking::SupportPhase::left_support ? msg::SUPPORT_LEFT
                                                               : msg::SUPPORT_RIGHT);
    out.phase_time_left(s.phase_time_left);  // +infinity while standing
    to_pose(s.left_foot, out.left_foot());
    to_pose(s.right_foot, out.right_foot());
    out.next_steps().resize(static_cast<std::size_t>(s.num_planned_steps));  // within capacity
    for (int j = 0; j < s.num_planned_steps; ++j) {
      const walking::PlannedStep& step = s.planned_steps[static_cast<std::size_t>(j)];
      msg::Footstep& f = out.next_steps()[static_cast<std::size_t>(j)];
      f.foot(step.foot == walking::Foot::left ? msg::FOOT_LEFT : msg::FOOT_RIGHT);
      to_pose(walking::FootReference{step.pose, 0.0, true}, f.sole_pose());
      f.landing_time(step.landing_time);
    }
    reference_out_.publish();
    return status;
  }

  void deactivate() override { started_at_tick_ = false; }

  // The walk goes on where it was: the generator's whole state (same parameters expected:
  // the horizon sizes are checked) and the component's bookkeeping.
  bool save_state(SavedState& state) const override {
    if (!generator_ || !started_at_tick_) return false;
    StateWriter out(state, "herdt_pattern_generator", 2);
    generator_->save_state(out);
    out.value(failure_reported_);
    out.value(unplaceable_reported_);
    return true;
  }
  bool restore_state(const SavedState& state) override {
    StateReader in(state, "herdt_pattern_generator", 2);
    if (!in.valid()) return false;
    generator_->restore_state(in);
    in.value(failure_reported_);
    in.value(unplaceable_reported_);
    restored_ = true;
    return true;
  }

 private:
  /// Resets the generator on the measured feet and CoM of the newest walking_status; false
  /// (and said once) while there is none or it is not usable.
  bool start_from_measured(double time) {
    const msg::WalkingStatus* s = status_in_.get();
    const auto sole = [](const msg::Pose& ankle, FootPose& out) {
      const auto& p = ankle.position();
      const auto& o = ankle.orientation();   // (w, x, y, z)
      // The sole frame is below the ankle frame: the same x, y and yaw on a foot that stands.
      out.position = Eigen::Vector2d(p[0], p[1]);
      out.yaw = std::atan2(2 * (o[0] * o[3] + o[1] * o[2]), 1 - 2 * (o[2] * o[2] + o[3] * o[3]));
      return std::isfinite(out.position.x()) && std::isfinite(out.position.y()) &&
             std::isfinite(out.yaw);
    };
    FootPose left, right;
    if (!s || !sole(s->left().measured(), left) || !sole(s->right().measured(), right) ||
        !std::isfinite(s->com_measured()[0]) || !std::isfinite(s->com_measured()[1])) {
      if (!waiting_reported_)
        report("initial_feet = measured: waiting for a walking_status with the measured feet");
      waiting_reported_ = true;
      return false;
    }
    generator_->reset(left, right, time);
    generator_->set_com_state(Eigen::Vector3d(s->com_measured()[0], 0.0, 0.0),
                              Eigen::Vector3d(s->com_measured()[1], 0.0, 0.0));
    report("started from the measured feet: right (%.3f, %.3f) m yaw %.3f rad, left (%.3f, "
           "%.3f) m yaw %.3f rad; CoM (%.3f, %.3f) m",
           right.position.x(), right.position.y(), right.yaw, left.position.x(),
           left.position.y(), left.yaw, s->com_measured()[0], s->com_measured()[1]);
    waiting_reported_ = false;
    return true;
  }

  /// The parameters left unset (right_sole, com_height, standing_feet_distance,
  /// initial_right_foot) from the robot standing in its posture; without `robot`, an error
  /// naming the first one unset.
  void take_robot_stance(const ConfigureContext& context, PatternGeneratorParameters& p,
                         std::vector<double>& right_sole, std::vector<double>& right_foot) const {
    const bool unset = right_sole.empty() || p.com_height == 0.0 || p.standing_feet_distance == 0.0 ||
                       right_foot.empty();
    if (!unset) return;
    if (robot_.empty()) {
      const char* first = right_sole.empty() ? "right_sole" : p.com_height == 0.0 ? "com_height"
                          : p.standing_feet_distance == 0.0 ? "standing_feet_distance" : "initial_right_foot";
      throw std::invalid_argument(std::string("parameter '") + first +
                                  "' is not set and no 'robot' description gives it");
    }
    const model::StandingStance stance =
        model::standing_stance(model::read_robot_parameter(robot_, context.resolve_path(robot_)));
    if (!stance.sole.axis_aligned())
      throw std::invalid_argument("robot '" + robot_ + "': the sole box is rotated in the foot frame; give right_sole");
    if (right_sole.empty()) {
      const Eigen::Vector3d& c = stance.sole.centre;
      const Eigen::Vector3d& s = stance.sole.size;
      right_sole = {c.x() - s.x() / 2, c.x() + s.x() / 2, c.y() - s.y() / 2, c.y() + s.y() / 2};
    }
    if (p.com_height == 0.0) p.com_height = stance.com_height;
    if (p.standing_feet_distance == 0.0) p.standing_feet_distance = stance.feet_distance;
    if (right_foot.empty()) right_foot = {stance.right_foot.x(), stance.right_foot.y(), stance.right_foot.z()};
  }

  InputPort<msg::WalkingCommand> command_in_;
  InputPort<msg::WalkingStatus> status_in_;
  OutputPort<msg::WalkingReference> reference_out_;
  PatternGeneratorParameters p_;
  std::int64_t horizon_ = 16, velocity_window_ = 16, stopping_steps_ = 1,
               qp_max_iterations_ = 200;
  std::vector<double> right_sole_, reachability_, initial_right_foot_;
  std::string initial_feet_, scene_, robot_;
  std::int64_t scene_seed_ = -1;
  double footstep_flatness_ = 0.005, max_footstep_tilt_ = 0.35, footstep_margin_ = 0.01;
  std::unique_ptr<SceneGround> ground_;   // before generator_: the generator points to it
  bool waiting_reported_ = false;
  FootPose initial_right_;
  std::optional<HerdtPatternGenerator> generator_;
  bool started_at_tick_ = false;
  bool restored_ = false;   // restore_state() before activate()
  std::uint64_t failure_reported_ = 0, unplaceable_reported_ = 0;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::HerdtPatternGeneratorComponent, "herdt_pattern_generator",
                "Herdt 2010 velocity-reference walking MPC: walking_command -> walking_reference")
