// joint_pd: a joint-space PD posture holder, tau = kp (q_ref - q) - kd qdot, clamped.
//
// Ports:   robot_state (in, RobotState)  ->  joint_command (out, JointCommand, effort mode)
// The reference posture is the `posture` parameter or, when it is empty, the first measured
// posture (hold where the robot starts).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "foothold/plugin.hpp"

namespace foothold::components {

class JointPd final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state_, "robot_state");
    d.output(command_, "joint_command");
    d.parameter("kp", kp_, {100.0}, "proportional gains, N m/rad (one value: all joints)",
                {0.0, 1e6});
    d.parameter("kd", kd_, {10.0}, "derivative gains, N m s/rad (one value: all joints)",
                {0.0, 1e5});
    d.parameter("posture", posture_, {}, "reference joint positions, rad (empty: the first "
                "measured posture)", {-1e3, 1e3});
    d.parameter("effort_limit", effort_limit_, 1e3, "|tau| bound, N m", {0.0, 1e6});
    d.parameter("joints", joints_, 64, "number of actuated joints of the robot", {1, 64});
  }

  void configure(const ConfigureContext&) override {
    const auto n = static_cast<std::size_t>(joints_);
    auto expand = [n](std::vector<double>& gains, const char* name) {
      if (gains.size() == 1) gains.assign(n, gains[0]);
      if (gains.size() != n)
        throw std::invalid_argument(std::string("parameter '") + name + "' has " +
                                    std::to_string(gains.size()) + " values; expected 1 or " +
                                    std::to_string(n));
    };
    expand(kp_, "kp");
    expand(kd_, "kd");
    if (!posture_.empty() && posture_.size() != n)
      throw std::invalid_argument("parameter 'posture' has " + std::to_string(posture_.size()) +
                                  " values; expected " + std::to_string(n) + " (or none)");
    reference_ = posture_;
    reference_.reserve(n);
    have_reference_ = !posture_.empty();
  }

  void activate() override {
    // Preallocate both publication slots: update() must not allocate.
    command_.preallocate([](msg::JointCommand& c) {
      c.effort().reserve(msg::MAX_JOINTS);
      c.position().reserve(msg::MAX_JOINTS);
      c.velocity().reserve(msg::MAX_JOINTS);
      c.acceleration().reserve(msg::MAX_JOINTS);
    });
  }

  UpdateStatus update(const Tick&) noexcept override {
    const msg::RobotState* state = state_.get();
    if (!state) return UpdateStatus::ok;   // nothing measured yet
    const std::size_t n = state->joint_position().size();
    if (n != kp_.size()) {
      report("robot_state has %zu joints, parameter 'joints' says %zu", n, kp_.size());
      return UpdateStatus::error;
    }
    if (!have_reference_) {
      reference_.assign(state->joint_position().begin(), state->joint_position().end());
      have_reference_ = true;
    }
    msg::JointCommand& command = command_.sample();
    command.mode(msg::COMMAND_EFFORT);
    command.effort().resize(n);
    command.position().assign(reference_.begin(), reference_.end());
    command.velocity().assign(n, 0.0);
    command.acceleration().clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double tau = kp_[i] * (reference_[i] - state->joint_position()[i]) -
                         kd_[i] * state->joint_velocity()[i];
      command.effort()[i] = std::clamp(tau, -effort_limit_, effort_limit_);
    }
    command_.publish();
    return UpdateStatus::ok;
  }

 private:
  InputPort<msg::RobotState> state_;
  OutputPort<msg::JointCommand> command_;
  std::vector<double> kp_, kd_, posture_, reference_;
  double effort_limit_ = 0;
  std::int64_t joints_ = 0;
  bool have_reference_ = false;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::JointPd, "joint_pd",
                "joint-space PD posture holder: robot_state -> joint_command (effort)")
